"""Growth of the river network (Génevaux et al. 2013, section 4.2; seed 002).

The network grows upstream from the river mouths on the domain contour by a grammar-like
rewriting process (the paper's Table 1). Each step selects one candidate node (4.2.1),
rewrites it with a Horton-Strahler expansion rule (4.2.2), keeps the new nodes that are
compatible with the graph already built (rules 3.1/3.2), and adjusts the priority of a
candidate that could not be expanded.

Our reading of the paper
------------------------
*Axiom (rule 0).* Every mouth ``s_i`` is a node (no parent, elevation ``mouth_elevation``)
and a candidate ``alpha(s_i)`` of its priority.

*Selection (4.2.1).* Among the candidate set ``X``: ``z_min`` = lowest candidate elevation;
the admissible set ``X_zeta`` holds the candidates with ``z <= z_min + zeta``; the selected
candidate is the one of highest priority, ties broken by the lowest elevation, then by the
lowest node index (determinism). ``zeta = 0`` grows the lowlands first (networks of
similar sizes), a large ``zeta`` lets the highest priorities run ahead (one large network
and small ones, the paper's Fig. 5).

*Expansion (Table 1).* A candidate of priority 1 gets ``p`` children of priority 1, ``p``
uniform in ``[1, max_filling]`` (rule 1, "filling"). A candidate of priority ``n > 1``
gets, with probability ``pc``, one child ``n`` (2.1, river growth); with ``ps`` two children
``n - 1`` (2.2, symmetric junction); with ``pa`` children ``n`` and ``m``, ``m`` uniform in
``[1, n - 1]`` (2.3, asymmetric junction). A child lies at distance ``e`` from its parent in
the parent's upstream direction (from the grandparent to the parent; the given inward
direction at a mouth) turned by a random angle: uniform in ``+-max_turn`` for a single child
(2.1, and rule 1 with ``p = 1``); ``+-(branch_angle + jitter)``, jitter uniform in
``+-max_turn / 2``, one child on each side, for the junctions 2.2/2.3; ``p >= 2`` filling
children in ``p`` equal angular slots spanning ``+-(branch_angle + max_turn)``. The child's
elevation is ``z_parent + river_slope(midpoint) * e / order_slope_ratio ** (s - 1)`` (the
river slope map, flattened for big rivers as in Flint's law; ratio 1 is the paper's plain
map), always above the parent since the slope must be positive.

*Compatibility (3.1/3.2).* A trial point ``p`` for a child of priority ``s`` of parent
``q`` is valid when

- ``p`` and the edge midpoint are in the domain and ``d(p, contour) > eta``;
- the edge ``(p, q)`` is farther than ``r = sigma * f(s)``, ``f(s) = 1 + g (s - 1)``
  (``g = sigma_order_growth``), from every existing edge (segment-to-segment distance),
  except the edges of the river's own neighbourhood: edges with an end node fewer than
  ``r / e`` hops from ``q`` in the tree. For ``r <= e`` these are exactly the edges sharing
  ``q`` (as the paper must mean: they touch the new edge); for ``r > e`` the consecutive
  edges of the same river are at distance ``e`` at most, so ``sigma f(s) > e`` would forbid
  any growth of big rivers if they were tested. The new edge must still not touch (cross)
  those neighbourhood edges that do not end at ``q``;
- ``p`` is farther than ``r`` from the far end of every edge sharing ``q``: its incoming edge
  and its other children, including the siblings placed in the same expansion (the sibling
  separation);
- the Lipschitz bound ``|z_p - z_i| < kappa(p) |p - p_i|`` holds for every node ``i`` within
  ``lipschitz_radius`` (the parent included, which needs a river slope below ``kappa``).

Each child gets ``attempts`` random directions, tried in order; the first valid one is
instantiated (3.1: a new node and a new candidate), a child that never fits is rejected
(3.2, the ``epsilon`` rule). The expanded candidate leaves ``X`` (terminal ``tau``).

*Priority adjustment.* A candidate of priority ``n > 1`` that places no child goes back to
``X`` with priority ``n - 1`` (the river may still end in a smaller branch); at priority 1
it becomes terminal. The node's ``priority`` in the result is the one it was created with;
``info["adjusted_priority"]`` holds the last priority it was expanded at.

*Sketches.* A sketched river (polyline from its mouth upstream) is resampled to a spacing
close to ``e`` (end points kept, equal arc-length steps); its points become nodes chained
mouth -> spring with elevations from the slope map and the sketch's priority, inserted
before the growth (after the given mouths) and never rejected. Every sketched node but the
last is a candidate whose continuation is the sketch itself: its expansion only adds side
branches (2.1 adds nothing, 2.2 one side child ``n - 1``, 2.3 one side child ``m``; at
priority 1 one side child of priority 1 unless 2.1 is drawn), at ``+-(branch_angle + u
max_turn)``, ``u`` uniform in [0, 1], from the local sketch direction (the bisector of its
two edges), side drawn per attempt: a bit wider than the junctions, for the side branch must
keep its distance from the sketch's continuation. The last sketched node
is an ordinary candidate.

Growth stops when ``X`` is empty or the network holds ``max_nodes`` nodes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from landforge.core.errors import ParameterError
from landforge.rivernet import _growth_kernels as _k
from landforge.rivernet.network import RiverNetwork

__all__ = ["Domain", "GrowthParams", "grow_network", "resample_polyline"]

ScalarField = Callable[[NDArray[np.float64]], NDArray[np.float64]]

_N_BUCKETS = 1 << 16
_RND_BLOCK = 1 << 15


class Domain(Protocol):
    """What the growth needs from the input domain (its contour ``Gamma``).

    ``contains(xy)`` tells which points of an ``(k, 2)`` array are inside the domain;
    ``distance(xy)`` gives their distance to the contour (metres).
    """

    def contains(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Inside test of ``(k, 2)`` points, shape ``(k,)``."""
        ...

    def distance(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance of ``(k, 2)`` points to the contour, shape ``(k,)``."""
        ...


def _bad(key: str, value: object, allowed: str) -> ParameterError:
    return ParameterError(f"{key} = {value!r} is outside the allowed range {allowed}", key=key)


@dataclass(frozen=True, kw_only=True)
class GrowthParams:
    """Parameters of :func:`grow_network` (lengths in metres, angles in degrees).

    Parameters
    ----------
    edge_length : float
        Edge length ``e`` (> 0).
    eta : float or None
        Minimum distance of a new node to the contour; default ``0.75 e``.
    sigma : float or None
        Minimum edge-to-edge distance; default ``0.75 e``.
    sigma_order_growth : float
        ``g`` in ``f(s) = 1 + g (s - 1)``, the growth of ``sigma`` with the priority (>= 0).
    zeta : float
        Admissible elevation range of the candidate selection (>= 0).
    pc, ps, pa : float
        Probabilities of rules 2.1 (continuation), 2.2 (symmetric junction) and 2.3
        (asymmetric junction); each in [0, 1], summing to 1 (tolerance 1e-6).
    kappa : float
        Lipschitz bound of the node elevations (> 0), used when no ``kappa_field`` is given.
    lipschitz_radius : float or None
        Nodes within this distance are checked against the Lipschitz bound; default ``3 e``.
    max_filling : int
        Upper bound of the number of children of the filling rule 1 (>= 1).
    order_slope_ratio : float
        The river slope is divided by this per priority level above 1 (>= 1).
    attempts : int
        Random directions tried per new node before rule 3.2 rejects it (>= 1).
    max_turn_deg : float
        Jitter of the continuation direction, in [0, 90].
    branch_angle_deg : float
        Mean branch angle of the junction children, in [0, 90].
    max_nodes : int
        Growth stops at this many nodes (>= 1).

    Examples
    --------
    >>> p = GrowthParams(edge_length=1000.0)
    >>> p.eta_value, p.sigma_value, p.lipschitz_radius_value
    (750.0, 750.0, 3000.0)
    >>> GrowthParams(pc=0.5)
    Traceback (most recent call last):
    ...
    landforge.core.errors.ParameterError: key 'pc': pc + ps + pa must be 1 (tolerance 1e-06), got pc = 0.5, ps = 0.7, pa = 0.1, sum 1.3
    """  # noqa: E501

    edge_length: float = 2000.0
    eta: float | None = None
    sigma: float | None = None
    sigma_order_growth: float = 0.25
    zeta: float = 20.0
    pc: float = 0.2
    ps: float = 0.7
    pa: float = 0.1
    kappa: float = 0.2
    lipschitz_radius: float | None = None
    max_filling: int = 5
    order_slope_ratio: float = 1.8
    attempts: int = 6
    max_turn_deg: float = 35.0
    branch_angle_deg: float = 50.0
    max_nodes: int = 200_000

    def __post_init__(self) -> None:
        def num(key: str, lo: float, hi: float = math.inf, *, lo_open: bool = False) -> None:
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise _bad(key, v, "(a finite number)")
            if (v <= lo if lo_open else v < lo) or v > hi:
                lb = "(" if lo_open else "["
                hb = "]" if math.isfinite(hi) else "["
                raise _bad(key, v, f"{lb}{lo:g}, {hi:g}{hb}")

        def count(key: str, lo: int) -> None:
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
                raise _bad(key, v, f"integers >= {lo}")

        num("edge_length", 0.0, lo_open=True)
        for key in ("eta", "sigma", "lipschitz_radius"):
            if getattr(self, key) is not None:
                num(key, 0.0)
        num("sigma_order_growth", 0.0)
        num("zeta", 0.0)
        for key in ("pc", "ps", "pa"):
            num(key, 0.0, 1.0)
        total = self.pc + self.ps + self.pa
        if abs(total - 1.0) > 1e-6:
            raise ParameterError(
                f"pc + ps + pa must be 1 (tolerance 1e-06), got pc = {self.pc:g}, "
                f"ps = {self.ps:g}, pa = {self.pa:g}, sum {total:g}",
                key="pc",
            )
        num("kappa", 0.0, lo_open=True)
        count("max_filling", 1)
        num("order_slope_ratio", 1.0)
        count("attempts", 1)
        num("max_turn_deg", 0.0, 90.0)
        num("branch_angle_deg", 0.0, 90.0)
        count("max_nodes", 1)

    @property
    def eta_value(self) -> float:
        """``eta`` with its default resolved (``0.75 e``)."""
        return float(0.75 * self.edge_length if self.eta is None else self.eta)

    @property
    def sigma_value(self) -> float:
        """``sigma`` with its default resolved (``0.75 e``)."""
        return float(0.75 * self.edge_length if self.sigma is None else self.sigma)

    @property
    def lipschitz_radius_value(self) -> float:
        """``lipschitz_radius`` with its default resolved (``3 e``)."""
        r = self.lipschitz_radius
        return float(3.0 * self.edge_length if r is None else r)

    def edge_sigma(self, s: int | NDArray[np.integer]) -> float | NDArray[np.float64]:
        """Edge separation ``sigma f(s)`` required for a new edge of priority ``s``."""
        return self.sigma_value * (1.0 + self.sigma_order_growth * (np.asarray(s) - 1.0))


def resample_polyline(points: NDArray[np.floating], spacing: float) -> NDArray[np.float64]:
    """Resample a polyline at equal arc-length steps close to ``spacing``, keeping its ends.

    The number of steps is ``max(1, round(L / spacing))`` for a polyline of length ``L``.

    Parameters
    ----------
    points : ndarray, shape (k, 2)
        Polyline vertices, k >= 2, of positive length.
    spacing : float
        Wanted spacing (> 0).

    Returns
    -------
    ndarray, shape (steps + 1, 2)

    Examples
    --------
    >>> resample_polyline(np.array([[0.0, 0.0], [0.0, 1000.0], [500.0, 1000.0]]), 500.0)
    array([[   0.,    0.],
           [   0.,  500.],
           [   0., 1000.],
           [ 500., 1000.]])
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2 or not np.isfinite(pts).all():
        raise ParameterError(
            f"a sketch must be a finite (k, 2) array with k >= 2, got shape {pts.shape}",
            key="sketches",
        )
    if not (spacing > 0 and math.isfinite(spacing)):
        raise _bad("spacing", spacing, "(0, inf[")
    seg = np.hypot(*np.diff(pts, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    length = float(cum[-1])
    if length <= 0.0:
        raise ParameterError("a sketch has zero length (all its points coincide)", key="sketches")
    steps = max(1, round(length / spacing))
    s = np.linspace(0.0, length, steps + 1)
    out = np.stack([np.interp(s, cum, pts[:, 0]), np.interp(s, cum, pts[:, 1])], axis=1)
    out[0] = pts[0]
    out[-1] = pts[-1]
    return out


class _State:
    """Growable per-node arrays of the growth, handed to the kernels."""

    NAMES = (
        "xy", "z", "parent", "pri", "curpri", "mode", "base", "basin", "esig",
        "first_child", "next_sib", "next_n", "next_e", "cand", "cand_pos", "stamp", "work",
        "sketched",
    )  # fmt: skip

    def __init__(self, cap: int) -> None:
        self.cap = cap
        self.xy = np.zeros((cap, 2))
        self.z = np.zeros(cap)
        self.parent = np.full(cap, -1, dtype=np.int64)
        self.pri = np.zeros(cap, dtype=np.int32)
        self.curpri = np.zeros(cap, dtype=np.int32)
        self.mode = np.zeros(cap, dtype=np.int8)
        self.base = np.zeros((cap, 2))
        self.basin = np.zeros(cap, dtype=np.int32)
        self.esig = np.zeros(cap)
        self.first_child = np.full(cap, -1, dtype=np.int64)
        self.next_sib = np.full(cap, -1, dtype=np.int64)
        self.next_n = np.full(cap, -1, dtype=np.int64)
        self.next_e = np.full(cap, -1, dtype=np.int64)
        self.cand = np.full(cap, -1, dtype=np.int64)
        self.cand_pos = np.full(cap, -1, dtype=np.int64)
        self.stamp = np.full(cap, -1, dtype=np.int64)
        self.work = np.zeros(cap, dtype=np.int64)
        self.sketched = np.zeros(cap, dtype=np.bool_)

    def ensure(self, needed: int) -> None:
        if needed <= self.cap:
            return
        cap = max(needed, 2 * self.cap)
        fresh = _State(cap)
        for name in self.NAMES:
            old = getattr(self, name)
            new = getattr(fresh, name)
            new[: self.cap] = old
            setattr(self, name, new)
        self.cap = cap


def _as_points(a: object, key: str) -> NDArray[np.float64]:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ParameterError(f"{key} must have shape (m, 2), got {arr.shape}", key=key)
    if not np.isfinite(arr).all():
        raise ParameterError(f"{key} holds non-finite values", key=key)
    return arr


def _eval_field(field: ScalarField, xy: NDArray[np.float64], key: str) -> NDArray[np.float64]:
    out = np.asarray(field(xy), dtype=np.float64)
    if out.shape != (xy.shape[0],):
        out = np.broadcast_to(out, (xy.shape[0],))
    return out


def _check_positive(values: NDArray[np.float64], key: str) -> None:
    bad = ~(np.isfinite(values) & (values > 0.0))
    if bad.any():
        v = float(values[np.flatnonzero(bad)[0]])
        raise ParameterError(f"{key} must be > 0 and finite in the domain, got {v!r}", key=key)


def grow_network(
    domain: Domain,
    mouths: NDArray[np.floating],
    mouth_directions: NDArray[np.floating],
    mouth_priority: NDArray[np.integer],
    rng: np.random.Generator,
    *,
    params: GrowthParams,
    river_slope: ScalarField,
    kappa_field: ScalarField | None = None,
    sketches: Sequence[NDArray[np.floating]] = (),
    sketch_priority: Sequence[int] | None = None,
    mouth_elevation: float = 0.0,
) -> RiverNetwork:
    """Grow a hierarchical river network upstream from the mouths (paper section 4.2).

    See the module docstring for the algorithm as implemented.

    Parameters
    ----------
    domain : Domain
        The input domain (``contains`` and ``distance`` to the contour).
    mouths : ndarray, shape (m, 2)
        River mouths on the contour, world metres.
    mouth_directions : ndarray, shape (m, 2)
        Inward directions at the mouths (normalised here; non-zero).
    mouth_priority : ndarray, shape (m,), int
        Priority (Horton-Strahler index) of each mouth, >= 1.
    rng : numpy.random.Generator
        Source of all randomness.
    params : GrowthParams
        Growth parameters.
    river_slope : callable
        ``f(xy (k, 2)) -> (k,)`` river slope (m/m), > 0 wherever nodes may be placed.
    kappa_field : callable, optional
        ``f(xy (k, 2)) -> (k,)`` Lipschitz bound replacing the constant ``params.kappa``.
    sketches : sequence of ndarray (k_i, 2)
        Sketched rivers, each from its mouth (on the contour) upstream.
    sketch_priority : sequence of int, optional
        Priority of each sketch; default ``max(mouth_priority)`` (1 without mouths).
    mouth_elevation : float
        Elevation of the mouths (sea level by default).

    Returns
    -------
    RiverNetwork
        Nodes in creation order: the given mouths first (basin ``i`` is mouth ``i``), then
        the sketched nodes (each sketch's mouth starts a basin), then the grown nodes.
        ``priority`` is the priority each node was created with. ``info`` holds the rule
        counts (``rule_1``, ``rule_2_1``, ``rule_2_2``, ``rule_2_3``), ``children_proposed``,
        ``children_placed``, ``rejections`` (rule 3.2), ``failed_attempts`` by test,
        ``adjustments``, ``terminal_without_child``, ``expansions``,
        ``sketch_expansions``, ``max_nodes_reached``, ``edge_sigma`` (per node, the
        ``sigma f(s)`` its incoming edge was tested with, 0 for mouths),
        ``adjusted_priority`` (per node) and the resolved ``params``.

    Raises
    ------
    ParameterError
        Bad shapes, priorities < 1, zero mouth directions, a river slope <= 0 (or not
        finite) where a node is placed, a ``kappa_field`` <= 0.

    Examples
    --------
    >>> class Disk:
    ...     def contains(self, xy):
    ...         return np.hypot(xy[:, 0], xy[:, 1]) < 10_000.0
    ...     def distance(self, xy):
    ...         return np.abs(10_000.0 - np.hypot(xy[:, 0], xy[:, 1]))
    >>> ang = np.linspace(0.0, 2 * np.pi, 4, endpoint=False)
    >>> mouths = 10_000.0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    >>> net = grow_network(Disk(), mouths, -mouths / 10_000.0, np.full(4, 3),
    ...                    np.random.default_rng(1), params=GrowthParams(edge_length=1000.0),
    ...                    river_slope=lambda xy: np.full(len(xy), 0.02))
    >>> bool(net.n > 100), bool(np.all(net.z[net.parent[4:]] < net.z[4:]))
    (True, True)
    """
    p = params
    if not isinstance(p, GrowthParams):
        raise ParameterError(f"params must be GrowthParams, got {type(p).__name__}", key="params")
    if not isinstance(rng, np.random.Generator):
        raise ParameterError(
            f"rng must be a numpy.random.Generator, got {type(rng).__name__}", key="rng"
        )
    mouths_a = _as_points(mouths, "mouths")
    m = mouths_a.shape[0]
    dirs = _as_points(mouth_directions, "mouth_directions")
    if dirs.shape[0] != m:
        raise ParameterError(
            f"mouth_directions must have one row per mouth ({m}), got {dirs.shape[0]}",
            key="mouth_directions",
        )
    norm = np.hypot(dirs[:, 0], dirs[:, 1])
    if m and not (norm > 0).all():
        raise ParameterError("mouth_directions holds a zero vector", key="mouth_directions")
    dirs = dirs / np.where(norm > 0, norm, 1.0)[:, None]
    mp = np.broadcast_to(np.asarray(mouth_priority), (m,))
    if m and (not np.issubdtype(mp.dtype, np.integer) or mp.min() < 1):
        raise ParameterError(
            f"mouth_priority must be integers >= 1, got {mp.tolist()[:5]}", key="mouth_priority"
        )
    mp = mp.astype(np.int32)
    if not math.isfinite(mouth_elevation):
        raise _bad("mouth_elevation", mouth_elevation, "(a finite number)")
    sk_list = [resample_polyline(s, p.edge_length) for s in sketches]
    if sketch_priority is None:
        sk_pri = [int(mp.max()) if m else 1] * len(sk_list)
    else:
        sk_pri = [int(v) for v in sketch_priority]
        if len(sk_pri) != len(sk_list) or any(v < 1 for v in sk_pri):
            raise ParameterError(
                f"sketch_priority must give one integer >= 1 per sketch ({len(sk_list)}), "
                f"got {list(sketch_priority)}",
                key="sketch_priority",
            )
    if m == 0 and not sk_list:
        raise ParameterError(
            "mouths is empty and no sketch is given: nothing to grow", key="mouths"
        )

    e = float(p.edge_length)
    sigma = p.sigma_value
    lip_r = p.lipschitz_radius_value
    max_fill = int(p.max_filling)
    att = int(p.attempts)
    kmax = max(max_fill, 2)
    cell = max(e, 0.5 * lip_r, 0.5 * sigma)

    n_sk = sum(len(s) for s in sk_list)
    st = _State(max(1024, 2 * (m + n_sk)))
    head_n = np.full(_N_BUCKETS, -1, dtype=np.int64)
    head_e = np.full(_N_BUCKETS, -1, dtype=np.int64)
    fl = np.zeros(_k.N_FL)
    fl[_k.F_E] = e
    fl[_k.F_SIGMA] = sigma
    fl[_k.F_GROWTH] = p.sigma_order_growth
    fl[_k.F_ZETA] = p.zeta
    fl[_k.F_PC] = p.pc
    fl[_k.F_PS] = p.ps
    fl[_k.F_LIPR] = lip_r
    fl[_k.F_RATIO] = p.order_slope_ratio
    fl[_k.F_TURN] = math.radians(p.max_turn_deg)
    fl[_k.F_BRANCH] = math.radians(p.branch_angle_deg)
    fl[_k.F_INVCELL] = 1.0 / cell
    ints = np.zeros(_k.N_INTS, dtype=np.int64)
    ints[_k.I_MAXFILL] = max_fill
    ints[_k.I_ATTEMPTS] = att
    ints[_k.I_MAXNODES] = p.max_nodes
    ints[_k.I_MASK] = _N_BUCKETS - 1
    ints[_k.I_CUR] = -1

    def add_node(xy, z, parent, pri, mode, base, basin, esig, sketched):  # type: ignore[no-untyped-def]
        i = int(ints[_k.I_N])
        st.xy[i] = xy
        st.z[i] = z
        st.parent[i] = parent
        st.pri[i] = pri
        st.curpri[i] = pri
        st.mode[i] = mode
        st.base[i] = base
        st.basin[i] = basin
        st.esig[i] = esig
        st.sketched[i] = sketched
        ints[_k.I_N] = i + 1
        _k.register_node(
            i, st.xy, st.parent, st.first_child, st.next_sib, head_n, st.next_n, head_e,
            st.next_e, fl, ints,
        )  # fmt: skip
        _k.cand_add(i, st.cand, st.cand_pos, ints)
        return i

    # axiom: mouths, then sketched rivers (never rejected)
    if m:
        _check_positive(_eval_field(river_slope, mouths_a, "river_slope"), "river_slope")
    for i in range(m):
        add_node(mouths_a[i], mouth_elevation, -1, mp[i], 0, dirs[i], i, 0.0, False)
    for b, (pts, s) in enumerate(zip(sk_list, sk_pri, strict=True)):
        mids = 0.5 * (pts[1:] + pts[:-1])
        seg = np.diff(pts, axis=0)
        ln = np.hypot(seg[:, 0], seg[:, 1])
        slope = _eval_field(river_slope, np.concatenate([pts[:1], mids]), "river_slope")
        _check_positive(slope, "river_slope")
        zs = mouth_elevation + np.concatenate(
            [[0.0], np.cumsum(slope[1:] * ln / p.order_slope_ratio ** (s - 1))]
        )
        u = seg / np.where(ln > 0, ln, 1.0)[:, None]
        prev = -1
        for k in range(len(pts)):
            if k == 0:
                d = u[0]
            elif k == len(pts) - 1:
                d = u[-1]
            else:
                d = u[k - 1] + u[k]
                nd = math.hypot(d[0], d[1])
                d = d / nd if nd > 0 else u[k]
            mode = 0 if k == len(pts) - 1 else 1
            esig = 0.0 if k == 0 else float(p.edge_sigma(s))
            prev = add_node(pts[k], zs[k], prev, s, mode, d, m + b, esig, True)
    if int(ints[_k.I_N]) > p.max_nodes:
        ints[_k.I_FULL] = 1

    ch_pri = np.zeros(kmax, dtype=np.int32)
    pts_buf = np.zeros((2 * kmax * att, 2))
    valid = np.zeros(kmax * att, dtype=np.bool_)
    slope_buf = np.zeros(kmax * att)
    kap_buf = np.full(kmax * att, float(p.kappa))
    need = 8 + 2 * kmax * att
    rnd = rng.random(max(_RND_BLOCK, 4 * need))
    eta = p.eta_value
    do_commit = False
    while True:
        st.ensure(int(ints[_k.I_N]) + kmax + 1)
        if ints[_k.I_PTR] + need > rnd.size:
            rnd = rng.random(rnd.size)
            ints[_k.I_PTR] = 0
        c = _k.step(
            do_commit, st.xy, st.z, st.parent, st.pri, st.curpri, st.mode, st.base, st.basin,
            st.esig, st.first_child, st.next_sib, head_n, st.next_n, head_e, st.next_e,
            st.cand, st.cand_pos, st.stamp, st.work, ch_pri, pts_buf, valid, slope_buf,
            kap_buf, rnd, fl, ints,
        )  # fmt: skip
        if c < 0:
            break
        do_commit = True
        k = int(ints[_k.I_NCH]) * att
        if k == 0:
            continue
        trial = pts_buf[:k]
        inside = np.asarray(domain.contains(pts_buf[: 2 * k]), dtype=np.bool_)
        ok = inside[:k] & inside[k:]
        sel = np.flatnonzero(ok)
        if sel.size:
            ok[sel] = np.asarray(domain.distance(trial[sel]), dtype=np.float64) > eta
        valid[:k] = ok
        if not ok.any():
            continue
        slope = _eval_field(river_slope, pts_buf[k : 2 * k], "river_slope")
        _check_positive(slope[ok], "river_slope")
        slope_buf[:k] = slope
        if kappa_field is not None:
            kap = _eval_field(kappa_field, trial, "kappa_field")
            _check_positive(kap[ok], "kappa_field")
            kap_buf[:k] = kap

    n = int(ints[_k.I_N])
    counts = {
        "rule_1": _k.I_R1,
        "rule_2_1": _k.I_R21,
        "rule_2_2": _k.I_R22,
        "rule_2_3": _k.I_R23,
        "sketch_expansions": _k.I_SKETCH_EXP,
        "children_proposed": _k.I_PROPOSED,
        "children_placed": _k.I_PLACED,
        "rejections": _k.I_REJECTED,
        "adjustments": _k.I_ADJUST,
        "terminal_without_child": _k.I_TERMINAL,
        "expansions": _k.I_EXPANSIONS,
    }
    info: dict[str, object] = {key: int(ints[slot]) for key, slot in counts.items()}
    info["failed_attempts"] = {
        "domain": int(ints[_k.I_F_DOMAIN]),
        "edge_distance": int(ints[_k.I_F_EDGE]),
        "sibling_distance": int(ints[_k.I_F_SIBLING]),
        "lipschitz": int(ints[_k.I_F_LIPSCHITZ]),
    }
    info["max_nodes_reached"] = bool(ints[_k.I_FULL])
    info["candidates_left"] = int(ints[_k.I_NCAND])
    info["n_sketch_nodes"] = n_sk
    info["edge_sigma"] = st.esig[:n].tolist()
    info["adjusted_priority"] = st.curpri[:n].tolist()
    params_d = asdict(p)
    params_d.update(eta=p.eta_value, sigma=p.sigma_value, lipschitz_radius=p.lipschitz_radius_value)
    info["params"] = params_d
    return RiverNetwork(
        st.xy[:n].copy(),
        st.z[:n].copy(),
        st.parent[:n].copy(),
        priority=st.pri[:n].copy(),
        basin=st.basin[:n].copy(),
        sketched=st.sketched[:n].copy(),
        info=info,
    )
