"""numba loops of :mod:`landforge.core.mesh`: region adjacency and exact cell moments.

numpy's versions (``np.unique`` of edge keys, ``np.add.at``, weighted ``bincount`` over
random gathers) took 0.5 s and 8 s for the adjacency of 100k and 1M regions; one pass
over the sides does it in milliseconds.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def region_csr(triangles_s, halfedges_s, num_regions):  # pragma: no cover - numba
    """CSR adjacency of the regions: every side gives ``begin -> end``, hull sides also
    ``end -> begin``; each row sorted ascending. Returns ``(indptr, indices)``."""
    ns = triangles_s.size
    deg = np.zeros(num_regions + 1, np.int64)
    for s in range(ns):
        a = triangles_s[s]
        deg[a + 1] += 1
        if halfedges_s[s] < 0:
            b = triangles_s[s - s % 3 + (s + 1) % 3]
            deg[b + 1] += 1
    for r in range(num_regions):
        deg[r + 1] += deg[r]
    fill = deg[:-1].copy()
    idx = np.empty(deg[num_regions], np.int32)
    for s in range(ns):
        a = triangles_s[s]
        b = triangles_s[s - s % 3 + (s + 1) % 3]
        idx[fill[a]] = b
        fill[a] += 1
        if halfedges_s[s] < 0:
            idx[fill[b]] = a
            fill[b] += 1
    for r in range(num_regions):  # rows are short (about 6): insertion sort
        lo = deg[r]
        hi = deg[r + 1]
        for i in range(lo + 1, hi):
            v = idx[i]
            j = i - 1
            while j >= lo and idx[j] > v:
                idx[j + 1] = idx[j]
                j -= 1
            idx[j + 1] = v
    return deg.astype(np.int32), idx


@njit(cache=True)
def cell_moments(
    points_r, vertex_t, triangles_s, halfedges_s, num_solid, num_regions
):  # pragma: no cover - numba
    """Area and first moment of every solid region's cell, as the fan of triangles
    (site, vertex across side s, vertex of s) over the sides s starting at the region."""
    area = np.zeros(num_regions)
    mx = np.zeros(num_regions)
    my = np.zeros(num_regions)
    for s in range(triangles_s.size):
        h = halfedges_s[s]
        r = triangles_s[s]
        if h < 0 or r >= num_solid:
            continue
        px = points_r[r, 0]
        py = points_r[r, 1]
        ax = vertex_t[h // 3, 0] - px
        ay = vertex_t[h // 3, 1] - py
        bx = vertex_t[s // 3, 0] - px
        by = vertex_t[s // 3, 1] - py
        cross = ax * by - ay * bx
        area[r] += cross
        mx[r] += px * cross + (ax + bx) * cross / 3.0
        my[r] += py * cross + (ay + by) * cross / 3.0
    moment = np.empty((num_regions, 2))
    for r in range(num_regions):
        area[r] *= 0.5
        moment[r, 0] = 0.5 * mx[r]
        moment[r, 1] = 0.5 * my[r]
    return area, moment
