"""Rosgen classification of the river edges (seed 002, Génevaux et al. 2013, section 5.2).

Every edge ``node -> parent`` of a :class:`~landforge.rivernet.network.RiverNetwork` gets a
Rosgen (1994) stream type from its slope, its flow, its flow distance to the mouth and the
relief around it. The rules, in order (first match wins), with ``S`` the edge slope,
``phi`` the edge flow (the child node's flow), ``d`` the flow distance of the edge's
midpoint to the mouth and ``R`` the local relief of the child node:

1. ``S > 0.10``: ``A+`` (very steep step-pools);
2. ``0.04 < S <= 0.10``: ``A``;
3. ``d < braid_distance`` (and ``S <= 0.04``): braided, ``DA`` when ``S < 0.005``, else ``D``;
4. ``0.02 < S <= 0.04``: ``G`` (gully) when ``phi < small_flow`` and ``R >= entrenched_relief``,
   else ``B``;
5. ``S <= 0.02``: ``F`` (entrenched) when ``phi >= small_flow`` and ``R >= entrenched_relief``;
   ``E`` when ``phi < small_flow``; else ``C``.

A mouth has no edge of its own: it takes the slope of its largest incoming edge and is
classified with ``d = 0``, so it is braided (coast rule) unless that edge is steep (then it
takes the incoming edge's ``A``/``A+`` type). Mouths whose flow exceeds ``delta_flow`` are
marked as deltas.

Channel geometry per type (:func:`type_geometry`) follows Rosgen's delineative criteria;
widths come from Leopold & Maddock's hydraulic geometry ``w = a phi^b`` (:func:`channel_width`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from landforge.core.errors import ParameterError
from landforge.rivernet.network import RiverNetwork
from landforge.rivernet.types import RosgenType

__all__ = [
    "Classification",
    "RosgenParams",
    "TypeGeometry",
    "channel_depth",
    "channel_width",
    "classify",
    "local_relief",
    "type_geometry",
]

#: Slope class limits (Rosgen 1994): A+ above STEEP_A_PLUS, A above STEEP_A, B/G above
#: MODERATE, C/E/F/D below, DA below VERY_GENTLE.
STEEP_A_PLUS = 0.10
STEEP_A = 0.04
MODERATE = 0.02
VERY_GENTLE = 0.005


@dataclass(frozen=True, kw_only=True)
class RosgenParams:
    """Thresholds of :func:`classify` (slope classes are fixed, Rosgen 1994).

    Parameters
    ----------
    braid_distance : float
        Edges whose midpoint is closer than this to the mouth (flow length, metres) and
        whose slope is at most 0.04 are braided: ``D``, or ``DA`` where the slope < 0.005.
    delta_flow : float
        Mouths whose flow (m³/s) is above this are deltas.
    small_flow : float
        Flow (m³/s) separating small streams (``E`` when gentle, ``G`` gullies when moderate
        and entrenched) from larger ones (``C``, ``F``, ``B``).
    entrenched_relief : float
        Local relief (metres, :func:`local_relief`) from which a river is entrenched: gentle
        rivers with flow >= ``small_flow`` become ``F``, moderate ones with flow < ``small_flow``
        become ``G``.
    relief_radius : float
        Radius (metres) of the neighbourhood of :func:`local_relief` when no relief is given.

    Examples
    --------
    >>> RosgenParams(delta_flow=20.0).delta_flow
    20.0
    """

    braid_distance: float = 3000.0
    delta_flow: float = 50.0
    small_flow: float = 2.0
    entrenched_relief: float = 200.0
    relief_radius: float = 5000.0

    def __post_init__(self) -> None:
        for key in ("braid_distance", "delta_flow", "small_flow", "entrenched_relief"):
            v = float(getattr(self, key))
            if not np.isfinite(v) or v < 0.0:
                raise ParameterError(f"{key} must be finite and >= 0, got {v}", key=key)
        r = float(self.relief_radius)
        if not np.isfinite(r) or r <= 0.0:
            raise ParameterError(
                f"relief_radius must be finite and > 0, got {r}", key="relief_radius"
            )


@dataclass(frozen=True)
class TypeGeometry:
    """Channel geometry of one Rosgen type.

    Parameters
    ----------
    width_depth_ratio : float
        Bankfull width over mean depth.
    entrenchment : float
        Flood-prone width over bankfull width.
    sinuosity : float
        Target channel length over valley length.
    meander_wavelength_widths : float
        Meander (or wander) wavelength in bankfull widths.
    profile : tuple of (float, float)
        Bankfull cross-section, piecewise linear: ``(u, d)`` points with ``u`` the distance
        to the centreline in half-widths (0 to 1) and ``d`` the depth below the bank as a
        fraction of the channel depth (1 at the thalweg, 0 at the bank).
    """

    width_depth_ratio: float
    entrenchment: float
    sinuosity: float
    meander_wavelength_widths: float
    profile: tuple[tuple[float, float], ...]


_V = ((0.0, 1.0), (0.5, 0.75), (1.0, 0.0))
_TRAP = ((0.0, 1.0), (0.6, 0.9), (1.0, 0.0))
_U = ((0.0, 1.0), (0.7, 0.9), (0.95, 0.4), (1.0, 0.0))
_FLAT = ((0.0, 1.0), (0.85, 0.9), (1.0, 0.0))

# Rosgen (1994) delineative criteria: w/d (A < 12, B > 12, C > 12, D > 40, E < 12, F > 12,
# G < 12), entrenchment (A, F, G < 1.4; B 1.4-2.2; C, E > 2.2; D, DA wide open), sinuosity
# (A 1.0-1.2, B > 1.2, C ~1.4, E > 1.5, F, G > 1.2, D low per channel, DA variable).
_GEOMETRY: dict[RosgenType, TypeGeometry] = {
    RosgenType.A_PLUS: TypeGeometry(8.0, 1.1, 1.03, 20.0, _V),
    RosgenType.A: TypeGeometry(10.0, 1.2, 1.1, 18.0, _V),
    RosgenType.B: TypeGeometry(18.0, 1.8, 1.25, 14.0, _TRAP),
    RosgenType.C: TypeGeometry(25.0, 3.0, 1.4, 12.0, _TRAP),
    RosgenType.D: TypeGeometry(50.0, 4.0, 1.1, 14.0, _FLAT),
    RosgenType.DA: TypeGeometry(20.0, 4.5, 1.3, 12.0, _U),
    RosgenType.E: TypeGeometry(7.0, 3.5, 1.8, 10.0, _U),
    RosgenType.F: TypeGeometry(20.0, 1.2, 1.3, 12.0, _TRAP),
    RosgenType.G: TypeGeometry(8.0, 1.2, 1.25, 12.0, _V),
}

#: Leopold & Maddock hydraulic geometry: w = WIDTH_COEF * phi ** WIDTH_EXP (m, m³/s).
WIDTH_COEF = 4.0
WIDTH_EXP = 0.5


def type_geometry(t: RosgenType | int) -> TypeGeometry:
    """Channel geometry (w/d ratio, entrenchment, sinuosity, ...) of Rosgen type ``t``.

    Values: ``A+`` 8, 1.1, 1.03; ``A`` 10, 1.2, 1.1; ``B`` 18, 1.8, 1.25; ``C`` 25, 3.0, 1.4;
    ``D`` 50, 4.0, 1.1 (per braid channel); ``DA`` 20, 4.5, 1.3; ``E`` 7, 3.5, 1.8;
    ``F`` 20, 1.2, 1.3; ``G`` 8, 1.2, 1.25 (w/d, entrenchment, sinuosity).

    Examples
    --------
    >>> g = type_geometry(RosgenType.E)
    >>> g.width_depth_ratio < 12 < type_geometry(RosgenType.C).width_depth_ratio
    True
    >>> type_geometry(3).sinuosity
    1.4
    """
    try:
        key = RosgenType(int(t))
    except ValueError:
        raise ParameterError(f"t must be a RosgenType code 0..8, got {t}", key="t") from None
    return _GEOMETRY[key]


def channel_width(flow: NDArray[np.floating] | float) -> NDArray[np.float64]:
    """Bankfull width (m) from the flow (m³/s): ``w = 4 phi^0.5`` (Leopold & Maddock).

    Examples
    --------
    >>> channel_width(np.array([1.0, 25.0])).tolist()
    [4.0, 20.0]
    """
    f = np.maximum(np.asarray(flow, dtype=np.float64), 0.0)
    return WIDTH_COEF * f**WIDTH_EXP


def channel_depth(
    flow: NDArray[np.floating] | float, kind: NDArray[np.integer] | int
) -> NDArray[np.float64]:
    """Mean bankfull depth (m): the width over the type's width/depth ratio.

    Examples
    --------
    >>> channel_depth(np.array([25.0]), np.array([RosgenType.C])).tolist()
    [0.8]
    """
    wd = _WD[np.asarray(kind, dtype=np.int64)]
    return channel_width(flow) / wd


_WD = np.array([_GEOMETRY[RosgenType(k)].width_depth_ratio for k in range(9)])


@dataclass(frozen=True, eq=False)
class Classification:
    """Rosgen types of the river edges.

    Parameters
    ----------
    edge_type : ndarray, shape (n,), int8
        :class:`RosgenType` code of the edge ``node -> parent`` (mouths: see :func:`classify`).
    edge_slope : ndarray, shape (n,), float64
        Slope of that edge (drop over horizontal length); mouths: their largest incoming edge's.
    delta : ndarray, shape (n,), bool
        Mouths marked as deltas.
    params : RosgenParams
        The thresholds used.
    """

    edge_type: NDArray[np.int8]
    edge_slope: NDArray[np.float64]
    delta: NDArray[np.bool_]
    params: RosgenParams = RosgenParams()

    @staticmethod
    def type_geometry(t: RosgenType | int) -> TypeGeometry:
        """Channel geometry of type ``t`` (:func:`type_geometry`)."""
        return type_geometry(t)

    def counts(self) -> NDArray[np.int64]:
        """Number of nodes of each type (9 entries, by code)."""
        return np.bincount(self.edge_type.astype(np.int64), minlength=9)


def local_relief(network: RiverNetwork, radius: float) -> NDArray[np.float64]:
    """Relief proxy: highest node elevation within ``radius`` minus the node's elevation.

    Nearby river nodes sit below the crests, so this underestimates the relief of the
    valley sides, but it is large for rivers that run deep below their neighbours.

    Examples
    --------
    >>> net = RiverNetwork(np.array([[0.0, 0.0], [1000.0, 0.0], [0.0, 900.0]]),
    ...                    np.array([0.0, 50.0, 300.0]), np.array([-1, 0, 0]))
    >>> local_relief(net, 1500.0).tolist()
    [300.0, 250.0, 0.0]
    """
    xy, z = network.xy, network.z
    if network.n == 0:
        return np.zeros(0)
    tree = cKDTree(xy)
    nbrs = tree.query_ball_point(xy, r=float(radius))
    out = np.empty(network.n)
    for i, nb in enumerate(nbrs):
        out[i] = z[nb].max() - z[i]
    return out


def _check(name: str, a: NDArray | None, n: int) -> NDArray[np.float64]:
    if a is None:
        raise ParameterError(f"{name} is required", key=name)
    arr = np.asarray(a, dtype=np.float64)
    if arr.shape != (n,):
        raise ParameterError(f"{name} must have shape ({n},), got {arr.shape}", key=name)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite everywhere", key=name)
    return arr


def classify(
    network: RiverNetwork,
    flow: NDArray[np.floating],
    coast_distance: NDArray[np.floating],
    mouth_distance: NDArray[np.floating],
    *,
    params: RosgenParams = RosgenParams(),
    relief: NDArray[np.floating] | None = None,
) -> Classification:
    """Rosgen type of every edge of ``network`` (rules in the module docstring).

    Parameters
    ----------
    network : RiverNetwork
        The river graph.
    flow : ndarray, shape (n,)
        Flow out of each node's cell, m³/s.
    coast_distance : ndarray, shape (n,)
        Euclidean distance of each node to the contour, metres (validated; the braid rule
        uses the flow distance ``mouth_distance``, which is never shorter).
    mouth_distance : ndarray, shape (n,)
        Flow length from each node to its mouth, metres.
    params : RosgenParams
        Thresholds.
    relief : ndarray, shape (n,), optional
        Local relief (crest height above the river node, metres); :func:`local_relief`
        with ``params.relief_radius`` when omitted.

    Returns
    -------
    Classification

    Examples
    --------
    >>> net = RiverNetwork(np.array([[0.0, 0.0], [0.0, 1000.0], [0.0, 6000.0], [0, 8000.0]]),
    ...                    np.array([0.0, 2.0, 100.0, 400.0]), np.array([-1, 0, 1, 2]))
    >>> md = np.array([0.0, 1000.0, 6000.0, 8000.0])
    >>> c = classify(net, np.array([60.0, 50.0, 20.0, 1.0]), md, md, relief=np.zeros(4))
    >>> [RosgenType(t).label for t in c.edge_type], c.delta.tolist()
    (['DA', 'DA', 'C', 'A+'], [True, False, False, False])
    """
    n = network.n
    flow = _check("flow", flow, n)
    _check("coast_distance", coast_distance, n)
    md = _check("mouth_distance", mouth_distance, n)
    if not isinstance(params, RosgenParams):
        raise ParameterError(
            f"params must be a RosgenParams, got {type(params).__name__}", key="params"
        )
    rel = (
        local_relief(network, params.relief_radius)
        if relief is None
        else _check("relief", relief, n)
    )
    par = network.parent
    xy, z = network.xy, network.z
    child = np.flatnonzero(par >= 0)
    pc = par[child]
    length = np.hypot(*(xy[child] - xy[pc]).T)
    slope = np.zeros(n)
    slope[child] = (z[child] - z[pc]) / np.maximum(length, 1e-9)
    dist = md.copy()
    dist[child] = 0.5 * (md[child] + md[pc])
    # mouths: slope of their largest incoming edge, distance 0
    mouths = np.flatnonzero(par < 0)
    best = np.full(n, -1, dtype=np.int64)
    if child.size:
        o = np.lexsort((-child, flow[child], pc))  # by parent, then flow, largest id last
        srt_p, srt_c = pc[o], child[o]
        last = np.r_[srt_p[1:] != srt_p[:-1], True]
        best[srt_p[last]] = srt_c[last]
    has = best[mouths] >= 0
    slope[mouths[has]] = slope[best[mouths[has]]]
    dist[mouths] = 0.0
    t = _types(slope, flow, dist, rel, params)
    delta = np.zeros(n, dtype=bool)
    delta[mouths] = flow[mouths] > params.delta_flow
    return Classification(edge_type=t, edge_slope=slope, delta=delta, params=params)


def _types(
    slope: NDArray[np.float64],
    flow: NDArray[np.float64],
    dist: NDArray[np.float64],
    relief: NDArray[np.float64],
    p: RosgenParams,
) -> NDArray[np.int8]:
    T = RosgenType
    small = flow < p.small_flow
    entrenched = relief >= p.entrenched_relief
    gentle_t = np.where(small, T.E, np.where(entrenched, T.F, T.C))
    moderate_t = np.where(small & entrenched, T.G, T.B)
    braided_t = np.where(slope < VERY_GENTLE, T.DA, T.D)
    out = np.select(
        [slope > STEEP_A_PLUS, slope > STEEP_A, dist < p.braid_distance, slope > MODERATE],
        [T.A_PLUS, T.A, braided_t, moderate_t],
        default=gentle_t,
    )
    return out.astype(np.int8)
