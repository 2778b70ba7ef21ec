"""Input checks shared by the hydrology kernels (private)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from landforge.core.errors import ParameterError, ShapeError


def as_grid(elevation: object, name: str = "elevation") -> NDArray[np.floating]:
    """A C-contiguous 2-D float32/float64 view (or copy) of ``elevation``; never writes to it."""
    a = np.asarray(elevation)
    if a.ndim != 2 or a.size == 0:
        raise ShapeError(f"{name} must be a non-empty 2-D array (rows, cols); got shape {a.shape}")
    if a.dtype not in (np.float32, np.float64):
        a = a.astype(np.float64)
    return np.ascontiguousarray(a)


def as_float32_grid(elevation: object, name: str = "elevation") -> NDArray[np.float32]:
    """Like :func:`as_grid` but always float32 (a copy only when needed)."""
    a = as_grid(elevation, name)
    return np.ascontiguousarray(a, dtype=np.float32)


def outlet_mask(outlets: object, shape: tuple[int, int]) -> tuple[NDArray[np.uint8], bool]:
    """Flat uint8 outlet mask and whether there is one (a 1-cell dummy when None)."""
    if outlets is None:
        return np.zeros(1, dtype=np.uint8), False
    m = np.asarray(outlets)
    if m.shape != tuple(shape):
        raise ShapeError(f"outlets has shape {m.shape}; expected the grid shape {tuple(shape)}")
    return np.ascontiguousarray(m.astype(bool).ravel().view(np.uint8)), True


def non_negative(key: str, value: float | None) -> float | None:
    """Check an optional non-negative finite number, naming ``key`` when it is not."""
    if value is None:
        return None
    v = float(value)
    if not np.isfinite(v) or v < 0:
        raise ParameterError(f"must be a finite number >= 0; got {value!r}", key=key)
    return v


def positive(key: str, value: float) -> float:
    """Check a positive finite number, naming ``key`` when it is not."""
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ParameterError(f"must be a finite number > 0; got {value!r}", key=key)
    return v
