"""River paths: junctions, refinement by type, deltas (seed 002, section 6.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landforge.core.errors import ParameterError
from landforge.rivernet.network import RiverNetwork
from landforge.rivernet.paths import build_paths, junction_angle
from landforge.rivernet.rosgen import Classification, RosgenParams, classify
from landforge.rivernet.types import RosgenType as T

E = 2000.0


def _seg_dist(p, a, b):
    """Distance from points p (k, 2) to segments a-b (m, 2): (k, m)."""
    ab = b - a
    ap = p[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    d = ap - t[..., None] * ab
    return np.hypot(d[..., 0], d[..., 1])


def random_network(rng, n_target=50, n_mouths=3, e=E):
    """A planar random tree forest grown upstream from mouths on the line y = 0: children at
    about ``e`` from their parent, nodes >= 0.7 e apart, new edges >= 0.5 e from others."""
    xy = [(3.0 * e * i, 0.0) for i in range(n_mouths)]
    z = [0.0] * n_mouths
    par = [-1] * n_mouths
    kids = [0] * n_mouths
    fails = [0] * n_mouths
    active = list(range(n_mouths))
    while len(xy) < n_target and active:
        i = active[int(rng.integers(len(active)))]
        p = np.array(xy[i])
        base = np.array([0.0, 1.0]) if par[i] < 0 else p - np.array(xy[par[i]])
        base /= np.hypot(*base)
        a = rng.uniform(-1.1, 1.1)
        d = np.array([math.cos(a) * base[0] - math.sin(a) * base[1],
                      math.sin(a) * base[0] + math.cos(a) * base[1]])  # fmt: skip
        q = p + e * rng.uniform(0.85, 1.15) * d
        pts = np.array(xy)
        ok = q[1] > 0.5 * e and np.hypot(*(pts - q).T).min() > 0.7 * e
        if ok and len(xy) > n_mouths:
            c = np.array([j for j in range(len(xy)) if par[j] >= 0])
            aa, bb = pts[c], pts[np.array(par)[c]]
            far = (c != i) & (np.array(par)[c] != i)
            # the new edge (sampled) and the new node keep away from the other edges
            samples = p + np.linspace(0.15, 1.0, 8)[:, None] * (q - p)
            dd = _seg_dist(samples, aa[far], bb[far]) if far.any() else np.full((8, 1), np.inf)
            ok = dd.min() > 0.5 * e
        if ok:
            xy.append(tuple(q))
            z.append(z[i] + rng.uniform(0.002, 0.08) * np.hypot(*(q - p)))
            par.append(i)
            kids.append(0)
            fails.append(0)
            kids[i] += 1
            active.append(len(xy) - 1)
            if kids[i] >= 3:
                active.remove(i)
        else:
            fails[i] += 1
            if fails[i] > 6:
                active.remove(i)
    return RiverNetwork(np.array(xy), np.array(z), np.array(par), info={"edge_length": e})


def flows(net, cell_km2=4.0):
    a = net.accumulate(np.full(net.n, cell_km2))
    return 0.42 * a**0.69


def mouth_distance(net):
    md = np.zeros(net.n)
    for i in net.topological_order:
        p = net.parent[i]
        if p >= 0:
            md[i] = md[p] + np.hypot(*(net.xy[i] - net.xy[p]))
    return md


def classified(net, **kw):
    f = flows(net)
    md = mouth_distance(net)
    return classify(net, f, md, md, params=RosgenParams(**kw), relief=np.zeros(net.n)), f


def forced(net, t):
    n = net.n
    return Classification(edge_type=np.full(n, int(t), np.int8), edge_slope=np.zeros(n),
                          delta=np.zeros(n, bool))  # fmt: skip


@pytest.fixture(scope="module")
def sample():
    net = random_network(np.random.default_rng(7), n_target=60)
    cls, f = classified(net, delta_flow=8.0, braid_distance=4500.0)
    paths = build_paths(net, cls, f, np.random.default_rng(3))
    return net, cls, f, paths


def test_sample_has_the_interesting_cases(sample):
    net, cls, _f, p = sample
    assert net.n >= 40 and np.any(np.diff(net.children()[0]) >= 2)
    assert cls.delta.any() and np.isin(cls.edge_type, (T.D, T.DA)).any()
    assert np.any(p.edge < 0)


def test_z_strictly_decreasing_and_segments_short(sample):
    _net, _cls, _f, p = sample
    for k in range(p.n_polylines):
        z = p.z[p.indptr[k] : p.indptr[k + 1]]
        assert z.size >= 2 and np.all(np.diff(z) < 0), k
        v = p.polyline(k)
        assert np.hypot(*np.diff(v, axis=0).T).max() < 250.0
    assert np.all(p.width > 0) and np.all(p.depth > 0)


def test_every_edge_has_its_polyline_from_child_to_parent(sample):
    net, cls, f, p = sample
    edges = net.edges
    assert np.array_equal(p.edge[: len(edges)], edges[:, 0])
    xy, z = net.xy, net.z
    for k, (c, par) in enumerate(edges):
        v = p.polyline(k)
        zz = p.z[p.indptr[k] : p.indptr[k + 1]]
        assert np.array_equal(v[0], xy[c]) and zz[0] == z[c]
        end = v[-1]
        if np.array_equal(end, xy[par]):
            assert zz[-1] == z[par]
            continue
        # a tributary: ends on a vertex of the river it joins, at the same elevation, near
        # the parent (within e/3)
        assert np.hypot(*(end - xy[par])) <= E / 3.0
        joined = False
        for r in np.flatnonzero((p.edge == par) | (net.parent[np.maximum(p.edge, 0)] == par)):
            if r == k or p.edge[r] < 0:
                continue
            rv = p.polyline(r)
            hit = np.flatnonzero((rv[:, 0] == end[0]) & (rv[:, 1] == end[1]))
            if hit.size:
                assert p.z[p.indptr[r] + hit[0]] == zz[-1]
                assert 0 < hit[0] < rv.shape[0] - 1 or r == k
                joined = True
        assert joined, (c, par)
    assert np.array_equal(p.order[: len(edges)], net.order[edges[:, 0]])
    np.testing.assert_allclose(p.flow[: len(edges)], f[edges[:, 0]])
    assert np.array_equal(p.kind[: len(edges)], cls.edge_type[edges[:, 0]])


def _crossings(p):
    """Brute force: pairs of polylines of different edges whose segments meet anywhere but at
    a tributary's end lying on the other polyline's vertex (or shared end points)."""
    segs = []
    for k in range(p.n_polylines):
        v = p.polyline(k)
        segs.append((v[:-1], v[1:]))
    group = np.where(p.edge >= 0, p.edge, -2 - np.arange(p.n_polylines))
    bad = []
    for i in range(p.n_polylines):
        a0, a1 = segs[i]
        ends_i = p.polyline(i)[[0, -1]]
        for j in range(i + 1, p.n_polylines):
            if group[i] == group[j]:
                continue
            b0, b1 = segs[j]
            lo = np.minimum(a0.min(0), a1.min(0))
            hi = np.maximum(a0.max(0), a1.max(0))
            if np.any(np.minimum(b0.min(0), b1.min(0)) > hi) or np.any(
                np.maximum(b0.max(0), b1.max(0)) < lo
            ):
                continue

            def orient(p_, q, r):
                return (q[..., 0] - p_[..., 0]) * (r[..., 1] - p_[..., 1]) - (
                    q[..., 1] - p_[..., 1]
                ) * (r[..., 0] - p_[..., 0])

            A0, A1 = a0[:, None], a1[:, None]
            B0, B1 = b0[None], b1[None]
            d1, d2 = orient(B0, B1, A0), orient(B0, B1, A1)
            d3, d4 = orient(A0, A1, B0), orient(A0, A1, B1)
            cross = (d1 * d2 <= 0) & (d3 * d4 <= 0)
            box = (np.maximum(np.minimum(A0, A1), np.minimum(B0, B1)) <= np.minimum(
                np.maximum(A0, A1), np.maximum(B0, B1))).all(-1)  # fmt: skip
            cross &= box
            if not cross.any():
                continue
            ends_j = p.polyline(j)[[0, -1]]
            allowed = np.concatenate([ends_i, ends_j])
            for si, sj in zip(*np.nonzero(cross), strict=True):
                pts = np.array([a0[si], a1[si], b0[sj], b1[sj]])
                shared = [q for q in pts[:2] if any(np.array_equal(q, w) for w in pts[2:])]
                if shared and any(np.array_equal(shared[0], w) for w in allowed):
                    continue
                bad.append((i, j))
                break
    return bad


def test_no_crossings_between_edges(sample):
    assert _crossings(sample[3]) == []


@settings(max_examples=4, deadline=None)
@given(st.integers(0, 10_000))
def test_no_crossings_random_networks(seed):
    rng = np.random.default_rng(seed)
    net = random_network(rng, n_target=35, n_mouths=2)
    cls, f = classified(net, delta_flow=6.0)
    p = build_paths(net, cls, f, rng, meander=1.5)
    assert _crossings(p) == []
    for k in range(p.n_polylines):
        assert np.all(np.diff(p.z[p.indptr[k] : p.indptr[k + 1]]) < 0)


def _y_network(f_trib):
    """Node 1 at (0, 2000) with main child 2 straight above and a tributary 3 to the right."""
    xy = np.array([[0.0, 0.0], [0.0, 2000.0], [0.0, 4000.0], [1900.0, 2700.0]])
    net = RiverNetwork(xy, np.array([0.0, 20.0, 60.0, 70.0]), np.array([-1, 0, 1, 1]))
    flow = np.array([25.0, 24.0, 10.0, f_trib])
    return net, flow


def _junction_angle(p, net):
    k_trib = int(np.flatnonzero(p.edge == 3)[0])
    t = p.polyline(k_trib)
    end = t[-1]
    for k in np.flatnonzero(p.edge >= 0):
        if k == k_trib:
            continue
        v = p.polyline(k)
        hit = np.flatnonzero((v[:, 0] == end[0]) & (v[:, 1] == end[1]))
        if hit.size and hit[0] < v.shape[0] - 1:
            dm = v[hit[0] + 1] - v[hit[0]]
            dt = t[-1] - t[-2]
            c = (dm @ dt) / (np.hypot(*dm) * np.hypot(*dt))
            return math.degrees(math.acos(np.clip(c, -1, 1)))
    raise AssertionError("tributary does not end on a vertex")


def test_junction_angle_depends_on_flow_ratio():
    angles = {}
    for ft in (10.0, 0.5):
        net, flow = _y_network(ft)
        p = build_paths(net, forced(net, T.B), flow, np.random.default_rng(0))
        angles[ft] = _junction_angle(p, net)
    assert angles[10.0] == pytest.approx(junction_angle(10.0, 10.0), abs=1.0)
    assert angles[0.5] == pytest.approx(junction_angle(0.5, 10.0), abs=1.0)
    assert angles[0.5] > angles[10.0] + 30.0
    assert 30.0 <= angles[10.0] <= 40.0 and 75.0 <= angles[0.5] <= 90.0


def test_confluence_widths():
    net, flow = _y_network(10.0)
    p = build_paths(net, forced(net, T.C), flow, np.random.default_rng(0))
    k_main, k_out, k_trib = (int(np.flatnonzero(p.edge == c)[0]) for c in (2, 1, 3))
    end = p.polyline(k_trib)[-1]
    mv = p.polyline(k_main)
    i = int(np.flatnonzero((mv[:, 0] == end[0]) & (mv[:, 1] == end[1]))[0])
    w = p.width[p.indptr[k_main] :]
    # downstream of the confluence the width comes from the summed flow
    assert w[i] == pytest.approx(4.0 * math.sqrt(20.0), rel=0.05)
    assert w[i - 1] < w[i]
    # continuous from the main entry into the outlet
    assert p.width[p.indptr[k_out]] == pytest.approx(p.width[p.indptr[k_main + 1] - 1])
    assert p.width[p.indptr[k_out + 1] - 1] == pytest.approx(4.0 * math.sqrt(24.0))


def _chain(n=12, e=E):
    xy = np.stack([np.zeros(n), np.arange(n) * e], axis=1)
    net = RiverNetwork(xy, np.arange(n) * 10.0, np.r_[-1, np.arange(n - 1)])
    flow = np.linspace(20.0, 3.0, n)
    return net, flow


def _sinuosity(p, net):
    k = np.flatnonzero(p.edge >= 0)
    length = sum(np.hypot(*np.diff(p.polyline(i), axis=0).T).sum() for i in k)
    return length / np.hypot(*(net.xy[-1] - net.xy[0]))


def test_sinuosity_order_by_type():
    net, flow = _chain()
    s = {}
    for t in (T.A_PLUS, T.A, T.B, T.C, T.E):
        vals = [_sinuosity(build_paths(net, forced(net, t), flow, np.random.default_rng(i)), net)
                for i in range(3)]  # fmt: skip
        s[t] = float(np.mean(vals))
    assert s[T.A_PLUS] < s[T.A] < s[T.B] < s[T.C] < s[T.E]
    assert 1.0 < s[T.A_PLUS] < 1.06
    assert s[T.A] < 1.15
    assert 1.08 < s[T.B] < 1.3
    assert 1.2 < s[T.C] < 1.45
    assert 1.35 < s[T.E] < 1.9
    flat = _sinuosity(build_paths(net, forced(net, T.E), flow, np.random.default_rng(0),
                                  meander=0.0), net)  # fmt: skip
    assert flat == pytest.approx(1.0)


def test_meanders_stay_within_a_quarter_sigma():
    net, flow = _chain()
    p = build_paths(net, forced(net, T.E), flow, np.random.default_rng(1), meander=2.0)
    lateral = np.abs(p.xy[:, 0])
    assert lateral.max() <= 0.75 * E / 4.0 + 1e-6
    assert lateral.max() > 50.0


def test_delta_distributaries():
    net, flow = _chain(6)
    cls = classify(net, flow, net.xy[:, 1], net.xy[:, 1], params=RosgenParams(delta_flow=15.0),
                   relief=np.zeros(net.n))  # fmt: skip
    assert cls.delta[0]
    p = build_paths(net, cls, flow, np.random.default_rng(0), delta_channels=3)
    d = np.flatnonzero(p.edge < 0)
    assert d.size == 3
    main = p.polyline(int(np.flatnonzero(p.edge == 1)[0]))
    for k in d:
        v = p.polyline(k)
        zz = p.z[p.indptr[k] : p.indptr[k + 1]]
        assert v[-1, 1] < 0.0  # past the mouth, seawards (the river runs towards -y)
        assert zz[-1] == pytest.approx(-1.0)
        assert any(np.array_equal(v[0], w) for w in main)
        assert p.flow[k] == pytest.approx(flow[0] / 3)
    assert build_paths(net, cls, flow, np.random.default_rng(0), delta_channels=0).edge.min() >= 0


def test_braided_channels_rejoin_their_reach():
    net, flow = _chain(6)
    for t, lo in ((T.D, 2), (T.DA, 1)):
        p = build_paths(net, forced(net, t), flow * 5, np.random.default_rng(2))
        n_edges = net.n - 1
        extra = np.arange(n_edges, p.n_polylines)
        assert extra.size >= lo * n_edges
        for k in extra:
            c = p.edge[k]
            main = p.polyline(int(np.flatnonzero(p.edge == c)[0]))
            v = p.polyline(k)
            assert any(np.array_equal(v[0], w) for w in main)
            assert any(np.array_equal(v[-1], w) for w in main)
            assert p.flow[k] < flow[c] * 5


def test_deterministic(sample):
    net, cls, f, p = sample
    q = build_paths(net, cls, f, np.random.default_rng(3))
    for name in ("xy", "z", "width", "depth", "indptr", "kind", "order", "flow", "edge"):
        assert np.array_equal(getattr(p, name), getattr(q, name)), name
    r = build_paths(net, cls, f, np.random.default_rng(4))
    assert not (r.xy.shape == p.xy.shape and np.array_equal(r.xy, p.xy))


def test_segments(sample):
    p = sample[3]
    s = p.segments()
    m = p.xy.shape[0] - p.n_polylines
    assert s.a_xy.shape == (m, 2) and s.polyline.shape == (m,)
    assert np.all(s.za > s.zb)
    assert np.array_equal(s.kind, p.kind[s.polyline])
    k = 5
    v = p.polyline(k)
    np.testing.assert_array_equal(s.a_xy[s.polyline == k], v[:-1])
    np.testing.assert_array_equal(s.b_xy[s.polyline == k], v[1:])
    assert np.all(s.half_width > 0)


def test_bad_parameters(sample):
    net, cls, f, _ = sample
    rng = np.random.default_rng(0)
    for kw, key in (({"max_segment": 0.0}, "max_segment"), ({"meander": -1.0}, "meander"),
                    ({"delta_channels": 9}, "delta_channels")):  # fmt: skip
        with pytest.raises(ParameterError, match=key):
            build_paths(net, cls, f, rng, **kw)
    with pytest.raises(ParameterError, match="flow"):
        build_paths(net, cls, f[:-1], rng)
