"""Tests of the drainage-network kernels (landforge.hydrology.network)."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from landforge.core.errors import ParameterError
from landforge.hydrology.directions import DC, DIST, DR
from landforge.hydrology.network import (
    basins,
    carve_rivers,
    discharge,
    extract_lakes,
    extract_rivers,
    find_outlets,
    river_depth,
    river_width,
    shreve_order,
    strahler_order,
    watershed_of,
)

SETTINGS = settings(max_examples=40, deadline=None)


# ---- small, obviously correct helpers (independent of the routing module) -----------


def steepest_receivers(z: np.ndarray) -> np.ndarray:
    """D8 steepest descent; edge cells and cells with no lower neighbour are outlets."""
    rows, cols = z.shape
    rcv = np.arange(z.size)
    for r in range(rows):
        for c in range(cols):
            if r in (0, rows - 1) or c in (0, cols - 1):
                continue
            best, slope = r * cols + c, 0.0
            for k in range(8):
                rr, cc = r + DR[k], c + DC[k]
                s = (z[r, c] - z[rr, cc]) / DIST[k]
                if s > slope:
                    best, slope = rr * cols + cc, s
            rcv[r * cols + c] = best
    return rcv


def stack_of(rcv: np.ndarray) -> np.ndarray:
    """Breadth-first order from the outlets: every receiver before its donors."""
    donors: list[list[int]] = [[] for _ in range(rcv.size)]
    for i, r in enumerate(rcv):
        if r != i:
            donors[r].append(i)
    out = []
    queue = deque(i for i in range(rcv.size) if rcv[i] == i)
    while queue:
        i = queue.popleft()
        out.append(i)
        queue.extend(donors[i])
    assert len(out) == rcv.size, "receivers have a cycle"
    return np.array(out, dtype=np.int64)


def accumulate(rcv: np.ndarray, stack: np.ndarray, cell_area: float = 1.0) -> np.ndarray:
    area = np.full(rcv.size, cell_area)
    for i in stack[::-1]:
        if rcv[i] != i:
            area[rcv[i]] += area[i]
    return area


def random_tree(draw_parents: list[int]) -> np.ndarray:
    """Receivers of a random forest: cell i drains to a cell with a smaller index (or itself)."""
    return np.array([min(p, i) for i, p in enumerate(draw_parents)], dtype=np.int64)


forests = st.lists(st.integers(0, 60), min_size=1, max_size=60).map(random_tree)


# ---- stream orders ------------------------------------------------------------------


def test_strahler_y_junction_is_two():
    # 0 and 2 are sources meeting at 1; 1 drains to the outlet 3.
    rcv = np.array([1, 3, 1, 3])
    order = strahler_order(rcv, stack=stack_of(rcv), channel_mask=np.ones(4, bool))
    assert order.tolist() == [1, 2, 1, 2]
    assert order.dtype == np.int32


def test_strahler_order_two_joined_by_one_stays_two_and_two_twos_make_three():
    #   0   2        5   7
    #    \ /          \ /
    #     1   4        6
    #      \ /         |
    #       3 -------> 8 (outlet)
    rcv = np.array([1, 3, 1, 8, 3, 6, 8, 6, 8])
    order = strahler_order(rcv, stack=stack_of(rcv), channel_mask=np.ones(9, bool))
    assert order.tolist() == [1, 2, 1, 2, 1, 1, 2, 1, 3]
    mag = shreve_order(rcv, stack=stack_of(rcv), channel_mask=np.ones(9, bool))
    assert mag.tolist() == [1, 2, 1, 3, 1, 1, 2, 1, 5]


def test_orders_zero_off_channel_and_keep_mask_shape():
    rcv = np.array([1, 3, 1, 3])
    mask = np.array([[True, True], [False, True]])
    order = strahler_order(rcv, stack=stack_of(rcv), channel_mask=mask)
    assert order.shape == (2, 2)
    assert order.tolist() == [[1, 1], [0, 1]]
    assert shreve_order(rcv, stack=stack_of(rcv), channel_mask=mask).tolist() == [[1, 1], [0, 1]]


@SETTINGS
@given(forests)
def test_shreve_counts_sources_and_strahler_bounds(rcv):
    n = rcv.size
    stack = stack_of(rcv)
    chan = np.ones(n, bool)
    mag = shreve_order(rcv, stack=stack, channel_mask=chan)
    order = strahler_order(rcv, stack=stack, channel_mask=chan)
    donors = np.bincount(rcv[rcv != np.arange(n)], minlength=n)
    sources = donors == 0
    for i in range(n):
        up = watershed_of(rcv, i, stack=stack)
        assert mag[i] == int((up & sources).sum())
        # Strahler order k needs at least 2^(k-1) sources upstream.
        assert 2 ** (order[i] - 1) <= mag[i]
    # downstream never decreases
    nonout = rcv != np.arange(n)
    assert np.all(order[rcv[nonout]] >= order[nonout])
    assert np.all(mag[rcv[nonout]] >= mag[nonout])


@SETTINGS
@given(forests)
def test_strahler_matches_recursive_definition(rcv):
    n = rcv.size
    donors: list[list[int]] = [[] for _ in range(n)]
    for i in range(n):
        if rcv[i] != i:
            donors[rcv[i]].append(i)

    def ref(i: int) -> int:
        if not donors[i]:
            return 1
        ks = sorted((ref(d) for d in donors[i]), reverse=True)
        return ks[0] + 1 if len(ks) >= 2 and ks[0] == ks[1] else ks[0]

    order = strahler_order(rcv, stack=stack_of(rcv), channel_mask=np.ones(n, bool))
    assert order.tolist() == [ref(i) for i in range(n)]


# ---- basins -------------------------------------------------------------------------


@SETTINGS
@given(forests)
def test_basin_label_is_label_of_the_outlet(rcv):
    n = rcv.size
    labels = basins(rcv, stack=stack_of(rcv))
    outlets = np.flatnonzero(rcv == np.arange(n))
    assert labels[outlets].tolist() == list(range(1, outlets.size + 1))
    for i in range(n):
        j = i
        while rcv[j] != j:
            j = rcv[j]
        assert labels[i] == labels[j]
    assert labels.dtype == np.int32


def test_basins_on_a_grid_and_watershed_of():
    z = np.array(
        [
            [9, 9, 9, 9, 9],
            [0, 3, 5, 3, 9],
            [9, 4, 6, 4, 9],
            [9, 9, 9, 1, 9],
        ],
        dtype=np.float64,
    )
    rcv = steepest_receivers(z)
    stack = stack_of(rcv)
    lab = basins(rcv, stack=stack, shape=z.shape)
    assert lab.shape == z.shape
    # (1,1) drains west to the outlet (1,0); (2,3) drains south to (3,3)
    assert lab[1, 1] == lab[1, 0]
    assert lab[2, 3] == lab[3, 3]
    ws = watershed_of(rcv, (1, 0), stack=stack, shape=z.shape)
    assert ws[1, 0] and ws[1, 1]
    assert ws.sum() == int((lab == lab[1, 0]).sum())
    with pytest.raises(ValueError):
        watershed_of(rcv, (7, 0), stack=stack, shape=z.shape)


# ---- outlets ------------------------------------------------------------------------


def test_find_outlets_modes():
    z = np.array([[1.0, 2.0, 3.0], [4.0, -1.0, np.nan], [7.0, 8.0, 9.0], [1.0, 1.0, 1.0]])
    edges = find_outlets(z)
    assert edges.sum() == 10 and not edges[1, 1] and not edges[2, 1]
    sea = find_outlets(z, mode="sea", sea_level=1.0)
    assert sea.tolist() == [
        [True, False, False],
        [False, True, True],
        [False, False, False],
        [True, True, True],
    ]
    m = np.zeros(z.shape, bool)
    m[2, 1] = True
    got = find_outlets(z, mode="mask", mask=m)
    assert got.sum() == 2 and got[2, 1] and got[1, 2]
    with pytest.raises(ParameterError, match="mode"):
        find_outlets(z, mode="ocean")
    with pytest.raises(ParameterError, match="mask"):
        find_outlets(z, mode="mask")


# ---- lakes --------------------------------------------------------------------------


def _exact_fill(z: np.ndarray) -> np.ndarray:
    """Slow minimax fill: the lowest level each cell can drain to the edge over."""
    rows, cols = z.shape
    big = np.inf
    f = np.full(z.shape, big)
    edge = np.zeros(z.shape, bool)
    edge[0, :] = edge[-1, :] = edge[:, 0] = edge[:, -1] = True
    f[edge] = z[edge]
    changed = True
    while changed:
        changed = False
        for r in range(rows):
            for c in range(cols):
                if edge[r, c]:
                    continue
                best = big
                for k in range(8):
                    best = min(best, f[r + DR[k], c + DC[k]])
                new = max(z[r, c], best)
                if new < f[r, c]:
                    f[r, c] = new
                    changed = True
    return f


def test_lake_spills_at_its_lowest_rim_cell():
    # A bowl with a notch at (0, 3) of height 6, rim elsewhere 8 or more.
    z = np.array(
        [
            [9, 9, 9, 6, 9, 9],
            [9, 2, 3, 4, 3, 9],
            [8, 3, 1, 2, 3, 9],
            [9, 3, 2, 3, 3, 9],
            [9, 9, 9, 9, 9, 9],
        ],
        dtype=np.float32,
    )
    filled = _exact_fill(z.astype(np.float64)).astype(np.float32)
    labels, depth, spill = extract_lakes(z, filled)
    assert labels.max() == 1
    lake = labels == 1
    assert lake.sum() == 12
    level = filled[lake]
    assert np.all(level == 6.0)
    assert spill.tolist() == [[0, 3]]
    r, c = spill[0]
    assert z[r, c] == level[0]
    # the spill height is the minimum of the original heights on the lake's outer boundary
    from scipy import ndimage

    rim = ndimage.binary_dilation(lake, structure=np.ones((3, 3), bool)) & ~lake
    assert z[r, c] == z[rim].min()
    np.testing.assert_array_equal(depth, np.where(lake, filled - z, 0))
    assert depth.dtype == np.float32 and labels.dtype == np.int32


@SETTINGS
@given(
    arrays(
        np.float32,
        st.tuples(st.integers(3, 9), st.integers(3, 9)),
        elements=st.integers(0, 9).map(float),
    )
)
def test_lakes_depth_level_and_spill_on_random_grids(z):
    filled = _exact_fill(z.astype(np.float64)).astype(np.float32)
    labels, depth, spill = extract_lakes(z, filled)
    np.testing.assert_array_equal(depth, np.where(labels > 0, filled - z, 0))
    assert np.array_equal(labels > 0, filled > z)
    from scipy import ndimage

    for k in range(1, labels.max() + 1):
        lake = labels == k
        levels = np.unique(filled[lake])
        assert levels.size == 1
        rim = ndimage.binary_dilation(lake, structure=np.ones((3, 3), bool)) & ~lake
        r, c = spill[k - 1]
        assert rim[r, c]
        assert z[r, c] == z[rim].min() == levels[0]


def test_lake_filters_drop_puddles_and_relabel():
    z = np.full((7, 9), 10.0, np.float32)
    z[2, 2] = 9.5  # puddle: 0.5 m deep, one cell
    z[2:5, 5:8] = 4.0  # lake: 6 m deep, nine cells
    filled = _exact_fill(z.astype(np.float64)).astype(np.float32)
    labels, _, spill = extract_lakes(z, filled)
    assert labels.max() == 2
    labels, depth, spill = extract_lakes(z, filled, min_depth=1.0)
    assert labels.max() == 1 and labels[3, 6] == 1 and depth[2, 2] == 0
    assert spill.shape == (1, 2)
    labels, _, _ = extract_lakes(z, filled, cell_size=10.0, min_area=1000.0)
    assert labels.max() == 0
    labels, _, spill = extract_lakes(z, z)
    assert labels.max() == 0 and spill.shape == (0, 2)


# ---- rivers -------------------------------------------------------------------------


def test_extract_rivers_threshold_and_errors():
    area = np.array([[1.0, 2.0], [3.0, 4.0]]) * 100.0
    assert extract_rivers(area, threshold=300.0).tolist() == [[False, False], [True, True]]
    assert extract_rivers(area, threshold=100.0, cell_area=100.0).all()
    for bad in (50.0, 401.0, float("nan")):
        with pytest.raises(ParameterError) as info:
            extract_rivers(area, threshold=bad, cell_area=100.0)
        msg = str(info.value)
        assert "threshold" in msg and repr(bad) in msg and "100.0" in msg and "400.0" in msg


def test_discharge_and_width_power_laws_are_exact():
    a = np.array([1e6, 4e6, 100e6])
    np.testing.assert_allclose(discharge(a), 0.42 * (a / 1e6) ** 0.69, rtol=1e-15)
    np.testing.assert_allclose(discharge(a, area_unit="m2"), 0.42 * a**0.69, rtol=1e-15)
    np.testing.assert_allclose(
        discharge(a, coefficient=2.0, exponent=1.0), 2.0 * a / 1e6, rtol=1e-15
    )
    q = np.array([0.0, 1.0, 4.0, 10.0])
    np.testing.assert_allclose(river_width(q, coefficient=3.0), 3.0 * np.sqrt(q), rtol=1e-15)
    np.testing.assert_allclose(river_depth(q, coefficient=0.5, exponent=0.4), 0.5 * q**0.4)
    # a river draining 100 km² is a few tens of metres wide by default
    assert 15.0 < float(river_width(discharge(100e6))) < 40.0
    with pytest.raises(ParameterError, match="area_unit"):
        discharge(a, area_unit="ha")


# ---- carving ------------------------------------------------------------------------


def _valley(rows=21, cols=15, cell=10.0, seed=0):
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:rows, 0:cols]
    z = 2.0 * np.abs(xx - cols // 2) + 0.5 * (rows - yy) + rng.uniform(0, 1.5, (rows, cols))
    return z.astype(np.float32), cell


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_carve_never_raises_and_beds_are_monotone(seed):
    z, cell = _valley(seed=seed)
    rcv = steepest_receivers(z.astype(np.float64))
    stack = stack_of(rcv)
    area = accumulate(rcv, stack, cell * cell)
    mask = area >= 8 * cell * cell
    q = discharge(area * 1e4)  # pretend larger basins so widths span cells
    width = np.where(mask, 3.0 * cell * np.sqrt(q / q.max()), 0.0)
    z0 = z.copy()
    out = carve_rivers(z, rcv, stack=stack, river_mask=mask, width=width, depth=2.0, cell_size=cell)
    assert np.array_equal(z, z0)
    assert out.dtype == np.float32 and out.shape == z.shape
    assert np.all(out <= z)
    flat = out.ravel()
    i = np.flatnonzero(mask & mask[rcv] & (rcv != np.arange(rcv.size)))
    assert i.size > 0
    assert np.all(flat[rcv[i]] <= flat[i])
    assert np.all(flat[mask] <= z.ravel()[mask] - 2.0 + 1e-4)
    # banks within the width were lowered, cells far away untouched
    assert (out < z)[~mask.reshape(z.shape)].any()
    assert np.array_equal(out[:, :2], z[:, :2])


def test_carve_breaches_a_bump_downstream():
    z = np.array([[5.0, 4.0, 6.0, 2.0, 1.0]], np.float32)
    rcv = np.array([1, 2, 3, 4, 4])
    out = carve_rivers(
        z, rcv, stack=stack_of(rcv), river_mask=np.ones(5, bool), width=0.0, depth=1.0
    )
    assert out.tolist() == [[4.0, 3.0, 3.0, 1.0, 0.0]]


@SETTINGS
@given(
    arrays(
        np.float32,
        st.tuples(st.integers(3, 10), st.integers(3, 10)),
        elements=st.floats(0, 100, width=32),
    ),
    st.floats(0.0, 30.0),
    st.floats(0.0, 5.0),
)
def test_carve_properties(z, width, depth):
    rcv = steepest_receivers(z.astype(np.float64))
    stack = stack_of(rcv)
    area = accumulate(rcv, stack)
    mask = area >= 3
    out = carve_rivers(
        z, rcv, stack=stack, river_mask=mask, width=width, depth=depth, cell_size=5.0
    )
    assert np.all(out <= z)
    flat = out.ravel()
    i = np.flatnonzero(mask & mask[rcv] & (rcv != np.arange(rcv.size)))
    assert np.all(flat[rcv[i]] <= flat[i])
    if width == 0:
        assert np.array_equal(flat[~mask], z.ravel()[~mask])


@SETTINGS
@given(
    arrays(
        np.float32,
        st.tuples(st.integers(3, 12), st.integers(3, 12)),
        elements=st.floats(0, 50, width=32),
    )
)
def test_lakes_of_priority_flood_spill_at_their_lowest_rim_cell(z):
    from scipy import ndimage

    from landforge.hydrology.fill import fill_depressions

    filled = fill_depressions(z, epsilon=0.0)
    labels, depth, spill = extract_lakes(z, filled)
    np.testing.assert_array_equal(depth, np.where(labels > 0, filled - z, 0).astype(np.float32))
    for k in range(1, labels.max() + 1):
        lake = labels == k
        level = filled[lake].max()
        assert np.all(filled[lake] == level)
        rim = ndimage.binary_dilation(lake, structure=np.ones((3, 3), bool)) & ~lake
        r, c = spill[k - 1]
        assert rim[r, c] and z[r, c] == z[rim].min() == level


@SETTINGS
@given(forests)
def test_results_do_not_depend_on_which_topological_order(rcv):
    from landforge.hydrology.routing import topological_order

    chan = np.ones(rcv.size, bool)
    a, b = stack_of(rcv), topological_order(rcv)
    for f in (strahler_order, shreve_order):
        assert np.array_equal(
            f(rcv, stack=a, channel_mask=chan), f(rcv, stack=b, channel_mask=chan)
        )
        assert np.array_equal(
            f(rcv, stack=a, channel_mask=chan), f(rcv, stack=None, channel_mask=chan)
        )
    assert np.array_equal(basins(rcv, stack=a), basins(rcv, stack=b))


def test_on_a_routed_surface_every_cell_drains_to_an_edge_basin():
    from landforge.hydrology.fill import fill_depressions
    from landforge.hydrology.routing import d8_receivers, flow_accumulation, topological_order

    z = np.random.default_rng(4).uniform(0, 100, (40, 30)).astype(np.float32)
    rcv = d8_receivers(fill_depressions(z))
    stack = topological_order(rcv)
    lab = basins(rcv, stack=stack, shape=z.shape)
    edge = find_outlets(z)
    assert set(np.unique(lab).tolist()) == set(lab[edge].tolist())
    area = flow_accumulation(rcv, stack=stack, shape=z.shape)
    for k in np.unique(lab)[:10]:
        outlet = np.flatnonzero((rcv == np.arange(rcv.size)) & (lab.ravel() == k))[0]
        assert area.ravel()[outlet] == (lab == k).sum()
        assert np.array_equal(watershed_of(rcv, int(outlet), stack=stack, shape=z.shape), lab == k)
