"""numba kernels of :mod:`landforge.rivernet.cells`."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def distance_to_ring(xy: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point ``xy`` (n, 2) to the closed polyline ``ring`` (k, 2).

    Every point is independent, so the result does not depend on the thread count.
    """
    n = xy.shape[0]
    k = ring.shape[0]
    out = np.empty(n)
    for i in prange(n):
        px = xy[i, 0]
        py = xy[i, 1]
        best = np.inf
        for j in range(k):
            ax = ring[j, 0]
            ay = ring[j, 1]
            jn = j + 1 if j + 1 < k else 0
            dx = ring[jn, 0] - ax
            dy = ring[jn, 1] - ay
            wx = px - ax
            wy = py - ay
            ll = dx * dx + dy * dy
            t = 0.0
            if ll > 0.0:
                t = (wx * dx + wy * dy) / ll
                if t < 0.0:
                    t = 0.0
                elif t > 1.0:
                    t = 1.0
            ex = wx - t * dx
            ey = wy - t * dy
            d2 = ex * ex + ey * ey
            if d2 < best:
                best = d2
        out[i] = np.sqrt(best)
    return out
