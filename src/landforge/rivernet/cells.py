"""Segmentation of the domain into river cells, watersheds, flows, crests and ridges.

Section 5.1 of Génevaux et al. 2013 (seed 002). The domain ``Ω`` (a closed contour) is cut
into the Voronoi cells of the river nodes. A node's watershed is its own cell plus every
cell upstream of it; its mean flow follows the empirical power law ``φ = 0.42 A^0.69``.
The Voronoi vertices inside the domain are the *crest points*: each is equidistant (by
``d``) from three nodes ``a, b, c`` and lifted above them to
``q_z = max(a_z, b_z, c_z) + λ(q) d`` with the terrain slope ``λ ∈ [0, 0.25]``. The
Voronoi edges that no river crosses are the *ridges*; those between two basins are the
watershed divides.

The Voronoi diagram is computed once with :class:`scipy.spatial.Delaunay` (crests, ridges)
and once with GEOS through :func:`shapely.voronoi_polygons` (cells); all clipping against
the contour is done with vectorised shapely calls.

Choices where the paper is silent:

* a cell cut in several pieces by a concave contour keeps all its pieces (a MultiPolygon),
  so the cells partition the domain exactly and the basin areas add up to the domain's;
* the unbounded Voronoi edges of hull node pairs are rays long enough to leave the domain
  and are then clipped; a ridge end cut by the contour gets ``coast_elevation``;
* a Voronoi edge is a ridge when its two nodes are not parent and child **and** no river
  edge crosses it (a river edge between two non-Gabriel neighbours can cross the Voronoi
  edge of a third pair; that edge carries water and is not a ridge);
* Voronoi vertices shared by four or more co-circular nodes (regular grids) are merged into
  one crest point lifted above the highest of them;
* ``φ`` takes ``A`` in km² (see :class:`Segmentation`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay

from landforge.core.errors import ParameterError
from landforge.rivernet._cells_kernels import distance_to_ring
from landforge.rivernet.network import RiverNetwork

__all__ = [
    "FLOW_COEFFICIENT",
    "FLOW_EXPONENT",
    "MAX_TERRAIN_SLOPE",
    "Segmentation",
    "river_flow",
    "segment",
    "upstream_cells",
    "watershed_polygons",
]

FLOW_COEFFICIENT = 0.42
"""``φ = FLOW_COEFFICIENT * A_km2 ** FLOW_EXPONENT`` (m³/s, A in km²)."""
FLOW_EXPONENT = 0.69
MAX_TERRAIN_SLOPE = 0.25
"""Upper bound of the terrain slope ``λ`` (the paper's ``λ ∈ [0, 0.25]``)."""

_MERGE_TOL = 1e-9  # Voronoi vertices closer than this (relative to the extent) are one vertex
_END_TOL = 1e-7  # ridge-end matching tolerance (relative to the extent)


@dataclass(frozen=True, eq=False)
class Segmentation:
    """The river cells of a network and everything derived from them (paper section 5.1).

    Parameters
    ----------
    cells : list of shapely.Polygon or shapely.MultiPolygon
        ``cells[i]`` is node ``i``'s Voronoi cell intersected with the domain. Where a
        concave contour cuts a cell in several pieces the whole intersection is kept (a
        MultiPolygon), so the cells always partition the domain exactly; the piece holding
        the node is ``[g for g in shapely.get_parts(cell) if g.covers(point)]``. A node
        outside the domain may get an empty cell.
    area : ndarray, shape (n,), float64
        Cell areas, m².
    upstream_area : ndarray, shape (n,), float64
        Watershed area ``A`` of every node: its cell plus all cells upstream, m².
    flow : ndarray, shape (n,), float64
        Mean flow ``φ = 0.42 A^0.69`` in m³/s with ``A`` in **km²**. The paper writes
        ``A [m²]``, but then a 100 km² basin would carry 1.4e5 m³/s (more than the
        Amazon); with km² it carries 10.1 m³/s, which is what Dunne and Leopold's law gives.
    basin : ndarray, shape (n,), int32
        Mouth (watershed) index of every node, ``network.basin``.
    crest_xy : ndarray, shape (t, 2), float64
        Crest points: the Voronoi vertices (Delaunay circumcentres) strictly inside the
        domain. Vertices shared by more than three nodes (co-circular nodes) appear once.
    crest_z : ndarray, shape (t,), float64
        ``max(a_z, b_z, c_z) + λ(q) d``, ``d`` the circumradius (or the distance to the
        contour where that is smaller, see ``coast_limited``).
    crest_nodes : ndarray, shape (t, 3), int64
        The three nodes ``a, b, c`` of each crest point (for a vertex shared by more nodes,
        the triangle holding the highest one).
    ridge_a, ridge_b : ndarray, shape (r, 2), float64
        End points of the ridge segments: the pieces, inside the domain, of the Voronoi
        edges between two nodes that are not parent and child and that no river edge
        crosses.
    ridge_za, ridge_zb : ndarray, shape (r,), float64
        Elevations of the ends: the crest elevation where the end is a crest point, the
        ``coast_elevation`` where the contour cuts the edge.
    ridge_nodes : ndarray, shape (r, 2), int64
        The two nodes each ridge separates.
    divide : ndarray, shape (r,), bool
        Ridges between two basins (watershed divides).
    coast_distance : ndarray, shape (n,), float64
        Euclidean distance from each node to the contour, m.
    mouth_distance : ndarray, shape (n,), float64
        Flow length from each node down to its mouth (sum of edge lengths), m.
    ridge_crest : ndarray, shape (r, 2), int64
        Index into ``crest_xy`` of each ridge end, -1 where the end lies on the contour.
    """

    cells: list[shapely.Geometry]
    area: NDArray[np.float64]
    upstream_area: NDArray[np.float64]
    flow: NDArray[np.float64]
    basin: NDArray[np.int32]
    crest_xy: NDArray[np.float64]
    crest_z: NDArray[np.float64]
    crest_nodes: NDArray[np.int64]
    ridge_a: NDArray[np.float64]
    ridge_b: NDArray[np.float64]
    ridge_za: NDArray[np.float64]
    ridge_zb: NDArray[np.float64]
    ridge_nodes: NDArray[np.int64]
    divide: NDArray[np.bool_]
    coast_distance: NDArray[np.float64]
    mouth_distance: NDArray[np.float64]
    ridge_crest: NDArray[np.int64]

    @property
    def n(self) -> int:
        """Number of nodes (cells)."""
        return int(self.area.shape[0])


def river_flow(upstream_area: NDArray[np.floating]) -> NDArray[np.float64]:
    """Mean flow ``0.42 * A_km2 ** 0.69`` (m³/s) of watersheds of area ``A`` given in m².

    Examples
    --------
    >>> river_flow(np.array([1e6, 100e6])).round(3).tolist()
    [0.42, 10.075]
    """
    a = np.asarray(upstream_area, dtype=np.float64)
    return FLOW_COEFFICIENT * np.power(np.maximum(a, 0.0) * 1e-6, FLOW_EXPONENT)


def _domain_polygon(ring: NDArray[np.floating]) -> tuple[NDArray[np.float64], shapely.Polygon]:
    r = np.asarray(ring, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 2 or r.shape[0] < 3:
        raise ParameterError(f"ring must have shape (k, 2) with k >= 3, got {r.shape}", key="ring")
    if not np.all(np.isfinite(r)):
        raise ParameterError("ring holds non-finite coordinates", key="ring")
    if np.array_equal(r[0], r[-1]):
        r = r[:-1]
    poly = shapely.Polygon(r)
    if not poly.is_valid or poly.area <= 0.0:
        reason = shapely.is_valid_reason(poly)
        raise ParameterError(f"ring is not a simple closed contour ({reason})", key="ring")
    return r, poly


def _circumcentres(
    pts: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Circumcentres (m, 2) and circumradii (m,) of triangles ``pts`` (m, 3, 2)."""
    a = pts[:, 0]
    b = pts[:, 1] - a
    c = pts[:, 2] - a
    den = 2.0 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    b2 = np.einsum("ij,ij->i", b, b)
    c2 = np.einsum("ij,ij->i", c, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        ux = (c[:, 1] * b2 - b[:, 1] * c2) / den
        uy = (b[:, 0] * c2 - c[:, 0] * b2) / den
    u = np.stack([ux, uy], axis=1)
    return a + u, np.hypot(ux, uy)


def _slope_at(
    terrain_slope: Callable[[NDArray[np.float64]], NDArray[np.floating]] | float,
    xy: NDArray[np.float64],
) -> NDArray[np.float64]:
    if callable(terrain_slope):
        if xy.shape[0] == 0:
            return np.zeros(0)
        lam = np.asarray(terrain_slope(xy), dtype=np.float64)
        if lam.shape not in ((), (xy.shape[0],)):
            raise ParameterError(
                f"terrain_slope must return one value per point, got shape {lam.shape} "
                f"for {xy.shape[0]} points",
                key="terrain_slope",
            )
        lam = np.broadcast_to(lam, (xy.shape[0],))
    else:
        lam = np.full(xy.shape[0], float(terrain_slope))
    bad = ~((lam >= 0.0) & (lam <= MAX_TERRAIN_SLOPE))
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(
            f"terrain_slope {lam[i]:g} at ({xy[i, 0]:g}, {xy[i, 1]:g}) is outside "
            f"[0, {MAX_TERRAIN_SLOPE:g}]",
            key="terrain_slope",
        )
    return np.array(lam)


def _mouth_distance(xy: NDArray[np.float64], parent: NDArray[np.int64]) -> NDArray[np.float64]:
    """Flow length to the mouth by pointer jumping (O(n log depth), vectorised)."""
    n = parent.size
    p = np.where(parent < 0, np.arange(n), parent)
    d = np.hypot(*(xy - xy[p]).T)
    while True:
        pp = p[p]
        if np.array_equal(pp, p):
            return d
        d = d + d[p]
        p = pp


def _voronoi_edges(
    xy: NDArray[np.float64], z: NDArray[np.float64], extent: float, reach: float
) -> tuple[
    NDArray[np.float64],  # vert_xy (v, 2)
    NDArray[np.float64],  # vert_d (v,)
    NDArray[np.int64],  # vert_nodes (v, 3)
    NDArray[np.int64],  # edge_nodes (e, 2)
    NDArray[np.float64],  # edge_p0 (e, 2)
    NDArray[np.float64],  # edge_p1 (e, 2)
    NDArray[np.int64],  # edge_v0 (e,)  vertex index of p0 (always a vertex)
    NDArray[np.int64],  # edge_v1 (e,)  vertex index of p1, -1 for a ray
]:
    """Voronoi vertices and edges (rays truncated at length ``reach``) from a Delaunay."""
    n = xy.shape[0]
    centred = xy - xy.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False) if n >= 2 else np.zeros(2)
    if n < 3 or sv[1] <= 1e-12 * max(sv[0], 1e-300):
        return _collinear_edges(xy, reach)
    tri = Delaunay(xy)
    simp = tri.simplices.astype(np.int64)
    nbr = tri.neighbors.astype(np.int64)
    m = simp.shape[0]
    cc, rad = _circumcentres(xy[simp])
    # merge coincident circumcentres of adjacent triangles (co-circular nodes)
    tt = np.repeat(np.arange(m), 3)
    kk = np.tile(np.arange(3), m)
    nb = nbr.ravel()
    interior = nb > tt  # each interior Delaunay edge once
    ti, ni = tt[interior], nb[interior]
    close = np.hypot(*(cc[ti] - cc[ni]).T) <= _MERGE_TOL * extent
    if np.any(close):
        g = coo_matrix((np.ones(int(close.sum())), (ti[close], ni[close])), shape=(m, m))
        _, label = connected_components(g, directed=False)
        # representative: the triangle with the highest node elevation in its group
        zmax = z[simp].max(axis=1)
        order = np.lexsort((-zmax, label))
        first = np.ones(m, dtype=bool)
        first[1:] = label[order][1:] != label[order][:-1]
        reps = order[first]  # one per label, labels increasing
        tri_vert = label.astype(np.int64)
    else:
        reps = np.arange(m)
        tri_vert = np.arange(m, dtype=np.int64)
    vert_xy = cc[reps]
    vert_d = rad[reps]
    vert_nodes = simp[reps]
    # interior Voronoi edges: between the circumcentres of two adjacent triangles
    keep = ~close
    ti, ni, ki = ti[keep], ni[keep], kk[interior][keep]
    ea = simp[ti, (ki + 1) % 3]
    eb = simp[ti, (ki + 2) % 3]
    v0 = tri_vert[ti]
    v1 = tri_vert[ni]
    # hull edges: rays from the circumcentre away from the opposite node
    hull = nb < 0
    th, kh = tt[hull], kk[hull]
    ha = simp[th, (kh + 1) % 3]
    hb = simp[th, (kh + 2) % 3]
    hc = simp[th, kh]
    dvec = xy[hb] - xy[ha]
    normal = np.stack([dvec[:, 1], -dvec[:, 0]], axis=1)
    normal /= np.hypot(*normal.T)[:, None]
    flip = np.einsum("ij,ij->i", normal, xy[hc] - xy[ha]) > 0.0
    normal[flip] *= -1.0
    hv = tri_vert[th]
    start = vert_xy[hv]
    edge_nodes = np.concatenate([np.stack([ea, eb], 1), np.stack([ha, hb], 1)])
    p0 = np.concatenate([vert_xy[v0], start])
    p1 = np.concatenate([vert_xy[v1], start + reach * normal])
    ev0 = np.concatenate([v0, hv])
    ev1 = np.concatenate([v1, np.full(hv.size, -1, dtype=np.int64)])
    return vert_xy, vert_d, vert_nodes, edge_nodes, p0, p1, ev0, ev1


def _collinear_edges(xy: NDArray[np.float64], reach: float):  # type: ignore[no-untyped-def]
    """Voronoi diagram of fewer than three or collinear nodes: parallel bisector lines."""
    n = xy.shape[0]
    empty_v = np.zeros((0, 2))
    if n < 2:
        e = np.zeros((0, 2))
        return (
            empty_v,
            np.zeros(0),
            np.zeros((0, 3), np.int64),
            np.zeros((0, 2), np.int64),
            e,
            e,
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
        )
    centred = xy - xy.mean(axis=0)
    _, _, vt = np.linalg.svd(centred)
    order = np.argsort(centred @ vt[0], kind="stable")
    a, b = order[:-1], order[1:]
    mid = 0.5 * (xy[a] + xy[b])
    dvec = xy[b] - xy[a]
    perp = np.stack([-dvec[:, 1], dvec[:, 0]], axis=1) / np.hypot(*dvec.T)[:, None]
    minus = np.full(a.size, -1, dtype=np.int64)
    return (
        empty_v,
        np.zeros(0),
        np.zeros((0, 3), np.int64),
        np.stack([a, b], 1).astype(np.int64),
        mid - reach * perp,
        mid + reach * perp,
        minus,
        minus.copy(),
    )


def segment(
    network: RiverNetwork,
    ring: NDArray[np.floating],
    *,
    terrain_slope: Callable[[NDArray[np.float64]], NDArray[np.floating]] | float = 0.1,
    coast_elevation: float = 0.0,
    coast_limited: bool = True,
) -> Segmentation:
    """Cut the domain into the river cells of ``network`` and derive watersheds and crests.

    Parameters
    ----------
    network : RiverNetwork
        The river network; its nodes should lie inside (or on) the contour.
    ring : ndarray, shape (k, 2)
        The domain contour, a simple closed ring of vertices (counter-clockwise; the
        closing vertex is not repeated, a repeated one is dropped).
    terrain_slope : callable or float, default 0.1
        The terrain slope ``λ``: a constant, or a function of an ``(t, 2)`` array of points
        returning ``(t,)`` values; sampled at the crest points, each in ``[0, 0.25]``.
    coast_elevation : float, default 0.0
        Elevation of the ridge ends where the contour cuts a ridge, metres.
    coast_limited : bool, default True
        Take ``d`` in the crest formula as the smaller of the circumradius and the crest's
        distance to the contour, so crests near the shore stay low (the paper's ``λ d``
        with the circumradius alone when False).

    Returns
    -------
    Segmentation

    Raises
    ------
    ParameterError
        On a malformed ring, duplicate node positions, a terrain slope outside
        ``[0, 0.25]`` or a non-finite ``coast_elevation``.

    Examples
    --------
    >>> sq = np.array([[0.0, 0.0], [4000.0, 0.0], [4000.0, 4000.0], [0.0, 4000.0]])
    >>> net = RiverNetwork(np.array([[2000.0, 0.0], [2000.0, 2000.0], [1000.0, 3000.0],
    ...                              [3000.0, 3000.0]]),
    ...                    np.array([0.0, 20.0, 60.0, 50.0]), np.array([-1, 0, 1, 1]))
    >>> seg = segment(net, sq, terrain_slope=0.1)
    >>> float(seg.area.sum()), float(seg.upstream_area[0])
    (16000000.0, 16000000.0)
    >>> seg.crest_nodes.shape[0] >= 1, bool(np.all(seg.crest_z > 60.0))
    (True, True)
    """
    if not isinstance(network, RiverNetwork):
        raise ParameterError(
            f"network must be a RiverNetwork, got {type(network).__name__}", key="network"
        )
    ce = float(coast_elevation)
    if not np.isfinite(ce):
        raise ParameterError(f"coast_elevation {ce} is not a finite number", key="coast_elevation")
    if not callable(terrain_slope):
        lam0 = float(terrain_slope)
        if not 0.0 <= lam0 <= MAX_TERRAIN_SLOPE:
            raise ParameterError(
                f"terrain_slope {lam0:g} is outside [0, {MAX_TERRAIN_SLOPE:g}]",
                key="terrain_slope",
            )
    ring_xy, poly = _domain_polygon(ring)
    xy, z, parent = network.xy, network.z, network.parent
    n = network.n
    if n == 0:
        raise ParameterError("network has no nodes", key="network")
    if not np.all(np.isfinite(xy)):
        raise ParameterError("network.xy holds non-finite coordinates", key="network")
    if np.unique(xy, axis=0).shape[0] != n:
        raise ParameterError("network has nodes at identical positions", key="network")
    shapely.prepare(poly)

    lo = np.minimum(ring_xy.min(axis=0), xy.min(axis=0))
    hi = np.maximum(ring_xy.max(axis=0), xy.max(axis=0))
    extent = float(np.hypot(*(hi - lo)))
    centre = 0.5 * (lo + hi)

    # --- cells: GEOS Voronoi polygons clipped to the domain ---------------------------
    if n == 1:
        cell_arr = np.array([poly], dtype=object)
    else:
        frame = shapely.box(*(lo - extent), *(hi + extent))
        vor = shapely.voronoi_polygons(shapely.multipoints(xy), extend_to=frame, ordered=True)
        cell_arr = shapely.get_parts(vor)
        inside = shapely.contains(poly, cell_arr)
        out = np.flatnonzero(~inside)
        if out.size:
            clipped = shapely.intersection(cell_arr[out], poly)
            mixed = shapely.get_type_id(clipped) == 7  # GeometryCollection: drop lines/points
            for j in np.flatnonzero(mixed):
                parts = shapely.get_parts(clipped[j])
                parts = parts[shapely.get_dimensions(parts) == 2]
                clipped[j] = shapely.union_all(parts) if parts.size else shapely.Polygon()
            cell_arr[out] = clipped
    area = shapely.area(cell_arr).astype(np.float64)
    upstream_area = network.accumulate(area)
    flow = river_flow(upstream_area)

    # --- Voronoi vertices and edges from the Delaunay triangulation -------------------
    reach = 2.0 * extent + 1.0
    vert_xy, vert_d, vert_nodes, edge_nodes, p0, p1, ev0, ev1 = _voronoi_edges(xy, z, extent, reach)
    # rays must leave the frame: lengthen them by the distance of their start to the centre
    ray = ev1 < 0
    if np.any(ray):
        dirn = (p1[ray] - p0[ray]) / reach
        far = reach + np.hypot(*(p0[ray] - centre).T)
        p1[ray] = p0[ray] + dirn * far[:, None]
    is_crest = shapely.contains_xy(poly, vert_xy[:, 0], vert_xy[:, 1])
    crest_id = np.full(vert_xy.shape[0], -1, dtype=np.int64)
    crest_id[is_crest] = np.arange(int(is_crest.sum()))
    crest_xy = vert_xy[is_crest]
    crest_nodes = vert_nodes[is_crest]
    lam = _slope_at(terrain_slope, crest_xy)
    rise_d = vert_d[is_crest]
    if coast_limited and crest_xy.shape[0]:
        # a crest rises no more above its nodes than the terrain slope allows from the
        # coast: near the shore the circumradius of the hull's wide triangles (kilometres
        # across the node-free band along the coast) would otherwise make knobs and cliffs
        rise_d = np.minimum(rise_d, distance_to_ring(np.ascontiguousarray(crest_xy), ring_xy))
    crest_z = z[crest_nodes].max(axis=1) + lam * rise_d

    # --- ridges: Voronoi edges between non parent-child pairs, clipped, not crossed ------
    ea, eb = edge_nodes[:, 0], edge_nodes[:, 1]
    river = (parent[ea] == eb) | (parent[eb] == ea)
    keep = ~river
    edge_nodes, p0, p1, ev0, ev1 = edge_nodes[keep], p0[keep], p1[keep], ev0[keep], ev1[keep]
    lines = shapely.linestrings(np.stack([p0, p1], axis=1))
    whole = shapely.contains(poly, lines)
    cut = np.flatnonzero(~whole)
    parts, src = shapely.get_parts(shapely.intersection(lines[cut], poly), return_index=True)
    good = (shapely.get_dimensions(parts) == 1) & (shapely.length(parts) > 0.0)
    parts, src = parts[good], cut[src[good]]
    keep_whole = np.flatnonzero(whole)
    seg_src = np.concatenate([keep_whole, src])
    seg_geom = np.concatenate([lines[keep_whole], parts])
    if seg_geom.size:
        coords = shapely.get_coordinates(seg_geom)
        last = np.cumsum(shapely.get_num_coordinates(seg_geom)) - 1
        ends_a = coords[np.concatenate([[0], last[:-1] + 1])]
        ends_b = coords[last]
    else:
        ends_a = ends_b = np.zeros((0, 2))
    # drop the pieces whose interior meets a river edge
    edges = network.edges
    if edges.shape[0] and seg_geom.size:
        river_lines = shapely.linestrings(np.stack([xy[edges[:, 0]], xy[edges[:, 1]]], axis=1))
        tree = shapely.STRtree(river_lines)
        qi, qr = tree.query(seg_geom, predicate="intersects")
        crossed = ~shapely.touches(seg_geom[qi], river_lines[qr])
        ok = np.ones(seg_geom.size, dtype=bool)
        ok[qi[crossed]] = False
        seg_src, ends_a, ends_b = seg_src[ok], ends_a[ok], ends_b[ok]
    # end elevations: a crest where the end is the edge's (inside) Voronoi vertex
    tol = _END_TOL * extent
    # index -1 (a ray's far end, or a vertex outside the domain) maps to "no crest"
    crest_of = np.append(crest_id, -1)
    c0, c1 = crest_of[ev0[seg_src]], crest_of[ev1[seg_src]]
    q0, q1 = p0[seg_src], p1[seg_src]

    def end_crest(end: NDArray[np.float64]) -> NDArray[np.int64]:
        at0 = (c0 >= 0) & (np.hypot(*(end - q0).T) <= tol)
        at1 = (c1 >= 0) & (np.hypot(*(end - q1).T) <= tol)
        return np.where(at0, c0, np.where(at1, c1, -1))

    ca, cb = end_crest(ends_a), end_crest(ends_b)
    # crest ends take the crest's exact coordinates and elevation, cut ends the coast's
    xy_of = np.vstack([crest_xy, np.zeros((1, 2))])
    z_of = np.append(crest_z, ce)
    ends_a = np.where((ca >= 0)[:, None], xy_of[ca], ends_a)
    ends_b = np.where((cb >= 0)[:, None], xy_of[cb], ends_b)
    za, zb = z_of[ca], z_of[cb]
    ridge_nodes = edge_nodes[seg_src]
    basin = np.array(network.basin, dtype=np.int32)
    divide = basin[ridge_nodes[:, 0]] != basin[ridge_nodes[:, 1]]

    coast = distance_to_ring(xy, ring_xy)
    return Segmentation(
        cells=list(cell_arr),
        area=area,
        upstream_area=upstream_area,
        flow=flow,
        basin=basin,
        crest_xy=np.ascontiguousarray(crest_xy),
        crest_z=np.asarray(crest_z, dtype=np.float64),
        crest_nodes=np.ascontiguousarray(crest_nodes, dtype=np.int64),
        ridge_a=np.ascontiguousarray(ends_a, dtype=np.float64),
        ridge_b=np.ascontiguousarray(ends_b, dtype=np.float64),
        ridge_za=za.astype(np.float64),
        ridge_zb=zb.astype(np.float64),
        ridge_nodes=np.ascontiguousarray(ridge_nodes, dtype=np.int64),
        divide=divide,
        coast_distance=np.asarray(coast, dtype=np.float64),
        mouth_distance=_mouth_distance(xy, parent),
        ridge_crest=np.stack([ca, cb], axis=1).astype(np.int64),
    )


def upstream_cells(seg: Segmentation, network: RiverNetwork, node: int) -> NDArray[np.int64]:
    """Nodes whose cells make the watershed of ``node``: itself and everything upstream.

    The paper defines the watershed of a cell's outlet as "the set of upstream connected
    cells"; the union of ``seg.cells`` over the result is that watershed, and the sum of
    their areas is ``seg.upstream_area[node]``.

    Examples
    --------
    >>> sq = np.array([[0.0, 0.0], [3000.0, 0.0], [3000.0, 3000.0], [0.0, 3000.0]])
    >>> net = RiverNetwork(np.array([[1500.0, 0.0], [1500.0, 1000.0], [700.0, 2200.0],
    ...                              [2300.0, 2200.0]]),
    ...                    np.array([0.0, 10.0, 30.0, 30.0]), np.array([-1, 0, 1, 1]))
    >>> seg = segment(net, sq)
    >>> upstream_cells(seg, net, 1).tolist(), upstream_cells(seg, net, 3).tolist()
    ([1, 2, 3], [3])
    """
    n = network.n
    if seg.n != n:
        raise ParameterError(f"seg has {seg.n} cells but the network has {n} nodes", key="network")
    i = int(node)
    if not 0 <= i < n:
        raise ParameterError(f"node {node} is outside [0, {n - 1}]", key="node")
    indptr, kids = network.children()
    out = [np.array([i], dtype=np.int64)]
    front = out[0]
    while front.size:
        lo, hi = indptr[front], indptr[front + 1]
        cnt = hi - lo
        if not cnt.sum():
            break
        idx = np.repeat(lo - np.cumsum(np.concatenate([[0], cnt[:-1]])), cnt) + np.arange(
            int(cnt.sum())
        )
        front = kids[idx]
        out.append(front)
    return np.sort(np.concatenate(out))


def watershed_polygons(seg: Segmentation, network: RiverNetwork) -> list[shapely.Geometry]:
    """One (multi)polygon per basin (mouth order): the union of the basin's cells.

    Examples
    --------
    >>> sq = np.array([[0.0, 0.0], [4000.0, 0.0], [4000.0, 4000.0], [0.0, 4000.0]])
    >>> net = RiverNetwork(np.array([[1000.0, 0.0], [1000.0, 2000.0], [3000.0, 0.0],
    ...                              [3000.0, 2000.0]]),
    ...                    np.array([0.0, 20.0, 0.0, 20.0]), np.array([-1, 0, -1, 2]))
    >>> [float(w.area) for w in watershed_polygons(segment(net, sq), net)]
    [8000000.0, 8000000.0]
    """
    if seg.n != network.n:
        raise ParameterError(
            f"seg has {seg.n} cells but the network has {network.n} nodes", key="network"
        )
    cells = np.array(seg.cells, dtype=object)
    basin = seg.basin
    nb = int(basin.max()) + 1 if basin.size else 0
    order = np.argsort(basin, kind="stable")
    bounds = np.searchsorted(basin[order], np.arange(nb + 1))
    return [shapely.union_all(cells[order[bounds[b] : bounds[b + 1]]]) for b in range(nb)]
