"""Mesh hydrology: priority-flood over Voronoi vertices, flow, rivers and lakes."""

from __future__ import annotations

import functools
import heapq

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landforge.core.errors import ParameterError
from landforge.core.mesh import DualMesh
from landforge.polygon._triangulate import triangulate_qhull
from landforge.polygon.rivers import (
    MeshRivers,
    accumulate,
    lake_t_from_fill,
    mesh_rivers,
    river_regions,
    river_segments,
    river_widths,
    route_mesh,
    vertex_catchment_area,
)

# ---- fixtures: a mirrored mesh and pit-rich terrain ---------------------------------------


def build_mesh(n: int, seed: int, size: float = 1000.0) -> DualMesh:
    """Random sites on a square, closed by ghost mirrors across the four sides."""
    g = np.random.default_rng(seed)
    pts = g.uniform(0.0, size, (n, 2))
    band = 3.0 * size / np.sqrt(n)
    idx = np.arange(n)
    x, y = pts[:, 0], pts[:, 1]
    lo_x, hi_x, lo_y, hi_y = x < band, x > size - band, y < band, y > size - band
    ghosts, src = [], []
    for sel, mx, my in (
        (lo_x, True, False),
        (hi_x, True, False),
        (lo_y, False, True),
        (hi_y, False, True),
        (lo_x & lo_y, True, True),
        (lo_x & hi_y, True, True),
        (hi_x & lo_y, True, True),
        (hi_x & hi_y, True, True),
    ):
        p = pts[sel].copy()
        if mx:
            p[:, 0] = np.where(p[:, 0] < size / 2, -p[:, 0], 2 * size - p[:, 0])
        if my:
            p[:, 1] = np.where(p[:, 1] < size / 2, -p[:, 1], 2 * size - p[:, 1])
        ghosts.append(p)
        src.append(idx[sel])
    allp = np.concatenate([pts, *ghosts])
    source = np.concatenate([idx, *src]).astype(np.int32)
    tri, half = triangulate_qhull(allp)
    a, b, c = (allp[tri.reshape(-1, 3)[:, k]] for k in range(3))
    d = 2.0 * (
        a[:, 0] * (b[:, 1] - c[:, 1])
        + b[:, 0] * (c[:, 1] - a[:, 1])
        + c[:, 0] * (a[:, 1] - b[:, 1])
    )
    a2, b2, c2 = (np.sum(p * p, axis=1) for p in (a, b, c))
    ux = (a2 * (b[:, 1] - c[:, 1]) + b2 * (c[:, 1] - a[:, 1]) + c2 * (a[:, 1] - b[:, 1])) / d
    uy = (a2 * (c[:, 0] - b[:, 0]) + b2 * (a[:, 0] - c[:, 0]) + c2 * (b[:, 0] - a[:, 0])) / d
    return DualMesh(allp, tri, half, n, np.stack([ux, uy], axis=1), (size, size), source_r=source)


def terrain(mesh: DualMesh, seed: int, *, noise: float = 30.0, sea: float = 0.0):
    """Island dome plus white noise per region (many pits), averaged onto the vertices."""
    g = np.random.default_rng(seed)
    ns = mesh.num_solid_regions
    xy = mesh.points_r[:ns] / np.asarray(mesh.extent) - 0.5
    e_r = 200.0 * (0.4 - np.hypot(xy[:, 0], xy[:, 1])) + g.uniform(0.0, noise, ns)
    e_full = e_r[mesh.source_r]
    elev_t = e_full[mesh.r_t].mean(axis=1)
    ocean_r = e_full < sea
    ocean_t = ocean_r[mesh.r_t].all(axis=1)
    return elev_t, ocean_t


@pytest.fixture(scope="module")
def mesh() -> DualMesh:
    return build_mesh(600, seed=3)


@pytest.fixture(scope="module")
def island(mesh):
    return terrain(mesh, seed=5)


# ---- an obviously correct reference: one heapq, plain Python ------------------------------


def reference_flood(mesh: DualMesh, elev, ocean, eps):
    """Priority-flood with a single heap ordered by (filled, index): filled and lake mask.

    No pit queue, no lake bookkeeping, no caller lakes: only the filling rule itself.
    """
    nbr = mesh.t_neighbors.tolist()
    active = mesh.is_solid_t
    n = len(elev)
    e = [float(v) for v in elev]
    filled = list(e)
    water = list(e)
    wet = [False] * n
    done = [bool(ocean[t] or not active[t]) for t in range(n)]
    heap = []
    for t in range(n):
        if ocean[t] and active[t]:
            water[t] = -np.inf
            if any(u >= 0 and active[u] and not ocean[u] for u in nbr[t]):
                heap.append((filled[t], t))
    heapq.heapify(heap)
    while True:
        if not heap:
            # no sea reaches the rest: its lowest vertex becomes a terminal basin
            rest = [(e[t], t) for t in range(n) if not done[t]]
            if not rest:
                break
            _, c = min(rest)
            done[c] = True
        else:
            _, c = heapq.heappop(heap)
        for u in nbr[c]:
            if u < 0 or done[u]:
                continue
            done[u] = True
            if e[u] < water[c]:
                filled[u], water[u], wet[u] = filled[c], water[c], True
            else:
                step = filled[c] + eps
                if step <= filled[c]:
                    step = float(np.nextafter(filled[c], np.inf))
                filled[u] = max(e[u], step)
            heapq.heappush(heap, (filled[u], u))
    return np.array(filled), np.array(wet)


# ---- invariant checks ----------------------------------------------------------------------


def drains_without_cycles(down, start_mask, outlet_mask):
    """Every start vertex's receiver path reaches an outlet without repeating a vertex."""
    n = down.size
    state = np.zeros(n, dtype=np.int8)  # 0 unknown, 1 on current path, 2 known to drain
    state[outlet_mask] = 2
    for t0 in np.flatnonzero(start_mask):
        path = []
        t = int(t0)
        while state[t] == 0:
            state[t] = 1
            path.append(t)
            t = int(down[t])
            if t < 0:
                return False  # left the graph somewhere other than an outlet
        if state[t] == 1:
            return False  # came back onto the current path: a cycle
        state[path] = 2
    return True


def check_routing(mesh, elev, ocean, down, filled, order, lake_id=None):
    land = mesh.is_solid_t & ~ocean
    # every land vertex drains to the sea, no cycles
    assert drains_without_cycles(down, land, ocean & mesh.is_solid_t)
    assert (down[~land] == -1).all()
    # receivers are neighbours and land or sea, never inert ghost vertices
    d = down[land]
    assert (mesh.t_neighbors[land] == d[:, None]).any(axis=1).all()
    assert mesh.is_solid_t[d].all()
    # filled never below the ground; strict descent off lakes, level inside lakes
    assert (filled >= elev).all()
    assert (filled[~land] == elev[~land]).all()
    if lake_id is not None:
        dry = land & (lake_id < 0)
        wet = land & (lake_id >= 0)
        assert (filled[dry] > filled[down[dry]]).all()
        assert (filled[wet] >= filled[down[wet]]).all()
    else:
        assert (filled[land] >= filled[down[land]]).all()
    # order: a permutation, sea and inert first, each receiver before its donors
    assert np.array_equal(np.sort(order), np.arange(elev.size))
    pos = np.empty(elev.size, dtype=np.int64)
    pos[order] = np.arange(elev.size)
    assert (pos[d] < pos[land]).all()
    assert (pos[~land] < (~land).sum()).all()


# ---- tests: routing -------------------------------------------------------------------------


def test_every_land_vertex_drains_to_the_sea(mesh, island):
    elev, ocean = island
    rv = mesh_rivers(mesh, elev, ocean)
    land = mesh.is_solid_t & ~ocean
    assert land.sum() > 300 and (ocean & mesh.is_solid_t).sum() > 100
    check_routing(mesh, elev, ocean, rv.downslope_t, rv.filled_t, rv.order_t, rv.lake_id_t)
    # the naive "lowest neighbour" rule of the paper would be stuck in pits here
    nb = mesh.t_neighbors
    nb_e = np.where(nb >= 0, elev[np.maximum(nb, 0)], np.inf)
    pits = land & (nb_e.min(axis=1) >= elev)
    assert pits.sum() > 5
    assert rv.num_lakes > 0 and rv.num_terminals == 0


def test_receiver_is_the_lowest_neighbour_in_filled_height(mesh, island):
    elev, ocean = island
    rv = mesh_rivers(mesh, elev, ocean)
    land = mesh.is_solid_t & ~ocean
    nb = mesh.t_neighbors
    ok = (nb >= 0) & mesh.is_solid_t[np.maximum(nb, 0)]
    nb_f = np.where(ok, rv.filled_t[np.maximum(nb, 0)], np.inf)
    assert np.array_equal(rv.filled_t[rv.downslope_t[land]], nb_f[land].min(axis=1))


def test_filled_matches_slow_reference(mesh, island):
    elev, ocean = island
    for eps in (0.0, 1e-6, 0.5):
        rv = mesh_rivers(mesh, elev, ocean, epsilon=eps)
        ref_filled, ref_wet = reference_flood(mesh, elev, ocean, eps)
        assert np.array_equal(rv.filled_t, ref_filled)
        assert np.array_equal(rv.lake_t, ref_wet)


def test_lakes_are_flat_with_one_outlet(mesh, island):
    elev, ocean = island
    rv = mesh_rivers(mesh, elev, ocean)
    lid, down = rv.lake_id_t, rv.downslope_t
    assert rv.num_lakes > 0
    for k in range(rv.num_lakes):
        members = np.flatnonzero(lid == k)
        assert members.size == rv.lake_size[k] > 0
        assert (rv.filled_t[members] == rv.lake_level[k]).all()
        assert (elev[members] < rv.lake_level[k]).all()
        outlet = rv.lake_outlet[k]
        assert lid[outlet] == -1 and rv.filled_t[outlet] == rv.lake_level[k]
        # all the lake's water leaves through its outlet
        for t in members:
            while lid[t] == k:
                t = down[t]
            assert t == outlet
    assert np.isclose(rv.lake_area.sum(), vertex_catchment_area(mesh)[lid >= 0].sum())
    deep = lake_t_from_fill(elev, rv.filled_t, tolerance=0.0)
    assert np.array_equal(deep, rv.lake_t)
    assert (lake_t_from_fill(elev, rv.filled_t, tolerance=1.0) <= deep).all()


def test_caller_lakes_become_flat_lakes(mesh, island):
    elev, ocean = island
    land = mesh.is_solid_t & ~ocean
    # a lake around the vertex nearest the island's centre, on a slope with no pit
    centre = np.asarray(mesh.extent) / 2
    dist = np.hypot(*(mesh.vertex_t - centre).T)
    lake = land & (dist < 60.0)
    assert lake.sum() > 5
    rv = mesh_rivers(mesh, elev, ocean, lake_t=lake)
    check_routing(mesh, elev, ocean, rv.downslope_t, rv.filled_t, rv.order_t, rv.lake_id_t)
    ids = np.unique(rv.lake_id_t[lake])
    assert ids.size == 1 and ids[0] >= 0
    k = int(ids[0])
    assert rv.lake_level[k] >= elev[lake].max()
    members = rv.lake_id_t == k
    assert lake[members].all() or (elev[members & ~lake] < rv.lake_level[k]).all()
    assert (rv.filled_t[members] == rv.lake_level[k]).all()
    outlet = rv.lake_outlet[k]
    assert outlet >= 0 and not members[outlet]
    for t in np.flatnonzero(members):
        while members[t]:
            t = rv.downslope_t[t]
        assert t == outlet


def test_no_sea_drains_to_one_terminal_basin(mesh, island):
    elev, _ = island
    ocean = np.zeros(mesh.num_triangles, dtype=bool)
    down, filled, order = route_mesh(mesh, elev, ocean)
    land = mesh.is_solid_t
    terminal = land & (down < 0)
    assert terminal.sum() == 1
    assert elev[terminal][0] == elev[land].min()
    assert drains_without_cycles(down, land & ~terminal, terminal)
    assert (filled >= elev).all()
    flow = accumulate(mesh, down, order, land.astype(float))
    assert flow[terminal][0] == land.sum()


def test_no_sea_with_a_lake_at_the_floor_is_a_closed_lake(mesh, island):
    elev, _ = island
    ocean = np.zeros(mesh.num_triangles, dtype=bool)
    land = mesh.is_solid_t
    low = int(np.flatnonzero(land)[np.argmin(elev[land])])
    lake = np.zeros_like(ocean)
    lake[low] = True
    lake[mesh.t_neighbors[low]] = True
    lake &= land
    rv = mesh_rivers(mesh, elev, ocean, lake_t=lake)
    assert rv.num_terminals == 1
    k = rv.lake_id_t[low]
    assert k >= 0 and rv.lake_outlet[k] == -1 and (rv.lake_id_t[lake] == k).all()
    terminal = land & (rv.downslope_t < 0)
    assert terminal.sum() == 1 and lake[terminal].all()
    assert drains_without_cycles(rv.downslope_t, land & ~terminal, terminal)
    assert np.isclose(rv.flow_t[terminal].sum(), rv.weight_t.sum())


def test_epsilon_zero_on_huge_heights_still_descends(mesh, island):
    elev, ocean = island
    high = elev + 1e7  # ulp is ~2e-9 here: +1e-12 would round away
    rv = mesh_rivers(mesh, high, ocean, epsilon=1e-12)
    check_routing(mesh, high, ocean, rv.downslope_t, rv.filled_t, rv.order_t, rv.lake_id_t)


def test_flats_are_tilted(mesh):
    # quantised heights: big exact flats everywhere
    elev, ocean = terrain(mesh, seed=2, noise=0.0)
    elev = np.floor(elev / 25.0) * 25.0
    for eps in (0.0, 1e-3):
        rv = mesh_rivers(mesh, elev, ocean, epsilon=eps)
        check_routing(mesh, elev, ocean, rv.downslope_t, rv.filled_t, rv.order_t, rv.lake_id_t)
        ref_filled, ref_wet = reference_flood(mesh, elev, ocean, eps)
        assert np.array_equal(rv.filled_t, ref_filled)
        assert np.array_equal(rv.lake_t, ref_wet)


def test_deterministic_and_float32_input(mesh, island):
    elev, ocean = island
    a = mesh_rivers(mesh, elev, ocean)
    b = mesh_rivers(mesh, elev.copy(), ocean.copy())
    for name in ("downslope_t", "filled_t", "order_t", "flow_t", "width_t", "lake_id_t"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    e32 = elev.astype(np.float32)
    c = mesh_rivers(mesh, e32, ocean)
    check_routing(mesh, e32.astype(np.float64), ocean, c.downslope_t, c.filled_t, c.order_t,
                  c.lake_id_t)  # fmt: skip


# ---- tests: accumulation, widths, outputs ---------------------------------------------------


def check_flow(mesh, ocean, down, flow, weight):
    land = mesh.is_solid_t & ~ocean
    sink = mesh.is_solid_t & (ocean | (down < 0))  # the sea, or a terminal basin
    assert np.isclose(flow[sink].sum() - weight[sink].sum(), weight[land & ~sink].sum(), rtol=1e-12)
    assert (flow >= weight - 1e-9 * np.abs(weight)).all()
    land = land & ~sink
    d = down[land]
    assert (flow[d] >= flow[land] * (1 - 1e-12)).all()
    # direct check: inflow plus own weight
    inflow = np.bincount(d, weights=flow[land], minlength=flow.size)
    assert np.allclose(flow, weight + inflow, rtol=1e-12, atol=1e-9)


def test_flow_conservation_and_monotone(mesh, island):
    elev, ocean = island
    g = np.random.default_rng(9)
    rain = g.uniform(0.2, 2.0, mesh.num_triangles)
    rv = mesh_rivers(mesh, elev, ocean, rain_t=rain)
    area = vertex_catchment_area(mesh)
    land = mesh.is_solid_t & ~ocean
    assert np.allclose(rv.weight_t, np.where(land, rain * area, 0.0))
    check_flow(mesh, ocean, rv.downslope_t, rv.flow_t, rv.weight_t)
    w = g.uniform(0.0, 1.0, mesh.num_triangles)
    flow = accumulate(mesh, rv.downslope_t, rv.order_t, w)
    check_flow(mesh, ocean, rv.downslope_t, flow, w)


def test_catchment_area_partitions_the_map(mesh):
    a = vertex_catchment_area(mesh)
    assert np.isclose(a.sum(), 1000.0 * 1000.0, rtol=1e-9)
    assert np.isclose(a.sum(), mesh.area_r[: mesh.num_solid_regions].sum(), rtol=1e-12)
    assert (a >= -1e-9).all() and (a[~mesh.is_solid_t] == 0).all()


def test_accumulate_rejects_a_bad_order(mesh, island):
    elev, ocean = island
    down, _, order = route_mesh(mesh, elev, ocean)
    w = np.ones(mesh.num_triangles)
    with pytest.raises(ParameterError, match="order_t"):
        accumulate(mesh, down, order[::-1].copy(), w)
    with pytest.raises(ParameterError, match="order_t"):
        accumulate(mesh, down, np.zeros_like(order), w)


def test_widths_monotone_and_thresholded():
    q = np.array([0.0, 0.5, 0.99, 1.0, 2.0, 4.0, 100.0, 1e6])
    w = river_widths(q, threshold=1.0, width_scale_m=3.0)
    assert w.dtype == np.float32
    assert (w[:3] == 0).all() and w[3] == pytest.approx(3.0)
    assert w[5] == pytest.approx(6.0)
    assert (np.diff(w) >= 0).all()
    capped = river_widths(q, threshold=1.0, width_scale_m=3.0, max_width=20.0)
    assert capped.max() == pytest.approx(20.0) and (capped <= w).all()
    w1 = river_widths(q, threshold=1.0, width_scale_m=3.0, exponent=1.0)
    assert w1[-1] == pytest.approx(3e6)


@given(st.lists(st.floats(0.0, 1e9), min_size=2, max_size=40), st.floats(1e-3, 1e6))
@settings(max_examples=25, deadline=None)
def test_widths_monotone_hypothesis(flows, threshold):
    q = np.sort(np.array(flows))
    w = river_widths(q, threshold=threshold)
    assert (np.diff(w) >= 0).all()
    assert (w[q < threshold] == 0).all() and (w[q >= threshold] > 0).all()


def test_segments_and_banks(mesh, island):
    elev, ocean = island
    rv = mesh_rivers(mesh, elev, ocean, threshold=5000.0)
    assert isinstance(rv, MeshRivers) and rv.river_t.any()
    xy0, xy1, width, flow = river_segments(mesh, rv)
    wet = rv.lake_id_t >= 0
    t = np.flatnonzero((rv.width_t > 0) & ~wet)
    assert xy0.shape == xy1.shape == (t.size, 2)
    assert np.array_equal(xy0, mesh.vertex_t[t])
    assert np.array_equal(xy1, mesh.vertex_t[rv.downslope_t[t]])
    assert (flow >= 5000.0).all() and (width > 0).all()
    wide = river_segments(mesh, rv, min_width=float(np.median(width)))[2]
    assert 0 < wide.size < width.size
    # by default a river pauses across a lake; include_lakes keeps those edges
    across = river_segments(mesh, rv, include_lakes=True)[0]
    assert across.shape[0] == ((rv.width_t > 0) & (rv.downslope_t >= 0)).sum() > t.size
    banks = river_regions(mesh, rv)
    assert banks.shape == (mesh.num_regions,)
    # each river edge separates two bank regions that both corners of it share
    for tt in t[:50]:
        common = set(mesh.r_t[tt]) & set(mesh.r_t[rv.downslope_t[tt]])
        assert len(common) == 2 and all(banks[r] for r in common)
    assert banks.sum() <= 2 * t.size


def test_bad_inputs_raise(mesh, island):
    elev, ocean = island
    with pytest.raises(ParameterError, match="elevation_t"):
        route_mesh(mesh, elev[:-1], ocean)
    bad = elev.copy()
    bad[3] = np.nan
    with pytest.raises(ParameterError, match="elevation_t"):
        route_mesh(mesh, bad, ocean)
    with pytest.raises(ParameterError, match="ocean_t"):
        route_mesh(mesh, elev, ocean.astype(np.int8))
    with pytest.raises(ParameterError, match="epsilon"):
        route_mesh(mesh, elev, ocean, epsilon=-1.0)
    with pytest.raises(ParameterError, match="rain_t"):
        mesh_rivers(mesh, elev, ocean, rain_t=-np.ones(mesh.num_triangles))
    with pytest.raises(ParameterError, match="threshold"):
        river_widths(np.ones(3), threshold=0.0)
    with pytest.raises(ParameterError, match="width_scale_m"):
        river_widths(np.ones(3), width_scale_m=-1.0)
    with pytest.raises(ParameterError, match="tolerance"):
        lake_t_from_fill(elev, elev, tolerance=-1.0)


# ---- hypothesis: random pit-rich terrain -----------------------------------------------------


@functools.cache
def small_mesh(which: int) -> DualMesh:
    n, s = ((80, 0), (150, 1), (300, 2))[which]
    return build_mesh(n, seed=s)


@given(
    which=st.integers(0, 2),
    seed=st.integers(0, 2**31 - 1),
    noise=st.sampled_from([0.0, 5.0, 60.0, 400.0]),
    sea=st.floats(-40.0, 60.0),
    eps=st.sampled_from([0.0, 1e-9, 1e-6, 0.1]),
    with_lakes=st.booleans(),
)
@settings(max_examples=25, deadline=None)
def test_routing_invariants_hypothesis(which, seed, noise, sea, eps, with_lakes):
    m = small_mesh(which)
    elev, ocean = terrain(m, seed, noise=noise, sea=sea)
    g = np.random.default_rng(seed)
    elev = elev + g.normal(0.0, noise / 4 + 1e-3, elev.size)  # per-vertex pits too
    lake = (g.uniform(size=elev.size) < 0.1) if with_lakes else None
    rv = mesh_rivers(m, elev, ocean, lake_t=lake, epsilon=eps, threshold=1.0)
    land = m.is_solid_t & ~ocean
    if (ocean & m.is_solid_t).any():
        check_routing(m, elev, ocean, rv.downslope_t, rv.filled_t, rv.order_t, rv.lake_id_t)
        assert rv.num_terminals == 0
    else:
        assert rv.num_terminals == 1
    check_flow(m, ocean, rv.downslope_t, rv.flow_t, rv.weight_t)
    for k in range(rv.num_lakes):
        members = rv.lake_id_t == k
        assert (rv.filled_t[members] == rv.lake_level[k]).all()
    if lake is not None:
        assert (rv.lake_id_t[lake & land] >= 0).all()
    else:
        ref_filled, ref_wet = reference_flood(m, elev, ocean, eps)
        assert np.array_equal(rv.filled_t, ref_filled)
        assert np.array_equal(rv.lake_t, ref_wet)
