"""Rosgen classification of river edges (seed 002, section 5.2)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landforge.core.errors import ParameterError
from landforge.rivernet.network import RiverNetwork
from landforge.rivernet.rosgen import (
    Classification,
    RosgenParams,
    channel_depth,
    channel_width,
    classify,
    local_relief,
    type_geometry,
)
from landforge.rivernet.types import RosgenType as T


def edges_case(cases):
    """One basin per case: mouth (0) <- a (1000 m) <- b; the tested edge is b -> a.

    ``cases``: (slope, flow, mouth distance of a, relief of b)."""
    xy, z, par, flow, md, rel = [], [], [], [], [], []
    for i, (slope, phi, d, r) in enumerate(cases):
        x = 10_000.0 * i
        base = len(xy)
        xy += [(x, 0.0), (x, 1000.0), (x, 3000.0)]
        z += [0.0, 5.0, 5.0 + 2000.0 * slope]
        par += [-1, base, base + 1]
        flow += [phi + 1.0, phi + 0.5, phi]
        md += [0.0, d, d + 2000.0]
        rel += [0.0, 0.0, r]
    net = RiverNetwork(np.array(xy), np.array(z), np.array(par))
    return net, np.array(flow), np.array(md), np.array(rel)


CASES = [
    ((0.15, 5.0, 9e3, 0.0), T.A_PLUS),
    ((0.07, 5.0, 9e3, 0.0), T.A),
    ((0.07, 5.0, 10.0, 0.0), T.A),  # steep near the coast: not braided
    ((0.03, 5.0, 9e3, 0.0), T.B),
    ((0.03, 1.0, 9e3, 0.0), T.B),  # small but not entrenched
    ((0.03, 1.0, 9e3, 500.0), T.G),
    ((0.01, 5.0, 9e3, 0.0), T.C),
    ((0.01, 1.0, 9e3, 0.0), T.E),
    ((0.01, 5.0, 9e3, 500.0), T.F),
    ((0.01, 5.0, 500.0, 0.0), T.D),
    ((0.03, 5.0, 500.0, 0.0), T.D),
    ((0.003, 5.0, 500.0, 0.0), T.DA),
]


def test_every_type_reachable_by_its_rule():
    net, flow, md, rel = edges_case([c for c, _ in CASES])
    cls = classify(net, flow, md, md, relief=rel)
    got = cls.edge_type[2::3]
    assert [T(int(t)) for t in got] == [t for _, t in CASES]
    assert set(int(t) for t in got) == set(range(9))
    np.testing.assert_allclose(cls.edge_slope[2::3], [c[0] for c, _ in CASES])


@pytest.mark.parametrize(
    ("slope", "expected"),
    [(0.1001, T.A_PLUS), (0.0999, T.A), (0.0401, T.A), (0.0399, T.B), (0.0201, T.B),
     (0.0199, T.C)],
)  # fmt: skip
def test_slope_thresholds(slope, expected):
    net, flow, md, rel = edges_case([(slope, 5.0, 9e3, 0.0)])
    assert classify(net, flow, md, md, relief=rel).edge_type[2] == expected


def test_braid_distance_uses_edge_midpoint():
    # a at 2000 m, b at 4000 m: midpoint 3000 -> not braided with the default 3000 m
    net, flow, md, rel = edges_case([(0.01, 5.0, 1900.0, 0.0), (0.01, 5.0, 2100.0, 0.0)])
    t = classify(net, flow, md, md, relief=rel).edge_type
    assert t[2] == T.D and t[5] == T.C
    t = classify(
        net, flow, md, md, relief=rel, params=RosgenParams(braid_distance=5000.0)
    ).edge_type
    assert t[5] == T.D


def test_delta_at_high_flow_and_mouth_type():
    net, flow, md, rel = edges_case([(0.01, 5.0, 9e3, 0.0)] * 2)
    flow = flow.copy()
    flow[0], flow[3] = 80.0, 20.0
    cls = classify(net, flow, md, md, relief=rel)
    assert cls.delta.tolist() == [True] + [False] * 5
    # mouths: braided by the coast rule (gentle incoming edge, slope 0.005 -> D); the edge
    # a -> mouth itself is 4.5 km from the mouth (midpoint): C
    assert cls.edge_type[0] == T.D and cls.edge_type[1] == T.C
    assert cls.edge_slope[0] == pytest.approx(0.005)
    assert not classify(
        net, flow, md, md, relief=rel, params=RosgenParams(delta_flow=100.0)
    ).delta.any()


def test_mouth_takes_its_largest_incoming_edge():
    # mouth 0 with a steep big river (1) and a gentle small one (2)
    net = RiverNetwork(
        np.array([[0.0, 0.0], [0.0, 1000.0], [1000.0, 0.0]]), np.array([0.0, 120.0, 1.0]),
        np.array([-1, 0, 0]),
    )  # fmt: skip
    flow = np.array([10.0, 8.0, 1.0])
    md = np.array([0.0, 1000.0, 1000.0])
    cls = classify(net, flow, md, md, relief=np.zeros(3))
    assert cls.edge_type[0] == T.A_PLUS
    assert cls.edge_slope[0] == pytest.approx(0.12)
    assert cls.edge_type[2] == T.DA


def test_relief_proxy_makes_entrenched_rivers():
    # a big gentle river next to high ground is F with the proxy relief, C without it
    xy = np.array([[0.0, 0.0], [0.0, 4000.0], [0.0, 8000.0], [2500.0, 8000.0]])
    net = RiverNetwork(xy, np.array([0.0, 40.0, 80.0, 600.0]), np.array([-1, 0, 1, 2]))
    flow = np.array([12.0, 11.0, 10.0, 0.5])
    md = np.array([0.0, 4000.0, 8000.0, 10500.0])
    rel = local_relief(net, 3000.0)
    assert rel[2] == pytest.approx(520.0) and rel[3] == 0.0
    assert classify(net, flow, md, md).edge_type[2] == T.F
    assert classify(net, flow, md, md, relief=np.zeros(4)).edge_type[2] == T.C


@settings(max_examples=20, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(0.0005, 0.3), st.floats(0.01, 100.0), st.floats(0.0, 2e4),
                  st.floats(0.0, 800.0)),
        min_size=1, max_size=12,
    )
)  # fmt: skip
def test_types_respect_slope_classes(cases):
    net, flow, md, rel = edges_case(cases)
    cls = classify(net, flow, md, md, relief=rel)
    s = cls.edge_slope[2::3]
    t = cls.edge_type[2::3]
    assert np.all((t == T.A_PLUS) == (s > 0.10))
    assert np.all((t == T.A) == ((s > 0.04) & (s <= 0.10)))
    assert np.all(s[np.isin(t, (T.B, T.G))] > 0.02)
    assert np.all(s[np.isin(t, (T.C, T.E, T.F))] <= 0.02)
    assert np.all(s[t == T.DA] < 0.005)
    assert np.all(s[np.isin(t, (T.D, T.DA))] <= 0.04)
    braided = np.isin(t, (T.D, T.DA))
    mid = md[2::3] - 1000.0
    assert np.all(braided == ((mid < 3000.0) & (s <= 0.04)))


def test_type_geometry_follows_rosgen_criteria():
    g = {t: type_geometry(t) for t in T}
    for t in (T.A_PLUS, T.A, T.E, T.G):
        assert g[t].width_depth_ratio < 12
    for t in (T.B, T.C, T.F):
        assert g[t].width_depth_ratio > 12
    assert g[T.D].width_depth_ratio > 40
    for t in (T.A_PLUS, T.A, T.F, T.G):
        assert g[t].entrenchment < 1.4
    assert 1.4 <= g[T.B].entrenchment <= 2.2
    assert g[T.C].entrenchment > 2.2 and g[T.E].entrenchment > 2.2
    assert 1.0 <= g[T.A].sinuosity <= 1.2 and g[T.B].sinuosity > 1.2
    assert g[T.E].sinuosity > 1.5 and g[T.F].sinuosity > 1.2 and g[T.G].sinuosity > 1.2
    assert g[T.A_PLUS].sinuosity < g[T.A].sinuosity < g[T.B].sinuosity < g[T.C].sinuosity
    assert g[T.C].sinuosity < g[T.E].sinuosity
    for t in T:
        prof = g[t].profile
        assert prof[0] == (0.0, 1.0) and prof[-1] == (1.0, 0.0)
        assert all(b[0] > a[0] for a, b in itertools.pairwise(prof))
    assert Classification.type_geometry(T.C) == g[T.C]
    with pytest.raises(ParameterError):
        type_geometry(9)


def test_hydraulic_geometry():
    w = channel_width(np.array([0.0, 4.0, 100.0]))
    np.testing.assert_allclose(w, [0.0, 8.0, 40.0])
    d = channel_depth(np.array([100.0, 100.0]), np.array([T.C, T.E]))
    np.testing.assert_allclose(d, [40.0 / 25.0, 40.0 / 7.0])


def test_bad_input():
    net, flow, md, _rel = edges_case([(0.01, 5.0, 9e3, 0.0)])
    with pytest.raises(ParameterError, match="flow"):
        classify(net, flow[:2], md, md)
    with pytest.raises(ParameterError, match="mouth_distance"):
        classify(net, flow, md, md * np.nan)
    with pytest.raises(ParameterError, match="relief"):
        classify(net, flow, md, md, relief=np.zeros(2))
    with pytest.raises(ParameterError, match="braid_distance"):
        RosgenParams(braid_distance=-1.0)
    with pytest.raises(ParameterError, match="relief_radius"):
        RosgenParams(relief_radius=0.0)
