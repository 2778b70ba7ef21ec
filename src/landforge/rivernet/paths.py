"""River paths: junctions inside the cells and refinement by Rosgen type (seed 002, section 6.1).

:func:`build_paths` turns every edge ``child -> parent`` of a river network into a polyline.

Junctions (paper Fig. 12). Inside the cell of a node ``N`` with two or more upstream edges,
the main entry (largest flow) runs straight through ``N`` to the outlet; the other entries
are joined to it one after the other at confluences ``k0, k1, ...`` placed on the main
path within a disk of radius ``r_N = min(e/3, 0.3 * shortest incident edge)`` around
``N``. An entry joins the leg (main entry or outlet) it is angularly closer to; on each
leg, entries closer in angle to the leg join farther from ``N``, so the junction paths are
nested and never cross. The last leg of a tributary meets the main path at the junction
angle ``alpha = 35 deg + 50 deg * (1 - min(phi_t, phi_m) / max(phi_t, phi_m))`` between
the tributary's flow direction and the main river's (``phi_t`` the tributary's flow,
``phi_m`` the main river's flow at the confluence): about 35 degrees for equal flows,
nearly perpendicular for very different ones. Where that approach would cross another
junction path, the tributary joins along the straight chord instead.

Refinement (paper Fig. 13). Between the junction disks each path is subdivided into pieces
shorter than ``max_segment`` and its direction angle perturbed by type: ``A+``/``A`` random
straight steps, ``B``/``D``/``DA``/``F``/``G`` gentle winding (a sum of three random
sines), ``C``/``E`` sine-generated meanders of wavelength ``max(12 widths, 2.5
max_segment)`` (10 widths for ``E``) whose sinuosity approaches the type's
(:func:`~landforge.rivernet.rosgen.type_geometry`). The perturbation vanishes at both ends
and its lateral excursion is capped at ``sigma / 4 = 3 e / 16``; any path that still
crosses a path of another edge is rebuilt straight (and side channels that cross are
dropped). ``D`` reaches split into 2-3 channels around islands that rejoin; ``DA`` reaches
carry one long second channel. At a delta mouth, ``delta_channels`` distributaries fan
out seawards from a point of the main path upstream of the mouth and end past it, 1 m
below the mouth.

Elevations are interpolated by arc length between the elevations of the nodes a path
joins (at a confluence: the confluence's elevation on the main path, capped halfway
between the node and the tributary's start so that every path descends strictly), widths
from the flow carried at each vertex (``w = 4 phi^0.5``), depths from the type's
width/depth ratio.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq
from scipy.special import j0

from landforge.core.errors import ParameterError
from landforge.rivernet import _paths_kernels as _k
from landforge.rivernet.network import RiverNetwork
from landforge.rivernet.rosgen import Classification, channel_width, type_geometry
from landforge.rivernet.types import RosgenType

__all__ = ["RiverPaths", "RiverSegments", "build_paths", "junction_angle"]

T = RosgenType
_NT = 9
_MODE = np.array(
    [
        _k.MODE_STEPS,  # A+
        _k.MODE_STEPS,  # A
        _k.MODE_WIND,  # B
        _k.MODE_MEANDER,  # C
        _k.MODE_WIND,  # D
        _k.MODE_WIND,  # DA
        _k.MODE_MEANDER,  # E
        _k.MODE_WIND,  # F
        _k.MODE_WIND,  # G
    ],
    dtype=np.int64,
)
_GEOM = [type_geometry(t) for t in range(_NT)]
_SIN = np.array([g.sinuosity for g in _GEOM])
_WD = np.array([g.width_depth_ratio for g in _GEOM])
_WLW = np.array([g.meander_wavelength_widths for g in _GEOM])


def _omega(t: int) -> float:
    s = _SIN[t]
    if _MODE[t] == _k.MODE_MEANDER:  # sine-generated curve: sinuosity 1 / J0(omega)
        return float(brentq(lambda w: j0(w) - 1.0 / s, 0.0, 2.404))
    return math.sqrt(2.0 * math.log(s))  # Gaussian angles: E[cos] = exp(-sigma^2 / 2)


_OMEGA = np.array([_omega(t) for t in range(_NT)])


def _amp_coef(w: float) -> float:
    """Lateral half-amplitude of a sine-generated curve over its arc wavelength."""
    u = np.linspace(0.0, math.pi / 2, 201)
    return float(np.trapezoid(np.sin(w * np.cos(u)), u) / (2.0 * math.pi))


_AMP = np.array([_amp_coef(_OMEGA[t]) for t in range(_NT)])
DELTA_DROP = 1.0
"""Distributaries end this many metres below the mouth."""


def junction_angle(phi_a: float, phi_b: float) -> float:
    """Junction angle (degrees) of two rivers of flows ``phi_a`` and ``phi_b``.

    ``35 + 50 (1 - min / max)``: 35 degrees for equal flows, 85 for very unequal ones.

    Examples
    --------
    >>> junction_angle(10.0, 10.0), junction_angle(1.0, 100.0)
    (35.0, 84.5)
    """
    lo, hi = sorted((max(float(phi_a), 0.0), max(float(phi_b), 0.0)))
    return 35.0 + 50.0 * (1.0 - (lo / hi if hi > 0 else 1.0))


class RiverSegments(NamedTuple):
    """Consecutive vertex pairs of :class:`RiverPaths`, for building river primitives."""

    a_xy: NDArray[np.float64]
    b_xy: NDArray[np.float64]
    za: NDArray[np.float64]
    zb: NDArray[np.float64]
    half_width: NDArray[np.float64]
    depth: NDArray[np.float64]
    kind: NDArray[np.int8]
    polyline: NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class RiverPaths:
    """Refined river polylines, flattened: polyline ``k``'s vertices are
    ``xy[indptr[k]:indptr[k + 1]]``, from upstream to downstream.

    Parameters
    ----------
    xy : ndarray, shape (m, 2), float64
        Vertices, world metres.
    z : ndarray, shape (m,), float64
        River surface elevation, strictly decreasing along each polyline.
    width, depth : ndarray, shape (m,), float64
        Bankfull width and depth at each vertex, metres.
    indptr : ndarray, shape (k + 1,), int64
        Polyline offsets.
    kind : ndarray, shape (k,), int8
        :class:`RosgenType` code of each polyline.
    order : ndarray, shape (k,), int32
        Horton-Strahler number of the edge's child node (the mouth's for distributaries).
    flow : ndarray, shape (k,), float64
        Flow carried, m³/s (a channel's share for braid channels and distributaries).
    edge : ndarray, shape (k,), int64
        Child node of the network edge carried; -1 for delta distributaries. Polylines
        ``0 .. n_edges - 1`` carry the edges in :attr:`RiverNetwork.edges` order; braid
        channels (same ``edge`` as their reach) and distributaries follow.
    """

    xy: NDArray[np.float64]
    z: NDArray[np.float64]
    width: NDArray[np.float64]
    depth: NDArray[np.float64]
    indptr: NDArray[np.int64]
    kind: NDArray[np.int8]
    order: NDArray[np.int32]
    flow: NDArray[np.float64]
    edge: NDArray[np.int64]

    @property
    def n_polylines(self) -> int:
        """Number of polylines."""
        return int(self.indptr.size - 1)

    def polyline(self, k: int) -> NDArray[np.float64]:
        """Vertices of polyline ``k``, shape (v, 2)."""
        return self.xy[self.indptr[k] : self.indptr[k + 1]]

    def segments(self) -> RiverSegments:
        """Every pair of consecutive vertices with its attributes.

        Returns
        -------
        RiverSegments
            ``(a_xy, b_xy, za, zb, half_width, depth, kind, polyline)``; ``half_width`` and
            ``depth`` are the means of the two vertices'.

        Examples
        --------
        >>> net = RiverNetwork(np.array([[0.0, 0.0], [0.0, 1000.0]]), np.array([0.0, 30.0]),
        ...                    np.array([-1, 0]))
        >>> cls = Classification(edge_type=np.array([2, 2], np.int8),
        ...                      edge_slope=np.full(2, 0.03), delta=np.zeros(2, bool))
        >>> p = build_paths(net, cls, np.array([2.0, 1.0]), np.random.default_rng(0))
        >>> seg = p.segments()
        >>> bool(np.all(seg.za > seg.zb)), int(seg.polyline.max())
        (True, 0)
        """
        counts = np.diff(self.indptr)
        pid = np.repeat(np.arange(counts.size, dtype=np.int64), np.maximum(counts - 1, 0))
        a = np.ones(self.xy.shape[0], dtype=bool)
        a[self.indptr[1:] - 1] = False
        ia = np.flatnonzero(a)
        ib = ia + 1
        return RiverSegments(
            self.xy[ia],
            self.xy[ib],
            self.z[ia],
            self.z[ib],
            0.25 * (self.width[ia] + self.width[ib]),
            0.5 * (self.depth[ia] + self.depth[ib]),
            self.kind[pid],
            pid,
        )


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    n = np.hypot(v[..., 0], v[..., 1])
    return v / np.maximum(n, 1e-12)[..., None]


def _rot(v: tuple[float, float], a: float) -> tuple[float, float]:
    c, s = math.cos(a), math.sin(a)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def _ang(u: tuple[float, float], v: tuple[float, float]) -> float:
    """Counter-clockwise angle from u to v in [0, 2 pi)."""
    a = math.atan2(u[0] * v[1] - u[1] * v[0], u[0] * v[0] + u[1] * v[1])
    return a + 2.0 * math.pi if a < 0.0 else a


def _cross(p, q, r, s) -> bool:
    """Proper or touching intersection of segments pq and rs, end points excluded."""

    def o(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2, d3, d4 = o(r, s, p), o(r, s, q), o(p, q, r), o(p, q, s)
    return (d1 * d2 < 0.0) and (d3 * d4 < 0.0)


class _Junction:
    """Junction layout of one node: where each tributary joins and how."""

    __slots__ = ("approach", "down", "fan", "up")

    def __init__(self) -> None:
        self.up: list[tuple[float, int]] = []  # (s along main entry, tributary), far to near
        self.down: list[tuple[float, int]] = []  # (s along outlet, tributary), near to far
        self.approach: dict[int, tuple[float, float] | None] = {}
        self.fan: float = 0.0  # distance of the delta fan point upstream of a mouth


def _check_inputs(network, classification, flow, max_segment, meander, delta_channels, el):
    if not isinstance(network, RiverNetwork):
        raise ParameterError(
            f"network must be a RiverNetwork, got {type(network).__name__}", key="network"
        )
    n = network.n
    f = np.asarray(flow, dtype=np.float64)
    if f.shape != (n,) or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ParameterError(f"flow must be {n} finite values >= 0", key="flow")
    et = np.asarray(classification.edge_type)
    if et.shape != (n,) or (et.size and (et.min() < 0 or et.max() > 8)):
        raise ParameterError(
            f"classification.edge_type must be {n} codes in 0..8", key="classification"
        )
    if not (np.isfinite(max_segment) and max_segment > 0):
        raise ParameterError(f"max_segment must be > 0, got {max_segment}", key="max_segment")
    if not (np.isfinite(meander) and 0.0 <= meander <= 2.0):
        raise ParameterError(f"meander must be in [0, 2], got {meander}", key="meander")
    if not (isinstance(delta_channels, (int, np.integer)) and 0 <= delta_channels <= 8):
        raise ParameterError(
            f"delta_channels must be an integer in [0, 8], got {delta_channels}",
            key="delta_channels",
        )
    if not (np.isfinite(el) and el > 0):
        raise ParameterError(f"edge_length must be > 0, got {el}", key="edge_length")
    return f, et.astype(np.int64)


def build_paths(
    network: RiverNetwork,
    classification: Classification,
    flow: NDArray[np.floating],
    rng: np.random.Generator,
    *,
    max_segment: float = 250.0,
    meander: float = 1.0,
    delta_channels: int = 3,
    edge_length: float | None = None,
) -> RiverPaths:
    """River polylines of every edge, with junctions, type-dependent windings and deltas.

    Parameters
    ----------
    network : RiverNetwork
        The river graph.
    classification : Classification
        Rosgen types and deltas (:func:`~landforge.rivernet.rosgen.classify`).
    flow : ndarray, shape (n,)
        Flow out of each node's cell, m³/s.
    rng : numpy.random.Generator
        Source of all randomness.
    max_segment : float
        Longest sub-segment, metres.
    meander : float
        Scale of the windings, 0 (straight) to 2.
    delta_channels : int
        Distributaries of each delta (0 to 8).
    edge_length : float, optional
        Growth edge length ``e``, metres; ``network.info["edge_length"]`` or 2000 if omitted.

    Returns
    -------
    RiverPaths

    Examples
    --------
    >>> net = RiverNetwork(np.array([[0.0, 0.0], [0.0, 2000.0], [-1500.0, 3500.0],
    ...                              [1500.0, 3500.0]]), np.array([0.0, 20.0, 60.0, 70.0]),
    ...                    np.array([-1, 0, 1, 1]))
    >>> cls = Classification(edge_type=np.array([3, 3, 2, 2], np.int8),
    ...                      edge_slope=np.zeros(4), delta=np.zeros(4, bool))
    >>> p = build_paths(net, cls, np.array([9.0, 8.0, 3.0, 5.0]), np.random.default_rng(1))
    >>> p.n_polylines, p.edge.tolist()
    (3, [1, 2, 3])
    >>> bool(np.allclose(p.polyline(1)[0], [-1500.0, 3500.0]))
    True
    """
    el = float(network.info.get("edge_length", 2000.0) if edge_length is None else edge_length)
    flow, etype = _check_inputs(
        network, classification, flow, float(max_segment), float(meander), delta_channels, el
    )
    max_segment = float(max_segment)
    n = network.n
    xy = network.xy
    par = network.parent
    delta = np.asarray(classification.delta, dtype=bool)
    if delta_channels == 0:
        delta = np.zeros(n, dtype=bool)
    acap_all = 0.75 * el / 4.0
    kptr_c, kids = network.children()
    nk = np.diff(kptr_c)

    # main child per node: largest flow, then lowest index
    main = np.full(n, -1, dtype=np.int64)
    child = np.flatnonzero(par >= 0)
    if child.size:
        o = np.lexsort((-child, flow[child], par[child]))
        sp_, sc_ = par[child][o], child[o]
        last = np.r_[sp_[1:] != sp_[:-1], True]
        main[sp_[last]] = sc_[last]
    elen = np.zeros(n)
    elen[child] = np.hypot(*(xy[child] - xy[par[child]]).T)
    # shortest incident edge per node
    minlen = np.full(n, np.inf)
    minlen[child] = elen[child]
    np.minimum.at(minlen, par[child], elen[child])
    radius = np.where((nk >= 2) | (delta & (nk >= 1)), np.minimum(el / 4.0, 0.25 * minlen), 0.0)
    radius[~np.isfinite(radius)] = 0.0
    u_out = np.zeros((n, 2))
    u_out[child] = _unit(xy[par[child]] - xy[child])
    u_in = np.zeros((n, 2))
    hasm = main >= 0
    u_in[hasm] = _unit(xy[main[hasm]] - xy[hasm])
    mouths = np.flatnonzero(par < 0)
    u_out[mouths] = -u_in[mouths]

    # ------------------------------------------------------------------ junctions
    junc: dict[int, _Junction] = {}
    is_trib = np.zeros(n, dtype=bool)
    for node in np.flatnonzero(radius > 0.0):
        junc[int(node)] = _junction(int(node), xy, flow, kids[kptr_c[node] : kptr_c[node + 1]],
                                    int(main[node]), u_in[node], u_out[node], radius[node],
                                    par[node] < 0, bool(delta[node]))  # fmt: skip
    for j in junc.values():
        for _, t in j.up + j.down:
            is_trib[t] = True

    # ------------------------------------------------------------------ anchors
    n_edges = child.size
    pos = np.full(n, -1, dtype=np.int64)
    pos[child] = np.arange(n_edges)
    anchors: list[tuple[float, float]] = []
    a_ptr = [0]
    mid_pair = np.full(n_edges, -1, dtype=np.int64)  # anchor index of the middle's start
    k_anchor: dict[tuple[int, int], int] = {}  # (node, tributary) -> anchor index of K
    end_anchor: dict[int, int] = {}  # tributary -> anchor index of its K (own copy)
    fan_anchor: dict[int, int] = {}
    for c in child:
        c = int(c)
        nd = int(par[c])
        pc, pn = xy[c], xy[nd]
        anchors.append((pc[0], pc[1]))
        jc = junc.get(c)
        rc = radius[c]
        if jc is not None:
            uo = u_out[c]
            for s, t in jc.down:
                k_anchor[(c, t)] = len(anchors)
                anchors.append((pc[0] + s * uo[0], pc[1] + s * uo[1]))
            anchors.append((pc[0] + rc * uo[0], pc[1] + rc * uo[1]))
        mid_pair[pos[c]] = len(anchors) - 1
        rn = radius[nd]
        jn = junc.get(nd)
        if jn is None:
            anchors.append((pn[0], pn[1]))
        else:
            v = _unit(pc - pn)
            anchors.append((pn[0] + rn * v[0], pn[1] + rn * v[1]))
            if main[nd] == c:
                ui = u_in[nd]
                for s, t in jn.up:
                    k_anchor[(nd, t)] = len(anchors)
                    anchors.append((pn[0] + s * ui[0], pn[1] + s * ui[1]))
                if jn.fan > 0.0:
                    fan_anchor[nd] = len(anchors)
                    anchors.append((pn[0] + jn.fan * ui[0], pn[1] + jn.fan * ui[1]))
                anchors.append((pn[0], pn[1]))
            else:
                ap = jn.approach.get(c)
                if ap is not None:
                    anchors.append(ap)
                end_anchor[c] = len(anchors)
                anchors.append((np.nan, np.nan))  # K: filled below from the receiver's anchor
        a_ptr.append(len(anchors))
    # delta distributaries: (mouth, start anchor kind) polylines of 2-3 anchors
    dist_info: list[tuple[int, bool]] = []
    for m in mouths:
        m = int(m)
        if not delta[m] or main[m] < 0 or m not in fan_anchor:
            continue
        pm = xy[m]
        sea = u_out[m]
        nrm = (-sea[1], sea[0])
        r = radius[m]
        kd = int(delta_channels)
        for jd in range(kd):
            off = 0.0 if kd == 1 else 0.5 * r * (2.0 * jd - (kd - 1)) / (kd - 1)
            centre = abs(off) < 1e-9
            start = (pm[0], pm[1]) if centre else anchors[fan_anchor[m]]
            endp = (
                pm[0] + 0.45 * r * sea[0] + off * nrm[0],
                pm[1] + 0.45 * r * sea[1] + off * nrm[1],
            )
            anchors.append(start)
            if not centre:
                anchors.append((pm[0] + 0.1 * r * sea[0] + 0.45 * off * nrm[0],
                                pm[1] + 0.1 * r * sea[1] + 0.45 * off * nrm[1]))  # fmt: skip
            anchors.append(endp)
            a_ptr.append(len(anchors))
            dist_info.append((m, centre))
    anc = np.array(anchors, dtype=np.float64).reshape(-1, 2)
    a_ptr_arr = np.array(a_ptr, dtype=np.int64)
    # receivers: tributary t of node N joins on main[N]'s polyline (up leg) or N's (down leg)
    recv_poly = {}
    for nd, j in junc.items():
        for _, t in j.up:
            anc[end_anchor[t]] = anc[k_anchor[(nd, t)]]
            recv_poly[t] = (pos[main[nd]], k_anchor[(nd, t)])
        for _, t in j.down:
            anc[end_anchor[t]] = anc[k_anchor[(nd, t)]]
            recv_poly[t] = (pos[nd], k_anchor[(nd, t)])
    n_pl_base = a_ptr_arr.size - 1

    # ------------------------------------------------------------------ pairs
    pl_of_anchor = np.repeat(np.arange(n_pl_base), np.diff(a_ptr_arr))
    is_pair = np.ones(anc.shape[0], dtype=bool)
    is_pair[a_ptr_arr[1:] - 1] = False
    pair_a = np.flatnonzero(is_pair)
    pair_pl = pl_of_anchor[pair_a]
    plen = np.hypot(*(anc[pair_a + 1] - anc[pair_a]).T)
    is_mid = np.zeros(pair_a.size, dtype=bool)
    mid_idx = np.searchsorted(pair_a, mid_pair)
    is_mid[mid_idx] = True
    # per-edge refinement parameters
    ce = child
    kt = etype[ce]
    w_edge = channel_width(flow[ce])
    mode = _MODE[kt].copy()
    omega = _OMEGA[kt] * meander
    lam = np.maximum(_WLW[kt] * w_edge, 2.5 * max_segment) * _SIN[kt]
    braid = np.isin(kt, (T.D, T.DA))
    braid_y = np.where(braid, np.minimum(0.5 * acap_all, np.maximum(8.0 * w_edge, 60.0)), 0.0)
    acap = acap_all - braid_y
    meand = mode == _k.MODE_MEANDER
    lam[meand] = np.minimum(lam[meand], 0.95 * acap[meand] / _AMP[kt[meand]])
    lam = np.maximum(lam, 4.0)
    h = np.where(
        mode == _k.MODE_STEPS, 0.6 * max_segment, np.minimum(0.6 * max_segment, lam / 12.0)
    )
    h = np.maximum(h, 1e-3)
    mid_len = plen[mid_idx]
    arc = mid_len * np.where(mode == _k.MODE_STRAIGHT, 1.0, _SIN[kt])
    phases = np.zeros((pair_a.size, 4))
    phases[mid_idx] = rng.random((n_edges, 4))
    straight_m = np.maximum(np.ceil(plen / (0.95 * max_segment)), 1).astype(np.int64)
    mid_m = np.maximum(np.ceil(arc / h), 1).astype(np.int64)
    mid_m_straight = np.maximum(np.ceil(mid_len / (0.95 * max_segment)), 1).astype(np.int64)
    max_rnd = int(mid_m.sum()) + 1
    normals_all = rng.standard_normal(max_rnd)
    flat = np.zeros(n_edges, dtype=bool)  # edges rebuilt straight after a crossing
    n_braid_rnd = rng.random((n_edges, 2))

    for _attempt in range(4):
        pm_ = np.where(flat | (omega <= 0.0), mid_m_straight, mid_m)
        pmode = np.where(flat, _k.MODE_STRAIGHT, mode)
        pair_m = straight_m.copy()
        pair_m[mid_idx] = pm_
        pair_mode = np.zeros(pair_a.size, dtype=np.int64)
        pair_mode[mid_idx] = pmode
        pair_par = np.zeros((pair_a.size, 4))
        pair_par[mid_idx, 0] = omega
        pair_par[mid_idx, 1] = lam
        pair_par[mid_idx, 2] = np.where(flat, mid_len, arc)
        pair_par[mid_idx, 3] = acap
        nrm_off = np.zeros(pair_a.size, dtype=np.int64)
        nrm_off[mid_idx] = np.r_[0, np.cumsum(mid_m)[:-1]]
        # vertex offsets: each polyline has sum(pair_m) + 1 vertices
        vcount = np.bincount(pair_pl, weights=pair_m, minlength=n_pl_base).astype(np.int64) + 1
        indptr = np.zeros(n_pl_base + 1, dtype=np.int64)
        np.cumsum(vcount, out=indptr[1:])
        # vertex of each pair's first anchor
        csum = np.cumsum(pair_m) - pair_m
        first_pair = np.searchsorted(pair_pl, np.arange(n_pl_base))
        pair_v = indptr[pair_pl] + csum - csum[first_pair][pair_pl]
        vxy = np.empty((indptr[-1], 2))
        _k.fill_pairs(anc, pair_a, pair_v, pair_m, pair_mode, pair_par, normals_all, nrm_off,
                      phases, vxy)  # fmt: skip
        last_v = indptr[1:] - 1
        vxy[last_v] = anc[a_ptr_arr[1:] - 1]
        anchor_v = np.empty(anc.shape[0], dtype=np.int64)
        anchor_v[pair_a] = pair_v
        anchor_v[a_ptr_arr[1:] - 1] = last_v
        # braid channels
        bxy, bptr, binfo = _braids(vxy, anchor_v, mid_pair, pair_a, a_ptr_arr, ce, kt, w_edge,
                                   braid_y, flat, max_segment, n_braid_rnd)  # fmt: skip
        all_xy = np.concatenate([vxy, bxy]) if bxy.shape[0] else vxy
        all_ptr = np.concatenate([indptr, indptr[-1] + bptr[1:]])
        group = np.concatenate([
            ce, -2 - np.arange(len(dist_info), dtype=np.int64),
            np.array([b[0] for b in binfo], dtype=np.int64),
        ])  # fmt: skip
        hit = _k.crossings(all_xy, all_ptr, group, max(max_segment, 1.0))
        bad_edge = hit[:n_edges] & ~flat
        bad_dist = hit[n_edges:n_pl_base]
        bad_braid = hit[n_pl_base:]
        if not bad_edge.any():
            break
        flat |= bad_edge
    # side channels and distributaries that still cross another edge are dropped
    return _finish(network, etype, flow, main, junc, recv_poly, pos, ce, kt, vxy, indptr,
                   anchor_v, k_anchor, end_anchor, fan_anchor, dist_info, bxy, bptr, binfo,
                   ~bad_braid, ~bad_dist, n_edges, int(delta_channels), nk)  # fmt: skip


def _junction(node, xy, flow, kids, main, u_in, u_out, r, is_mouth, is_delta) -> _Junction:
    """Where and how each non-main entry of ``node`` joins the main path (module docstring)."""
    j = _Junction()
    pn = (float(xy[node, 0]), float(xy[node, 1]))
    uo = (float(u_out[0]), float(u_out[1]))
    ui = (float(u_in[0]), float(u_in[1]))
    phi_ccw = _ang(uo, ui)
    up: list[tuple[float, int, int]] = []
    down: list[tuple[float, int, int]] = []
    for t in kids:
        t = int(t)
        if t == main:
            continue
        d = xy[t] - xy[node]
        ln = math.hypot(d[0], d[1])
        v = (d[0] / ln, d[1] / ln) if ln > 0 else ui
        psi_ccw = _ang(uo, v)
        if psi_ccw < phi_ccw:
            side, psi, phi = 1, psi_ccw, phi_ccw
        else:
            side, psi, phi = -1, 2.0 * math.pi - psi_ccw, 2.0 * math.pi - phi_ccw
        if is_mouth or psi >= 0.5 * phi:
            up.append((phi - psi, t, side))
        else:
            down.append((psi, t, side))
    up.sort()
    down.sort()
    lo_u = 0.4 if is_delta else 0.25
    s_up = _spread(len(up), lo_u, 0.8)[::-1]  # closest to the main entry joins farthest
    s_dn = _spread(len(down), 0.3, 0.8)[::-1]  # closest to the outlet joins farthest
    j.up = [(r * s, t) for s, (_, t, _) in zip(s_up, up, strict=True)]
    j.down = sorted((r * s, t) for s, (_, t, _) in zip(s_dn, down, strict=True))
    sides = {t: sd for _, t, sd in up + down}
    # approach points, in joining order along the main path
    fm = float(flow[main])
    ell = 0.3 * r
    paths: dict[int, list[tuple[float, float]]] = {}
    kpts: dict[int, tuple[float, float]] = {}
    for leg, items in ((0, j.up), (1, j.down)):
        for s, t in items:
            a = math.radians(junction_angle(flow[t], fm))
            fm += float(flow[t])
            if leg == 0:
                k = (pn[0] + s * ui[0], pn[1] + s * ui[1])
                dv = _rot(ui, -sides[t] * a)
            else:
                k = (pn[0] + s * uo[0], pn[1] + s * uo[1])
                dv = _rot(uo, sides[t] * (math.pi - a))
            ap = (k[0] + ell * dv[0], k[1] + ell * dv[1])
            if math.hypot(ap[0] - pn[0], ap[1] - pn[1]) > 0.95 * r:
                ap = None
            d = xy[t] - xy[node]
            ln = max(math.hypot(d[0], d[1]), 1e-12)
            q = (pn[0] + r * d[0] / ln, pn[1] + r * d[1] / ln)
            kpts[t] = k
            j.approach[t] = ap
            paths[t] = [q, ap, k] if ap is not None else [q, k]
    legs = [((pn[0] + r * ui[0], pn[1] + r * ui[1]), pn)]
    if not is_mouth:
        legs.append((pn, (pn[0] + r * uo[0], pn[1] + r * uo[1])))
    # fall back to straight chords wherever an approach crosses the main legs or another path
    for _round in range(len(paths) + 1):
        changed = False
        ts = list(paths)
        for ia, ta in enumerate(ts):
            pa = paths[ta]
            segs_a = list(itertools.pairwise(pa))
            bad = any(_cross(p, q, u, v) for p, q in segs_a for u, v in legs)
            for tb in ts[ia + 1 :]:
                pb = paths[tb]
                for p, q in segs_a:
                    for u, v in itertools.pairwise(pb):
                        if _cross(p, q, u, v):
                            bad = True
                            if j.approach[tb] is not None:
                                j.approach[tb] = None
                                paths[tb] = [pb[0], kpts[tb]]
                                changed = True
            if bad and j.approach[ta] is not None:
                j.approach[ta] = None
                paths[ta] = [pa[0], kpts[ta]]
                changed = True
        if not changed:
            break
    j.fan = 0.2 * r if (is_delta and is_mouth) else 0.0
    return j


def _spread(m: int, lo: float, hi: float) -> list[float]:
    """``m`` fractions from ``lo`` to ``hi`` (the middle one for a single value)."""
    if m == 0:
        return []
    if m == 1:
        return [0.5 * (lo + hi)]
    return [lo + (hi - lo) * i / (m - 1) for i in range(m)]


def _braids(
    vxy, anchor_v, mid_pair, pair_a, a_ptr, ce, kt, w_edge, braid_y, flat, max_segment, rnd
):
    """Side channels of ``D`` (islands with 2-3 channels) and ``DA`` (one long second channel)
    reaches: ``(xy, indptr, info)`` with info ``(edge child, first vertex, last vertex,
    share)`` per channel."""
    out_xy: list[NDArray[np.float64]] = []
    ptr = [0]
    info: list[tuple[int, int, int, float]] = []
    for e in np.flatnonzero((braid_y > 0.0) & ~flat):
        i0 = int(anchor_v[mid_pair[e]])
        i1 = int(anchor_v[mid_pair[e] + 1])
        if i1 - i0 < 6:
            continue
        p = vxy[i0 : i1 + 1]
        seg = np.hypot(*np.diff(p, axis=0).T)
        s = np.r_[0.0, np.cumsum(seg)]
        sm = s[-1]
        tan = np.empty_like(p)
        tan[1:-1] = p[2:] - p[:-2]
        tan[0] = p[1] - p[0]
        tan[-1] = p[-1] - p[-2]
        tan = _unit(tan)
        nrm = np.stack([-tan[:, 1], tan[:, 0]], axis=1)
        side0 = 1.0 if rnd[e, 1] < 0.5 else -1.0
        if kt[e] == T.DA:
            islands = [(0.15 * sm, 0.85 * sm)]
            y = min(braid_y[e], 0.15 * 0.7 * sm)
            n_ch = 2
        else:
            l_isl = max(25.0 * w_edge[e], 2.4 * max_segment)
            n_isl = int(0.8 * sm / l_isl)
            if n_isl == 0:
                continue
            ln = min(l_isl, 0.8 * sm / n_isl)
            islands = [(sm * (i + 0.5) / n_isl - 0.5 * ln, sm * (i + 0.5) / n_isl + 0.5 * ln)
                       for i in range(n_isl)]  # fmt: skip
            y = min(braid_y[e], 0.22 * ln)
            n_ch = 3 if rnd[e, 0] < 0.5 else 2
        share = 1.0 / n_ch
        for ii, (a, b) in enumerate(islands):
            ia = int(np.searchsorted(s, a))
            ib = int(np.searchsorted(s, b))
            if ib - ia < 3:
                continue
            t = (s[ia : ib + 1] - s[ia]) / (s[ib] - s[ia])
            bump = y * np.sin(np.pi * t)
            sides = (1.0, -1.0) if n_ch == 3 else (side0 * (1.0 if ii % 2 == 0 else -1.0),)
            for sd in sides:
                c = p[ia : ib + 1] + (sd * bump)[:, None] * nrm[ia : ib + 1]
                c[0] = p[ia]
                c[-1] = p[ib]
                out_xy.append(c)
                ptr.append(ptr[-1] + c.shape[0])
                info.append((int(ce[e]), i0 + ia, i0 + ib, share))
    bxy = np.concatenate(out_xy) if out_xy else np.zeros((0, 2))
    return bxy, np.array(ptr, dtype=np.int64), info


def _csr(lists: list[list]) -> tuple[NDArray[np.int64], list]:
    ptr = np.zeros(len(lists) + 1, dtype=np.int64)
    np.cumsum([len(x) for x in lists], out=ptr[1:])
    flat = [it for x in lists for it in x]
    return ptr, flat


def _finish(network, etype, flow, main, junc, recv_poly, pos, ce, kt, vxy, indptr, anchor_v,
            k_anchor, end_anchor, fan_anchor, dist_info, bxy, bptr, binfo, keep_b, keep_d,
            n_edges, kd, nk) -> RiverPaths:  # fmt: skip
    """Elevations, flows, widths and depths of every polyline; drop the rejected channels."""
    zn = network.z
    n_base = indptr.size - 1
    xy = np.concatenate([vxy, bxy]) if bxy.shape[0] else vxy
    ptr = np.concatenate([indptr, indptr[-1] + bptr[1:]])
    npl = ptr.size - 1
    s = _k.arclength(xy, ptr)
    first = ptr[:-1]
    last = ptr[1:] - 1
    # ---- knots (vertex, value, ref, cap) and flow jumps (vertex, amount)
    knots: list[list[tuple[int, float, int, bool]]] = []
    jumps: list[list[tuple[int, float]]] = []
    f0 = np.zeros(npl)
    df = np.zeros(npl)
    for k in range(n_edges):
        c = int(ce[k])
        nd = int(network.parent[c])
        kn = [(int(first[k]), float(zn[c]), -1, False)]
        jp: list[tuple[int, float]] = []
        jc = junc.get(c)
        down_sum = 0.0
        if nk[c] == 0:
            f0[k], df[k] = 0.2 * flow[c], 0.8 * flow[c]
        else:
            up_sum = sum(float(flow[t]) for _, t in jc.up) if jc is not None else 0.0
            f0[k] = flow[main[c]] + up_sum
            if jc is not None:
                for _, t in jc.down:
                    jp.append((int(anchor_v[k_anchor[(c, t)]]), float(flow[t])))
                    down_sum += float(flow[t])
            df[k] = flow[c] - f0[k] - down_sum
        jn = junc.get(nd)
        if c in recv_poly:
            kn.append((int(last[k]), 0.0, int(anchor_v[recv_poly[c][1]]), False))
        else:
            if jn is not None and main[nd] == c:
                for _, t in jn.up:
                    v = int(anchor_v[k_anchor[(nd, t)]])
                    kn.append((v, float(zn[nd] + 0.5 * (zn[t] - zn[nd])), -1, True))
                    jp.append((v, float(flow[t])))
            kn.append((int(last[k]), float(zn[nd]), -1, False))
        knots.append(kn)
        jumps.append(jp)
    for q, (m, centre) in enumerate(dist_info):
        k = n_edges + q
        mk = pos[main[m]]
        v0 = int(last[mk]) if centre else int(anchor_v[fan_anchor[m]])
        knots.append([(int(first[k]), 0.0, v0, False),
                      (int(last[k]), float(zn[m] - DELTA_DROP), -1, False)])  # fmt: skip
        jumps.append([])
        f0[k] = flow[m] / kd
    for q, (c, ia, ib, share) in enumerate(binfo):
        k = n_base + q
        knots.append([(int(first[k]), 0.0, ia, False), (int(last[k]), 0.0, ib, False)])
        jumps.append([])
        f0[k] = share * flow[c]
    kptr, kl = _csr(knots)
    kv = np.array([x[0] for x in kl], dtype=np.int64)
    kval = np.array([x[1] for x in kl], dtype=np.float64)
    kref = np.array([x[2] for x in kl], dtype=np.int64)
    kcap = np.array([x[3] for x in kl], dtype=np.bool_)
    jptr, jl = _csr(jumps)
    jv = np.array([x[0] for x in jl], dtype=np.int64)
    jamt = np.array([x[1] for x in jl], dtype=np.float64)
    # processing order: main paths, then tributaries parents first, then side channels
    rank = np.empty(network.n, dtype=np.int64)
    rank[network.topological_order] = np.arange(network.n)
    trib = np.array([int(c) in recv_poly for c in ce], dtype=bool)
    et = np.arange(n_edges)
    order = np.concatenate([
        et[~trib], et[trib][np.argsort(rank[ce[trib]], kind="stable")],
        np.arange(n_edges, npl),
    ]).astype(np.int64)  # fmt: skip
    z = np.zeros(xy.shape[0])
    _k.fill_z(s, ptr, order, kptr, kv, kval, kref, kcap, z)
    fv = np.zeros(xy.shape[0])
    _k.fill_flow(s, ptr, f0, df, jptr, jv, jamt, fv)
    for _c, ia, ib, share in dict.fromkeys(binfo):  # once per island
        fv[ia + 1 : ib] *= share
    fv = np.maximum(fv, 1e-3)
    # kinds and meta per polyline
    order_n = network.order
    kind = np.concatenate([kt, [etype[m] for m, _ in dist_info], [etype[b[0]] for b in binfo]])
    strahler = np.concatenate([order_n[ce], [order_n[m] for m, _ in dist_info],
                               [order_n[b[0]] for b in binfo]])  # fmt: skip
    pflow = np.concatenate([flow[ce], [flow[m] / kd for m, _ in dist_info],
                            [b[3] * flow[b[0]] for b in binfo]])  # fmt: skip
    pedge = np.concatenate([ce, np.full(len(dist_info), -1), [b[0] for b in binfo]])
    counts = np.diff(ptr)
    pid = np.repeat(np.arange(npl), counts)
    width = channel_width(fv)
    wd = _WD[kind.astype(np.int64)][pid]
    # the w/d ratio changes from the upstream type's over the first third of an edge path
    up_t = np.full(npl, -1, dtype=np.int64)
    up_t[:n_edges] = np.where(main[ce] >= 0, etype[np.maximum(main[ce], 0)], -1)
    ramp = up_t[pid] >= 0
    tot = s[last][pid]
    w = np.clip(1.0 - s / np.maximum(tot / 3.0, 1e-9), 0.0, 1.0)
    wd_up = _WD[np.maximum(up_t, 0)][pid]
    wd = np.where(ramp, wd + (wd_up - wd) * w, wd)
    depth = width / wd
    keep = np.concatenate(
        [np.ones(n_edges, bool), np.asarray(keep_d, bool), np.asarray(keep_b, bool)]
    )
    if not keep.all():
        vkeep = np.repeat(keep, counts)
        xy, z, width, depth = xy[vkeep], z[vkeep], width[vkeep], depth[vkeep]
        counts = counts[keep]
        kind, strahler, pflow, pedge = kind[keep], strahler[keep], pflow[keep], pedge[keep]
    iptr = np.zeros(counts.size + 1, dtype=np.int64)
    np.cumsum(counts, out=iptr[1:])
    return RiverPaths(
        xy=np.ascontiguousarray(xy),
        z=z,
        width=width,
        depth=depth,
        indptr=iptr,
        kind=np.asarray(kind, dtype=np.int8),
        order=np.asarray(strahler, dtype=np.int32),
        flow=np.asarray(pflow, dtype=np.float64),
        edge=np.asarray(pedge, dtype=np.int64),
    )
