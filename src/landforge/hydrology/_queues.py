"""Array-backed queues for the numba hydrology kernels (private).

A binary min-heap keyed by packed ``uint64`` keys (a sortable image of a float32
height in the high 32 bits, an insertion counter in the low 32 bits, so equal
heights pop first-in first-out and results are deterministic), and growable
FIFO / LIFO buffers. Every function returns the (possibly reallocated) arrays.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_SIGN = np.uint32(0x80000000)
_MASK32 = np.uint64(0xFFFFFFFF)


@njit(cache=True, inline="always")
def sortable_bits(bits: np.uint32) -> np.uint64:
    """Map float32 bits to an unsigned integer with the same order as the floats."""
    if bits & _SIGN:
        return np.uint64(~bits & np.uint32(0xFFFFFFFF))
    return np.uint64(bits | _SIGN)


@njit(cache=True)
def _grow(a, size):
    b = np.empty(max(2 * a.shape[0], 16), dtype=a.dtype)
    b[:size] = a[:size]
    return b


@njit(cache=True)
def heap_push(keys, vals, size, key, val):
    """Push ``(key, val)``; return ``(keys, vals, size)``."""
    if size >= keys.shape[0]:
        keys = _grow(keys, size)
        vals = _grow(vals, size)
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= key:
            break
        keys[i] = keys[p]
        vals[i] = vals[p]
        i = p
    keys[i] = key
    vals[i] = val
    return keys, vals, size + 1


@njit(cache=True)
def heap_pop(keys, vals, size):
    """Remove the smallest entry; return ``(key, val, size)`` (arrays are updated in place)."""
    top_k = keys[0]
    top_v = vals[0]
    size -= 1
    if size > 0:
        k = keys[size]
        v = vals[size]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= size:
                break
            if c + 1 < size and keys[c + 1] < keys[c]:
                c += 1
            if keys[c] >= k:
                break
            keys[i] = keys[c]
            vals[i] = vals[c]
            i = c
        keys[i] = k
        vals[i] = v
    return top_k, top_v, size


@njit(cache=True)
def stack_push(a, size, val):
    """Push onto a growable LIFO; return ``(a, size)``."""
    if size >= a.shape[0]:
        a = _grow(a, size)
    a[size] = val
    return a, size + 1


@njit(cache=True)
def fifo_push(a, head, tail, val):
    """Append to a growable FIFO held in ``a[head:tail]``; return ``(a, head, tail)``."""
    if tail >= a.shape[0]:
        count = tail - head
        if head >= a.shape[0] // 2:
            a[:count] = a[head:tail].copy()
        else:
            b = np.empty(max(2 * a.shape[0], 16), dtype=a.dtype)
            b[:count] = a[head:tail]
            a = b
        head = 0
        tail = count
    a[tail] = val
    return a, head, tail + 1


@njit(cache=True, inline="always")
def heap4_push(h, size, key, val):
    """Push ``(key, val)`` onto a 4-ary min-heap stored interleaved in the uint64 array
    ``h`` (``h[2 i]`` key, ``h[2 i + 1]`` value); return ``(h, size)``.

    With unique keys any min-heap pops the same sequence, so this is interchangeable
    with :func:`heap_push` / :func:`heap_pop`.
    """
    if 2 * size + 2 > h.shape[0]:
        h2 = np.empty(2 * h.shape[0], dtype=h.dtype)
        h2[: 2 * size] = h[: 2 * size]
        h = h2
    i = size
    while i > 0:
        p = (i - 1) >> 2
        if h[2 * p] <= key:
            break
        h[2 * i] = h[2 * p]
        h[2 * i + 1] = h[2 * p + 1]
        i = p
    h[2 * i] = key
    h[2 * i + 1] = np.uint64(val)
    return h, size + 1


@njit(cache=True, inline="always")
def heap4_pop(h, size):
    """Remove the smallest entry of a :func:`heap4_push` heap; return ``(key, val, size)``."""
    top_k = h[0]
    top_v = h[1]
    size -= 1
    if size > 0:
        k = h[2 * size]
        v = h[2 * size + 1]
        i = 0
        while True:
            c = 4 * i + 1
            if c >= size:
                break
            # smallest of the up to four children
            best = c
            bk = h[2 * c]
            end = c + 4 if c + 4 <= size else size
            for d in range(c + 1, end):
                dk = h[2 * d]
                if dk < bk:
                    bk = dk
                    best = d
            if bk >= k:
                break
            h[2 * i] = bk
            h[2 * i + 1] = h[2 * best + 1]
            i = best
        h[2 * i] = k
        h[2 * i + 1] = v
    return top_k, top_v, size
