"""Tests of landforge.polygon.vector: GeoJSON cells and rivers, SVG pictures."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from landforge.core.errors import ParameterError, ShapeError
from landforge.core.mesh import DualMesh
from landforge.polygon._triangulate import triangulate_qhull
from landforge.polygon.vector import (
    cells_geojson,
    render_svg,
    rivers_geojson,
    write_geojson,
    write_svg,
)

SVG = "{http://www.w3.org/2000/svg}"


def circumcentres(pts, tri):
    a, b, c = (pts[tri.reshape(-1, 3)[:, k]] for k in range(3))
    d = 2.0 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]))
    d += 2.0 * c[:, 0] * (a[:, 1] - b[:, 1])
    sa, sb, sc = (np.sum(p * p, axis=1) for p in (a, b, c))
    ux = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
    uy = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    return np.column_stack([ux, uy])


def make_mesh(n=50, *, seed=0, extent=(100.0, 80.0), origin=(0.0, 0.0)):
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
    tri, half = triangulate_qhull(allp)
    return DualMesh(
        allp,
        tri,
        half,
        n,
        circumcentres(allp, tri),
        extent,
        origin=origin,
        source_r=np.tile(np.arange(n), 5),
    )


def shoelace(ring):
    p = np.asarray(ring, dtype=np.float64)
    x, y = p[:-1, 0], p[:-1, 1]
    x1, y1 = p[1:, 0], p[1:, 1]
    return 0.5 * float(np.sum(x * y1 - x1 * y))


@pytest.fixture(scope="module")
def mesh():
    return make_mesh(60, seed=1, origin=(5000.0, 200.0))


# ---- cells ---------------------------------------------------------------------------------


def test_cells_geojson_round_trip_rings_and_areas(mesh):
    ns = mesh.num_solid_regions
    fc = cells_geojson(mesh, precision=6)
    back = json.loads(json.dumps(fc, allow_nan=False))
    assert back["type"] == "FeatureCollection" and len(back["features"]) == ns
    areas = []
    for r, f in enumerate(back["features"]):
        assert f["id"] == r and f["geometry"]["type"] == "Polygon"
        rings = f["geometry"]["coordinates"]
        assert len(rings) == 1
        ring = rings[0]
        assert len(ring) >= 4 and ring[0] == ring[-1]
        a = shoelace(ring)
        assert a > 0  # counter-clockwise exterior (RFC 7946)
        areas.append(a)
        # world coordinates: the ring surrounds the site shifted by the origin
        site = mesh.points_r[r] + np.asarray(mesh.origin)
        xy = np.asarray(ring)
        assert xy[:, 0].min() <= site[0] <= xy[:, 0].max()
    np.testing.assert_allclose(areas, mesh.area_r[:ns], rtol=1e-6)
    # the cells tile the map rectangle
    assert sum(areas) == pytest.approx(100.0 * 80.0, rel=1e-6)
    xy = np.concatenate([np.asarray(f["geometry"]["coordinates"][0]) for f in back["features"]])
    assert xy[:, 0].min() == pytest.approx(5000.0, abs=1e-5)
    assert xy[:, 1].max() == pytest.approx(280.0, abs=1e-5)


def test_cells_geojson_precision_and_properties(mesh):
    ns = mesh.num_solid_regions
    elev = np.linspace(-1.0, 1.0, ns).astype(np.float32)
    elev[3] = np.nan
    props = {
        "elevation": elev,
        "biome": np.arange(mesh.num_regions, dtype=np.int64) % 4,
        "name": np.array([f"cell{i}" for i in range(ns)]),
        "land": elev > 0,
    }
    fc = cells_geojson(mesh, props, precision=1)
    p0 = fc["features"][0]["properties"]
    assert type(p0["elevation"]) is float and type(p0["biome"]) is int
    assert type(p0["name"]) is str and type(p0["land"]) is bool
    assert fc["features"][3]["properties"]["elevation"] is None  # NaN -> null
    assert fc["features"][5]["properties"]["biome"] == 1
    for f in fc["features"]:
        for x, y in f["geometry"]["coordinates"][0]:
            assert round(x, 1) == x and round(y, 1) == y
        ring = f["geometry"]["coordinates"][0]
        assert ring[0] == ring[-1] and shoelace(ring) > 0
    json.dumps(fc, allow_nan=False)


def test_cells_geojson_deterministic(mesh):
    a = json.dumps(cells_geojson(mesh, {"v": np.arange(mesh.num_solid_regions)}))
    b = json.dumps(cells_geojson(mesh, {"v": np.arange(mesh.num_solid_regions)}))
    assert a == b


def test_cells_geojson_errors(mesh):
    with pytest.raises(ParameterError, match="elev"):
        cells_geojson(mesh, {"elev": np.ones(3)})
    with pytest.raises(ParameterError, match="precision"):
        cells_geojson(mesh, precision=-1)
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    open_mesh = DualMesh(
        pts, np.array([0, 1, 2], np.int32), np.full(3, -1, np.int32), 3, pts[:1], (1.0, 1.0)
    )
    with pytest.raises(ShapeError, match="hull"):
        cells_geojson(open_mesh)


# ---- rivers --------------------------------------------------------------------------------


def y_network():
    # two springs join at J = (2, 0), then two segments to the mouth M = (4, 0)
    xy0 = np.array([[0.0, 1.0], [1.0, 1.0], [0.0, -1.0], [2.0, 0.0], [3.0, 0.0]])
    xy1 = np.array([[1.0, 1.0], [2.0, 0.0], [2.0, 0.0], [3.0, 0.0], [4.0, 0.0]])
    flow = np.array([1.0, 2.0, 1.5, 4.0, 4.5])
    width = np.array([0.1, 0.2, 0.15, 0.4, 0.45])
    return xy0, xy1, flow, width


def test_rivers_chained_from_springs_to_junctions_and_mouths():
    xy0, xy1, flow, width = y_network()
    # shuffle the segment order: chaining must not depend on it
    order = np.array([4, 2, 0, 3, 1])
    fc = rivers_geojson(xy0[order], xy1[order], flow[order], width[order])
    back = json.loads(json.dumps(fc))
    lines = sorted(
        (tuple(map(tuple, f["geometry"]["coordinates"])), f["properties"]) for f in back["features"]
    )
    assert [ln[0] for ln in lines] == [
        ((0.0, -1.0), (2.0, 0.0)),
        ((0.0, 1.0), (1.0, 1.0), (2.0, 0.0)),
        ((2.0, 0.0), (3.0, 0.0), (4.0, 0.0)),
    ]
    assert lines[1][1] == {"flow": 2.0, "width": 0.2, "segments": 2}
    assert lines[2][1] == {"flow": 4.5, "width": 0.45, "segments": 2}
    assert all(f["geometry"]["type"] == "LineString" for f in back["features"])


def test_rivers_unmerged_and_loops():
    xy0, xy1, flow, width = y_network()
    fc = rivers_geojson(xy0, xy1, flow, width, merge=False)
    assert len(fc["features"]) == 5
    assert fc["features"][3]["geometry"]["coordinates"] == [[2.0, 0.0], [3.0, 0.0]]
    # a closed loop still comes out, as one chain
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    loop = rivers_geojson(sq, np.roll(sq, -1, axis=0), 1.0, 1.0)
    assert len(loop["features"]) == 1
    assert loop["features"][0]["properties"]["segments"] == 4
    assert rivers_geojson(np.zeros((0, 2)), np.zeros((0, 2)), [], [])["features"] == []
    with pytest.raises(ParameterError):
        rivers_geojson([[0.0, 0.0]], [[np.nan, 1.0]], 1.0, 1.0)


def test_write_geojson_atomic(tmp_path, mesh):
    fc = cells_geojson(mesh, {"r": np.arange(mesh.num_solid_regions)})
    path = write_geojson(tmp_path / "cells.geojson", fc)
    assert json.loads(path.read_text()) == json.loads(json.dumps(fc))
    assert [p.name for p in tmp_path.iterdir()] == ["cells.geojson"]
    with pytest.raises(ParameterError):
        write_geojson(tmp_path / "bad.geojson", {"type": "Feature", "properties": {"x": np.nan}})
    assert not (tmp_path / "bad.geojson").exists()


# ---- SVG -----------------------------------------------------------------------------------


def test_svg_one_path_per_colour_and_flipped(mesh):
    ns = mesh.num_solid_regions
    palette = np.array([[26, 128, 51], [230, 204, 153], [51, 77, 230]]) / 255.0
    groups = np.arange(ns) % 3
    # rivers: two segments in world coordinates
    o = np.asarray(mesh.origin)
    a0 = o + np.array([[10.0, 10.0], [50.0, 40.0]])
    a1 = o + np.array([[50.0, 40.0], [90.0, 70.0]])
    rivers = (a0, a1, [1.0, 3.0])
    text = render_svg(mesh, palette[groups], rivers=rivers, width_px=500)
    root = ET.fromstring(text)
    assert root.tag == SVG + "svg"
    assert (root.get("width"), root.get("height")) == ("500", "400")
    cells = root.find(f"{SVG}g[@id='cells']")
    paths = cells.findall(f"{SVG}path")
    assert len(paths) == 3
    group_of = {"#1a8033": 0, "#e6cc99": 1, "#334de6": 2}
    assert {p.get("fill") for p in paths} == set(group_of)
    # each colour path holds one closed sub-path per cell of that colour
    for p in paths:
        n_cells = p.get("d").count("M")
        assert n_cells == p.get("d").count("Z")
        assert n_cells == int((groups == group_of[p.get("fill")]).sum())
    river = root.find(f"{SVG}g[@id='rivers']").findall(f"{SVG}path")
    assert sorted(float(p.get("stroke-width")) for p in river) == [5.0, 15.0]
    # y flipped: the first river point (y = 10 m of 80) lies near the bottom
    d = next(p.get("d") for p in river if p.get("stroke-width") == "5")
    x, y = (float(v) for v in d[1:].split("L")[0].split(","))
    assert (x, y) == (50.0, 350.0)


def test_svg_flip_puts_north_up():
    m = make_mesh(30, seed=2)
    ns = m.num_solid_regions
    top = int(np.argmax(m.points_r[:ns, 1]))
    col = np.zeros((ns, 3), np.uint8)
    col[top] = [255, 0, 0]
    root = ET.fromstring(render_svg(m, col, width_px=100))
    red = next(p for p in root.iter(f"{SVG}path") if p.get("fill") == "#ff0000")
    ys = [float(pair.split(",")[1]) for pair in red.get("d").strip("MZ").split(" ")]
    assert min(ys) == pytest.approx(0.0, abs=0.06)  # touches the top edge of the picture


def test_svg_stroke_deterministic_and_errors(tmp_path, mesh):
    col = np.random.default_rng(0).random((mesh.num_regions, 3))
    a = render_svg(mesh, col, stroke=True, width_px=300)
    assert a == render_svg(mesh, col, stroke=True, width_px=300)
    root = ET.fromstring(a)
    assert all(p.get("stroke") == "#000000" for p in root.iter(f"{SVG}path"))
    path = write_svg(tmp_path / "map.svg", a)
    assert path.read_text(encoding="utf-8") == a
    with pytest.raises(ParameterError, match="colours_r"):
        render_svg(mesh, np.ones((3, 3)))
    with pytest.raises(ParameterError, match="width_px"):
        render_svg(mesh, col, width_px=0)
