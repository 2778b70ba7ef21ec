"""Tests of river polylines and GeoJSON (landforge.hydrology.vectors)."""

from __future__ import annotations

import itertools
import json
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landforge.core.terrain import RasterDomain
from landforge.hydrology.fill import fill_depressions
from landforge.hydrology.network import discharge, river_width, strahler_order
from landforge.hydrology.routing import d8_receivers, flow_accumulation, topological_order
from landforge.hydrology.vectors import river_polylines, to_geojson, write_geojson
from tests.hydrology.test_network import stack_of


def _network(seed: int, shape=(24, 20), cell=30.0, origin=(500.0, -200.0)):
    rng = np.random.default_rng(seed)
    z = rng.uniform(0, 50, shape)
    yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
    z += 10.0 * np.hypot(yy - shape[0] / 2, xx - shape[1] / 2)
    rcv = d8_receivers(fill_depressions(z))
    stack = topological_order(rcv)
    area = flow_accumulation(rcv, stack=stack, cell_area=cell * cell)
    chan = area >= 3 * cell * cell
    order = strahler_order(rcv, stack=stack, channel_mask=chan)
    domain = RasterDomain(shape, cell, origin)
    return rcv, stack, chan, order, area, domain


def _junctions(rcv, chan):
    n = rcv.size
    ok = chan & chan[rcv] & (rcv != np.arange(n))
    return np.bincount(rcv[ok], minlength=n)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_every_channel_cell_in_exactly_one_polyline(seed):
    rcv, stack, chan, order, area, domain = _network(seed)
    lines = river_polylines(
        rcv, stack=stack, channel_mask=chan, order=order, area=area, domain=domain
    )
    ndon = _junctions(rcv, chan)
    seen: Counter[int] = Counter()
    for line in lines:
        cells = line["cells"]
        # interior points are never junctions; a link is a path along receivers
        assert all(ndon[c] < 2 for c in cells[1:-1])
        assert all(rcv[a] == b for a, b in itertools.pairwise(cells))
        assert all(chan[c] for c in cells)
        # one Strahler order along a link's own cells
        own = cells[:-1] if len(cells) >= 2 and ndon[cells[-1]] >= 2 else cells
        assert {int(order[c]) for c in own} == {line["order"]}
        # every cell counted once, except the shared junction at a link's start
        start = 1 if ndon[cells[0]] >= 2 else 0
        seen.update(cells[start:])
    chan_cells = set(np.flatnonzero(chan).tolist())
    assert set(seen) == chan_cells
    for c, k in seen.items():
        assert k == (ndon[c] if ndon[c] >= 2 else 1)


def test_coordinates_follow_the_domain_convention_and_properties():
    rcv, stack, chan, order, area, domain = _network(5)
    lines = river_polylines(
        rcv, stack=stack, channel_mask=chan, order=order, area=area, domain=domain
    )
    assert lines
    for line in lines:
        for (x, y), c in zip(line["coordinates"], line["cells"], strict=True):
            row, col = divmod(c, domain.cols)
            assert x == domain.origin[0] + col * domain.cell_size
            assert y == domain.origin[1] + row * domain.cell_size
        pts = np.array(line["coordinates"])
        assert line["length"] == pytest.approx(np.hypot(*np.diff(pts, axis=0).T).sum())
        assert line["discharge"] == pytest.approx(float(discharge(line["upstream_area"])))
        assert line["width"] == pytest.approx(float(river_width(line["discharge"])))
        assert line["upstream_area"] in area[line["cells"]]


def test_y_junction_links_share_the_junction():
    # (0,0) and (0,2) drain to (0,1), which drains to (1,1), then the outlet (2,1).
    rcv = np.array([1, 4, 1, 3, 7, 5, 6, 7, 8])
    chan = np.zeros(9, bool)
    chan[[0, 1, 2, 4, 7]] = True
    order = strahler_order(rcv, stack=stack_of(rcv), channel_mask=chan)
    area = np.array([1, 3, 1, 1, 4, 1, 1, 5, 1], float)
    lines = river_polylines(
        rcv, channel_mask=chan, order=order, area=area, domain=RasterDomain((3, 3), 2.0)
    )
    assert [line["cells"] for line in lines] == [[0, 1], [1, 4, 7], [2, 1]]
    assert [line["order"] for line in lines] == [1, 2, 1]
    assert [line["upstream_area"] for line in lines] == [1.0, 5.0, 1.0]
    assert lines[1]["length"] == 4.0


def test_geojson_round_trip(tmp_path):
    rcv, stack, chan, order, area, domain = _network(7)
    lines = river_polylines(
        rcv, stack=stack, channel_mask=chan, order=order, area=area, domain=domain
    )
    fc = to_geojson(lines)
    back = json.loads(json.dumps(fc))
    assert back == fc
    assert back["type"] == "FeatureCollection"
    assert len(back["features"]) == len(lines)
    for feat, line in zip(back["features"], lines, strict=True):
        assert feat["type"] == "Feature"
        assert feat["geometry"]["type"] == "LineString"
        assert len(feat["geometry"]["coordinates"]) >= 2
        assert set(feat["properties"]) == {"order", "discharge", "width", "length", "upstream_area"}
        assert feat["properties"]["order"] == line["order"]
    path = write_geojson(tmp_path / "rivers.geojson", lines)
    assert json.loads(path.read_text()) == fc
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rivers.geojson"]


def test_single_cell_link_is_a_degenerate_linestring():
    rcv = np.array([0, 0])
    chan = np.array([False, True])
    lines = river_polylines(
        rcv, channel_mask=chan, order=[0, 1], area=[2.0, 1.0], domain=RasterDomain((1, 2))
    )
    assert [line["cells"] for line in lines] == [[1]]
    geom = to_geojson(lines)["features"][0]["geometry"]
    assert geom["coordinates"] == [[1.0, 0.0], [1.0, 0.0]]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(0, 40), min_size=1, max_size=40), st.data())
def test_links_cover_random_forests(parents, data):
    rcv = np.array([min(p, i) for i, p in enumerate(parents)], dtype=np.int64)
    n = rcv.size
    chan = np.array(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    order = strahler_order(rcv, stack=stack_of(rcv), channel_mask=chan)
    lines = river_polylines(
        rcv, channel_mask=chan, order=order, area=np.ones(n), domain=RasterDomain((1, n))
    )
    ndon = _junctions(rcv, chan)
    seen: Counter[int] = Counter()
    for line in lines:
        cells = line["cells"]
        seen.update(cells[1:] if ndon[cells[0]] >= 2 else cells)
    assert set(seen) == set(np.flatnonzero(chan).tolist())
    assert all(k == max(1, ndon[c] if ndon[c] >= 2 else 1) for c, k in seen.items())
