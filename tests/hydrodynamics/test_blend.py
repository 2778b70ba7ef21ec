"""blend_heights: every mode against its formula, and its errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from landforge.core.errors import ParameterError, ShapeError
from landforge.hydrodynamics.blend import BlendMode, blend_heights

Z = np.array([[0.0, 50.0, 100.0]], np.float32)
C = np.array([[10.0, -20.0, 5.0]], np.float32)


def test_modes_against_formulas() -> None:
    np.testing.assert_allclose(blend_heights(Z, C, weight=2.0), Z + 2 * C)
    np.testing.assert_allclose(
        blend_heights(Z, C, mode="multiply", weight=0.5, height=20.0), Z * (1 + 0.5 * C / 20)
    )
    np.testing.assert_allclose(blend_heights(Z, C, mode="max", weight=3.0), np.maximum(Z, 3 * C))
    mask = np.array([[0.0, 0.5, 2.0]], np.float32)  # clipped to 1
    np.testing.assert_allclose(
        blend_heights(Z, C, mode="lerp", mask=mask), [[0.0, 50 + 0.5 * (-70), 5.0]]
    )
    np.testing.assert_allclose(blend_heights(Z, C, mode="lerp"), C)  # no mask: replace
    np.testing.assert_array_equal(blend_heights(Z, C, mode="none"), Z)


def test_overlay_keeps_the_base_range_and_neutral_contribution() -> None:
    z = np.linspace(0, 1000, 12, dtype=np.float32).reshape(3, 4)
    zero = np.zeros_like(z)
    # c = 0 maps to 0.5, the overlay's neutral value: 2 a 0.5 = a and 1 - (1 - a) = a
    np.testing.assert_allclose(blend_heights(z, zero, mode="overlay", height=50.0), z, atol=1e-3)
    up = blend_heights(z, np.full_like(z, 1e4), mode="overlay", height=50.0)
    assert up.min() >= z.min() and up.max() <= z.max() + 1e-3
    assert (up >= z - 1e-3).all()


@settings(max_examples=50, deadline=None)
@given(
    arrays(np.float32, (4, 5), elements=st.floats(-500, 500, width=32)),
    arrays(np.float32, (4, 5), elements=st.floats(-50, 50, width=32)),
    st.sampled_from(list(BlendMode)),
)
def test_weight_zero_leaves_the_base(z: np.ndarray, c: np.ndarray, mode: BlendMode) -> None:
    out = blend_heights(z, c, mode=mode, weight=0.0, height=10.0)
    if mode is BlendMode.MAX:
        np.testing.assert_array_equal(out, np.maximum(z, 0))
    else:
        np.testing.assert_allclose(out, z, atol=1e-4)
    assert out.dtype == np.float32


def test_errors() -> None:
    with pytest.raises(ParameterError, match="blend"):
        blend_heights(Z, C, mode="screen")
    with pytest.raises(ParameterError, match="height"):
        blend_heights(Z, C, height=0.0)
    with pytest.raises(ParameterError, match="weight"):
        blend_heights(Z, C, weight=float("nan"))
    with pytest.raises(ShapeError):
        blend_heights(Z, C[:, :2])
    with pytest.raises(ShapeError):
        blend_heights(Z, C, mode="lerp", mask=np.ones((2, 2)))
