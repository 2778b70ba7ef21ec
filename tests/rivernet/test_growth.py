"""Tests of the river network growth (landforge.rivernet.growth), checked by brute force."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import shortest_path

from landforge.core.errors import ParameterError
from landforge.rivernet.growth import GrowthParams, grow_network, resample_polyline

E = 1000.0


# ---------------------------------------------------------------- analytic domains
class Disk:
    """Open disk; distance to the circle is exact."""

    def __init__(self, radius: float, center: tuple[float, float] = (0.0, 0.0)) -> None:
        self.radius = radius
        self.center = np.asarray(center, dtype=float)

    def _r(self, xy):
        return np.hypot(xy[:, 0] - self.center[0], xy[:, 1] - self.center[1])

    def contains(self, xy):
        return self._r(xy) < self.radius

    def distance(self, xy):
        return np.abs(self.radius - self._r(xy))

    def mouths(self, angles):
        u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return self.center + self.radius * u, -u


class Polygon:
    """Simple polygon (counter-clockwise), even-odd inside test, exact edge distance."""

    def __init__(self, vertices) -> None:
        self.v = np.asarray(vertices, dtype=float)
        self.a = self.v
        self.b = np.roll(self.v, -1, axis=0)

    def contains(self, xy):
        x = xy[:, 0][:, None]
        y = xy[:, 1][:, None]
        ax, ay, bx, by = self.a[:, 0], self.a[:, 1], self.b[:, 0], self.b[:, 1]
        cond = (ay > y) != (by > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = ax + (y - ay) * (bx - ax) / (by - ay)
        return (np.count_nonzero(cond & (x < xc), axis=1) % 2) == 1

    def distance(self, xy):
        p = xy[:, None, :]
        d = self.b - self.a
        t = np.clip(((p - self.a) * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
        q = self.a + t[..., None] * d
        return np.sqrt(((p - q) ** 2).sum(-1)).min(axis=1)

    def mouths(self, fractions):
        """Points at ``fractions`` of the edges (edge index + position) with inward normals."""
        pts, dirs = [], []
        for f in fractions:
            k = int(f) % len(self.v)
            t = f - int(f)
            d = self.b[k] - self.a[k]
            pts.append(self.a[k] + t * d)
            n = np.array([-d[1], d[0]])
            dirs.append(n / np.hypot(*n))
        return np.array(pts), np.array(dirs)


def slope_field(xy):
    """Gentle river slope rising towards +x (positive everywhere used)."""
    return 0.006 + 0.004 * (1.0 + np.tanh(xy[:, 0] / 20_000.0))


def disk_network(seed=0, radius=12 * E, n_mouths=6, priority=3, **kw):
    rng = np.random.default_rng(seed)
    disk = Disk(radius)
    ang = np.linspace(0.0, 2 * np.pi, n_mouths, endpoint=False) + 0.3
    mouths, dirs = disk.mouths(ang)
    params = GrowthParams(edge_length=E, **kw)
    net = grow_network(
        disk, mouths, dirs, np.full(n_mouths, priority), rng, params=params,
        river_slope=slope_field,
    )  # fmt: skip
    return disk, net


# ---------------------------------------------------------------- brute-force oracles
def seg_dist(a, b, c, d):
    """Distance between segments ab and cd, vectorised over the leading axis."""

    def pt_seg(p, s0, s1):
        v = s1 - s0
        ll = (v * v).sum(-1)
        t = np.clip(((p - s0) * v).sum(-1) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
        return np.hypot(*(s0 + t[..., None] * v - p).T)

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
            r[..., 0] - p[..., 0]
        )

    o1, o2 = orient(a, b, c), orient(a, b, d)
    o3, o4 = orient(c, d, a), orient(c, d, b)
    cross = (o1 * o2 < 0) & (o3 * o4 < 0)
    dist = np.minimum.reduce([pt_seg(a, c, d), pt_seg(b, c, d), pt_seg(c, a, b), pt_seg(d, a, b)])
    return np.where(cross, 0.0, dist)


def hops(parent):
    """All-pairs hop distances in the (undirected) forest; inf across trees."""
    n = parent.size
    c = np.flatnonzero(parent >= 0)
    g = coo_matrix((np.ones(c.size), (c, parent[c])), shape=(n, n))
    return shortest_path(g, directed=False, unweighted=True)


def strahler_reference(parent):
    """Horton-Strahler numbers by explicit recursion over children lists."""
    n = parent.size
    kids = [[] for _ in range(n)]
    for i, p in enumerate(parent):
        if p >= 0:
            kids[p].append(i)
    out = np.zeros(n, dtype=int)
    order = []
    stack = [i for i in range(n) if parent[i] < 0]
    while stack:  # preorder, then reversed: children before parents
        i = stack.pop()
        order.append(i)
        stack.extend(kids[i])
    for i in reversed(order):
        if not kids[i]:
            out[i] = 1
        else:
            s = sorted((out[k] for k in kids[i]), reverse=True)
            out[i] = s[0] + 1 if len(s) > 1 and s[1] == s[0] else s[0]
    return out


def check_compatibility(net, params, kappa_at=None):
    """Assert rules 3.1/3.2 for every grown node against every earlier node and edge."""
    e = params.edge_length
    xy, z, par = net.xy, net.z, net.parent
    esig = np.asarray(net.info["edge_sigma"])
    grown = np.flatnonzero((par >= 0) & ~net.sketched)
    assert np.all(esig[par < 0] == 0.0)
    np.testing.assert_allclose(esig[grown], params.edge_sigma(net.priority[grown]))
    hop = hops(par)
    lip_r = params.lipschitz_radius_value
    n_checked = 0
    for j in grown:
        q = par[j]
        r = esig[j]
        earlier = np.flatnonzero(par[:j] >= 0)
        earlier = earlier[earlier != j]
        ci, pi = earlier, par[earlier]
        d = seg_dist(xy[j][None], xy[q][None], xy[ci], xy[pi])
        h = np.minimum(hop[q, ci], hop[q, pi])
        far = h * e >= r  # outside the river's own neighbourhood
        assert np.all(d[far] > r), f"edge {j} closer than sigma f(s) = {r} to an edge"
        n_checked += int(far.sum())
        shares_q = (ci == q) | (pi == q)
        if r <= e:  # then the neighbourhood is exactly the edges sharing the parent
            assert np.array_equal(~far, shares_q)
        # never touching an edge it does not share a node with
        assert np.all(d[~shares_q] > 0.0)
        # sibling separation: far ends of the earlier edges sharing q
        far_end = np.where(ci == q, pi, ci)[shares_q]
        assert np.all(np.hypot(*(xy[far_end] - xy[j]).T) > r)
        # Lipschitz against every earlier node within the radius
        dd = np.hypot(*(xy[:j] - xy[j]).T)
        near = dd <= lip_r
        kap = params.kappa if kappa_at is None else kappa_at(xy[j][None])[0]
        assert np.all(np.abs(z[j] - z[:j][near]) < kap * dd[near])
    return n_checked


# ---------------------------------------------------------------- invariants
def test_nodes_inside_disk_and_away_from_contour():
    disk, net = disk_network(seed=3)
    p = GrowthParams(edge_length=E)
    inner = net.parent >= 0
    assert net.n > 200
    r = np.hypot(net.xy[:, 0], net.xy[:, 1])
    assert np.all(disk.radius - r[inner] > p.eta_value)  # exact distance to the circle
    np.testing.assert_allclose(r[~inner], disk.radius)
    np.testing.assert_allclose(np.hypot(*(net.xy[inner] - net.xy[net.parent[inner]]).T), E)


def test_elevation_rises_upstream_with_the_slope_map():
    _, net = disk_network(seed=4, order_slope_ratio=1.5)
    c = np.flatnonzero(net.parent >= 0)
    q = net.parent[c]
    assert np.all(net.z[c] > net.z[q])
    mid = 0.5 * (net.xy[c] + net.xy[q])
    expected = net.z[q] + slope_field(mid) * E / 1.5 ** (net.priority[c] - 1.0)
    np.testing.assert_allclose(net.z[c], expected, rtol=1e-12)
    assert np.all(net.z[net.parent < 0] == 0.0)


def test_compatibility_rules_hold_by_brute_force():
    for seed in (0, 1):
        _, net = disk_network(seed=seed, priority=4)
        assert net.priority.max() >= 3  # sigma f(s) > e is exercised
        assert check_compatibility(net, GrowthParams(edge_length=E)) > 10_000


def test_concave_l_shape():
    ell = Polygon([(0, 0), (24 * E, 0), (24 * E, 12 * E), (12 * E, 12 * E), (12 * E, 24 * E),
                   (0, 24 * E)])  # fmt: skip
    mouths, dirs = ell.mouths([0.3, 0.7, 1.5, 2.5, 3.5, 4.4, 5.2, 5.8])
    params = GrowthParams(edge_length=E, pc=0.3, ps=0.4, pa=0.3)
    net = grow_network(
        ell, mouths, dirs, np.array([3, 2, 4, 3, 3, 2, 4, 1]), np.random.default_rng(7),
        params=params, river_slope=slope_field,
    )  # fmt: skip
    inner = net.parent >= 0
    pts = net.xy[inner]
    assert net.n > 150
    assert ell.contains(pts).all()
    assert np.all(ell.distance(pts) > params.eta_value)
    mids = 0.5 * (pts + net.xy[net.parent[inner]])
    assert ell.contains(mids).all()
    # no node in the notch, which is outside
    assert not np.any((net.xy[:, 0] > 12 * E + 1e-6) & (net.xy[:, 1] > 12 * E + 1e-6))
    check_compatibility(net, params)


def test_kappa_field_is_the_lipschitz_bound():
    def kappa(xy):
        return 0.011 + 0.02 * (xy[:, 1] > 0)

    rng = np.random.default_rng(5)
    disk = Disk(12 * E)
    mouths, dirs = disk.mouths(np.linspace(0, 2 * np.pi, 6, endpoint=False))
    params = GrowthParams(edge_length=E)
    net = grow_network(
        disk, mouths, dirs, np.full(6, 3), rng, params=params,
        river_slope=lambda xy: np.full(len(xy), 0.01), kappa_field=kappa,
    )  # fmt: skip
    check_compatibility(net, params, kappa_at=kappa)
    # the tight bound (0.011 vs slope 0.01) rejects attempts in y < 0
    assert net.info["failed_attempts"]["lipschitz"] > 0
    grown = net.parent >= 0
    assert np.count_nonzero(net.xy[grown, 1] > 0) > np.count_nonzero(net.xy[grown, 1] < 0)


def test_strahler_numbers_follow_the_rule_at_every_junction():
    _, net = disk_network(seed=2, priority=4)
    ref = strahler_reference(net.parent)
    np.testing.assert_array_equal(net.order, ref)
    indptr, kids = net.children()
    junctions = 0
    for i in range(net.n):
        k = kids[indptr[i] : indptr[i + 1]]
        if k.size == 0:
            assert net.order[i] == 1
            continue
        top = np.sort(net.order[k])[::-1]
        want = top[0] + 1 if k.size > 1 and top[1] == top[0] else top[0]
        assert net.order[i] == want
        junctions += k.size > 1
    assert junctions > 20
    assert net.order.max() >= 3


def test_children_follow_the_grammar():
    """Each expansion's children are a subset of one rule of Table 1 at the node's priority."""
    params = GrowthParams(edge_length=E, max_filling=4)
    _, net = disk_network(seed=6, priority=4, max_filling=4)
    adj = np.asarray(net.info["adjusted_priority"])
    assert np.all(adj <= net.priority) and np.all(adj >= 1)
    indptr, kids = net.children()
    for i in range(net.n):
        pri = sorted(net.priority[kids[indptr[i] : indptr[i + 1]]].tolist(), reverse=True)
        n = adj[i]
        if not pri:
            continue
        if n == 1:
            assert pri == [1] * len(pri) and len(pri) <= params.max_filling
        elif len(pri) == 1:  # 2.1, or a junction with one child rejected
            assert 1 <= pri[0] <= n, (n, pri)
        else:  # 2.2 (n - 1, n - 1) or 2.3 (n, m < n)
            assert len(pri) == 2, (n, pri)
            assert pri == [n - 1, n - 1] or (pri[0] == n and 1 <= pri[1] < n), (n, pri)
    info = net.info
    assert info["rule_1"] > 0 and info["rule_2_2"] > 0
    assert info["children_placed"] == net.n - 6
    assert info["children_proposed"] == info["children_placed"] + info["rejections"]
    assert info["adjustments"] > 0
    assert info["candidates_left"] == 0 and not info["max_nodes_reached"]


def test_selection_order_lowest_first_or_priority_first():
    """Nodes are created in expansion order, so the parents' (elevation, priority) sequence
    shows the selection of 4.2.1: zeta = 0 expands the lowest candidate; an unbounded zeta
    expands the highest priority (lowest elevation among equals)."""
    _, low = disk_network(seed=8, priority=4, zeta=0.0)
    q = low.parent[low.parent >= 0]
    assert np.all(np.diff(low.z[q]) >= 0.0)
    _, big = disk_network(seed=8, priority=4, zeta=1e12)
    q = big.parent[big.parent >= 0]
    pri = np.asarray(big.info["adjusted_priority"])[q]
    assert np.all(np.diff(pri) <= 0)
    same = pri[1:] == pri[:-1]
    assert np.all(np.diff(big.z[q])[same] >= 0.0)
    assert not np.all(np.diff(big.z[q]) >= 0.0)  # the two orders differ


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    radius=st.floats(6 * E, 14 * E),
    sigma=st.floats(0.4 * E, 1.2 * E),
    eta=st.floats(0.2 * E, 1.5 * E),
    zeta=st.sampled_from([0.0, 20.0, 1e6]),
    priority=st.integers(1, 5),
    probs=st.sampled_from([(0.2, 0.7, 0.1), (0.2, 0.1, 0.7), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)]),
)
def test_invariants_hold_for_varied_parameters(seed, radius, sigma, eta, zeta, priority, probs):
    pc, ps, pa = probs
    kw = dict(sigma=sigma, eta=eta, zeta=zeta, pc=pc, ps=ps, pa=pa)
    disk, net = disk_network(seed=seed, radius=radius, n_mouths=4, priority=priority, **kw)
    inner = net.parent >= 0
    assert np.all(disk.radius - np.hypot(*net.xy[inner].T) > eta)
    assert np.all(net.z[inner] > net.z[net.parent[inner]])
    check_compatibility(net, GrowthParams(edge_length=E, **kw))


# ---------------------------------------------------------------- determinism, errors
def test_same_seed_same_network_other_seed_differs():
    _, a = disk_network(seed=11)
    _, b = disk_network(seed=11)
    _, c = disk_network(seed=12)
    for name in ("xy", "z", "parent", "priority", "basin", "sketched"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.info == b.info
    assert a.n != c.n or not np.array_equal(a.xy, c.xy)


def test_probabilities_must_sum_to_one():
    with pytest.raises(ParameterError) as err:
        GrowthParams(pc=0.3, ps=0.7, pa=0.1)
    msg = str(err.value)
    assert "\n" not in msg
    for part in ("pc", "ps", "pa", "0.3", "0.7", "0.1", "1.1"):
        assert part in msg
    GrowthParams(pc=0.2, ps=0.7, pa=0.1 + 5e-7)  # within tolerance


@pytest.mark.parametrize(
    "kw",
    [
        dict(edge_length=0.0),
        dict(eta=-1.0),
        dict(sigma=float("nan")),
        dict(zeta=-1.0),
        dict(pc=1.5, ps=-0.5, pa=0.0),
        dict(kappa=0.0),
        dict(max_filling=0),
        dict(attempts=0),
        dict(order_slope_ratio=0.5),
        dict(max_turn_deg=120.0),
        dict(max_nodes=0),
    ],
)
def test_bad_parameters_raise(kw):
    with pytest.raises(ParameterError) as err:
        GrowthParams(**kw)
    assert err.value.key in kw


def test_bad_inputs_raise():
    disk = Disk(8 * E)
    mouths, dirs = disk.mouths(np.array([0.0, 2.0]))
    rng = np.random.default_rng(0)
    p = GrowthParams(edge_length=E)
    one = lambda xy: np.full(len(xy), 0.01)  # noqa: E731

    def grow(**kw):
        args = dict(mouths=mouths, mouth_directions=dirs, mouth_priority=np.array([2, 2]))
        args.update(kw)
        return grow_network(disk, rng=rng, params=p, river_slope=one, **args)

    with pytest.raises(ParameterError, match="mouth_priority"):
        grow(mouth_priority=np.array([2, 0]))
    with pytest.raises(ParameterError, match="mouth_directions"):
        grow(mouth_directions=np.zeros((2, 2)))
    with pytest.raises(ParameterError, match="mouths"):
        grow(mouths=np.zeros((2, 3)))
    with pytest.raises(ParameterError, match="river_slope"):
        grow_network(disk, mouths, dirs, np.array([2, 2]), rng, params=p,
                     river_slope=lambda xy: np.zeros(len(xy)))  # fmt: skip
    with pytest.raises(ParameterError, match="river_slope"):  # negative inside, later
        grow_network(disk, mouths, dirs, np.array([2, 2]), rng, params=p,
                     river_slope=lambda xy: 0.01 - 0.02 * (np.hypot(*xy.T) < 5 * E))  # fmt: skip
    with pytest.raises(ParameterError, match="sketch_priority"):
        grow_network(disk, mouths, dirs, np.array([2, 2]), rng, params=p, river_slope=one,
                     sketches=[np.array([[8e3, 0], [0, 0]])], sketch_priority=[0])  # fmt: skip


def test_max_nodes_stops_the_growth():
    _, net = disk_network(seed=1, max_nodes=40)
    assert net.n == 40
    assert net.info["max_nodes_reached"]


# ---------------------------------------------------------------- sketches
def test_sketches_are_kept_verbatim_and_branch():
    disk = Disk(14 * E)
    t = np.linspace(0.0, 1.0, 30)
    sketch = np.stack([-14 * E + 22 * E * t, 4 * E * np.sin(3 * t)], axis=1)  # from (-R, 0)
    sketch2 = np.array([[14 * E, 0.0], [9 * E, 1 * E], [5 * E, -3 * E]])
    mouths, dirs = disk.mouths(np.array([1.2, 2.4, 4.0, 5.0]))
    params = GrowthParams(edge_length=E, pc=0.1, ps=0.5, pa=0.4)
    nets = []
    for seed in (0, 1):
        net = grow_network(
            disk, mouths, dirs, np.array([3, 3, 2, 3]), np.random.default_rng(seed),
            params=params, river_slope=slope_field, sketches=[sketch, sketch2],
            sketch_priority=[4, 2],
        )  # fmt: skip
        nets.append(net)
        start = 4
        for k, (sk, s) in enumerate([(sketch, 4), (sketch2, 2)]):
            res = resample_polyline(sk, E)
            idx = np.arange(start, start + len(res))
            np.testing.assert_array_equal(net.xy[idx], res)
            assert net.sketched[idx].all()
            assert net.parent[idx[0]] == -1 and np.array_equal(net.parent[idx[1:]], idx[:-1])
            assert np.all(net.priority[idx] == s) and np.all(net.basin[idx] == 4 + k)
            assert np.all(np.diff(net.z[idx]) > 0)
            steps = np.hypot(*np.diff(res, axis=0).T)
            assert steps.min() > 0.5 * E and steps.max() < 1.5 * E
            assert k == 1 or np.ptp(steps) < 1e-3 * E  # smooth sketch: equal chords
            # side branches grow from the sketch
            indptr, kids = net.children()
            side = [
                c for i in idx[:-1] for c in kids[indptr[i] : indptr[i + 1]] if not net.sketched[c]
            ]
            if k == 0:
                assert len(side) >= 3
                assert np.all(net.priority[side] <= 3)
            start += len(res)
        assert net.sketched.sum() == net.info["n_sketch_nodes"]
        assert not net.sketched[:4].any() and not net.sketched[start:].any()
        check_compatibility(net, params)
    assert nets[0].n != nets[1].n or not np.array_equal(nets[0].xy, nets[1].xy)


def test_resample_polyline_keeps_ends_and_spacing():
    pts = np.array([[0.0, 0.0], [3000.0, 0.0], [3000.0, 2200.0]])
    out = resample_polyline(pts, 1000.0)
    assert out.shape == (6, 2)  # round(5200 / 1000) = 5 steps
    np.testing.assert_array_equal(out[[0, -1]], pts[[0, -1]])
    # equal arc-length steps of 5200 / 5 = 1040 m along the polyline
    want = [[0, 0], [1040, 0], [2080, 0], [3000, 120], [3000, 1160], [3000, 2200]]
    np.testing.assert_allclose(out, want, atol=1e-9)
    short = resample_polyline(np.array([[0.0, 0.0], [300.0, 0.0]]), 1000.0)
    np.testing.assert_array_equal(short, [[0.0, 0.0], [300.0, 0.0]])
    with pytest.raises(ParameterError):
        resample_polyline(np.zeros((3, 2)), 1000.0)


# ---------------------------------------------------------------- statistics (paper 4.2)
def _stats(probs, seed, **kw):
    pc, ps, pa = probs
    _, net = disk_network(seed=seed, radius=20 * E, n_mouths=8, priority=4, pc=pc, ps=ps,
                          pa=pa, **kw)  # fmt: skip
    c = net.edges[:, 0]
    depth = np.zeros(net.n, dtype=int)
    for i in net.topological_order:
        if net.parent[i] >= 0:
            depth[i] = depth[net.parent[i]] + 1
    sizes = np.bincount(net.basin)
    big = np.isin(net.basin, np.argsort(sizes)[::-1][:3])  # the three biggest basins
    spring = np.ones(net.n, dtype=bool)
    spring[net.parent[net.parent >= 0]] = False
    mean_path = depth[spring & big].mean()  # mouth-to-spring path length, edges
    max_path = depth[big].max()
    return np.mean(net.order[c] == 1), np.mean(net.priority[c] == 1), mean_path, max_path


A = (0.2, 0.7, 0.1)
B = (0.2, 0.1, 0.7)


def test_symmetric_junctions_give_more_first_order_streams_and_shorter_main_rivers():
    sa = np.array([_stats(A, s) for s in range(5)])
    sb = np.array([_stats(B, s) for s in range(5)])
    head = "topo order-1 share, priority-1 share, mean / max mouth-to-spring path"
    print(f"\n{head}\nA (0.2, 0.7, 0.1): {sa.mean(0)}\nB (0.2, 0.1, 0.7): {sb.mean(0)}")
    # paper Fig. 8 counts edges by their Horton-Strahler index: > 75 % of order 1 for A
    assert sa[:, 1].mean() > 0.75
    assert sa[:, 1].mean() > sb[:, 1].mean() + 0.05
    # B keeps the priority of the main stems: longer rivers in the biggest basins
    assert sb[:, 2].mean() > sa[:, 2].mean() + 1.5
    assert sb[:, 3].mean() > sa[:, 3].mean()


def test_topological_first_order_share_without_filling_branches():
    """With single-child filling the topology is the grammar's: A has more order-1 edges."""
    sa = np.array([_stats(A, s, max_filling=1) for s in range(4)])
    sb = np.array([_stats(B, s, max_filling=1) for s in range(4)])
    print("\nmax_filling=1 topo order-1 share: A", sa[:, 0].mean(), "B", sb[:, 0].mean())
    assert sa[:, 0].mean() > 0.75
    assert sa[:, 0].mean() > sb[:, 0].mean() + 0.05


def test_zeta_changes_the_spread_of_basin_sizes():
    """Paper Fig. 5: zeta = 0 gives basins of similar sizes, a large zeta lets high-priority
    rivers run ahead."""
    cv = {}
    for zeta in (0.0, 1e6):
        vals = []
        for seed in range(8):
            rng = np.random.default_rng(seed)
            disk = Disk(20 * E)
            mouths, dirs = disk.mouths(np.linspace(0, 2 * np.pi, 10, endpoint=False) + rng.random())
            pri = rng.integers(1, 6, 10)
            params = GrowthParams(edge_length=E, zeta=zeta, pc=0.2, ps=0.1, pa=0.7)
            net = grow_network(disk, mouths, dirs, pri, rng, params=params,
                               river_slope=lambda xy: np.full(len(xy), 0.01))  # fmt: skip
            sizes = np.bincount(net.basin, minlength=10)
            vals.append(sizes.std() / sizes.mean())
        cv[zeta] = np.array(vals)
    print("\nbasin size CV: zeta=0", cv[0.0].mean(), "zeta=1e6", cv[1e6].mean())
    assert cv[1e6].mean() > cv[0.0].mean() + 0.1
