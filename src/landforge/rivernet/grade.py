"""Grading: node elevations from the drainage area (Flint's law), once the cells are known.

The paper raises each new node above its parent by the river slope map times the edge
length, while the network grows, when no node yet knows how much water it will carry.
Real long profiles are concave: the channel slope falls with the drainage area as
``S = k_s A^-θ`` (Flint 1974; θ ≈ 0.4-0.6, Whipple & Tucker 1999). Once the cells give
every node its upstream area ``A``, :func:`grade_network` recomputes the elevations from
the mouths upward with

``z_child = z_parent + L · slope(p) · (A_child / A_ref)^-θ``

where ``slope`` is the river slope map at the edge's midpoint (so it still says how
steep the rivers are where), ``L`` the edge length and ``A_ref`` the mean cell area: a
spring's edge keeps the map's slope and a river draining a hundred cells runs
``100^θ`` times gentler. ``θ = 0`` keeps the map's slope everywhere.

The Lipschitz bound of the growth (``|z_i - z_j| < κ d_ij`` between nodes closer than
``radius``) is then restored by raising the lower node of a violating pair together
with everything upstream of it (which keeps every river descending), until no pair
violates it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from landforge.core.errors import ParameterError
from landforge.rivernet.network import RiverNetwork

__all__ = ["grade_network", "lipschitz_violations"]


def lipschitz_violations(
    network: RiverNetwork, kappa: float, radius: float
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Pairs ``(i, j)`` of nodes closer than ``radius`` with ``|z_i - z_j| >= κ d_ij``,
    and by how much each exceeds the bound (metres).

    Examples
    --------
    >>> net = RiverNetwork(np.array([[0.0, 0.0], [100.0, 0.0]]), np.array([0.0, 50.0]),
    ...                    np.array([-1, 0]))
    >>> pairs, excess = lipschitz_violations(net, 0.2, 500.0)
    >>> pairs.tolist(), excess.tolist()
    ([[0, 1]], [30.0])
    """
    if network.n < 2:
        return np.zeros((0, 2), np.int64), np.zeros(0)
    pairs = cKDTree(network.xy).query_pairs(radius, output_type="ndarray").astype(np.int64)
    if pairs.size == 0:
        return np.zeros((0, 2), np.int64), np.zeros(0)
    d = np.hypot(*(network.xy[pairs[:, 0]] - network.xy[pairs[:, 1]]).T)
    excess = np.abs(network.z[pairs[:, 0]] - network.z[pairs[:, 1]]) - kappa * d
    bad = excess >= 0.0
    return pairs[bad], excess[bad]


def grade_network(
    network: RiverNetwork,
    upstream_area: NDArray[np.floating],
    river_slope: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    *,
    theta: float = 0.45,
    reference_area: float | None = None,
    kappa: float = 0.2,
    radius: float | None = None,
    max_rounds: int = 200,
) -> RiverNetwork:
    """The network with elevations graded by Flint's law, Lipschitz bound restored.

    Parameters
    ----------
    network : RiverNetwork
        The grown network (its mouths keep their elevations).
    upstream_area : ndarray
        Drainage area of every node, m² (``Segmentation.upstream_area``).
    river_slope : callable
        The river slope map, ``f(xy) -> slope`` (m/m, > 0).
    theta : float
        Concavity θ, 0 to 1 (0 keeps the map's slope).
    reference_area : float, optional
        Area at which a river has the map's slope; default the mean cell area.
    kappa : float
        Lipschitz bound (m/m) between nodes closer than ``radius``.
    radius : float, optional
        Reach of the Lipschitz bound; default three mean edge lengths.
    max_rounds : int
        Most raising rounds; the network's ``info["lipschitz_violations"]`` says how many
        pairs still break the bound if they run out (0 normally).

    Returns
    -------
    RiverNetwork
        The same topology with new ``z``; ``info`` gains ``grade``.

    Examples
    --------
    >>> net = RiverNetwork(np.array([[0.0, 0.0], [0.0, 1000.0], [0.0, 2000.0]]),
    ...                    np.zeros(3), np.array([-1, 0, 1]))
    >>> g = grade_network(net, np.array([4e6, 2e6, 1e6]), lambda p: np.full(len(p), 0.01),
    ...                   theta=0.5, reference_area=1e6)
    >>> np.round(g.z, 3).tolist()
    [0.0, 7.071, 17.071]
    """
    if not (math.isfinite(theta) and 0.0 <= theta <= 1.0):
        raise ParameterError(f"concavity {theta!r} is outside [0, 1]", key="concavity")
    if not (math.isfinite(kappa) and kappa > 0):
        raise ParameterError(f"kappa {kappa!r} must be > 0", key="kappa")
    area = np.asarray(upstream_area, dtype=np.float64)
    n = network.n
    if area.shape != (n,):
        raise ParameterError(f"upstream_area must have {n} values, got {area.shape}", key="area")
    par = network.parent
    child = np.flatnonzero(par >= 0)
    xy = network.xy
    length = np.hypot(*(xy[child] - xy[par[child]]).T)
    if reference_area is None:
        reference_area = float(area[network.mouths].sum() / max(n, 1))
    a_ref = max(float(reference_area), 1e-9)
    mid = 0.5 * (xy[child] + xy[par[child]])
    slope = np.asarray(river_slope(mid), dtype=np.float64)
    if slope.size and not np.all(slope > 0):
        raise ParameterError("river_slope must be > 0 everywhere", key="river_slope")
    rise = np.zeros(n)
    rise[child] = length * slope * np.maximum(area[child] / a_ref, 1e-12) ** (-theta)
    z = np.array(network.z, dtype=np.float64)
    for i in network.topological_order:
        if par[i] >= 0:
            z[i] = z[par[i]] + rise[i]
    if radius is None:
        radius = 3.0 * float(length.mean()) if length.size else 0.0
    graded = RiverNetwork(xy, z, par, network.priority, network.basin, network.sketched,
                          dict(network.info))  # fmt: skip
    rounds = 0
    pairs, excess = lipschitz_violations(graded, kappa, radius)
    order = network.topological_order
    while pairs.size and rounds < max_rounds:
        rounds += 1
        lo = np.where(z[pairs[:, 0]] < z[pairs[:, 1]], pairs[:, 0], pairs[:, 1])
        need = np.zeros(n)
        # raise by the excess plus a margin, so the pair ends strictly inside the bound
        np.maximum.at(need, lo, excess + 1e-6 * (1.0 + np.abs(z[lo])))
        need[par < 0] = 0.0  # mouths stay at sea level
        if not need.any():
            break
        # a node rises by the most any of its downstream nodes (or itself) needs: every
        # river keeps descending and every raised node's upstream rises with it
        raise_by = need.copy()
        for i in order:
            p = par[i]
            if p >= 0 and raise_by[p] > raise_by[i]:
                raise_by[i] = raise_by[p]
        z = z + raise_by
        graded = RiverNetwork(xy, z, par, network.priority, network.basin, network.sketched,
                              dict(network.info))  # fmt: skip
        pairs, excess = lipschitz_violations(graded, kappa, radius)
    info = dict(network.info)
    info["grade"] = {
        "concavity": theta,
        "reference_area": a_ref,
        "rounds": rounds,
        "lipschitz_violations": int(pairs.shape[0]),
    }
    return RiverNetwork(xy, z, par, network.priority, network.basin, network.sketched, info)
