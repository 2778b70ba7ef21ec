"""Tests of landforge.polygon.rasterize: barycentric, nearest-cell and river rasters."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import LinearNDInterpolator
from scipy.spatial import cKDTree

from landforge.core.errors import ParameterError
from landforge.core.mesh import DualMesh
from landforge.core.terrain import RasterDomain
from landforge.polygon._triangulate import triangulate_qhull
from landforge.polygon.rasterize import (
    _triangle_ids,
    colour_map,
    interpolate_points,
    map_domain,
    nearest_regions,
    rasterize_nearest,
    rasterize_regions,
    river_mask,
)


def circumcentres(pts, tri):
    a, b, c = (pts[tri.reshape(-1, 3)[:, k]] for k in range(3))
    d = 2.0 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]))
    d += 2.0 * c[:, 0] * (a[:, 1] - b[:, 1])
    sa, sb, sc = (np.sum(p * p, axis=1) for p in (a, b, c))
    ux = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
    uy = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    return np.column_stack([ux, uy])


def make_mesh(n=60, *, seed=0, extent=(100.0, 80.0), origin=(0.0, 0.0), mirror_sources=True):
    """Random sites with ghost mirror images across the four map edges."""
    rng = np.random.default_rng(seed)
    w, h = extent
    pts = rng.uniform((0.01 * w, 0.01 * h), (0.99 * w, 0.99 * h), size=(n, 2))
    allp = np.vstack(
        [
            pts,
            np.column_stack([-pts[:, 0], pts[:, 1]]),
            np.column_stack([2 * w - pts[:, 0], pts[:, 1]]),
            np.column_stack([pts[:, 0], -pts[:, 1]]),
            np.column_stack([pts[:, 0], 2 * h - pts[:, 1]]),
        ]
    )
    src = np.tile(np.arange(n), 5) if mirror_sources else np.arange(5 * n)
    tri, half = triangulate_qhull(allp)
    return DualMesh(
        allp, tri, half, n, circumcentres(allp, tri), extent, origin=origin, source_r=src
    )


@pytest.fixture(scope="module")
def mesh():
    return make_mesh(80, seed=3, origin=(1000.0, -500.0))


@pytest.fixture(scope="module")
def linear_mesh():
    return make_mesh(80, seed=4, origin=(250.0, 40.0), mirror_sources=False)


def world(m):
    return m.points_r + np.asarray(m.origin)


# ---- interpolate_points ------------------------------------------------------------------


@pytest.mark.parametrize("origin", [(0.0, 0.0), (1000.0, -500.0)])
def test_interpolate_exact_at_sites(origin):
    m = make_mesh(80, seed=3, origin=origin)
    v = np.random.default_rng(1).normal(size=m.num_solid_regions) * 100.0
    p = world(m)
    got = interpolate_points(m, v, p[:, 0], p[:, 1])
    assert got.dtype == np.float32
    want = v[m.source_r].astype(np.float32)  # ghosts carry the value of the site they mirror
    if origin == (0.0, 0.0):
        np.testing.assert_array_equal(got, want)  # exactly at the vertex: exact
    else:  # world -> map-local rounding moves the point by ~1e-13 m
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9)


def test_interpolate_matches_scipy_linear(mesh):
    rng = np.random.default_rng(2)
    v = rng.normal(size=mesh.num_solid_regions)
    q = rng.uniform((-20, -20), (120, 100), size=(500, 2)) + np.asarray(mesh.origin)
    got = interpolate_points(mesh, v, q[:, 0], q[:, 1])
    ref = LinearNDInterpolator(world(mesh), v[mesh.source_r])(q)
    np.testing.assert_allclose(got, ref, rtol=1e-5, atol=1e-5)


def test_interpolate_outside_hull_is_nan(mesh):
    ox, oy = mesh.origin
    got = interpolate_points(mesh, np.ones(mesh.num_solid_regions), [ox - 500.0, np.nan], oy)
    assert np.isnan(got).all()


def test_interpolate_broadcasts_shape(mesh):
    x = np.full((3, 4), mesh.origin[0] + 50.0)
    got = interpolate_points(mesh, np.ones(mesh.num_solid_regions), x, mesh.origin[1] + 40.0)
    assert got.shape == (3, 4)
    np.testing.assert_allclose(got, 1.0)


# ---- rasterize_regions -------------------------------------------------------------------


def linear(x, y):
    return 0.75 * x - 1.25 * y + 30.0


@settings(max_examples=25, deadline=None)
@given(
    cols=st.integers(1, 70),
    rows=st.integers(1, 70),
    cell=st.floats(0.3, 6.0),
    ox=st.floats(-30.0, 110.0),
    oy=st.floats(-30.0, 90.0),
)
def test_linear_field_reproduced_at_every_pixel(linear_mesh, cols, rows, cell, ox, oy):
    m = linear_mesh
    p = world(m)
    domain = RasterDomain((rows, cols), cell, (m.origin[0] + ox, m.origin[1] + oy))
    out = rasterize_regions(m, {"f": linear(p[:, 0], p[:, 1])}, domain)["f"]
    X, Y = np.meshgrid(domain.x(), domain.y())
    want = linear(X, Y)
    inside = ~np.isnan(out)
    # the mirrored sites span three map widths: a domain inside that is fully covered
    lo = np.asarray(m.origin) - np.asarray(m.extent) * 0.2
    hi = np.asarray(m.origin) + np.asarray(m.extent) * 1.2
    within = (lo[0] <= X) & (hi[0] >= X) & (lo[1] <= Y) & (hi[1] >= Y)
    assert inside[within].all()
    np.testing.assert_allclose(out[inside], want[inside], rtol=1e-5, atol=2e-3)


def test_map_domain_covered_and_smooth(mesh):
    d = map_domain(mesh, 64)
    assert d.shape == (51, 64)
    v = np.random.default_rng(5).normal(size=mesh.num_solid_regions)
    out = rasterize_regions(mesh, {"v": v}, d)["v"]
    assert out.dtype == np.float32 and not np.isnan(out).any()
    # barycentric values stay within the range of the sites
    assert v.min() - 1e-6 <= out.min() and out.max() <= v.max() + 1e-6


def test_raster_agrees_with_interpolate_points(mesh):
    d = map_domain(mesh, 48)
    v = np.random.default_rng(6).normal(size=mesh.num_solid_regions)
    out = rasterize_regions(mesh, {"v": v}, d)["v"]
    X, Y = np.meshgrid(d.x(), d.y())
    np.testing.assert_allclose(out, interpolate_points(mesh, v, X, Y), rtol=1e-5, atol=1e-5)


def test_several_fields_one_pass_equal_single(mesh):
    d = map_domain(mesh, 40)
    rng = np.random.default_rng(7)
    fields = {k: rng.normal(size=mesh.num_solid_regions) for k in "abc"}
    together = rasterize_regions(mesh, fields, d)
    assert list(together) == ["a", "b", "c"]
    for k, v in fields.items():
        np.testing.assert_array_equal(together[k], rasterize_regions(mesh, {k: v}, d)[k])


def test_full_length_field_uses_ghost_sources(mesh):
    d = map_domain(mesh, 32)
    v = np.random.default_rng(8).normal(size=mesh.num_solid_regions)
    full = np.concatenate([v, np.full(mesh.num_regions - v.size, 1e9)])  # ghosts ignored
    a = rasterize_regions(mesh, {"v": v}, d)["v"]
    b = rasterize_regions(mesh, {"v": full}, d)["v"]
    np.testing.assert_array_equal(a, b)


def test_outside_triangulation_gets_fill(mesh):
    ox, oy = mesh.origin
    d = RasterDomain((10, 40), 10.0, (ox - 200.0, oy + 10.0))
    out = rasterize_regions(mesh, {"v": np.ones(mesh.num_solid_regions)}, d, fill=-7.0)["v"]
    X = d.x()
    assert (out[:, ox - 100.0 - 1e-9 > X] == -7.0).all()  # left of every mirrored site
    assert (out[:, (ox < X) & (ox + 100.0 > X)] == 1.0).all()


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 1000),
    cols=st.integers(1, 60),
    rows=st.integers(1, 60),
    cell=st.sampled_from([0.5, 1.0, 1.7, 2.5, 4.0]),
)
def test_every_pixel_claimed_once(seed, cols, rows, cell):
    m = make_mesh(40, seed=seed)
    d = RasterDomain((rows, cols), cell, (0.5 * cell, 0.5 * cell))
    count = _triangle_ids(m, d, count=True)
    X, Y = np.meshgrid(d.x(), d.y())
    in_map = (X <= 100.0) & (Y <= 80.0)
    assert (count[in_map] == 1).all()
    assert count.max() <= 1
    ids = _triangle_ids(m, d)
    np.testing.assert_array_equal(ids >= 0, count == 1)


def test_lattice_centres_on_edges_and_vertices_claimed_once():
    # sites on an integer lattice: many pixel centres fall exactly on edges and vertices
    g = np.stack(np.meshgrid(np.arange(-2.0, 13.0), np.arange(-2.0, 13.0)), -1).reshape(-1, 2)
    tri, half = triangulate_qhull(g)
    m = DualMesh(g, tri, half, len(g), circumcentres(g, tri), (10.0, 10.0))
    for shape, cell, origin in [
        ((21, 21), 0.5, (0.0, 0.0)),
        ((11, 11), 1.0, (0.0, 0.0)),
        ((37, 41), 0.25, (1.0, 2.0)),
    ]:
        d = RasterDomain(shape, cell, origin)
        assert (_triangle_ids(m, d, count=True) == 1).all()
    # and the lattice's linear field comes out exact
    d = RasterDomain((20, 20), 0.5, (0.0, 0.0))
    out = rasterize_regions(m, {"f": linear(g[:, 0], g[:, 1])}, d)["f"]
    X, Y = np.meshgrid(d.x(), d.y())
    np.testing.assert_allclose(out, linear(X, Y), atol=1e-4)


def test_thread_count_independent(mesh):
    d = map_domain(mesh, 96)
    v = np.random.default_rng(9).normal(size=mesh.num_solid_regions)
    codes = np.arange(mesh.num_solid_regions, dtype=np.int16)
    p0 = world(mesh)[:40]
    p1 = world(mesh)[40:80]
    w = np.linspace(0.1, 8.0, 40)
    before = numba.get_num_threads()
    results = []
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            results.append(
                (
                    rasterize_regions(mesh, {"v": v}, d)["v"],
                    rasterize_nearest(mesh, codes, d),
                    river_mask(p0, p1, w, d),
                )
            )
    finally:
        numba.set_num_threads(before)
    for a, b in zip(results[0], results[1], strict=True):
        np.testing.assert_array_equal(a, b)


def test_deterministic(mesh):
    d = map_domain(mesh, 50)
    v = np.random.default_rng(10).normal(size=mesh.num_solid_regions)
    a = rasterize_regions(mesh, {"v": v}, d)["v"]
    b = rasterize_regions(mesh, {"v": v}, d)["v"]
    np.testing.assert_array_equal(a, b)


# ---- nearest -------------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 1000),
    cols=st.integers(1, 80),
    rows=st.integers(1, 80),
    cell=st.floats(0.4, 5.0),
    ox=st.floats(-60.0, 120.0),
    oy=st.floats(-60.0, 100.0),
)
def test_nearest_matches_kdtree(seed, cols, rows, cell, ox, oy):
    m = make_mesh(50, seed=seed, origin=(10.0, 20.0))
    d = RasterDomain((rows, cols), cell, (10.0 + ox, 20.0 + oy))
    got = nearest_regions(m, d)
    X, Y = np.meshgrid(d.x(), d.y())
    _, near = cKDTree(world(m)).query(np.column_stack([X.ravel(), Y.ravel()]), workers=-1)
    np.testing.assert_array_equal(got.ravel(), m.source_r[near])


def test_nearest_inside_map_is_nearest_solid_site(mesh):
    d = map_domain(mesh, 100)
    got = nearest_regions(mesh, d)
    X, Y = np.meshgrid(d.x(), d.y())
    solid = world(mesh)[: mesh.num_solid_regions]
    _, near = cKDTree(solid).query(np.column_stack([X.ravel(), Y.ravel()]))
    np.testing.assert_array_equal(got.ravel(), near)


def test_rasterize_nearest_dtypes(mesh):
    d = map_domain(mesh, 30)
    ids = nearest_regions(mesh, d)
    codes = (np.arange(mesh.num_solid_regions) % 7).astype(np.uint8)
    got = rasterize_nearest(mesh, codes, d)
    assert got.dtype == np.uint8
    np.testing.assert_array_equal(got, codes[ids])
    f = rasterize_nearest(mesh, np.linspace(0, 1, mesh.num_solid_regions), d)
    assert f.dtype == np.float32
    names = np.array([f"b{i}" for i in range(mesh.num_solid_regions)])
    np.testing.assert_array_equal(rasterize_nearest(mesh, names, d), names[ids])


# ---- river mask ------------------------------------------------------------------------------


def test_river_horizontal_segment():
    d = RasterDomain((41, 101), 0.5, (0.0, 0.0))
    w = 4.0
    m = river_mask([[10.0, 10.0]], [[40.0, 10.0]], [w], d)
    assert m.dtype == np.float32 and m.min() >= 0.0 and m.max() <= 1.0
    X, Y = np.meshgrid(d.x(), d.y())
    on_line = (np.abs(Y - 10.0) < 1e-9) & (X >= 10.0) & (X <= 40.0)
    assert (m[on_line] == 1.0).all()
    dist = np.hypot(np.clip(X, 10.0, 40.0) - X, Y - 10.0)
    assert (m[dist >= w / 2 + d.cell_size] == 0.0).all()
    area = float(m.sum()) * d.cell_size**2
    want = w * 30.0 + np.pi * (w / 2) ** 2
    assert abs(area - want) / want < 0.02


def test_river_thin_segment_fades():
    d = RasterDomain((20, 40), 1.0, (0.0, 0.0))
    full = river_mask([[5.0, 10.0]], [[30.0, 10.0]], [1.0], d)
    thin = river_mask([[5.0, 10.0]], [[30.0, 10.0]], [0.25], d)
    np.testing.assert_allclose(thin, 0.25 * full, rtol=1e-6)
    assert thin.max() == pytest.approx(0.25)
    wide = river_mask([[5.0, 10.0]], [[30.0, 10.0]], [0.25], d, min_pixel_width=0.0)
    assert wide.max() == pytest.approx(0.5 + 0.125)  # coverage formula without a floor


def test_river_segments_combine_by_max():
    d = RasterDomain((30, 30), 1.0, (0.0, 0.0))
    a = river_mask([[2.0, 15.0]], [[28.0, 15.0]], [3.0], d)
    b = river_mask([[15.0, 2.0]], [[15.0, 28.0]], [0.5], d)
    both = river_mask([[2.0, 15.0], [15.0, 2.0]], [[28.0, 15.0], [15.0, 28.0]], [3.0, 0.5], d)
    np.testing.assert_array_equal(both, np.maximum(a, b))


def test_river_diagonal_matches_bruteforce():
    rng = np.random.default_rng(11)
    d = RasterDomain((25, 35), 2.0, (-3.0, 4.0))
    p0 = rng.uniform(-10, 70, size=(30, 2))
    p1 = p0 + rng.normal(0, 8, size=(30, 2))
    w = rng.uniform(0.2, 9.0, 30)
    got = river_mask(p0, p1, w, d)
    X, Y = np.meshgrid(d.x(), d.y())
    ref = np.zeros(d.shape)
    for a, b, wi in zip(p0, p1, w, strict=True):
        ab = b - a
        t = np.clip(((X - a[0]) * ab[0] + (Y - a[1]) * ab[1]) / (ab @ ab), 0, 1)
        dist = np.hypot(X - a[0] - t * ab[0], Y - a[1] - t * ab[1])
        drawn = max(wi, d.cell_size)
        cov = np.clip(0.5 + (drawn / 2 - dist) / d.cell_size, 0, 1) * (wi / drawn)
        ref = np.maximum(ref, cov)
    np.testing.assert_allclose(got, ref, atol=1e-6)


def test_river_empty_and_bad_input():
    d = RasterDomain((4, 4), 1.0)
    assert (river_mask(np.zeros((0, 2)), np.zeros((0, 2)), [], d) == 0).all()
    with pytest.raises(ParameterError):
        river_mask([[0.0, 0.0]], [[1.0, 1.0]], [-1.0], d)
    with pytest.raises(ParameterError):
        river_mask([[0.0, 0.0]], [[1.0]], [1.0], d)


# ---- colour map and errors --------------------------------------------------------------------


def test_colour_map_shades_relief():
    rgb = np.full((20, 20, 3), 0.5)
    flat = colour_map(rgb, np.zeros((20, 20)))
    np.testing.assert_allclose(flat, 0.5, atol=1e-6)
    # a slope facing the light (azimuth 315: it falls towards the north-west) is brighter
    y = np.arange(20.0)[:, None]  # rows run north
    x = np.arange(20.0)[None, :]
    lit = colour_map(rgb, (x - y) * 0.5)
    shaded = colour_map(rgb, (y - x) * 0.5)
    assert lit[5:15, 5:15].mean() > 0.5 > shaded[5:15, 5:15].mean()
    u8 = colour_map(np.full((4, 4, 3), 128, np.uint8), np.zeros((4, 4)))
    np.testing.assert_allclose(u8, 128 / 255, atol=1e-6)


def test_bad_inputs(mesh):
    d = map_domain(mesh, 8)
    with pytest.raises(ParameterError, match="values_r"):
        interpolate_points(mesh, np.ones(3), 0.0, 0.0)
    with pytest.raises(ParameterError, match="elev"):
        rasterize_regions(mesh, {"elev": np.ones(3)}, d)
    with pytest.raises(ParameterError):
        rasterize_regions(mesh, {}, d)
    with pytest.raises(ParameterError, match="domain"):
        rasterize_regions(mesh, {"a": np.ones(mesh.num_solid_regions)}, (8, 8))
    with pytest.raises(ParameterError, match="cols"):
        map_domain(mesh, 0)
    with pytest.raises(ParameterError, match="mesh"):
        nearest_regions("mesh", d)
