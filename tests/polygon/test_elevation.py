"""Tests of landforge.polygon.elevation: anchors, redistribution, metres, water."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from landforge.core.errors import InputFileError, ParameterError
from landforge.noise import fbm_points
from landforge.polygon.elevation import (
    Anchor,
    _mirror_mesh,
    anchor_elevation,
    anchors_from_mask,
    classify_water,
    elevation_metres,
    elevation_t,
    polygon_elevation,
    random_anchors,
    redistribute,
    unit_field,
)

SIZE = 1000.0


def make_mesh(n: int = 30, size: float = SIZE, seed: int = 0, uniform: bool = False):
    """A mesh on a ``size`` square: jittered grid (or uniform random) sites + ghosts."""
    g = np.random.default_rng(seed)
    step = size / n
    if uniform:
        pts = g.uniform(0.0, size, (n * n, 2))
    else:
        jx, jy = np.meshgrid(np.arange(n) + 0.5, np.arange(n) + 0.5)
        pts = np.stack([jx.ravel(), jy.ravel()], axis=1) * step
        pts += g.uniform(-0.35, 0.35, pts.shape) * step
    return _mirror_mesh(pts, (size, size), band=3.0 * step)


MESH = make_mesh()
NS = MESH.num_solid_regions


def nearest_region(mesh, x, y):
    p = mesh.points_r[: mesh.num_solid_regions]
    d = np.hypot(p[:, 0] - x, p[:, 1] - y)
    return int(np.argmin(d))


# ---- parameter errors -------------------------------------------------------------------


@pytest.mark.parametrize("wl", [-0.1, 1.5, 2.0])
def test_water_level_outside_unit_range_is_rejected(wl):
    for call in (
        lambda: polygon_elevation(MESH, water_level=wl, rng=0),
        lambda: redistribute(np.array([0.5]), water_level=wl),
        lambda: elevation_metres(np.array([0.5]), water_level=wl, sea_depth_m=1, peak_height_m=1),
    ):
        with pytest.raises(ParameterError) as err:
            call()
        assert err.value.key == "water_level"
        assert str(wl) in str(err.value)


def test_anchor_outside_map_names_index_and_coordinates():
    anchors = [Anchor(100.0, 100.0), Anchor(500.0, 500.0), Anchor(1200.0, 300.0)]
    with pytest.raises(ParameterError) as err:
        anchor_elevation(MESH, anchors)
    assert err.value.key == "anchors[2].x"
    msg = str(err.value)
    assert "1200" in msg and "300" in msg and "[0, 1000]" in msg
    with pytest.raises(ParameterError) as err:
        polygon_elevation(MESH, [Anchor(10.0, -1.0)])
    assert err.value.key == "anchors[0].y"
    with pytest.raises(ParameterError) as err:
        anchor_elevation(MESH, [Anchor(10.0, 10.0, weight=0.0)])
    assert err.value.key == "anchors[0].weight"
    with pytest.raises(ParameterError) as err:
        anchor_elevation(MESH, [])
    assert err.value.key == "anchors"


def test_other_bad_parameters():
    with pytest.raises(ParameterError) as err:
        redistribute(np.array([0.5]), water_level=0.5, beach=1.0)
    assert err.value.key == "beach"
    with pytest.raises(ParameterError) as err:
        redistribute(np.array([1.5]), water_level=0.5)
    assert err.value.key == "e"
    with pytest.raises(ParameterError) as err:
        elevation_metres(np.array([0.5]), water_level=0.5, sea_depth_m=1.0, peak_height_m=0.0)
    assert err.value.key == "peak_height_m"
    with pytest.raises(ParameterError) as err:
        random_anchors(0, (10.0, 10.0), 0)
    assert err.value.key == "count"
    with pytest.raises(ParameterError) as err:
        random_anchors(2, (10.0, 10.0), 0, margin_fraction=0.5)
    assert err.value.key == "margin_fraction"


# ---- anchors ----------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(st.floats(150.0, 850.0), st.floats(150.0, 850.0)), min_size=1, max_size=4),
    st.integers(0, 2**31 - 1),
)
def test_anchors_put_land_at_their_positions(points, seed):
    anchors = [Anchor(x, y) for x, y in points]
    pe = polygon_elevation(MESH, anchors, noise_amplitude=0.2, water_level=0.4, rng=seed)
    for a in anchors:
        r = nearest_region(MESH, a.x, a.y)
        assert pe.land_r[r], (a, pe.elevation_r[r])
        assert pe.elevation_r[r] >= 0.0


def test_without_noise_elevation_falls_off_with_distance_to_anchor():
    a = Anchor(400.0, 600.0)
    e = anchor_elevation(MESH, [a], noise_amplitude=0.0)[:NS]
    d = np.hypot(MESH.points_r[:NS, 0] - a.x, MESH.points_r[:NS, 1] - a.y)
    r_map = 0.5 * np.hypot(SIZE, SIZE)
    np.testing.assert_allclose(e, -((d / r_map) ** 2), rtol=1e-12, atol=1e-15)
    # a weight stretches the falloff
    e2 = anchor_elevation(MESH, [Anchor(a.x, a.y, weight=2.0)], noise_amplitude=0.0)[:NS]
    np.testing.assert_allclose(e2, -((d / (2.0 * r_map)) ** 2), rtol=1e-12, atol=1e-15)
    # nearest anchor wins
    b = Anchor(900.0, 100.0)
    e3 = anchor_elevation(MESH, [a, b], noise_amplitude=0.0, radius=300.0)[:NS]
    db = np.hypot(MESH.points_r[:NS, 0] - b.x, MESH.points_r[:NS, 1] - b.y)
    np.testing.assert_allclose(e3, -((np.minimum(d, db) / 300.0) ** 2), rtol=1e-12)


def test_noise_is_sampled_at_world_coordinates():
    shifted = _mirror_mesh(np.asarray(MESH.points_r[:NS]), (SIZE, SIZE), band=100.0)
    shifted = type(shifted)(
        shifted.points_r,
        shifted.triangles_s,
        shifted.halfedges_s,
        NS,
        shifted.vertex_t,
        shifted.extent,
        origin=(5000.0, -3000.0),
        source_r=shifted.source_r,
    )
    e = anchor_elevation(
        shifted, [Anchor(500.0, 500.0)], radius=1e12, noise_wavelength=300.0, octaves=3, seed=4
    )[:NS]
    p = shifted.points_r[:NS]
    n = fbm_points(p[:, 0] + 5000.0, p[:, 1] - 3000.0, wavelength=300.0, octaves=3, seed=4)
    np.testing.assert_allclose(e, n.astype(np.float64), atol=1e-9)


def test_ghosts_copy_their_source():
    pe = polygon_elevation(MESH, rng=3)
    src = MESH.source_r
    for arr in (pe.elevation_r, pe.unit_r, pe.ocean_r, pe.lake_r, pe.coast_r):
        assert arr.shape == (MESH.num_regions,)
        np.testing.assert_array_equal(arr, arr[src])


def test_random_anchors_in_margins_and_deterministic():
    a = random_anchors(50, (2000.0, 1000.0), 11, margin_fraction=0.2)
    xs = np.array([p.x for p in a])
    ys = np.array([p.y for p in a])
    assert xs.min() >= 400 and xs.max() <= 1600 and ys.min() >= 200 and ys.max() <= 800
    assert a == random_anchors(50, (2000.0, 1000.0), np.random.default_rng(11), margin_fraction=0.2)


def test_anchors_from_png_mask(tmp_path):
    from PIL import Image

    img = np.zeros((50, 100), dtype=np.uint8)
    # an image is read as seen (top row = north edge): rows 10..20 of 50 from the top are
    # y in [600, 800] of 1000; cols 60..90 -> x in [600, 900]
    img[10:20, 60:90] = 255
    img[40:45, 5:10] = 1  # faint: almost never chosen
    path = tmp_path / "mask.png"
    Image.fromarray(img).save(path)
    anchors = anchors_from_mask(path, (1000.0, 1000.0), 40, 3)
    inside = [600 <= a.x <= 900 and 600 <= a.y <= 800 for a in anchors]
    assert len(anchors) == 40 and sum(inside) >= 38
    assert anchors == anchors_from_mask(str(path), (1000.0, 1000.0), 40, 3)
    # 16-bit image
    Image.fromarray(img.astype(np.uint16) * 257).save(tmp_path / "m16.png")
    a16 = anchors_from_mask(tmp_path / "m16.png", (1000.0, 1000.0), 10, 3)
    assert sum(600 <= a.x <= 900 and 600 <= a.y <= 800 for a in a16) >= 9


def test_unreadable_mask_file(tmp_path):
    bad = tmp_path / "broken.png"
    bad.write_text("not a png")
    with pytest.raises(InputFileError, match=r"broken\.png"):
        anchors_from_mask(bad, (10.0, 10.0), 2, 0)
    with pytest.raises(InputFileError, match=r"missing\.png"):
        anchors_from_mask(tmp_path / "missing.png", (10.0, 10.0), 2, 0)
    with pytest.raises(ParameterError):
        anchors_from_mask(np.zeros((4, 4)), (10.0, 10.0), 2, 0)
    with pytest.raises(ParameterError):
        anchors_from_mask(np.full((4, 4), 2.0), (10.0, 10.0), 2, 0)


def rect_signed_distance(x, y, x0, x1, y0, y1):
    """Exact signed distance to a rectangle's outline (< 0 inside)."""
    dx = np.maximum(x0 - x, x - x1)
    dy = np.maximum(y0 - y, y - y1)
    outside = np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0))
    return np.where((dx <= 0) & (dy <= 0), np.maximum(dx, dy), outside)


@pytest.mark.parametrize("wl", [0.3, 0.5, 0.65])
def test_mask_distance_field_shapes_the_land(wl):
    mask = np.zeros((40, 40))
    mask[8:32, 6:20] = 1.0  # x in [150, 500], y in [200, 800]
    pe = polygon_elevation(MESH, mask=mask, noise_amplitude=0.01, water_level=wl, rng=2)
    x, y = MESH.points_r[:NS, 0], MESH.points_r[:NS, 1]
    sd = rect_signed_distance(x, y, 150.0, 500.0, 200.0, 800.0)
    land = pe.land_r[:NS]
    if wl <= 0.5:  # 0.5 puts the coast on the outline; a higher level erodes the paint
        assert land[sd < -25.0].all()
    # the land is the painted shape grown by some offset: a level set of the distance
    keep = ~MESH.is_border_r[:NS]
    c = np.quantile(sd[keep], land[keep].mean())
    # near the outline the falloff (d / R)^2 is below the noise (0.01) within about 70 m,
    # so the cells of that band may go either way
    assert np.mean(land[keep] == (sd[keep] <= c)) > 0.97
    assert pe.anchors == ()


def test_mask_and_anchors_combine():
    mask = np.zeros((20, 20))
    mask[4:8, 4:8] = 1.0
    pe = polygon_elevation(
        MESH, [Anchor(750.0, 750.0)], mask=mask, noise_amplitude=0.01, water_level=0.9, rng=0
    )
    assert pe.land_r[nearest_region(MESH, 750.0, 750.0)]
    assert pe.land_r[nearest_region(MESH, 300.0, 300.0)]
    assert pe.water_r[nearest_region(MESH, 750.0, 250.0)]


# ---- redistribution and metres -------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    st.floats(0.0, 1.0),
    st.floats(0.0, 0.9),
    st.floats(0.2, 5.0),
    st.floats(0.2, 5.0),
)
def test_redistribute_is_monotone_continuous_and_keeps_fixed_points(wl, beach, pe_, se):
    e = np.linspace(0.0, 1.0, 2001)
    out = redistribute(e, water_level=wl, beach=beach, peak_exponent=pe_, sea_exponent=se)
    assert np.all(np.diff(out) >= 0.0)
    assert out.min() >= 0.0 and out.max() <= 1.0
    ends = redistribute(
        np.array([0.0, wl, 1.0]), water_level=wl, beach=beach, peak_exponent=pe_, sea_exponent=se
    )
    np.testing.assert_allclose(ends, [0.0, wl, 1.0], atol=1e-12)
    eps = 1e-9
    near = redistribute(
        np.clip(np.array([wl - eps, wl + eps]), 0, 1),
        water_level=wl,
        beach=beach,
        peak_exponent=pe_,
        sea_exponent=se,
    )
    # continuous at the water level: the jump shrinks with eps like a power of it
    assert abs(near[1] - near[0]) <= 4.0 * eps ** min(1.0, pe_, se) + 1e-12
    # land stays land, sea stays sea
    assert np.array_equal(out >= wl, e >= wl)


def test_redistribute_flattens_beaches_and_sharpens_peaks():
    wl = 0.5
    t = np.array([0.55, 0.6, 0.9, 0.95, 1.0])
    out = redistribute(t, water_level=wl, beach=0.2, peak_exponent=2.0)
    lin = t  # the identity curve
    assert out[0] - wl < 0.1 * (lin[0] - wl)  # low land squeezed flat
    assert (out[4] - out[3]) > (lin[4] - lin[3])  # steeper near the peak
    assert (out[1] - out[0]) < (out[4] - out[3])


def test_elevation_metres_known_values():
    e = np.array([0.0, 0.15, 0.3, 0.3 + 1e-12, 0.65, 1.0])
    m = elevation_metres(e, water_level=0.3, sea_depth_m=300.0, peak_height_m=2100.0)
    assert m.dtype == np.float32
    np.testing.assert_allclose(m, [-300.0, -150.0, 0.0, 0.0, 1050.0, 2100.0], atol=1e-3)
    assert m[2] == 0.0 and m[1] < 0.0
    # no sea at water level 0, no land above 0 at water level 1
    assert elevation_metres(e, water_level=0.0, sea_depth_m=1.0, peak_height_m=10.0).min() == 0.0
    assert elevation_metres(e, water_level=1.0, sea_depth_m=10.0, peak_height_m=1.0).max() == 0.0


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.2, 0.8))
def test_heights_use_the_full_range(seed, wl):
    pe = polygon_elevation(MESH, water_level=wl, sea_depth_m=250.0, peak_height_m=1800.0, rng=seed)
    e = pe.elevation_r[:NS]
    land = pe.land_r[:NS]
    assert e.dtype == np.float32
    if land.any():
        assert float(e[land].max()) == pytest.approx(1800.0, rel=1e-6)
        assert e[land].min() >= 0.0
    assert np.all(e[~land] < 0.0) and e.min() >= -250.0
    assert float(e.min()) == pytest.approx(-250.0, rel=1e-6)
    # every border region is ocean
    assert pe.ocean_r[MESH.is_border_r].all()


# ---- water classification -------------------------------------------------------------------


def independent_ocean(mesh, water):
    """Ocean by connected components of the water subgraph (scipy), as an oracle."""
    ns = mesh.num_solid_regions
    ptr, idx = np.asarray(mesh.neighbors_indptr_r), np.asarray(mesh.neighbors_r)
    owner = np.repeat(np.arange(mesh.num_regions), np.diff(ptr))
    keep = (owner < ns) & (idx < ns)
    keep &= water[np.minimum(owner, ns - 1)] & water[np.minimum(idx, ns - 1)]
    g = csr_matrix((np.ones(keep.sum()), (owner[keep], idx[keep])), shape=(ns, ns))
    _, label = connected_components(g, directed=False)
    border_labels = np.unique(label[water & mesh.is_border_r[:ns]])
    return water & np.isin(label, border_labels)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_ocean_is_connected_to_border_and_lakes_are_not(seed):
    mesh = make_mesh(40, seed=seed, uniform=True)
    ns = mesh.num_solid_regions
    g = np.random.default_rng(seed)
    elev = fbm_points(*mesh.points_r[:ns].T, wavelength=150.0, octaves=3, seed=seed) * 100.0
    elev = elev + g.uniform(-5, 5, ns)
    for border_ocean in (False, True):
        ocean, lake = classify_water(mesh, elev, border_ocean=border_ocean)
        water = elev < 0.0
        if border_ocean:
            water = water | mesh.is_border_r[:ns]
        np.testing.assert_array_equal(ocean[:ns], independent_ocean(mesh, water))
        np.testing.assert_array_equal(lake[:ns], water & ~ocean[:ns])
        assert not (ocean & lake).any()
    assert lake.any() and ocean.any()


def test_lake_inside_island():
    x, y = MESH.points_r[:, 0], MESH.points_r[:, 1]
    d = np.hypot(x - 500.0, y - 500.0)
    elev = np.where(d < 120, -5.0, np.where(d < 350, 50.0, -20.0))
    ocean, lake = classify_water(MESH, elev, border_ocean=False)
    assert lake[:NS][d[:NS] < 100].all() and not lake[:NS][d[:NS] > 130].any()
    assert ocean[:NS][d[:NS] > 380].all() and not ocean[:NS][d[:NS] < 340].any()


def test_coast_is_land_next_to_ocean():
    pe = polygon_elevation(MESH, rng=8)
    ptr, idx = MESH.neighbors_indptr_r, MESH.neighbors_r
    src = MESH.source_r
    for r in range(NS):
        nbr = src[idx[ptr[r] : ptr[r + 1]]]
        expected = pe.land_r[r] and pe.ocean_r[nbr].any()
        assert pe.coast_r[r] == expected


def test_elevation_t_is_mean_of_corners():
    pe = polygon_elevation(MESH, rng=1)
    et = elevation_t(MESH, pe.elevation_r)
    assert et.dtype == np.float32 and et.shape == (MESH.num_triangles,)
    g = np.random.default_rng(0)
    for t in g.integers(0, MESH.num_triangles, 50):
        corners = MESH.triangles_s[3 * t : 3 * t + 3]
        expected = np.mean(pe.elevation_r[MESH.source_r[corners]].astype(np.float64))
        assert et[t] == pytest.approx(expected, rel=1e-6, abs=1e-4)
    np.testing.assert_array_equal(et, elevation_t(MESH, pe.elevation_r[:NS]))


def test_unit_field_spans_zero_to_one():
    u = unit_field(MESH, anchor_elevation(MESH, [Anchor(300.0, 300.0)], seed=2))
    assert u[:NS].min() == 0.0 and u[:NS].max() == 1.0
    assert np.all(unit_field(MESH, np.full(MESH.num_regions, 3.0)) == 1.0)


def test_determinism():
    a = polygon_elevation(MESH, rng=42)
    b = polygon_elevation(MESH, rng=np.random.default_rng(42))
    c = polygon_elevation(MESH, rng=43)
    for name in ("elevation_r", "unit_r", "ocean_r", "lake_r", "coast_r"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert a.elevation_r.tobytes() == b.elevation_r.tobytes()
    assert a.anchors == b.anchors
    assert not np.array_equal(a.elevation_r, c.elevation_r)


def test_on_a_mesh_from_the_mesh_builder():
    mesh_mod = pytest.importorskip("landforge.polygon.mesh")
    pts = np.random.default_rng(2).random((3000, 2)) * [2000.0, 1000.0]
    mesh = mesh_mod.build_mesh(pts, (2000.0, 1000.0), origin=(500.0, 700.0), backend="qhull")
    ns = mesh.num_solid_regions
    anchors = [Anchor(600.0, 500.0), Anchor(1500.0, 400.0, weight=1.5)]
    pe = polygon_elevation(mesh, anchors, noise_amplitude=0.2, water_level=0.4, rng=7)
    for a in anchors:
        assert pe.land_r[nearest_region(mesh, a.x, a.y)]
    assert float(pe.elevation_r[:ns][pe.land_r[:ns]].max()) == pytest.approx(1500.0)
    assert pe.ocean_r[mesh.is_border_r].all()
    np.testing.assert_array_equal(pe.elevation_r, pe.elevation_r[mesh.source_r])
