from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from landforge.core.errors import ParameterError, ShapeError
from landforge.hydrology.fill import fill_depressions, find_depressions
from tests.hydrology import reference as ref


@st.composite
def grids(draw, nan=True):
    rows = draw(st.integers(3, 24))
    cols = draw(st.integers(3, 24))
    z = draw(arrays(np.float64, (rows, cols), elements=st.floats(0, 10, width=32)))
    if draw(st.booleans()):
        z = np.round(z)  # plateaus
    z = z.astype(np.float32)
    if nan and draw(st.booleans()):
        holes = draw(arrays(np.bool_, (rows, cols), elements=st.booleans()))
        holes &= draw(arrays(np.bool_, (rows, cols), elements=st.booleans()))
        z[holes] = np.nan
    return z


def _never_up_to_outlet(f, outlets=None):
    """Every non-NaN cell has a non-ascending path to an outlet."""
    rows, cols = f.shape
    ok = np.zeros(f.shape, bool)
    stack = []
    for r in range(rows):
        for c in range(cols):
            if np.isnan(f[r, c]):
                continue
            nan_nb = any(np.isnan(f[rr, cc]) for _, rr, cc in ref.neighbours(r, c, rows, cols))
            if ref.is_outlet(f, r, c, outlets) or nan_nb:
                ok[r, c] = True
                stack.append((r, c))
    while stack:
        r, c = stack.pop()
        for _, rr, cc in ref.neighbours(r, c, rows, cols):
            if not ok[rr, cc] and not np.isnan(f[rr, cc]) and f[rr, cc] >= f[r, c]:
                ok[rr, cc] = True
                stack.append((rr, cc))
    return ok[~np.isnan(f)].all()


@settings(max_examples=150, deadline=None)
@given(grids())
def test_fill_matches_reference_and_invariants(z):
    z0 = z.copy()
    f = fill_depressions(z)
    np.testing.assert_array_equal(z, z0, "input mutated")
    assert f.dtype == np.float32 and f.shape == z.shape
    np.testing.assert_array_equal(f, ref.priority_flood(z))
    assert np.array_equal(np.isnan(f), np.isnan(z))
    assert (f[~np.isnan(z)] >= z[~np.isnan(z)]).all()
    assert _never_up_to_outlet(f)
    np.testing.assert_array_equal(fill_depressions(f), f)  # idempotent


@settings(max_examples=100, deadline=None)
@given(grids(), st.sampled_from([1e-3, 0.01, 0.5, 1e-12]))
def test_epsilon_gives_strict_descent(z, eps):
    f = fill_depressions(z, epsilon=eps)
    rows, cols = z.shape
    valid = ~np.isnan(z)
    assert (f[valid] >= z[valid]).all()
    for r in range(rows):
        for c in range(cols):
            if ref.is_outlet(z, r, c):
                continue
            nbs = [f[rr, cc] for _, rr, cc in ref.neighbours(r, c, rows, cols)]
            assert any(np.isnan(v) or v < f[r, c] for v in nbs), (r, c)


@settings(max_examples=60, deadline=None)
@given(grids(nan=False), st.data())
def test_outlet_mask(z, data):
    mask = data.draw(arrays(np.bool_, z.shape, elements=st.booleans()))
    f = fill_depressions(z, outlets=mask)
    np.testing.assert_array_equal(f, ref.priority_flood(z, mask))
    np.testing.assert_array_equal(f[mask], z[mask])


def test_known_small_fill():
    z = np.array([[5, 5, 5, 5], [5, 1, 2, 5], [5, 3, 4, 5], [5, 5, 4.5, 5]], np.float32)
    f = fill_depressions(z)
    assert f[1:3, 1:3].tolist() == [[4.5, 4.5], [4.5, 4.5]]
    assert f[3, 2] == 4.5


def test_nan_cells_are_outlets():
    z = np.full((7, 7), 10.0, np.float32)
    z[3, 3] = np.nan
    z[3, 4] = 1.0  # next to the hole: drains into it, never raised
    z[1, 1] = 2.0  # a pit away from it: filled
    f = fill_depressions(z)
    assert np.isnan(f[3, 3])
    assert f[3, 4] == 1.0 and f[1, 1] == 10.0


def _bowl(n=41, depth=20.0):
    y, x = np.mgrid[0:n, 0:n]
    r = np.hypot(y - n // 2, x - n // 2)
    z = np.minimum(depth * r / (n // 3), depth + 0.5 * r).astype(np.float32) + 100
    z[n // 2, n // 2] = 100
    return z


def test_max_depth_and_area_keep_lakes():
    z = _bowl()
    full = fill_depressions(z)
    assert (full > z).sum() > 100
    for kw in ({"max_depth": 5.0}, {"max_area": 50.0}):
        kept = fill_depressions(z, **kw)
        np.testing.assert_array_equal(kept, z)  # smooth bowl: nothing to fill inside it
    assert (fill_depressions(z, max_depth=50.0) == full).all()
    assert (fill_depressions(z, max_area=1e9, cell_size=10.0) == full).all()
    assert (fill_depressions(z, max_area=1e3, cell_size=10.0) == z).all()


def test_max_depth_keeps_big_fills_small():
    z = _bowl()
    small = np.full((9, 9), 100.0, np.float32)
    small[4, 4] = 99.0
    big = np.concatenate([z, np.pad(small, ((16, 16), (0, 0)), constant_values=100)], axis=1)
    f = fill_depressions(big, max_depth=5.0)
    assert f[20, 41 + 4] == 100.0  # small pit filled
    assert f[20, 20] == 100.0  # big lake kept at its floor
    labels, pits, depth, cells = find_depressions(big, fill_depressions(big))
    assert labels.max() == len(pits) == len(depth) == len(cells)


def test_out_and_dtype():
    z = _bowl().astype(np.float64)
    out = np.empty(z.shape, np.float32)
    res = fill_depressions(z, out=out)
    assert res is out and out.dtype == np.float32
    np.testing.assert_array_equal(res, fill_depressions(z.astype(np.float32)))


@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros((0, 3)), np.zeros((2, 2, 2))])
def test_bad_shape(bad):
    with pytest.raises(ShapeError, match="shape"):
        fill_depressions(bad)


@pytest.mark.parametrize("key", ["epsilon", "max_depth", "max_area"])
def test_negative_parameters(key):
    with pytest.raises(ParameterError, match=key):
        fill_depressions(np.zeros((3, 3)), **{key: -1.0})


@settings(max_examples=60, deadline=None)
@given(grids())
def test_in_place_and_out_match_a_fresh_fill(z):
    z = z.astype(np.float32)
    expected = fill_depressions(z, epsilon=1e-3)
    inplace = z.copy()
    assert fill_depressions(inplace, epsilon=1e-3, out=inplace) is inplace
    np.testing.assert_array_equal(inplace.view(np.uint32), expected.view(np.uint32))
    out = np.full_like(z, -7.0)
    fill_depressions(z, epsilon=1e-3, out=out)
    np.testing.assert_array_equal(out.view(np.uint32), expected.view(np.uint32))
