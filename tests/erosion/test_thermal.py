from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from landforge.core.errors import ParameterError, ShapeError
from landforge.erosion.thermal import erode_thermal, talus_heights


@st.composite
def grids(draw):
    rows = draw(st.integers(2, 20))
    cols = draw(st.integers(2, 20))
    z = draw(arrays(np.float64, (rows, cols), elements=st.floats(0, 50, width=32)))
    return z.astype(np.float32)


def _cone(n=33, slope=3.0, cell=1.0):
    yy, xx = np.mgrid[0:n, 0:n]
    c = n // 2
    return (slope * cell * (c - np.hypot(yy - c, xx - c))).clip(0).astype(np.float32)


def _max_excess(z, angle, cell):
    """Largest height difference above the talus height over all 8-neighbour links."""
    t = talus_heights(angle, cell)
    z = z.astype(np.float64)
    rows, cols = z.shape
    worst = -np.inf
    for (dr, dc), tk in zip([(0, 1), (1, 1), (1, 0), (1, -1)], t[:4], strict=True):
        a = z[0 : rows - dr, max(0, -dc) : cols - max(0, dc)]
        b = z[dr:rows, max(0, dc) : cols - max(0, -dc)]
        worst = max(worst, float((np.abs(a - b) - tk).max()))
    return worst


@settings(max_examples=60, deadline=None)
@given(grids(), st.floats(5, 80), st.floats(0.05, 1.0), st.integers(0, 30))
def test_conserves_volume_and_balances(z, angle, rate, iterations):
    new, eroded, deposited = erode_thermal(
        z, cell_size=2.0, talus_angle=angle, rate=rate, iterations=iterations
    )
    n = z.size
    scale = max(1.0, float(np.abs(z).max()))
    tol = n * scale * 4 * np.finfo(np.float32).eps
    assert abs(float(new.astype(np.float64).sum()) - float(z.astype(np.float64).sum())) <= tol
    assert abs(float(eroded.sum(dtype=np.float64)) - float(deposited.sum(dtype=np.float64))) <= tol
    assert new.dtype == eroded.dtype == deposited.dtype == np.float32
    assert (eroded >= 0).all() and (deposited >= 0).all()
    np.testing.assert_allclose(
        new.astype(np.float64), z + deposited.astype(np.float64) - eroded, atol=tol
    )
    # relaxation never creates new extremes
    assert new.max() <= z.max() + tol and new.min() >= z.min() - tol


def test_converges_below_talus_on_a_cone():
    z = _cone()
    assert _max_excess(z, 30.0, 1.0) > 1.0
    new, _, _ = erode_thermal(z, cell_size=1.0, talus_angle=30.0, rate=1.0, iterations=3000)
    assert _max_excess(new, 30.0, 1.0) < 1e-3
    assert _max_excess(new, 30.0, 1.0) < _max_excess(z, 30.0, 1.0)


def test_diagonal_talus_distance():
    t = talus_heights(45.0, 3.0)
    assert t[0] == pytest.approx(3.0) and t[1] == pytest.approx(3.0 * math.sqrt(2))


@settings(max_examples=40, deadline=None)
@given(grids(), st.floats(0.1, 1.0))
def test_grid_below_talus_is_unchanged(z, rate):
    gentle = (z * 0.01).astype(np.float32)  # at most 0.5 m over 5 m cells: < tan(60) * 5
    new, eroded, deposited = erode_thermal(
        gentle, cell_size=5.0, talus_angle=60.0, rate=rate, iterations=10
    )
    assert np.array_equal(new, gentle)
    assert not eroded.any() and not deposited.any()


def test_single_pair_reaches_talus_in_one_step_at_full_rate():
    z = np.array([[0.0, 10.0]], np.float32)
    new, _, _ = erode_thermal(z, cell_size=1.0, talus_angle=45.0, rate=1.0, iterations=1)
    assert float(new[0, 1] - new[0, 0]) == pytest.approx(1.0, abs=1e-5)


def test_pit_does_not_overshoot():
    z = np.full((3, 3), 10.0, np.float32)
    z[1, 1] = 0.0
    new, _, _ = erode_thermal(z, cell_size=1.0, talus_angle=10.0, rate=1.0, iterations=1)
    assert new[1, 1] <= new[0, 1] and new[1, 1] > 0


def test_rate_is_monotone():
    z = _cone()
    totals = []
    for rate in (0.1, 0.3, 0.6, 1.0):
        _, eroded, _ = erode_thermal(z, cell_size=1.0, talus_angle=30.0, rate=rate, iterations=1)
        totals.append(float(eroded.sum()))
    assert totals == sorted(totals) and totals[0] < totals[-1]
    # one step is linear in the rate
    assert totals[-1] == pytest.approx(10 * totals[0], rel=1e-4)


def test_hardness_is_monotone_and_one_stops_erosion():
    z = _cone()
    totals = []
    for h in (0.0, 0.25, 0.5, 0.9, 1.0):
        hard = np.full(z.shape, h, np.float32)
        _, eroded, _ = erode_thermal(
            z, cell_size=1.0, talus_angle=30.0, iterations=5, hardness=hard
        )
        totals.append(float(eroded.sum()))
    assert totals == sorted(totals, reverse=True)
    assert totals[-1] == 0.0
    # a hard region keeps its heights while a soft one erodes
    hard = np.zeros(z.shape, np.float32)
    hard[:, : z.shape[1] // 2] = 1.0
    _, eroded, _ = erode_thermal(z, cell_size=1.0, talus_angle=30.0, iterations=5, hardness=hard)
    assert eroded[:, : z.shape[1] // 2].sum() < eroded[:, z.shape[1] // 2 + 1 :].sum()


def test_bit_identical_across_thread_counts():
    rng = np.random.default_rng(3)
    z = (rng.random((96, 80)) * 40).astype(np.float32)
    hard = rng.random(z.shape).astype(np.float32)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        a = erode_thermal(z, cell_size=1.0, iterations=20, hardness=hard)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        b = erode_thermal(z, cell_size=1.0, iterations=20, hardness=hard)
    finally:
        numba.set_num_threads(before)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)


def test_input_not_mutated_and_out_buffer():
    z = _cone(17)
    before = z.copy()
    buf = np.empty_like(z)
    new, _, _ = erode_thermal(z, cell_size=1.0, iterations=5, out=buf)
    assert new is buf
    assert np.array_equal(z, before)


def test_nan_cells_are_inert():
    z = _cone(17)
    z[8, 3] = np.nan
    new, eroded, deposited = erode_thermal(z, cell_size=1.0, iterations=10)
    assert np.isnan(new[8, 3]) and np.isfinite(np.delete(new.ravel(), 8 * 17 + 3)).all()
    assert np.isfinite(eroded).all() and np.isfinite(deposited).all()


def test_progress_reaches_one():
    seen = []
    erode_thermal(_cone(9), cell_size=1.0, iterations=4, progress=seen.append)
    assert seen[-1] == 1.0 and seen == sorted(seen)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"talus_angle": 90.0}, "talus_angle"),
        ({"talus_angle": 0.0}, "talus_angle"),
        ({"talus_angle": -5.0}, "talus_angle"),
        ({"rate": -0.1}, "rate"),
        ({"rate": 0.0}, "rate"),
        ({"rate": 1.5}, "rate"),
        ({"iterations": -1}, "iterations"),
        ({"iterations": 2.5}, "iterations"),
        ({"cell_size": 0.0}, "cell_size"),
        ({"cell_size": float("nan")}, "cell_size"),
        ({"hardness": np.full((4, 4), 1.5)}, "hardness"),
    ],
)
def test_bad_parameters(kwargs, key):
    args = {"cell_size": 1.0, **kwargs}
    with pytest.raises(ParameterError) as info:
        erode_thermal(np.zeros((4, 4), np.float32), **args)
    assert info.value.key == key


def test_bad_shapes():
    with pytest.raises(ShapeError, match=r"\(4,\)"):
        erode_thermal(np.zeros(4), cell_size=1.0)
    with pytest.raises(ShapeError, match=r"\(3, 3\)"):
        erode_thermal(np.zeros((4, 4)), cell_size=1.0, hardness=np.zeros((3, 3)))
    with pytest.raises(ShapeError):
        erode_thermal(np.zeros((4, 4)), cell_size=1.0, out=np.zeros((4, 4)))
