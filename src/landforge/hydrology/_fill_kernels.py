"""Numba kernels of depression filling (private; see :mod:`landforge.hydrology.fill`)."""

from __future__ import annotations

import numpy as np
from numba import njit

from landforge.hydrology._queues import (
    heap_pop,
    heap_push,
    sortable_bits,
    stack_push,
)
from landforge.hydrology.directions import DC, DR

_LOW32 = np.uint64(0xFFFFFFFF)
_INF32 = np.float32(np.inf)

UNSEEN = np.uint8(0)
QUEUED = np.uint8(1)
DONE = np.uint8(2)
REOPEN = np.uint8(3)  # final, and queued again as a possible spill point


@njit(cache=True, inline="always")
def _step(v, eps):
    w = np.float32(v + eps)
    if w <= v:
        w = np.float32(np.nextafter(v, _INF32))
    return w


@njit(cache=True, inline="always")
def _nb(p, k, r, c, rows, cols, offs, interior):
    """Flat index of neighbour ``k`` of cell ``p`` at ``(r, c)``, or -1 off the grid."""
    if interior:
        return p + offs[k]
    rr = r + DR[k]
    cc = c + DC[k]
    if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
        return -1
    return rr * cols + cc


@njit(cache=True)
def flood(zin, out, bits, outlet, has_outlet, eps):
    """Priority-flood ``out`` (a float32 copy of ``zin``) in place.

    ``zin`` and ``out`` are flat float32 arrays of ``rows * cols`` cells given as 2-D
    views; ``bits`` is ``out`` viewed as uint32. ``outlet`` is a flat uint8 mask (used
    when ``has_outlet``). ``eps`` >= 0 is the epsilon step in metres.

    The flood is the improved Priority-Flood of Barnes et al. (2014) (cells raised in a
    depression go through a plain FIFO instead of the heap) combined with the
    slope-tracing of Zhou et al. (2016): a cell reached from a finalised cell whose
    filled height it does not undercut is final at its own height, and is expanded at
    once (depth first) without touching the heap. A slope cell that, once the sweep of the
    current heap entry is over, still borders an unfinished cell not above it is a
    possible spill point: it is queued again at its own height, and popping it floods
    those cells as any popped cell does. Returns the number of heap pushes (for diagnostics).
    """
    rows, cols = out.shape
    n = rows * cols
    zi = zin.ravel()
    z = out.ravel()
    b = bits.ravel()
    state = np.zeros(n, dtype=np.uint8)
    offs = np.array([1, cols + 1, cols, cols - 1, -1, -cols - 1, -cols, -cols + 1], dtype=np.int64)
    use_eps = eps > 0.0
    epsf = np.float32(eps)

    hk = np.empty(4096, dtype=np.uint64)
    hv = np.empty(4096, dtype=np.int64)
    hs = 0
    counter = np.uint64(0)
    pushes = 0

    nnan = 0
    for i in range(n):
        if zi[i] != zi[i]:
            state[i] = DONE
            nnan += 1
    # seeds: domain edge, outlet mask, neighbours of no-data cells (in index order)
    for i in range(n):
        if state[i] != UNSEEN:
            continue
        r = i // cols
        c = i - r * cols
        seed = r == 0 or r == rows - 1 or c == 0 or c == cols - 1
        if not seed and has_outlet and outlet[i]:
            seed = True
        if not seed and nnan > 0:
            for k in range(8):
                j = i + offs[k]
                if zi[j] != zi[j]:
                    seed = True
                    break
        if seed:
            state[i] = QUEUED
            key = (sortable_bits(b[i]) << np.uint64(32)) | (counter & _LOW32)
            counter += np.uint64(1)
            hk, hv, hs = heap_push(hk, hv, hs, key, i)
            pushes += 1

    # pit FIFO from the front of buf, trace stack from its back: every cell enters one of
    # them at most once per heap entry's sweep, so n slots never overflow; same for defer
    buf = np.empty(n, dtype=np.int64)
    defer = np.empty(n, dtype=np.int64)
    last = n - 1
    ts = 0
    ds = 0

    while hs > 0:
        key, c0, hs = heap_pop(hk, hv, hs)
        if state[c0] == DONE:
            continue  # a seed finalised before its turn
        state[c0] = DONE
        ph = 0
        pt = 0
        buf[0] = c0
        pt = 1
        ds = 0
        while ph < pt:
            p = buf[ph]
            ph += 1
            lvl = z[p]
            v = _step(lvl, epsf) if use_eps else lvl
            pr = p // cols
            pc = p - pr * cols
            interior = pr > 0 and pr < rows - 1 and pc > 0 and pc < cols - 1
            for k in range(8):
                j = _nb(p, k, pr, pc, rows, cols, offs, interior)
                if j < 0:
                    continue
                s = state[j]
                if s >= DONE:
                    continue
                zj = zi[j]
                if zj > lvl:
                    # slope cell: final at its own height; expand depth first
                    z[j] = zj
                    state[j] = DONE
                    buf[last] = j
                    ts = 1
                    while ts > 0:
                        ts -= 1
                        m = buf[last - ts]
                        zm = z[m]
                        mr = m // cols
                        mc = m - mr * cols
                        mint = mr > 0 and mr < rows - 1 and mc > 0 and mc < cols - 1
                        lower = False
                        for q in range(8):
                            t = _nb(m, q, mr, mc, rows, cols, offs, mint)
                            if t < 0:
                                continue
                            if state[t] >= DONE:
                                continue
                            zt = zi[t]
                            if zt > zm or (zt == zm and not use_eps):
                                z[t] = zt
                                state[t] = DONE
                                buf[last - ts] = t
                                ts += 1
                            else:
                                lower = True
                        if lower:
                            defer[ds] = m
                            ds += 1
                else:
                    # in the depression (or on the flat) drained through p: raise to v
                    if s == QUEUED and z[j] <= v:
                        continue
                    z[j] = v
                    state[j] = DONE
                    buf[pt] = j
                    pt += 1
        # slope cells that still border lower unfinished cells may be spill points:
        # queue them at their own height (they are final; popping re-expands them)
        for d in range(ds):
            m = defer[d]
            zm = z[m]
            mr = m // cols
            mc = m - mr * cols
            mint = mr > 0 and mr < rows - 1 and mc > 0 and mc < cols - 1
            for q in range(8):
                t = _nb(m, q, mr, mc, rows, cols, offs, mint)
                if t < 0 or state[t] >= DONE:
                    continue
                if zi[t] <= zm:
                    state[m] = REOPEN
                    key = (sortable_bits(b[m]) << np.uint64(32)) | (counter & _LOW32)
                    counter += np.uint64(1)
                    hk, hv, hs = heap_push(hk, hv, hs, key, m)
                    pushes += 1
                    break
    return pushes


@njit(cache=True)
def label_raised(zin, filled):
    """Label 8-connected components of cells with ``filled > zin``.

    Returns ``(labels, count, pit, depth, area)``: int32 labels (0 = not raised), and per
    label (index ``label - 1``) the flat index of the lowest cell, the depth
    ``max(filled - zin)`` and the number of cells.
    """
    rows, cols = zin.shape
    n = rows * cols
    zi = zin.ravel()
    f = filled.ravel()
    labels = np.zeros(n, dtype=np.int32)
    pits = np.empty(1024, dtype=np.int64)
    depth = np.empty(1024, dtype=np.float64)
    area = np.empty(1024, dtype=np.int64)
    nlab = 0
    stack = np.empty(1024, dtype=np.int64)
    for i in range(n):
        if labels[i] != 0 or not (f[i] > zi[i]):
            continue
        if nlab >= pits.shape[0]:
            pits2 = np.empty(2 * nlab, dtype=np.int64)
            pits2[:nlab] = pits[:nlab]
            pits = pits2
            d2 = np.empty(2 * nlab, dtype=np.float64)
            d2[:nlab] = depth[:nlab]
            depth = d2
            a2 = np.empty(2 * nlab, dtype=np.int64)
            a2[:nlab] = area[:nlab]
            area = a2
        nlab += 1
        lab = nlab
        labels[i] = lab
        stack[0] = i
        ss = 1
        best = i
        dmax = 0.0
        cnt = 0
        while ss > 0:
            ss -= 1
            p = stack[ss]
            cnt += 1
            d = np.float64(f[p]) - np.float64(zi[p])
            if d > dmax:
                dmax = d
            if zi[p] < zi[best] or (zi[p] == zi[best] and p < best):
                best = p
            pr = p // cols
            pc = p - pr * cols
            for k in range(8):
                rr = pr + DR[k]
                cc = pc + DC[k]
                if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                    continue
                q = rr * cols + cc
                if labels[q] == 0 and f[q] > zi[q]:
                    labels[q] = lab
                    stack, ss = stack_push(stack, ss, q)
        pits[lab - 1] = best
        depth[lab - 1] = dmax
        area[lab - 1] = cnt
    return labels.reshape(rows, cols), nlab, pits[:nlab], depth[:nlab], area[:nlab]
