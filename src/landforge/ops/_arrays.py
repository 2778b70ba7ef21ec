"""Private helpers shared by the ops kernels: input checks and ``out=`` buffers."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from landforge.core.errors import ShapeError

__all__ = ["as_input", "output_buffer"]


def output_buffer(out: NDArray[np.float32] | None, shape: tuple[int, ...]) -> NDArray[np.float32]:
    """A float32 buffer of ``shape``: ``out`` itself if given and compatible, else a new one."""
    if out is None:
        return np.empty(shape, dtype=np.float32)
    if not isinstance(out, np.ndarray) or out.dtype != np.float32:
        raise TypeError(f"out must be a float32 ndarray, got {getattr(out, 'dtype', type(out))}")
    if out.shape != shape:
        raise ShapeError(f"out has shape {out.shape}; expected {shape}")
    return out


def as_input(values: ArrayLike) -> NDArray[np.floating]:
    """``values`` as a non-empty numeric ndarray (not copied when already one)."""
    arr = np.asarray(values)
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise TypeError(f"expected a numeric array, got dtype {arr.dtype}")
    if arr.size == 0:
        raise ShapeError("expected a non-empty array")
    return arr
