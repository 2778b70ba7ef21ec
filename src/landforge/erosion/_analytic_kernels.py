"""Numba kernels of :mod:`landforge.erosion.analytic` (private).

The fluvial solution of one pass walks the receiver forest depth first from every
root, keeping the current root-to-node path (its nodes and travel times) in arrays
indexed by depth, and a segment tree over depth of the initial heights on that path,
so that each node's window minimum is one O(log depth) query.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

_SQRT2 = math.sqrt(2.0)


@njit(cache=True)
def dfs_travel_times(rcv, area, k_a, k_s, has_k, m, cs, cols, order, depth, tau):
    """Preorder of the receiver forest (LIFO, roots in index order), each node's depth
    and its travel time from its root ``tau = sum L / (K A^m)`` along the path.

    Returns the number of nodes placed (``n`` for a forest) and the largest depth."""
    n = rcv.size
    # donors in CSR form
    count = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        r = rcv[i]
        if r != i:
            count[r + 1] += 1
    for i in range(n):
        count[i + 1] += count[i]
    fill = count[:-1].copy()
    donors = np.empty(max(1, count[n]), dtype=np.int64)
    for i in range(n):
        r = rcv[i]
        if r != i:
            donors[fill[r]] = i
            fill[r] += 1
    stack = np.empty(n, dtype=np.int64)
    placed = 0
    maxd = 0
    for root in range(n):
        if rcv[root] != root:
            continue
        top = 0
        stack[0] = root
        depth[root] = 0
        tau[root] = 0.0
        while top >= 0:
            x = stack[top]
            top -= 1
            order[placed] = x
            placed += 1
            dx = depth[x]
            if dx > maxd:
                maxd = dx
            for q in range(count[x], count[x + 1]):
                d = donors[q]
                depth[d] = dx + 1
                kk = k_a[d] if has_k else k_s
                dr = abs(d // cols - x // cols)
                dc = abs(d % cols - x % cols)
                length = cs * _SQRT2 if (dr + dc) == 2 else cs
                rate = kk * area[d] ** m
                if rate > 0.0 and tau[x] < math.inf:
                    tau[d] = tau[x] + length / rate
                else:
                    tau[d] = math.inf
                top += 1
                stack[top] = d
    return placed, maxd


@njit(cache=True)
def _seg_set(seg, p, i, v):
    j = i + p
    seg[j] = v
    j >>= 1
    while j >= 1:
        a = seg[2 * j]
        b = seg[2 * j + 1]
        seg[j] = a if a < b else b
        j >>= 1


@njit(cache=True)
def _seg_min(seg, p, lo, hi):
    """Minimum of leaves lo..hi inclusive."""
    res = math.inf
    lo += p
    hi += p + 1
    while lo < hi:
        if lo & 1:
            if seg[lo] < res:
                res = seg[lo]
            lo += 1
        if hi & 1:
            hi -= 1
            if seg[hi] < res:
                res = seg[hi]
        lo >>= 1
        hi >>= 1
    return res


@njit(cache=True)
def solve_n1(z0, rcv, base, order, depth, tau, maxd, u, t, z):
    """The n = 1 stream-power solution on a fixed receiver forest (see the module
    docstring of :mod:`landforge.erosion.analytic`), written to ``z``."""
    n = z0.size
    p = 1
    while p < maxd + 1:
        p *= 2
    seg = np.full(2 * p, math.inf)
    path = np.empty(maxd + 1, dtype=np.int64)
    ptau = np.empty(maxd + 1)
    ut = u * t
    zroot = 0.0
    root_base = True
    for q in range(n):
        x = order[q]
        d = depth[x]
        path[d] = x
        ptau[d] = tau[x]
        _seg_set(seg, p, d, z0[x])
        if d == 0:
            zroot = z0[x]
            root_base = base[x] != 0
            z[x] = z0[x] if root_base else z0[x] + ut
            continue
        tx = tau[x]
        if tx == math.inf:
            z[x] = z0[x] + ut
            continue
        s = tx - t
        if s <= 0.0:
            w = _seg_min(seg, p, 0, d) + ut
            b = zroot + (u * tx if root_base else ut)
            z[x] = b if b < w else w
        else:
            # largest j with ptau[j] <= s (ptau strictly increasing, ptau[d] > s)
            lo = 0
            hi = d
            while hi - lo > 1:
                mid = (lo + hi) >> 1
                if ptau[mid] <= s:
                    lo = mid
                else:
                    hi = mid
            a = z0[path[lo]]
            b2 = z0[path[lo + 1]]
            f = (s - ptau[lo]) / (ptau[lo + 1] - ptau[lo])
            v = a + f * (b2 - a)
            w = _seg_min(seg, p, lo + 1, d)
            if v < w:
                w = v
            z[x] = w + ut
    return 0


@njit(cache=True)
def talus_clamp(z, base, rows, cols, cs, sc, max_sweeps):
    """Lower every cell to at most ``min over neighbours (z_nb + sc * distance)`` (a
    chamfer distance transform over the 8 neighbours, forward and backward raster
    sweeps until nothing changes), so no slope between neighbours exceeds ``sc``.
    Only lowers; base cells are fixed. Returns the sweeps run."""
    h1 = sc * cs
    h2 = sc * cs * _SQRT2
    sweeps = 0
    for _ in range(max_sweeps):
        changed = False
        sweeps += 1
        for r in range(rows):
            for c in range(cols):
                i = r * cols + c
                if base[i]:
                    continue
                best = z[i]
                for dr in range(-1, 2):
                    rr = r + dr
                    if rr < 0 or rr >= rows:
                        continue
                    for dc in range(-1, 2):
                        cc = c + dc
                        if (dr == 0 and dc == 0) or cc < 0 or cc >= cols:
                            continue
                        h = h2 if dr != 0 and dc != 0 else h1
                        v = z[rr * cols + cc] + h
                        if v < best:
                            best = v
                if best < z[i]:
                    z[i] = best
                    changed = True
        for r in range(rows - 1, -1, -1):
            for c in range(cols - 1, -1, -1):
                i = r * cols + c
                if base[i]:
                    continue
                best = z[i]
                for dr in range(-1, 2):
                    rr = r + dr
                    if rr < 0 or rr >= rows:
                        continue
                    for dc in range(-1, 2):
                        cc = c + dc
                        if (dr == 0 and dc == 0) or cc < 0 or cc >= cols:
                            continue
                        h = h2 if dr != 0 and dc != 0 else h1
                        v = z[rr * cols + cc] + h
                        if v < best:
                            best = v
                if best < z[i]:
                    z[i] = best
                    changed = True
        if not changed:
            break
    return sweeps


@njit(cache=True, parallel=True)
def same(a, b):
    """Number of entries where two int arrays differ."""
    n = a.size
    c = 0
    for i in prange(n):
        if a[i] != b[i]:
            c += 1
    return c
