"""Fused per-particle loops of emission: cone directions and disk-window offsets.

numpy spends most of an emission of 100,000 particles on temporaries (ten arrays for a
cone, four for a disk); these loops do the same arithmetic in one pass each.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def cone_velocities(cos_t, phi, d0, u, v, speed, vx, vy, vz):  # pragma: no cover - numba
    """``speed * (cos_t d0 + sin_t cos(phi) u + sin_t sin(phi) v)`` into ``vx, vy, vz``
    (element by element: the same on any number of threads)."""
    for i in prange(cos_t.size):
        c = cos_t[i]
        s = math.sqrt(max(1.0 - c * c, 0.0))
        a = s * math.cos(phi[i])
        b = s * math.sin(phi[i])
        vx[i] = speed[i] * (c * d0[0] + a * u[0] + b * v[0])
        vy[i] = speed[i] * (c * d0[1] + a * u[1] + b * v[1])
        vz[i] = speed[i] * (c * d0[2] + a * u[2] + b * v[2])


@njit(cache=True, parallel=True)
def disk_offsets(size, r01, phi, ox, oy):  # pragma: no cover - numba
    """Offsets ``size * sqrt(r01) * (cos phi, sin phi)``: uniform over a disk."""
    for i in prange(r01.size):
        r = size * math.sqrt(r01[i])
        ox[i] = r * math.cos(phi[i])
        oy[i] = r * math.sin(phi[i])


@njit(cache=True)
def first_bad(a, lo, hi, open_lo):  # pragma: no cover - numba
    """Index of the first value of ``a`` that is not finite or outside ``[lo, hi]``
    (``(lo, hi]`` with ``open_lo``), or -1: one pass, no temporaries."""
    for i in range(a.size):
        v = a[i]
        if not (math.isfinite(v) and v <= hi and (v > lo if open_lo else v >= lo)):
            return i
    return -1


def as_f64(a: object) -> np.ndarray:
    """A contiguous float64 copy-free view when possible."""
    return np.ascontiguousarray(a, dtype=np.float64)
