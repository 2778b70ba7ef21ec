"""Hypothesis property tests of the ops kernels."""

from __future__ import annotations

import os

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from landforge.ops.filters import smooth_box, smooth_gaussian
from landforge.ops.kernels import clamp, normalize, redistribute_power, rescale, terrace
from landforge.ops.masks import edge_falloff_mask, radial_mask

finite = st.floats(-1e5, 1e5, allow_nan=False, width=32)
grids = arrays(
    np.float32,
    st.tuples(st.integers(1, 12), st.integers(1, 12)),
    elements=finite,
)
bounds = st.tuples(st.floats(-1e4, 1e4), st.floats(1e-2, 1e4)).map(lambda t: (t[0], t[0] + t[1]))
modes = st.sampled_from(["reflect", "wrap", "nearest"])


OPS = settings(max_examples=int(os.environ.get("OPS_EXAMPLES", "60")), deadline=None)


@OPS
@given(grids, bounds)
def test_rescale_lands_in_range_and_is_monotone(a: np.ndarray, lh: tuple[float, float]) -> None:
    lo, hi = lh
    out = rescale(a, low=lo, high=hi)
    assert out.dtype == np.float32
    assert out.min() >= np.float32(lo) and out.max() <= np.float32(hi)
    if a.max() > a.min():
        assert out.min() == np.float32(lo) and out.max() == np.float32(hi)
    order = np.argsort(a, axis=None, kind="stable")
    assert np.all(np.diff(out.ravel()[order]) >= 0)


@OPS
@given(grids)
def test_normalize_in_unit_interval(a: np.ndarray) -> None:
    out = normalize(a)
    assert out.min() >= 0.0 and out.max() <= 1.0


@OPS
@given(grids, st.floats(0.05, 20.0))
def test_power_keeps_range(a: np.ndarray, p: float) -> None:
    out = redistribute_power(a, exponent=p)
    assert out.min() == a.min() and out.max() == a.max()


@OPS
@given(grids, st.floats(0.1, 1e3), st.floats(0.0, 1.0), st.floats(-1e3, 1e3))
def test_terrace_stays_in_band(a: np.ndarray, step: float, sharp: float, off: float) -> None:
    out = terrace(a, step=step, sharpness=sharp, offset=off).astype(np.float64)
    a64 = a.astype(np.float64)
    tol = 1e-3 * (1.0 + np.abs(a64))
    assert np.all(out <= a64 + tol)
    assert np.all(out >= a64 - step - tol)


@OPS
@given(grids, st.floats(0.0, 30.0), st.floats(0.5, 5.0), modes)
def test_gaussian_never_widens_range(a: np.ndarray, sigma: float, cs: float, mode: str) -> None:
    out = smooth_gaussian(a, sigma=sigma, cell_size=cs, mode=mode)
    assert out.max() <= a.max() and out.min() >= a.min()


@OPS
@given(grids, st.floats(0.0, 30.0), st.floats(0.5, 5.0), modes)
def test_box_never_widens_range(a: np.ndarray, size: float, cs: float, mode: str) -> None:
    out = smooth_box(a, size=size, cell_size=cs, mode=mode)
    assert out.max() <= a.max() and out.min() >= a.min()


@OPS
@given(grids, bounds)
def test_clamp_within_bounds_and_idempotent(a: np.ndarray, lh: tuple[float, float]) -> None:
    once = clamp(a, low=lh[0], high=lh[1])
    assert once.min() >= np.float32(lh[0]) and once.max() <= np.float32(lh[1])
    np.testing.assert_array_equal(clamp(once, low=lh[0], high=lh[1]), once)


@OPS
@given(
    st.tuples(st.integers(1, 40), st.integers(1, 40)),
    st.tuples(st.floats(0, 1), st.floats(0, 1)),
    st.floats(0.01, 3.0),
    st.sampled_from(["linear", "smoothstep", "smootherstep"]),
)
def test_radial_mask_in_unit_interval(shape, center, radius, curve) -> None:  # type: ignore[no-untyped-def]
    m = radial_mask(shape, center=center, radius=radius, curve=curve)
    assert m.shape == shape and m.min() >= 0.0 and m.max() <= 1.0


@OPS
@given(
    st.tuples(st.integers(1, 40), st.integers(1, 40)),
    st.floats(0.1, 500.0),
    st.sampled_from(["square", "round"]),
)
def test_falloff_mask_in_unit_interval_and_zero_on_edges(shape, width, fshape) -> None:  # type: ignore[no-untyped-def]
    m = edge_falloff_mask(shape, width=width, cell_size=10.0, falloff_shape=fshape)
    assert m.min() >= 0.0 and m.max() <= 1.0
    assert np.all(m[0] == 0) and np.all(m[-1] == 0) and np.all(m[:, 0] == 0)
