"""Input checks shared by the thermal and diffusion kernels (private)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from landforge.core.errors import ParameterError, ShapeError


def as_grid64(elevation: object, name: str = "elevation") -> NDArray[np.float64]:
    """A float64 copy of a non-empty 2-D array; never writes to the input."""
    a = np.asarray(elevation)
    if a.ndim != 2 or a.size == 0:
        raise ShapeError(f"{name} must be a non-empty 2-D array (rows, cols); got shape {a.shape}")
    if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise ParameterError(f"must be a real-valued array; got dtype {a.dtype}", key=name)
    return np.array(a, dtype=np.float64, order="C", copy=True)


def finite(
    key: str,
    value: float,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> float:
    """``value`` as a float, or a :class:`ParameterError` naming ``key`` if out of range."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"must be a number; got {value!r}", key=key) from None
    bad = not math.isfinite(v)
    bad |= gt is not None and not v > gt
    bad |= ge is not None and not v >= ge
    bad |= lt is not None and not v < lt
    bad |= le is not None and not v <= le
    if bad:
        parts = []
        if gt is not None:
            parts.append(f"> {gt:g}")
        if ge is not None:
            parts.append(f">= {ge:g}")
        if lt is not None:
            parts.append(f"< {lt:g}")
        if le is not None:
            parts.append(f"<= {le:g}")
        allowed = " and ".join(parts) or "finite"
        raise ParameterError(f"must be a finite number {allowed}; got {value!r}", key=key)
    return v


def out_buffer(out: object, shape: tuple[int, int]) -> NDArray[np.float32]:
    """The caller's float32 output buffer, checked, or a new one."""
    if out is None:
        return np.empty(shape, dtype=np.float32)
    if not isinstance(out, np.ndarray) or out.dtype != np.float32 or out.shape != shape:
        got = getattr(out, "shape", None), getattr(out, "dtype", None)
        raise ShapeError(f"out must be a float32 array of shape {shape}; got {got}")
    return out
