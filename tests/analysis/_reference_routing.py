"""A small, obviously-correct reference router for the analysis tests.

Used only while (or where) ``landforge.hydrology`` routing is unavailable: priority-flood
filling (Barnes et al. 2014, optional +epsilon), steepest-descent D8 receivers, a
receivers-before-donors stack, accumulation and Strahler order. Pure numpy + heapq.
"""

from __future__ import annotations

import heapq

import numpy as np

from landforge.hydrology.directions import DC, DIST, DR


def fill(z, epsilon=0.0):
    z = np.asarray(z, dtype=np.float64)
    rows, cols = z.shape
    out = z.copy()
    done = np.zeros(z.shape, dtype=bool)
    heap = []
    for r in range(rows):
        for c in range(cols):
            edge = r in (0, rows - 1) or c in (0, cols - 1)
            nan_next = False
            if not edge:
                for k in range(8):
                    if not np.isfinite(z[r + DR[k], c + DC[k]]):
                        nan_next = True
            if not np.isfinite(z[r, c]):
                done[r, c] = True
            elif edge or nan_next:
                heapq.heappush(heap, (out[r, c], r, c))
                done[r, c] = True
    while heap:
        h, r, c = heapq.heappop(heap)
        for k in range(8):
            rr, cc = r + DR[k], c + DC[k]
            if 0 <= rr < rows and 0 <= cc < cols and not done[rr, cc]:
                done[rr, cc] = True
                if out[rr, cc] <= h + epsilon:
                    out[rr, cc] = h + epsilon
                heapq.heappush(heap, (out[rr, cc], rr, cc))
    return out


def receivers(z, cell_size=1.0):
    z = np.asarray(z, dtype=np.float64)
    rows, cols = z.shape
    rcv = np.arange(rows * cols, dtype=np.int64)
    for r in range(1, rows - 1):
        for c in range(1, cols - 1):
            if not np.isfinite(z[r, c]):
                continue
            best, bk = 0.0, -1
            for k in range(8):
                zn = z[r + DR[k], c + DC[k]]
                if not np.isfinite(zn):
                    bk = -1
                    break
                s = (z[r, c] - zn) / (DIST[k] * cell_size)
                if s > best:
                    best, bk = s, k
            if bk >= 0:
                rcv[r * cols + c] = (r + DR[bk]) * cols + c + DC[bk]
    return rcv


def stack(rcv):
    n = rcv.size
    donors = [[] for _ in range(n)]
    for i in range(n):
        if rcv[i] != i:
            donors[rcv[i]].append(i)
    out = []
    for i in range(n):
        if rcv[i] == i:
            todo = [i]
            while todo:
                j = todo.pop()
                out.append(j)
                todo.extend(donors[j])
    return np.array(out, dtype=np.int64)


def accumulation(rcv, stk, cell_area=1.0, weights=None):
    a = np.full(rcv.size, cell_area, dtype=np.float64)
    if weights is not None:
        a *= np.asarray(weights, dtype=np.float64).ravel()
    for i in stk[::-1]:
        if rcv[i] != i:
            a[rcv[i]] += a[i]
    return a


def strahler(rcv, stk, channel):
    n = rcv.size
    order = np.zeros(n, dtype=np.int32)
    mx = np.zeros(n, dtype=np.int32)
    cnt = np.zeros(n, dtype=np.int32)
    for i in stk[::-1]:
        if not channel[i]:
            continue
        o = 1 if mx[i] == 0 else mx[i] + (1 if cnt[i] >= 2 else 0)
        order[i] = o
        r = rcv[i]
        if r != i:
            if o > mx[r]:
                mx[r], cnt[r] = o, 1
            elif o == mx[r]:
                cnt[r] += 1
    return order


def reference_route(elevation, *, cell_size):
    """A :class:`landforge.analysis.Routing` made with the reference helpers above."""
    from landforge.analysis import Routing

    z = np.asarray(elevation, dtype=np.float64)
    f0 = fill(z, 0.0)
    relief = float(np.nanmax(z) - np.nanmin(z)) or 1.0
    rcv = receivers(fill(z, 1e-7 * relief), cell_size)
    stk = stack(rcv)
    area = accumulation(rcv, stk, cell_size * cell_size, np.isfinite(z).ravel())
    return Routing(f0, rcv, stk, area)


def hydrology_routing_available():
    try:
        import landforge.hydrology.routing  # noqa: F401
    except ImportError:
        return False
    return True


def patch_routing(monkeypatch):
    """Use the reference router where landforge.hydrology.routing is not there yet."""
    if not hydrology_routing_available():
        import landforge.analysis.report as report

        monkeypatch.setattr(report, "route", reference_route)
