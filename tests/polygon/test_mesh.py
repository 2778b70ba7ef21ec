"""Mesh builder: exact clipped Voronoi cells, ghosts, backends, Lloyd relaxation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from landforge.core.errors import ParameterError
from landforge.polygon._triangulate import (
    _numba_available,
    halfedges_from_neighbors,
    halfedges_from_triangles,
    resolve_backend,
    triangulate,
    triangulate_qhull,
)
from landforge.polygon.mesh import (
    Backend,
    VertexMode,
    add_ghosts,
    build_mesh,
    circumcentres,
    lloyd,
    mesh_stats,
)
from landforge.polygon.points import generate_points

W, H = 300.0, 200.0
HAVE_NUMBA = _numba_available()

BACKENDS = [
    "qhull",
    pytest.param(
        "numba", marks=pytest.mark.skipif(not HAVE_NUMBA, reason="_delaunay not available")
    ),
    "triangle",
]


def _backend(name):
    if name == "triangle":
        pytest.importorskip("triangle")
    return name


def _points(method, n=400, seed=0, extent=(W, H)):
    return generate_points(n, extent, np.random.default_rng(seed), method=method)


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _shoelace(poly):
    nxt = np.roll(poly, -1, axis=0)
    c = _cross(poly, nxt)
    area = 0.5 * c.sum()
    cen = ((poly + nxt) * c[:, None]).sum(axis=0) / (6 * area)
    return area, cen


def _is_image(g, s, w=W, h=H):
    """Whether each ghost ``g`` is a mirror image of its site ``s`` (side or corner)."""
    ok = np.zeros(len(g), bool)
    for xs in (s[:, 0], -s[:, 0], 2 * w - s[:, 0]):
        for ys in (s[:, 1], -s[:, 1], 2 * h - s[:, 1]):
            ok |= (g[:, 0] == xs) & (g[:, 1] == ys)
    return ok & ((g[:, 0] != s[:, 0]) | (g[:, 1] != s[:, 1]))


def _no_solid_on_hull(m):
    s = np.flatnonzero(m.halfedges_s < 0)
    ns = m.num_solid_regions
    return bool((m.triangles_s[s] >= ns).all() and (m.r_end_s(s) >= ns).all())


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", ["uniform", "jittered", "poisson"])
def test_cells_are_exact_clipped_voronoi(method, backend):
    backend = _backend(backend)
    p = _points(method)
    m = build_mesh(p, (W, H), backend=backend)
    ns = m.num_solid_regions
    assert ns == len(p)
    np.testing.assert_array_equal(m.points_r[:ns], p)
    # the solid cells tile the rectangle
    assert m.area_r[:ns].sum() == pytest.approx(W * H, rel=1e-9)
    assert (m.area_r[:ns] > 0).all()
    assert _no_solid_on_hull(m)
    tol = 1e-9 * max(W, H)
    for r in range(ns):
        poly = m.polygon_r(r)
        assert poly.shape[0] >= 3
        # inside the rectangle
        assert (poly >= -tol).all() and (poly[:, 0] <= W + tol).all()
        assert (poly[:, 1] <= H + tol).all()
        edges = np.roll(poly, -1, axis=0) - poly
        # convex and counter-clockwise: every turn is a left turn (or straight)
        assert (_cross(edges, np.roll(edges, -1, axis=0)) >= -1e-9 * W * H).all()
        # contains its site
        assert (_cross(edges, m.points_r[r] - poly) >= -1e-9 * W * H).all()
        # centroid_r is the polygon's centroid
        area, cen = _shoelace(poly)
        assert area == pytest.approx(m.area_r[r], rel=1e-9)
        np.testing.assert_allclose(m.centroid_r[r], cen, rtol=0, atol=1e-9 * W)


def test_every_probe_lies_in_the_cell_of_its_nearest_site():
    p = _points("uniform", 300, seed=4)
    m = build_mesh(p, (W, H), backend="qhull")
    q = np.random.default_rng(1).random((300, 2)) * [W, H]
    _, near = cKDTree(p).query(q)
    for x, r in zip(q, near, strict=True):
        poly = m.polygon_r(int(r))
        edges = np.roll(poly, -1, axis=0) - poly
        assert (_cross(edges, x - poly) >= -1e-9 * W * H).all()


def test_ghosts_are_mirror_images():
    p = _points("uniform", 500, seed=2)
    band = 25.0
    allp, src = add_ghosts(p, (W, H), band=band)
    n = len(p)
    np.testing.assert_array_equal(allp[:n], p)
    np.testing.assert_array_equal(src[:n], np.arange(n))
    g, s = allp[n:], p[src[n:]]
    # every ghost is the image of its source across a side or through a corner
    assert _is_image(g, s).all()
    # ghosts lie outside the rectangle and within the band of it
    outside = (g[:, 0] < 0) | (g[:, 0] > W) | (g[:, 1] < 0) | (g[:, 1] > H)
    assert outside.all()
    assert (g[:, 0] > -band).all() and (g[:, 0] < W + band).all()
    # the expected number: each side's band, and the corners' squares
    x, y = p[:, 0], p[:, 1]
    sides = (x < band).sum() + (x > W - band).sum() + (y < band).sum() + (y > H - band).sum()
    corners = sum(
        ((x < band) if cx == 0 else (x > W - band))
        .__and__((y < band) if cy == 0 else (y > H - band))
        .sum()
        for cx in (0, 1)
        for cy in (0, 1)
    )
    assert len(g) == sides + corners
    # infinite band mirrors everything: 8 images per site
    allp, _ = add_ghosts(p, (W, H), band=math.inf)
    assert len(allp) == 9 * n


def test_sites_on_the_border_are_handled():
    p = np.array([[0.0, 0.0], [W, 0.0], [0.0, H], [W, H], [0.0, 50.0], [150.0, H], [150.0, 100.0]])
    m = build_mesh(p, (W, H), backend="qhull")
    assert m.area_r[:7].sum() == pytest.approx(W * H, rel=1e-9)
    assert np.abs(m.points_r[:7] - p).max() <= 1.01e-9 * max(W, H)
    for r in range(7):
        m.polygon_r(r)


@pytest.mark.parametrize("backend", BACKENDS)
def test_lattice_cells_are_all_equal(backend):
    backend = _backend(backend)
    p = generate_points(
        150, (W, H), np.random.default_rng(0), method="jittered", jitter=0.0
    )  # 15 x 10 cells of 20 m, every quad cocircular
    m = build_mesh(p, (W, H), backend=backend)
    np.testing.assert_allclose(m.area_r[: len(p)], 400.0, rtol=1e-9)
    np.testing.assert_allclose(m.centroid_r[: len(p)], p, rtol=0, atol=1e-9 * W)


def test_centroid_vertex_mode():
    p = _points("poisson", 300, seed=1)
    m = build_mesh(p, (W, H), vertices="centroid", backend="qhull")
    want = m.points_r[m.r_t].mean(axis=1)
    np.testing.assert_array_equal(m.vertex_t, want)
    assert _no_solid_on_hull(m)
    for r in range(len(p)):
        assert m.polygon_r(r).shape[0] >= 3
    # not clipped any more, but close to the rectangle's area
    assert m.area_r[: len(p)].sum() == pytest.approx(W * H, rel=0.05)
    assert VertexMode("centroid") is VertexMode.CENTROID


def test_origin_is_recorded_and_frame_is_local():
    p = _points("uniform", 100)
    m = build_mesh(p, (W, H), origin=(5000.0, -200.0), backend="qhull")
    assert m.origin == (5000.0, -200.0) and m.extent == (W, H)
    np.testing.assert_array_equal(m.points_r[:100], p)


def test_source_r_points_ghosts_to_their_sites():
    p = _points("poisson", 400)
    m = build_mesh(p, (W, H), backend="qhull")
    ns = m.num_solid_regions
    src = m.source_r
    np.testing.assert_array_equal(src[:ns], np.arange(ns))
    assert m.num_regions > ns and (src[ns:] < ns).all()
    assert _is_image(m.points_r[ns:], m.points_r[src[ns:]]).all()
    # border cells are exactly those next to a ghost, and they touch the border
    tol = 1e-9 * max(W, H)
    for r in range(ns):
        poly = m.polygon_r(r)
        touches = (
            (poly[:, 0] <= tol).any()
            or (poly[:, 0] >= W - tol).any()
            or (poly[:, 1] <= tol).any()
            or (poly[:, 1] >= H - tol).any()
        )
        assert touches == bool(m.is_border_r[r]), r


def test_lloyd_evens_out_cell_areas():
    p = _points("uniform", 500, seed=7)
    ext = (W, H)

    def var(q):
        return mesh_stats(build_mesh(q, ext, backend="qhull"))["area_var"]

    v0 = var(p)
    p1 = lloyd(p, ext, 1, backend="qhull")
    p3 = lloyd(p, ext, 3, backend="qhull")
    v1, v3 = var(p1), var(p3)
    assert v1 < 0.6 * v0
    assert v3 < v1
    for q in (p1, p3):
        assert q.shape == p.shape
        assert ((q >= 0) & (q <= [W, H])).all()
    # one iteration moves every site to the centroid of its cell
    np.testing.assert_allclose(
        p1, build_mesh(p, ext, backend="qhull").centroid_r[:500], rtol=0, atol=1e-9 * W
    )
    # 3 iterations == 1 then 2
    np.testing.assert_allclose(p3, lloyd(p1, ext, 2, backend="qhull"), rtol=0, atol=1e-9 * W)
    # 0 iterations: an equal copy
    p0 = lloyd(p, ext, 0)
    assert p0 is not p and np.array_equal(p0, p)


@pytest.mark.parametrize("backend", BACKENDS)
def test_determinism(backend):
    backend = _backend(backend)

    def make():
        p = generate_points(600, (W, H), np.random.default_rng(21), method="poisson")
        p = lloyd(p, (W, H), 2, backend=backend)
        return p, build_mesh(p, (W, H), backend=backend)

    (pa, a), (pb, b) = make(), make()
    assert pa.tobytes() == pb.tobytes()
    for name in ("points_r", "triangles_s", "halfedges_s", "vertex_t", "source_r"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name


def _triangle_set(tri):
    return set(map(tuple, np.sort(tri.reshape(-1, 3), axis=1).tolist()))


@pytest.mark.parametrize(
    "other",
    [
        pytest.param(
            "numba", marks=pytest.mark.skipif(not HAVE_NUMBA, reason="_delaunay not available")
        ),
        "triangle",
    ],
)
def test_backends_agree_on_general_position_points(other):
    other = _backend(other)
    p = np.random.default_rng(3).random((3000, 2)) * [W, H]
    a, ha = triangulate(p, "qhull")
    b, hb = triangulate(p, other)
    assert _triangle_set(a) == _triangle_set(b)
    for tri, half in ((a, ha), (b, hb)):
        np.testing.assert_array_equal(half, halfedges_from_triangles(tri, len(p)))


def test_halfedges_from_neighbors_matches_sorting():
    p = np.random.default_rng(8).random((500, 2))
    tri, half = triangulate_qhull(p)
    np.testing.assert_array_equal(half, halfedges_from_triangles(tri, len(p)))
    # counter-clockwise
    q = p[tri.reshape(-1, 3)]
    assert (_cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]) > 0).all()
    t = np.array([[0, 1, 2], [2, 1, 3]])
    assert halfedges_from_neighbors(t, np.array([[1, -1, -1], [-1, -1, 0]])).tolist() == [
        -1,
        3,
        -1,
        1,
        -1,
        -1,
    ]


def test_circumcentres_are_equidistant():
    p = np.random.default_rng(0).random((200, 2)) * 1000.0
    tri, _ = triangulate_qhull(p)
    c = circumcentres(p, tri)
    d = np.linalg.norm(p[tri.reshape(-1, 3)] - c[:, None, :], axis=2)
    np.testing.assert_allclose(d, d[:, :1].repeat(3, axis=1), rtol=1e-9)


def test_auto_backend_resolves():
    assert resolve_backend("auto") in (Backend.NUMBA, Backend.QHULL)
    assert resolve_backend("auto") is (Backend.NUMBA if HAVE_NUMBA else Backend.QHULL)


def test_mesh_stats():
    p = _points("jittered", 200)
    s = mesh_stats(build_mesh(p, (W, H), backend="qhull"))
    assert s["num_solid_regions"] == len(p)
    assert s["num_regions"] == s["num_solid_regions"] + s["num_ghost_regions"]
    assert s["area_total"] == pytest.approx(W * H, rel=1e-9)
    assert s["area_mean"] == pytest.approx(W * H / len(p), rel=1e-9)
    assert 0 < s["min_angle_deg"] <= 60 and s["area_min"] <= s["area_mean"] <= s["area_max"]


@pytest.mark.parametrize(
    ("call", "key"),
    [
        (lambda p: build_mesh(p[:2], (W, H)), "points"),
        (lambda p: build_mesh(p[:, :1], (W, H)), "points"),
        (lambda p: build_mesh(p + np.array([W, 0.0]), (W, H)), "points"),
        (lambda p: build_mesh(np.where(p == p[0, 0], np.nan, p), (W, H)), "points"),
        (lambda p: build_mesh(np.vstack([p, p[:1]]), (W, H), backend="qhull"), "points"),
        (lambda p: build_mesh(p, (0.0, H)), "extent"),
        (lambda p: build_mesh(p, (W, H), origin=(math.nan, 0.0)), "origin"),
        (lambda p: build_mesh(p, (W, H), backend="cgal"), "backend"),
        (lambda p: build_mesh(p, (W, H), vertices="incentre"), "vertices"),
        (lambda p: lloyd(p, (W, H), -1), "iterations"),
        (lambda p: lloyd(p, (W, H), 101), "iterations"),
        (lambda p: lloyd(p, (W, H), 1.5), "iterations"),
        (lambda p: lloyd(p[:1], (W, H), 1), "points"),
        (lambda p: lloyd(p, (W, H), 1, backend="fast"), "backend"),
        (lambda p: add_ghosts(p, (W, H), band=0.0), "band"),
    ],
)
def test_errors(call, key):
    p = _points("uniform", 50)
    with pytest.raises(ParameterError) as e:
        call(p)
    assert e.value.key == key


def test_triangle_backend_missing_message(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def fake(name, *args, **kwargs):
        if name == "triangle":
            raise ImportError("no triangle")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(ParameterError, match="pip install triangle") as e:
        build_mesh(_points("uniform", 20), (W, H), backend="triangle")
    assert e.value.key == "backend"


@settings(max_examples=25, deadline=None)
@given(
    count=st.integers(3, 300),
    width=st.floats(1.0, 1e4),
    aspect=st.floats(0.2, 5.0),
    method=st.sampled_from(["uniform", "jittered", "poisson"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_properties(count, width, aspect, method, seed):
    ext = (width, width * aspect)
    p = generate_points(count, ext, np.random.default_rng(seed), method=method)
    m = build_mesh(p, ext, backend="qhull")
    ns = m.num_solid_regions
    assert m.area_r[:ns].sum() == pytest.approx(ext[0] * ext[1], rel=1e-9)
    assert (m.area_r[:ns] > 0).all()
    assert _no_solid_on_hull(m)
    for r in range(0, ns, max(1, ns // 20)):
        assert m.polygon_r(r).shape[0] >= 3
    c = m.centroid_r[:ns]
    assert ((c >= 0) & (c <= ext)).all()
