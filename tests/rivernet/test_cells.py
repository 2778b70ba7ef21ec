"""Tests of the segmentation (paper section 5.1): cells, watersheds, flow, crests, ridges."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay, Voronoi

from landforge.core.errors import ParameterError
from landforge.rivernet.cells import (
    Segmentation,
    river_flow,
    segment,
    upstream_cells,
    watershed_polygons,
)
from landforge.rivernet.network import RiverNetwork

# ---------------------------------------------------------------- helpers


def square_ring(w: float, h: float) -> np.ndarray:
    return np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])


def disk_ring(radius: float, k: int = 256) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    return radius * np.stack([np.cos(t), np.sin(t)], axis=1)


def star_ring(radius: float, k: int = 200, arms: int = 5, depth: float = 0.45) -> np.ndarray:
    """A concave star-like contour (cells get cut in several pieces)."""
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    r = radius * (1.0 - depth * 0.5 * (1.0 + np.cos(arms * t)))
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def grid_network(w: int, h: int, comb: bool, e: float = 1000.0) -> RiverNetwork:
    """Nodes at the centres of a w x h grid of e-squares.

    ``comb``: one mouth at column 0 of row 0, a main stem along row 0 and a vertical tooth
    up every column. Otherwise every column is its own chain with its mouth in row 0.
    """
    ii, jj = np.meshgrid(np.arange(w), np.arange(h), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    idx = ii * h + jj
    xy = np.stack([(ii + 0.5) * e, (jj + 0.5) * e], axis=1)
    parent = np.where(jj > 0, idx - 1, -1)
    if comb:
        parent = np.where((jj == 0) & (ii > 0), idx - h, parent)
        z = 10.0 * (ii + jj)
    else:
        z = 10.0 * jj
    return RiverNetwork(xy, z.astype(float), parent)


def bfs_forest(xy: np.ndarray, roots: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Random spanning forest of the Delaunay graph, breadth first from ``roots``."""
    n = xy.shape[0]
    tri = Delaunay(xy)
    indptr, nbr = tri.vertex_neighbor_vertices
    parent = np.full(n, -2, dtype=np.int64)
    parent[roots] = -1
    front = list(roots)
    while front:
        nxt = []
        for i in rng.permutation(front):
            for j in rng.permutation(nbr[indptr[i] : indptr[i + 1]]):
                if parent[j] == -2:
                    parent[j] = i
                    nxt.append(j)
        front = nxt
    assert np.all(parent >= -1)
    return parent


def forest_network(xy: np.ndarray, ring: np.ndarray, n_mouths: int, seed: int) -> RiverNetwork:
    """A forest rooted at the nodes closest to the contour; z grows with flow length."""
    rng = np.random.default_rng(seed)
    dist = shapely.distance(shapely.points(xy), shapely.LinearRing(ring))
    roots = np.argsort(dist)[:n_mouths]
    parent = bfs_forest(xy, roots, rng)
    z = np.zeros(xy.shape[0])
    for i in RiverNetwork(xy, z, parent).topological_order:
        if parent[i] >= 0:
            z[i] = z[parent[i]] + 0.01 * np.hypot(*(xy[i] - xy[parent[i]])) + rng.uniform(0, 5)
    return RiverNetwork(xy, z, parent)


def jittered_nodes(poly: shapely.Polygon, spacing: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = poly.bounds
    gx, gy = np.meshgrid(np.arange(x0, x1, spacing), np.arange(y0, y1, spacing))
    pts = np.stack([gx.ravel(), gy.ravel()], 1) + rng.uniform(-0.3, 0.3, (gx.size, 2)) * spacing
    inner = poly.buffer(-0.15 * spacing)
    return pts[shapely.contains_xy(inner, pts[:, 0], pts[:, 1])]


def segments_cross(a0, a1, b0, b1) -> bool:
    """Whether segments a and b meet anywhere except at an end point of either one."""
    la, lb = shapely.LineString([a0, a1]), shapely.LineString([b0, b1])
    if not la.intersects(lb):
        return False
    inter = la.intersection(lb)
    ends = shapely.MultiPoint([a0, a1, b0, b1])
    return not inter.difference(ends.buffer(1e-6)).is_empty


def check_invariants(seg: Segmentation, net: RiverNetwork, ring: np.ndarray) -> None:
    """Properties every segmentation must satisfy, whatever the network."""
    poly = shapely.Polygon(ring)
    n = net.n
    cells = np.array(seg.cells, dtype=object)
    # partition: areas add up, cells do not overlap, each node in its own cell
    assert seg.area.shape == (n,)
    assert np.isclose(seg.area.sum(), poly.area, rtol=1e-6)
    np.testing.assert_allclose(seg.area, shapely.area(cells))
    assert np.isclose(shapely.union_all(cells).area, poly.area, rtol=1e-6)
    tree = shapely.STRtree(cells)
    qi, qj = tree.query(cells, predicate="intersects")
    pair = qi < qj
    overlap = shapely.area(shapely.intersection(cells[qi[pair]], cells[qj[pair]]))
    assert np.all(overlap <= 1e-6 * poly.area / n)
    # (to rounding: a mouth snapped onto the contour may lie a hair outside it)
    assert np.all(shapely.distance(cells, shapely.points(net.xy)) <= 1e-9 * np.sqrt(poly.area))
    assert np.all(shapely.within(cells, poly.buffer(1e-6 * np.sqrt(poly.area))))
    # watershed areas and flow
    np.testing.assert_allclose(seg.upstream_area, net.accumulate(seg.area))
    mouths = net.mouths
    for b, m in enumerate(mouths):
        assert np.isclose(seg.upstream_area[m], seg.area[net.basin == b].sum(), rtol=1e-12)
    assert np.isclose(seg.upstream_area[mouths].sum(), poly.area, rtol=1e-6)
    np.testing.assert_allclose(seg.flow, 0.42 * (seg.upstream_area / 1e6) ** 0.69, rtol=1e-12)
    np.testing.assert_array_equal(seg.basin, net.basin)
    # crests: equidistant from their three nodes, higher than them, inside the domain
    if seg.crest_xy.shape[0]:
        d = np.hypot(*(seg.crest_xy[:, None, :] - net.xy[seg.crest_nodes]).transpose(2, 0, 1))
        np.testing.assert_allclose(d, d[:, :1].repeat(3, 1), rtol=1e-6)
        assert np.all(seg.crest_z[:, None] >= net.z[seg.crest_nodes])
        assert np.all(shapely.contains_xy(poly, *seg.crest_xy.T))
        # no other node is closer than the three (a true Voronoi vertex)
        alld = np.hypot(*(seg.crest_xy[:, None, :] - net.xy[None]).transpose(2, 0, 1))
        assert np.all(alld.min(axis=1) >= d[:, 0] * (1 - 1e-9))
    # ridges: inside the domain, on the bisector of their nodes, on both cells' boundary
    r = seg.ridge_a.shape[0]
    for arr in (seg.ridge_b, seg.ridge_za, seg.ridge_zb, seg.ridge_nodes, seg.divide):
        assert arr.shape[0] == r
    if r:
        a, b = seg.ridge_nodes[:, 0], seg.ridge_nodes[:, 1]
        assert not np.any((net.parent[a] == b) | (net.parent[b] == a))
        scale = np.sqrt(poly.area)
        for end in (seg.ridge_a, seg.ridge_b, 0.5 * (seg.ridge_a + seg.ridge_b)):
            da = np.hypot(*(end - net.xy[a]).T)
            db = np.hypot(*(end - net.xy[b]).T)
            np.testing.assert_allclose(da, db, rtol=1e-6, atol=1e-6 * scale)
        lines = shapely.linestrings(np.stack([seg.ridge_a, seg.ridge_b], 1))
        assert np.all(shapely.length(lines) > 0)
        assert np.all(shapely.covered_by(lines, poly.buffer(1e-6 * scale)))
        mids = shapely.points(0.5 * (seg.ridge_a + seg.ridge_b))
        assert np.all(shapely.distance(mids, shapely.boundary(cells[a])) < 1e-6 * scale)
        assert np.all(shapely.distance(mids, shapely.boundary(cells[b])) < 1e-6 * scale)
        # ends: crests carry the crest elevation, contour cuts the coast elevation
        for end, zend, ci in (
            (seg.ridge_a, seg.ridge_za, seg.ridge_crest[:, 0]),
            (seg.ridge_b, seg.ridge_zb, seg.ridge_crest[:, 1]),
        ):
            c = ci >= 0
            np.testing.assert_array_equal(end[c], seg.crest_xy[ci[c]])
            np.testing.assert_array_equal(zend[c], seg.crest_z[ci[c]])
            on_coast = shapely.distance(shapely.points(end[~c]), poly.exterior)
            assert np.all(on_coast < 1e-6 * scale)
        # ridges never cross a river edge (brute force over all pairs that meet)
        edges = net.edges
        river = shapely.linestrings(np.stack([net.xy[edges[:, 0]], net.xy[edges[:, 1]]], 1))
        qi, qr = shapely.STRtree(river).query(lines, predicate="intersects")
        for i, k in zip(qi, qr, strict=True):
            c, p = edges[k]
            assert not segments_cross(seg.ridge_a[i], seg.ridge_b[i], net.xy[c], net.xy[p])
        np.testing.assert_array_equal(seg.divide, net.basin[a] != net.basin[b])
    # distances
    np.testing.assert_allclose(
        seg.coast_distance,
        shapely.distance(shapely.points(net.xy), shapely.LinearRing(ring)),
        rtol=1e-12,
        atol=1e-9,
    )
    md = np.zeros(n)
    for i in net.topological_order:
        p = net.parent[i]
        if p >= 0:
            md[i] = md[p] + np.hypot(*(net.xy[i] - net.xy[p]))
    np.testing.assert_allclose(seg.mouth_distance, md, rtol=1e-12, atol=1e-9)


# ---------------------------------------------------------------- regular grids


@pytest.mark.parametrize("comb", [False, True])
def test_grid_cells_are_the_squares(comb):
    w, h = 5, 4
    net = grid_network(w, h, comb)
    ring = square_ring(w * 1000.0, h * 1000.0)
    seg = segment(net, ring, terrain_slope=0.2)
    check_invariants(seg, net, ring)
    np.testing.assert_allclose(seg.area, 1e6, rtol=1e-9)
    for i, cell in enumerate(seg.cells):
        x, y = net.xy[i]
        square = shapely.box(x - 500, y - 500, x + 500, y + 500)
        assert cell.symmetric_difference(square).area < 1e-6


def test_grid_crests_merge_cocircular_corners():
    w, h = 5, 4
    net = grid_network(w, h, comb=False)
    lam = 0.2
    seg = segment(net, square_ring(w * 1000.0, h * 1000.0), terrain_slope=lam)
    # one crest per interior grid corner, although two Delaunay triangles share each
    assert seg.crest_xy.shape == ((w - 1) * (h - 1), 2)
    corners = {(round(x), round(y)) for x, y in seg.crest_xy}
    assert corners == {(1000 * i, 1000 * j) for i in range(1, w) for j in range(1, h)}
    # the corner between rows j-1 and j sees nodes with z = 10 (j - 1) and 10 j
    j = np.round(seg.crest_xy[:, 1] / 1000.0)
    np.testing.assert_allclose(seg.crest_z, 10.0 * j + lam * 500.0 * np.sqrt(2.0), rtol=1e-12)
    assert np.all(seg.crest_z > net.z[seg.crest_nodes].max(axis=1))


def test_parallel_chains_divides():
    w, h = 5, 4
    net = grid_network(w, h, comb=False)
    ring = square_ring(w * 1000.0, h * 1000.0)
    seg = segment(net, ring, coast_elevation=-3.0)
    # ridges: the vertical unit segments between columns, all divides
    assert seg.ridge_a.shape[0] == (w - 1) * h
    assert np.all(seg.divide)
    np.testing.assert_allclose(seg.ridge_a[:, 0], seg.ridge_b[:, 0])
    length = np.hypot(*(seg.ridge_a - seg.ridge_b).T)
    np.testing.assert_allclose(length, 1000.0, rtol=1e-9)
    # ends on the top/bottom edges are at the coast elevation
    on_edge = np.isclose(seg.ridge_a[:, 1], 0.0) | np.isclose(seg.ridge_a[:, 1], h * 1000.0)
    np.testing.assert_array_equal(seg.ridge_za[on_edge], -3.0)
    assert np.all(seg.ridge_crest[on_edge, 0] == -1)
    # divide length == shared length of the watershed polygons
    sheds = watershed_polygons(seg, net)
    shared = (sum(s.length for s in sheds) - shapely.Polygon(ring).length) / 2.0
    assert np.isclose(length[seg.divide].sum(), shared, rtol=1e-9)
    for b, shed in enumerate(sheds):
        assert np.isclose(shed.area, h * 1e6)
        assert shed.covers(shapely.points(net.xy[net.basin == b])).all()


def test_comb_topology():
    w, h = 5, 4
    net = grid_network(w, h, comb=True)
    seg = segment(net, square_ring(w * 1000.0, h * 1000.0), terrain_slope=0.0)
    ii, jj = np.divmod(np.arange(net.n), h)
    # upstream area: the stem node (i, 0) drains columns i..w-1, a tooth node (i, j) its top
    expect = np.where(jj == 0, (w - ii) * h, h - jj) * 1e6
    np.testing.assert_allclose(seg.upstream_area, expect, rtol=1e-9)
    np.testing.assert_allclose(seg.mouth_distance, 1000.0 * (ii + jj), rtol=1e-12)
    # ridges separate the teeth (rows >= 1 only); a single basin has no divide
    assert seg.ridge_a.shape[0] == (w - 1) * (h - 1)
    assert not np.any(seg.divide)
    assert np.all(jj[seg.ridge_nodes] >= 1)
    # lambda = 0: crests sit exactly at the highest of their nodes
    np.testing.assert_allclose(seg.crest_z, net.z[seg.crest_nodes].max(axis=1))
    node = 2 * h  # stem node of column 2
    up = upstream_cells(seg, net, node)
    assert up.tolist() == sorted(range(2 * h, w * h))
    assert np.isclose(seg.area[up].sum(), seg.upstream_area[node])
    assert upstream_cells(seg, net, net.n - 1).tolist() == [net.n - 1]


def test_mouth_distance_chain():
    xy = np.array([[0.0, 0.0], [300.0, 400.0], [300.0, 1400.0], [1500.0, 1900.0]])
    net = RiverNetwork(xy, np.array([0.0, 5.0, 15.0, 30.0]), np.array([-1, 0, 1, 2]))
    ring = np.array([[-100.0, -100.0], [2000.0, -100.0], [2000.0, 2000.0], [-100.0, 2000.0]])
    seg = segment(net, ring)
    np.testing.assert_allclose(seg.mouth_distance, [0.0, 500.0, 1500.0, 2800.0])
    np.testing.assert_allclose(seg.coast_distance, [100.0, 400.0, 400.0, 100.0])
    check_invariants(seg, net, ring)


# ---------------------------------------------------------------- irregular networks


def test_disk_forest():
    ring = disk_ring(10_000.0)
    poly = shapely.Polygon(ring)
    xy = jittered_nodes(poly, 1500.0, seed=3)
    net = forest_network(xy, ring, n_mouths=6, seed=3)
    seg = segment(net, ring, terrain_slope=0.15, coast_elevation=0.0)
    check_invariants(seg, net, ring)
    assert np.all(seg.crest_z > net.z[seg.crest_nodes].max(axis=1))
    # crests are exactly the Voronoi vertices inside the domain (scipy's Voronoi as oracle)
    vv = Voronoi(xy).vertices
    vv = vv[shapely.contains_xy(poly, *vv.T)]
    assert vv.shape[0] == seg.crest_xy.shape[0]
    d = np.hypot(*(vv[:, None] - seg.crest_xy[None]).transpose(2, 0, 1))
    assert np.all(d.min(axis=1) < 1e-6 * 10_000.0)
    # the divides follow the watershed boundaries
    sheds = watershed_polygons(seg, net)
    assert len(sheds) == net.mouths.size
    assert np.isclose(sum(s.area for s in sheds), poly.area, rtol=1e-6)
    assert np.isclose(shapely.union_all(sheds).area, poly.area, rtol=1e-6)
    for i in range(len(sheds)):
        for j in range(i + 1, len(sheds)):
            assert sheds[i].intersection(sheds[j]).area < 1e-6 * poly.area
    a, b = seg.ridge_nodes[seg.divide].T
    mids = shapely.points(0.5 * (seg.ridge_a + seg.ridge_b)[seg.divide])
    shed_arr = np.array(sheds, dtype=object)
    for basin_of in (net.basin[a], net.basin[b]):
        dist = shapely.distance(mids, shapely.boundary(shed_arr[basin_of]))
        assert np.all(dist < 1e-6 * 10_000.0)
    # each watershed is the union of the cells upstream of its mouth
    for bi, m in enumerate(net.mouths):
        up = upstream_cells(seg, net, int(m))
        np.testing.assert_array_equal(up, np.flatnonzero(net.basin == bi))


def test_mouths_on_the_contour():
    ring = disk_ring(9000.0, 180)
    poly = shapely.Polygon(ring)
    xy = jittered_nodes(poly, 1500.0, seed=11)
    net = forest_network(xy, ring, n_mouths=5, seed=11)
    # move the mouths onto the contour, as the domain's mouth placement does
    xy = net.xy.copy()
    coast = shapely.LinearRing(ring)
    for m in net.mouths:
        xy[m] = shapely.get_coordinates(coast.interpolate(coast.project(shapely.Point(xy[m]))))
    net = RiverNetwork(xy, net.z, net.parent)
    seg = segment(net, ring, coast_elevation=0.0)
    check_invariants(seg, net, ring)
    assert np.all(seg.coast_distance[net.mouths] < 1e-6)


def test_callable_slope_is_sampled_at_crests():
    ring = disk_ring(8000.0)
    xy = jittered_nodes(shapely.Polygon(ring), 1500.0, seed=5)
    net = forest_network(xy, ring, n_mouths=3, seed=5)

    def slope(p):
        return 0.25 * np.clip(np.hypot(p[:, 0], p[:, 1]) / 8000.0, 0.0, 1.0)

    seg = segment(net, ring, terrain_slope=slope, coast_limited=False)
    d = np.hypot(*(seg.crest_xy - net.xy[seg.crest_nodes[:, 0]]).T)
    expect = net.z[seg.crest_nodes].max(axis=1) + slope(seg.crest_xy) * d
    np.testing.assert_allclose(seg.crest_z, expect, rtol=1e-12)
    # by default the rise is limited by the distance to the coast
    lim = segment(net, ring, terrain_slope=slope)
    coast = shapely.distance(shapely.LinearRing(ring), shapely.points(lim.crest_xy))
    expect = net.z[lim.crest_nodes].max(axis=1) + slope(lim.crest_xy) * np.minimum(d, coast)
    np.testing.assert_allclose(lim.crest_z, expect, rtol=1e-9)
    assert np.any(coast < d)  # the limit binds somewhere near the shore


def test_concave_domain_multipart_cells():
    ring = star_ring(10_000.0, arms=5, depth=0.6)
    poly = shapely.Polygon(ring)
    xy = jittered_nodes(poly, 2500.0, seed=1)
    net = forest_network(xy, ring, n_mouths=5, seed=1)
    seg = segment(net, ring)
    check_invariants(seg, net, ring)
    # ridges cut by the contour get their ends on it
    assert np.any(seg.ridge_crest == -1)


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(3, 60),
    mouths=st.integers(1, 4),
    shape=st.sampled_from(["disk", "square", "star"]),
    lam=st.one_of(st.just(0.0), st.floats(0.01, 0.25)),
)
def test_invariants_random(seed, n, mouths, shape, lam):
    ring = {
        "disk": disk_ring(5000.0, 64),
        "square": square_ring(8000.0, 6000.0),
        "star": star_ring(5000.0, 120, arms=4, depth=0.5),
    }[shape]
    poly = shapely.Polygon(ring)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = poly.bounds
    pts = rng.uniform((x0, y0), (x1, y1), (8 * n, 2))
    pts = pts[shapely.contains_xy(poly, *pts.T)][:n]
    if pts.shape[0] < 3:
        return
    net = forest_network(pts, ring, n_mouths=min(mouths, pts.shape[0]), seed=seed)
    seg = segment(net, ring, terrain_slope=lam)
    check_invariants(seg, net, ring)
    if lam > 0 and seg.crest_xy.shape[0]:
        assert np.all(seg.crest_z > net.z[seg.crest_nodes].max(axis=1))


# ---------------------------------------------------------------- small and degenerate inputs


def test_single_node_and_collinear_nodes():
    ring = square_ring(4000.0, 2000.0)
    one = RiverNetwork(np.array([[2000.0, 0.0]]), np.zeros(1), np.array([-1]))
    seg = segment(one, ring)
    assert np.isclose(seg.area[0], 8e6) and seg.crest_xy.shape == (0, 2)
    assert seg.ridge_a.shape == (0, 2)
    # two basins on a line: one ridge, the bisector, cut by the contour at both ends
    two = RiverNetwork(
        np.array([[1000.0, 0.0], [3000.0, 0.0], [1000.0, 1000.0]]),
        np.array([0.0, 0.0, 10.0]),
        np.array([-1, -1, 0]),
    )
    seg = segment(two, ring, coast_elevation=1.5)
    check_invariants(seg, two, ring)
    line = RiverNetwork(
        np.array([[500.0, 1000.0], [1500.0, 1000.0], [2500.0, 1000.0]]),
        np.array([0.0, 5.0, 0.0]),
        np.array([-1, 0, -1]),
    )
    seg = segment(line, ring, coast_elevation=1.5)
    check_invariants(seg, line, ring)
    assert seg.ridge_a.shape[0] == 1 and seg.divide.tolist() == [True]
    np.testing.assert_allclose(sorted([seg.ridge_a[0, 1], seg.ridge_b[0, 1]]), [0.0, 2000.0])
    np.testing.assert_allclose(seg.ridge_a[0, 0], 2000.0)
    assert seg.ridge_za.tolist() == [1.5] and seg.ridge_zb.tolist() == [1.5]


def test_river_flow_units():
    np.testing.assert_allclose(
        river_flow(np.array([0.0, 1e6, 100e6])), [0.0, 0.42, 10.0751], rtol=1e-5
    )


# ---------------------------------------------------------------- errors


def _small():
    return grid_network(3, 3, comb=True), square_ring(3000.0, 3000.0)


@pytest.mark.parametrize("bad", [0.3, -0.01, float("nan")])
def test_constant_slope_out_of_range(bad):
    net, ring = _small()
    with pytest.raises(ParameterError, match=r"terrain_slope .* is outside \[0, 0.25\]"):
        segment(net, ring, terrain_slope=bad)


def test_callable_slope_out_of_range_names_the_point():
    net, ring = _small()
    with pytest.raises(ParameterError, match=r"terrain_slope 0.3 at \(\d+, \d+\) is outside"):
        segment(net, ring, terrain_slope=lambda p: np.full(p.shape[0], 0.3))
    with pytest.raises(ParameterError, match="one value per point"):
        segment(net, ring, terrain_slope=lambda p: np.zeros((p.shape[0], 2)))


def test_bad_ring_and_network():
    net, ring = _small()
    with pytest.raises(ParameterError, match="ring"):
        segment(net, ring[:2])
    bow = np.array([[0.0, 0.0], [3000.0, 3000.0], [3000.0, 0.0], [0.0, 3000.0]])
    with pytest.raises(ParameterError, match="simple closed contour"):
        segment(net, bow)
    dup = RiverNetwork(np.array([[1.0, 1.0], [1.0, 1.0]]), np.zeros(2), np.array([-1, 0]))
    with pytest.raises(ParameterError, match="identical positions"):
        segment(dup, ring)
    with pytest.raises(ParameterError, match="coast_elevation"):
        segment(net, ring, coast_elevation=float("inf"))
    seg = segment(net, ring)
    with pytest.raises(ParameterError, match="node"):
        upstream_cells(seg, net, net.n)


def test_closed_ring_accepted_and_deterministic():
    net, ring = _small()
    a = segment(net, ring)
    b = segment(net, np.vstack([ring, ring[:1]]))
    np.testing.assert_array_equal(a.area, b.area)
    np.testing.assert_array_equal(a.crest_xy, b.crest_xy)
    np.testing.assert_array_equal(a.ridge_a, b.ridge_a)
