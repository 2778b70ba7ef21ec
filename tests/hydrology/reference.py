"""Slow, obviously correct reference implementations (oracles for the hydrology kernels).

Importable by other test modules. Conventions match :mod:`landforge.hydrology.routing`:
domain-edge, NaN and masked outlet cells are outlets; a cell next to a NaN drains into
it; receivers are flat indices and an outlet is its own receiver.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from landforge.hydrology.directions import DC, DR


def neighbours(r, c, rows, cols):
    """In-grid D8 neighbours ``(k, rr, cc)`` of ``(r, c)`` in code order."""
    for k in range(8):
        rr, cc = r + int(DR[k]), c + int(DC[k])
        if 0 <= rr < rows and 0 <= cc < cols:
            yield k, rr, cc


def is_outlet(z, r, c, outlets=None):
    """True for domain-edge, NaN and masked cells."""
    rows, cols = z.shape
    return (
        r in (0, rows - 1)
        or c in (0, cols - 1)
        or math.isnan(z[r, c])
        or (outlets is not None and bool(outlets[r, c]))
    )


def priority_flood(z, outlets=None):
    """Original priority-flood (Barnes et al. 2014, Algorithm 1) with heapq, float32."""
    z = np.asarray(z, dtype=np.float32)
    rows, cols = z.shape
    out = z.copy()
    closed = np.zeros(z.shape, bool)
    heap = []
    for r in range(rows):
        for c in range(cols):
            if math.isnan(z[r, c]):
                closed[r, c] = True
    for r in range(rows):
        for c in range(cols):
            if closed[r, c]:
                continue
            nan_nb = any(math.isnan(z[rr, cc]) for _, rr, cc in neighbours(r, c, rows, cols))
            if is_outlet(z, r, c, outlets) or nan_nb:
                heapq.heappush(heap, (float(z[r, c]), r, c))
                closed[r, c] = True
    while heap:
        h, r, c = heapq.heappop(heap)
        for _, rr, cc in neighbours(r, c, rows, cols):
            if closed[rr, cc]:
                continue
            closed[rr, cc] = True
            out[rr, cc] = max(out[rr, cc], np.float32(h))
            heapq.heappush(heap, (float(out[rr, cc]), rr, cc))
    return out


def steepest_receivers(z, outlets=None):
    """Plain steepest-descent D8 receivers; -1 for interior cells with no lower neighbour."""
    z = np.asarray(z, dtype=np.float64)
    rows, cols = z.shape
    rcv = np.full(z.size, -1, dtype=np.int64)
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            if is_outlet(z, r, c, outlets):
                rcv[i] = i
                continue
            nan = [
                rr * cols + cc
                for _, rr, cc in neighbours(r, c, rows, cols)
                if math.isnan(z[rr, cc])
            ]
            if nan:
                rcv[i] = nan[0]
                continue
            best, bs = -1, 0.0
            for k, rr, cc in neighbours(r, c, rows, cols):
                s = (z[r, c] - z[rr, cc]) / (math.sqrt(2.0) if k % 2 else 1.0)
                if s > bs:
                    best, bs = rr * cols + cc, s
            rcv[i] = best
    return rcv


def accumulate_by_paths(rcv, weights=None):
    """Drainage area by walking every cell's path to its outlet (O(n * path length))."""
    n = len(rcv)
    w = np.ones(n) if weights is None else np.asarray(weights, float).ravel()
    acc = np.zeros(n)
    for i in range(n):
        c, steps = i, 0
        while True:
            acc[c] += w[i]
            if rcv[c] == c:
                break
            c = rcv[c]
            steps += 1
            assert steps <= n, "cycle"
    return acc


def drains(rcv):
    """True if every cell's receiver path ends at an outlet (no cycles)."""
    n = len(rcv)
    for i in range(n):
        c, steps = i, 0
        while rcv[c] != c:
            c = rcv[c]
            steps += 1
            if steps > n:
                return False
    return True
