"""Inputs of the hydrology-first method: contour, mouths, sketches and slope maps."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from landforge.core.errors import InputFileError, ParameterError
from landforge.rivernet.domain import (
    RIVER_SLOPE_RANGE,
    TERRAIN_SLOPE_RANGE,
    Contour,
    ScalarField,
    check_mouths,
    check_range,
    check_sketch,
    place_mouths,
)

SQUARE = [(0, 0), (100, 0), (100, 100), (0, 100), (0, 0)]
# a "C" shape: the bay between x = 30..70 above y = 30 is outside
BAY = [(0, 0), (100, 0), (100, 100), (70, 100), (70, 30), (30, 30), (30, 100), (0, 100), (0, 0)]


def _star(radii, angles, centre=(500.0, 300.0)):
    a = np.asarray(angles)
    r = np.asarray(radii)
    ring = np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)])
    return np.vstack([ring, ring[:1]])


@st.composite
def star_polygons(draw):
    n = draw(st.integers(3, 40))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    angles = np.cumsum(gaps) / gaps.sum() * 2 * math.pi
    radii = draw(st.lists(st.floats(50.0, 400.0), min_size=n, max_size=n))
    return _star(radii, angles)


# ---- construction and validation ------------------------------------------------------


def test_square_is_made_counter_clockwise_keeping_the_first_vertex():
    cw = Contour.from_points([(0, 0), (0, 10), (20, 10), (20, 0), (0, 0)])
    assert cw.vertices.tolist() == [[0, 0], [20, 0], [20, 10], [0, 10]]
    ccw = Contour.from_points([(0, 0), (20, 0), (20, 10), (0, 10), (0, 0)])
    assert ccw.vertices.tolist() == cw.vertices.tolist()
    assert cw.area == 200.0 and cw.length == 60.0 and cw.bounds == (0.0, 0.0, 20.0, 10.0)
    assert not cw.vertices.flags.writeable
    assert shapely.Polygon(cw.vertices).exterior.is_ccw
    assert cw.polygon.equals(shapely.box(0, 0, 20, 10))


def test_repeated_vertices_are_dropped():
    c = Contour.from_points([(0, 0), (0, 0), (4, 0), (4, 0), (4, 3), (0, 0)])
    assert len(c.vertices) == 3 and c.area == 6.0


def test_open_contour_is_refused_with_its_end_points():
    with pytest.raises(ParameterError) as e:
        Contour.from_points([(0, 0), (4, 0), (4, 3)])
    assert e.value.key == "contour"
    assert e.value.detail == (
        "contour is open: its first point (0, 0) differs from its last (4, 3); "
        "repeat the first point at the end"
    )
    with pytest.raises(ParameterError, match="coast is open") as e:
        Contour.from_points([(0, 0), (4, 0), (4, 3)], name="coast")
    assert e.value.key == "coast"


def test_self_intersection_names_the_crossing():
    with pytest.raises(ParameterError) as e:
        Contour.from_points([(0, 0), (1, 1), (1, 0), (0, 1), (0, 0)])  # bow tie
    assert e.value.key == "contour"
    assert e.value.detail == "contour intersects itself near (0.5, 0.5)"
    # a figure eight touching itself at a vertex
    with pytest.raises(ParameterError, match=r"intersects itself near \(1, 1\)"):
        Contour.from_points([(0, 0), (1, 1), (2, 0), (2, 2), (1, 1), (0, 2), (0, 0)])
    # a spike folding back along itself
    with pytest.raises(ParameterError, match="intersects itself"):
        Contour.from_points([(0, 0), (4, 0), (4, 4), (4, 6), (4, 5), (0, 4), (0, 0)])


@pytest.mark.parametrize(
    ("points", "message"),
    [
        ([(0, 0), (1, 1), (0, 0)], "has 2 distinct vertices; a polygon needs at least 3"),
        ([(1, 1), (1, 1)], "has 1 distinct vertices"),
        ([(0, 0), (1, 1), (2, 2), (0, 0)], "zero area: its vertices are collinear"),
        ([(0, 0), (1, 0), (2, 0), (3, 0), (0, 0)], "zero area"),
        ([(0, 0), (1, 0), (np.nan, 1), (0, 0)], "non-finite"),
        ([0, 1, 2], r"\(k, 2\) array"),
    ],
)
def test_degenerate_contours_are_refused(points, message):
    with pytest.raises(ParameterError, match=message) as e:
        Contour.from_points(points)
    assert e.value.key == "contour"


@settings(max_examples=20, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 100), st.floats(0, 100)), min_size=4, max_size=9))
def test_simplicity_agrees_with_shapely(points):
    ring = np.array(points + points[:1], dtype=float)
    lr = shapely.LinearRing(ring)
    scale = np.ptp(ring, axis=0).max()
    expect = bool(shapely.is_simple(lr)) and shapely.Polygon(ring).area > 1e-9 * scale**2
    try:
        Contour.from_points(ring)
        ok = True
    except ParameterError:
        ok = False
    assert ok == expect


# ---- other constructors ---------------------------------------------------------------


def test_from_mask_disk_area():
    r, cs = 20.0, 10.0
    rows, cols = np.mgrid[0:64, 0:64]
    mask = (rows - 31.5) ** 2 + (cols - 30.0) ** 2 <= r * r
    c = Contour.from_mask(mask, cell_size=cs, origin=(1000.0, 2000.0))
    assert abs(c.area - math.pi * (r * cs) ** 2) < 0.03 * math.pi * (r * cs) ** 2
    x0, y0, x1, y1 = c.bounds
    assert x0 > 1000.0 and y0 > 2000.0 and x1 < 1000.0 + 63 * cs and y1 < 2000.0 + 63 * cs
    cx, cy = np.asarray(c.polygon.centroid.coords[0])
    assert abs(cx - (1000.0 + 30.0 * cs)) < cs and abs(cy - (2000.0 + 31.5 * cs)) < cs
    # simplification keeps far fewer vertices than the raw trace
    raw = Contour.from_mask(mask, cell_size=cs, simplify=0)
    assert len(c.vertices) < len(raw.vertices)


def test_from_mask_takes_the_largest_region_and_closes_it_at_the_border():
    m = np.zeros((30, 40))
    m[0:12, 0:12] = 1.0  # touches the image border
    m[20:24, 30:34] = 1.0
    c = Contour.from_mask(m, cell_size=1.0, simplify=0)
    assert c.bounds == (-0.5, -0.5, 11.5, 11.5)
    with pytest.raises(ParameterError, match="no region above level") as e:
        Contour.from_mask(np.zeros((5, 5)), cell_size=1.0)
    assert e.value.key == "mask"
    with pytest.raises(ParameterError, match="cell_size"):
        Contour.from_mask(m, cell_size=0.0)


def test_from_geojson_round_trip_through_a_file(tmp_path):
    c = Contour.from_noise((5000.0, 4000.0), np.random.default_rng(4), vertices=64)
    p = tmp_path / "coast.geojson"
    p.write_text(json.dumps(c.to_geojson()))
    back = Contour.from_geojson(p)
    assert np.array_equal(back.vertices, c.vertices)
    back2 = Contour.from_geojson(str(p))
    assert back2.area == c.area


def test_from_geojson_kinds(tmp_path):
    small = [[0, 0], [1, 0], [1, 1], [0, 0]]
    big = [[10, 10], [20, 10], [20, 20], [10, 20], [10, 10]]
    multi = {"type": "MultiPolygon", "coordinates": [[small], [big]]}
    assert Contour.from_geojson(multi).area == 100.0
    coll = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "geometry": {"type": "Point", "coordinates": [0, 0]}},
            {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [small]}},
            {"type": "Feature", "geometry": multi},
        ],
    }
    assert Contour.from_geojson(coll).area == 0.5
    z = {"type": "Polygon", "coordinates": [[[0, 0, 5], [2, 0, 5], [0, 2, 5], [0, 0, 5]]]}
    assert Contour.from_geojson(z).area == 2.0
    line = {"type": "LineString", "coordinates": [[0, 0], [1, 0], [1, 1]]}
    with pytest.raises(ParameterError, match="contour is open: its first point"):
        Contour.from_geojson(line)
    with pytest.raises(ParameterError, match="'Point' is not a Polygon"):
        Contour.from_geojson({"type": "Point", "coordinates": [0, 0]})
    with pytest.raises(InputFileError, match="cannot read GeoJSON"):
        Contour.from_geojson(tmp_path / "missing.geojson")
    bad = tmp_path / "bad.geojson"
    bad.write_text("{not json")
    with pytest.raises(InputFileError, match="cannot read GeoJSON"):
        Contour.from_geojson(bad)


def test_from_noise_is_deterministic_simple_and_inside_its_rectangle():
    kw = dict(vertices=256, origin=(100.0, -50.0))
    a = Contour.from_noise((3000.0, 2000.0), np.random.default_rng(7), **kw)
    b = Contour.from_noise((3000.0, 2000.0), np.random.default_rng(7), **kw)
    c = Contour.from_noise((3000.0, 2000.0), np.random.default_rng(8), **kw)
    assert np.array_equal(a.vertices, b.vertices)
    assert not np.array_equal(a.vertices, c.vertices)
    for k in (a, c):
        assert len(k.vertices) == 256
        assert k.polygon.is_valid and shapely.LinearRing(k.vertices).is_simple
        x0, y0, x1, y1 = k.bounds
        assert x0 > 100.0 and y0 > -50.0 and x1 < 3100.0 and y1 < 1950.0
    # roughness 0 is the circle of radius radius_fraction * min(extent)
    circ = Contour.from_noise((3000.0, 2000.0), np.random.default_rng(7), roughness=0.0)
    r = np.hypot(*(circ.vertices - (1500.0, 1000.0)).T)
    assert np.allclose(r, 0.38 * 2000.0)
    # the largest roughness still gives a simple polygon inside the rectangle
    wild = Contour.from_noise((1000.0, 1000.0), np.random.default_rng(1), roughness=0.99)
    assert wild.polygon.is_valid and wild.bounds[2] < 1000.0
    # a wavelength sets the lowest harmonic
    w = Contour.from_noise((1000.0, 1000.0), np.random.default_rng(1), wavelength=100.0)
    assert w.polygon.is_valid


@pytest.mark.parametrize(
    ("kw", "key"),
    [
        ({"radius_fraction": 0.6}, "radius_fraction"),
        ({"roughness": 1.0}, "roughness"),
        ({"vertices": 8}, "vertices"),
        ({"wavelength": -1.0}, "wavelength"),
    ],
)
def test_from_noise_bad_parameters(kw, key):
    with pytest.raises(ParameterError) as e:
        Contour.from_noise((100.0, 100.0), np.random.default_rng(0), **kw)
    assert e.value.key == key
    with pytest.raises(ParameterError, match="extent"):
        Contour.from_noise((0.0, 100.0), np.random.default_rng(0))


# ---- queries against shapely ----------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(star_polygons(), st.integers(0, 2**31))
def test_point_queries_agree_with_shapely(ring, seed):
    c = Contour.from_points(ring)
    poly = shapely.Polygon(ring)
    pts = np.random.default_rng(seed).uniform((0, -200), (1000, 800), (400, 2))
    inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
    dist = shapely.distance(poly.exterior, shapely.points(pts))
    assert np.array_equal(c.contains(pts), inside)
    np.testing.assert_allclose(c.distance(pts), dist, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(c.signed_distance(pts), np.where(inside, dist, -dist), atol=1e-9)
    s, foot = c.project(pts)
    np.testing.assert_allclose(np.hypot(*(foot - pts).T), dist, atol=1e-9)
    np.testing.assert_allclose(c.point_at(s), foot, atol=1e-7)
    assert ((s >= 0) & (s < c.length)).all()
    loc = shapely.line_locate_point(
        shapely.LineString(np.vstack([c.vertices, c.vertices[:1]])), shapely.points(foot)
    )
    np.testing.assert_allclose(s, loc, atol=1e-6)


@settings(max_examples=20, deadline=None)
@given(star_polygons(), st.integers(0, 2**31))
def test_segment_inside_agrees_with_shapely(ring, seed):
    c = Contour.from_points(ring)
    rng = np.random.default_rng(seed)
    a = rng.uniform((0, -200), (1000, 800), (300, 2))
    b = a + rng.normal(0.0, 150.0, (300, 2))
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    expect = shapely.contains_properly(shapely.Polygon(ring), lines)
    assert np.array_equal(c.segment_inside(a, b), expect)


def test_queries_keep_shapes_and_big_batches_match_small_ones():
    c = Contour.from_noise((2000.0, 2000.0), np.random.default_rng(3), vertices=300)
    pts = np.random.default_rng(5).uniform(0, 2000, (20000, 2))
    big = c.signed_distance(pts)  # runs in parallel
    small = np.concatenate([c.signed_distance(p) for p in np.array_split(pts, 10)])
    assert np.array_equal(big, small)
    assert np.array_equal(c.contains(pts), np.concatenate([c.contains(p) for p in pts[:, None]]))
    s_big, f_big = c.project(pts)
    s_small, f_small = c.project(pts[:100])
    assert np.array_equal(s_big[:100], s_small) and np.array_equal(f_big[:100], f_small)
    grid = pts[:24].reshape(2, 3, 4, 2)
    assert c.distance(grid).shape == (2, 3, 4)
    assert c.contains(grid).shape == (2, 3, 4)
    assert c.project(grid)[1].shape == (2, 3, 4, 2)
    assert c.distance(pts[0]).shape == ()
    assert c.segment_inside(pts[0], pts[:5]).shape == (5,)
    with pytest.raises(ParameterError, match=r"shape \(\.\.\., 2\)"):
        c.distance(np.zeros((4, 3)))


def test_arc_length_parametrisation():
    c = Contour.from_points(SQUARE)
    assert c.point_at([0.0, 50.0, 150.0, 400.0, -10.0]).tolist() == [
        [0.0, 0.0],
        [50.0, 0.0],
        [100.0, 50.0],
        [0.0, 0.0],
        [0.0, 10.0],
    ]
    assert c.normal_at([50.0, 150.0, 250.0, 350.0]).tolist() == [
        [-0.0, 1.0],
        [-1.0, 0.0],
        [-0.0, -1.0],
        [1.0, -0.0],
    ]
    noisy = Contour.from_noise((1000.0, 800.0), np.random.default_rng(2), vertices=128)
    s = np.linspace(0.0, noisy.length, 500, endpoint=False) + 0.37
    xy = noisy.point_at(s)
    s2, foot = noisy.project(xy)
    np.testing.assert_allclose(foot, xy, atol=1e-8)
    np.testing.assert_allclose(np.minimum(abs(s2 - s), noisy.length - abs(s2 - s)), 0, atol=1e-6)
    # a small step along the inward normal enters the domain
    assert noisy.contains(xy + 1e-3 * noisy.normal_at(s)).all()
    assert not noisy.contains(xy - 1e-3 * noisy.normal_at(s)).any()


def test_segment_inside_rules():
    c = Contour.from_points(BAY)
    a = [[10, 10], [10, 50], [50, 0], [50, 10], [30, 50], [10, 10]]
    b = [[90, 10], [90, 50], [50, 20], [50, 30], [70, 50], [10, 10.5]]
    # inside / across the bay / from the contour inward / ending on the contour /
    # a chord across the bay between two contour points / a tiny inside segment
    assert c.segment_inside(a, b).tolist() == [True, False, True, True, False, True]
    # running along the contour, or touching it in the middle, is not inside
    assert not c.segment_inside([0, 0], [50, 0])
    assert not c.segment_inside([20, 20], [40, 40])  # touches the bay corner (30, 30)


# ---- mouths ---------------------------------------------------------------------------


def test_place_mouths_on_the_contour_spaced_and_reproducible():
    c = Contour.from_noise((10000.0, 8000.0), np.random.default_rng(0), vertices=200)
    for count in (1, 5, 17):
        m = place_mouths(c, count, np.random.default_rng(11))
        assert m.shape == (count, 2)
        np.testing.assert_allclose(c.distance(m), 0.0, atol=1e-6)
        assert np.array_equal(m, place_mouths(c, count, np.random.default_rng(11)))
        if count > 1:
            s = np.sort(c.project(m)[0])
            gaps = np.diff(np.concatenate([s, [s[0] + c.length]]))
            assert gaps.min() >= c.length / (2 * count) - 1e-6
    m = place_mouths(c, 10, np.random.default_rng(1), min_spacing=c.length / 10.5)
    s = np.sort(c.project(m)[0])
    assert np.diff(np.concatenate([s, [s[0] + c.length]])).min() >= c.length / 10.5 - 1e-6
    assert not np.array_equal(m, place_mouths(c, 10, np.random.default_rng(2)))


def test_place_mouths_errors():
    c = Contour.from_points(SQUARE)
    rng = np.random.default_rng(0)
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ParameterError) as e:
            place_mouths(c, bad, rng)
        assert e.value.key == "count"
    with pytest.raises(ParameterError, match="min_spacing 101 m cannot be met by 4") as e:
        place_mouths(c, 4, rng, min_spacing=101.0)
    assert e.value.key == "min_spacing"
    assert place_mouths(c, 4, rng, min_spacing=100.0).shape == (4, 2)


def test_check_mouths_snaps_and_names_the_bad_mouth():
    c = Contour.from_points(SQUARE)
    out = check_mouths(c, [(50, 3), (101, 40), (0, 0)], tolerance=5.0)
    assert out.tolist() == [[50, 0], [100, 40], [0, 0]]
    with pytest.raises(ParameterError) as e:
        check_mouths(c, [(50, 0), (50, 1), (-900, 50)], tolerance=10.0)
    assert e.value.key == "mouths"
    assert e.value.detail == (
        "mouth 2 at (-900, 50) is 900 m from the contour; mouths must lie on it (within 10 m)"
    )
    with pytest.raises(ParameterError, match="mouths 0 and 2 coincide"):
        check_mouths(c, [(50, 1), (80, 0), (50, -1)], tolerance=2.0)
    with pytest.raises(ParameterError, match="tolerance"):
        check_mouths(c, [(50, 0)], tolerance=-1.0)


# ---- sketches -------------------------------------------------------------------------


def test_check_sketch_snaps_the_mouth():
    c = Contour.from_points(BAY)
    line = [(10, -1), (10, 10), (10, 10), (20, 60), (15, 90)]
    out = check_sketch(c, line, index=0, eta=2.0)
    assert out.tolist() == [[10, 0], [10, 10], [20, 60], [15, 90]]


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ([(10, 20), (10, 50)], r"sketched river 3 starts at \(10, 20\), 10 m from the contour"),
        ([(10, 0), (20, 50), (50, 50)], r"sketched river 3 leaves the domain near \(30, 50\)"),
        ([(10, 0), (10, 50), (10, 150)], r"sketched river 3 leaves the domain near \(10, 100\)"),
        ([(10, 0), (10, 20), (20, 10), (20, 20), (5, 15)], r"crosses itself near \(10, 16.6667\)"),
        ([(10, 0)], "k >= 2"),
        ([(10, 0), (10, 0)], "fewer than 2 distinct points"),
    ],
)
def test_check_sketch_errors(line, message):
    c = Contour.from_points(BAY)
    with pytest.raises(ParameterError, match=message) as e:
        check_sketch(c, line, index=3, eta=2.0)
    assert e.value.key == "sketches"


# ---- scalar fields --------------------------------------------------------------------


def test_constant_field():
    f = ScalarField.constant(0.12)
    assert f.sample(np.zeros((3, 4, 2))).shape == (3, 4)
    assert (f.sample(np.random.default_rng(0).normal(size=(10, 2))) == 0.12).all()
    assert ScalarField.coerce(0.3).value == 0.3 and ScalarField.coerce(f) is f
    with pytest.raises(ParameterError):
        ScalarField.constant(math.inf)


def test_grid_field_is_exact_on_a_plane_and_clamped_outside():
    rows, cols, cs, ox, oy = 7, 9, 25.0, 100.0, -40.0
    r, cc = np.mgrid[0:rows, 0:cols]
    x, y = ox + cc * cs, oy + r * cs
    plane = 3.0 + 0.01 * x - 0.02 * y
    f = ScalarField.from_grid(plane, cell_size=cs, origin=(ox, oy))
    pts = np.random.default_rng(0).uniform((ox, oy), (ox + 8 * cs, oy + 6 * cs), (500, 2))
    np.testing.assert_allclose(f.sample(pts), 3.0 + 0.01 * pts[:, 0] - 0.02 * pts[:, 1], atol=1e-12)
    # at the cell centres the grid values come back exactly
    centres = np.stack([x, y], axis=-1)
    np.testing.assert_allclose(f.sample(centres), plane, atol=1e-12)
    # beyond the grid the value of the nearest edge
    far = np.array([[ox - 500.0, oy + 2 * cs], [ox + 3 * cs, oy + 1e5], [-1e6, -1e6]])
    np.testing.assert_allclose(f.sample(far), [plane[2, 0], plane[-1, 3], plane[0, 0]])
    assert not f.grid.flags.writeable
    with pytest.raises(ParameterError, match="values"):
        ScalarField.from_grid(np.zeros(4), cell_size=1.0)
    with pytest.raises(ParameterError, match="cell_size"):
        ScalarField.from_grid(np.zeros((2, 2)), cell_size=-1.0)


def test_image_field_maps_black_to_lo_white_to_hi_top_row_north(tmp_path):
    img = np.array([[255, 255, 255, 255], [128, 128, 128, 128], [0, 0, 0, 0]], np.uint8)
    p = tmp_path / "slope.png"
    Image.fromarray(img).save(p)
    f = ScalarField.from_image(p, lo=0.1, hi=0.5, extent=(400.0, 300.0), origin=(1000.0, 0.0))
    # rows of 100 m: the bottom row (black) at y = 0..100, the top (white) at 200..300
    v = f.sample([[1200.0, 20.0], [1200.0, 150.0], [1200.0, 290.0], [900.0, 290.0]])
    np.testing.assert_allclose(v, [0.1, 0.1 + 0.4 * 128 / 255, 0.5, 0.5])
    # 16-bit PNG and float TIFF
    p16 = tmp_path / "s16.png"
    Image.fromarray(np.array([[0, 65535]], np.uint16)).save(p16)
    f16 = ScalarField.from_image(p16, lo=0.0, hi=1.0, extent=(2.0, 1.0))
    np.testing.assert_allclose(f16.sample([[0.5, 0.5], [1.0, 0.5], [1.5, 0.5]]), [0, 0.5, 1])
    import tifffile

    pt = tmp_path / "s.tif"
    tifffile.imwrite(pt, np.array([[0.25, 0.75]], np.float32))
    ft = ScalarField.from_image(pt, lo=0.0, hi=0.2, extent=(2.0, 1.0))
    np.testing.assert_allclose(ft.sample([[0.5, 0.5], [1.5, 0.5]]), [0.05, 0.15])
    tifffile.imwrite(tmp_path / "hot.tif", np.array([[2.0]], np.float32))
    with pytest.raises(ParameterError, match=r"outside \[0, 1\]"):
        ScalarField.from_image(tmp_path / "hot.tif", lo=0.0, hi=1.0, extent=(1.0, 1.0))
    with pytest.raises(InputFileError, match="no such file"):
        ScalarField.from_image(tmp_path / "nope.png", lo=0.0, hi=1.0, extent=(1.0, 1.0))
    (tmp_path / "junk.png").write_bytes(b"not a png")
    with pytest.raises(InputFileError, match="cannot read image"):
        ScalarField.from_image(tmp_path / "junk.png", lo=0.0, hi=1.0, extent=(1.0, 1.0))


def test_noise_field_range_and_determinism():
    f = ScalarField.noise(0.02, 0.2, wavelength=3000.0, seed=5)
    pts = np.random.default_rng(0).uniform(0, 30000, (4000, 2))
    v = f.sample(pts)
    assert v.min() >= 0.02 and v.max() <= 0.2 and v.std() > 0.005
    assert np.array_equal(v, ScalarField.noise(0.02, 0.2, wavelength=3000.0, seed=5).sample(pts))
    assert not np.array_equal(
        v, ScalarField.noise(0.02, 0.2, wavelength=3000.0, seed=6).sample(pts)
    )
    # smooth at the scale of the wavelength: close points have close values
    near = f.sample(pts + 1.0)
    assert np.abs(near - v).max() < 0.01
    with pytest.raises(ParameterError, match="lo <= hi"):
        ScalarField.noise(0.3, 0.1, wavelength=1.0, seed=0)
    with pytest.raises(ParameterError, match="octaves"):
        ScalarField.noise(0.0, 0.1, wavelength=1.0, seed=0, octaves=0)


def test_range_validation():
    with pytest.raises(ParameterError) as e:
        ScalarField.constant(0.4).validate("terrain_slope", *TERRAIN_SLOPE_RANGE)
    assert e.value.key == "terrain_slope"
    assert e.value.detail == "terrain_slope 0.4 is outside [0, 0.25]"
    with pytest.raises(ParameterError, match=r"river_slope 0 is outside \(0, 1\]"):
        check_range(0.0, "river_slope", *RIVER_SLOPE_RANGE, lo_open=True)
    assert check_range(1.0, "river_slope", *RIVER_SLOPE_RANGE, lo_open=True).value == 1.0
    # every grid value counts, even where no lattice point falls
    g = np.full((50, 50), 0.1)
    g[17, 33] = -0.05
    f = ScalarField.from_grid(g, cell_size=1.0)
    with pytest.raises(ParameterError, match=r"terrain_slope -0.05 is outside \[0, 0.25\]"):
        check_range(f, "terrain_slope", 0.0, 0.25)
    # the declared range of a noise field
    n = ScalarField.noise(0.1, 0.3, wavelength=100.0, seed=1)
    with pytest.raises(ParameterError, match=r"terrain_slope 0\.3 is outside"):
        n.validate("terrain_slope", 0.0, 0.25)
    assert n.validate("river_slope", 0.0, 1.0, lo_open=True) is n
    # the lattice over the bounds: a field that is fine at its grid values but is
    # checked over a region
    c = Contour.from_points(SQUARE)
    ok = ScalarField.from_grid([[0.1, 0.2]], cell_size=50.0)
    assert ok.validate("terrain_slope", 0.0, 0.25, bounds=c.bounds) is ok
    assert ok.validate("terrain_slope", 0.0, 0.25, c.bounds) is ok  # bounds by position
    with pytest.raises(ParameterError, match="bounds"):
        ok.validate("terrain_slope", 0.0, 0.25, bounds=(0, 1))
