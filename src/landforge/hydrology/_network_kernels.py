"""Numba kernels behind :mod:`landforge.hydrology.network` and :mod:`.vectors`.

Every kernel works on flat arrays: ``rcv`` (int64 flat receivers, ``rcv[i] == i`` for an
outlet) and ``stack`` (int64, every receiver before its donors). All are O(n) and
iterative (no recursion), so they run on 8192² grids.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from landforge.hydrology.directions import DC, DR


@njit(cache=True)
def strahler_kernel(rcv, stack, channel):
    n = rcv.size
    order = np.zeros(n, dtype=np.int32)
    maxin = np.zeros(n, dtype=np.int32)
    count = np.zeros(n, dtype=np.int32)
    for k in range(n - 1, -1, -1):  # donors before receivers
        i = stack[k]
        if not channel[i]:
            continue
        m = maxin[i]
        if m == 0:
            o = 1
        elif count[i] >= 2:
            o = m + 1
        else:
            o = m
        order[i] = o
        r = rcv[i]
        if r != i and channel[r]:
            if o > maxin[r]:
                maxin[r] = o
                count[r] = 1
            elif o == maxin[r]:
                count[r] += 1
    return order


@njit(cache=True)
def shreve_kernel(rcv, stack, channel):
    n = rcv.size
    mag = np.zeros(n, dtype=np.int64)
    for k in range(n - 1, -1, -1):
        i = stack[k]
        if not channel[i]:
            continue
        if mag[i] == 0:
            mag[i] = 1
        r = rcv[i]
        if r != i and channel[r]:
            mag[r] += mag[i]
    return mag


@njit(cache=True)
def basins_kernel(rcv, stack):
    n = rcv.size
    label = np.zeros(n, dtype=np.int32)
    nxt = 0
    for i in range(n):  # outlets labelled by flat index
        if rcv[i] == i:
            nxt += 1
            label[i] = nxt
    for k in range(n):  # receivers before donors
        i = stack[k]
        r = rcv[i]
        if r != i:
            label[i] = label[r]
    return label


@njit(cache=True)
def watershed_kernel(rcv, stack, cell):
    n = rcv.size
    inside = np.zeros(n, dtype=np.bool_)
    inside[cell] = True
    for k in range(n):
        i = stack[k]
        r = rcv[i]
        if r != i and inside[r]:
            inside[i] = True
    return inside


@njit(cache=True)
def spill_kernel(labels, original, n_lakes):
    """Lowest non-lake cell 8-adjacent to each lake: (flat index or -1, height)."""
    rows, cols = labels.shape
    best_h = np.full(n_lakes + 1, np.inf)
    best_i = np.full(n_lakes + 1, -1, dtype=np.int64)
    for r in range(rows):
        for c in range(cols):
            if labels[r, c] != 0:
                continue
            h = original[r, c]
            if not np.isfinite(h):
                continue
            idx = r * cols + c
            for k in range(8):
                rr = r + DR[k]
                cc = c + DC[k]
                if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                    continue
                lab = labels[rr, cc]
                if lab == 0:
                    continue
                if h < best_h[lab] or (h == best_h[lab] and idx < best_i[lab]):
                    best_h[lab] = h
                    best_i[lab] = idx
    return best_i[1:], best_h[1:]


@njit(cache=True)
def monotone_beds(rcv, stack, channel, bed):
    """Lower each channel receiver to at most the bed of every channel donor, in place."""
    n = rcv.size
    for k in range(n - 1, -1, -1):  # donors before receivers
        i = stack[k]
        if not channel[i]:
            continue
        r = rcv[i]
        if r != i and channel[r] and bed[r] > bed[i]:
            bed[r] = bed[i]


@njit(cache=True)
def carve_kernel(elev, channel, bed, depth, half_width, cell_size):
    """Channel cells become ``bed``; other cells within a channel cell's half-width are
    lowered to ``bed + depth * smoothstep(d / half_width)`` (never raised)."""
    rows, cols = elev.shape
    out = elev.copy()
    for r in range(rows):
        for c in range(cols):
            i = r * cols + c
            if not channel[i] or not np.isfinite(elev[r, c]):
                continue
            b = bed[i]
            if b < out[r, c]:
                out[r, c] = b
            h = half_width[i]
            if not h > 0.0:
                continue
            rad = int(np.ceil(h / cell_size))
            d0 = depth[i]
            for dr in range(-rad, rad + 1):
                rr = r + dr
                if rr < 0 or rr >= rows:
                    continue
                for dc in range(-rad, rad + 1):
                    cc = c + dc
                    if cc < 0 or cc >= cols or (dr == 0 and dc == 0):
                        continue
                    if channel[rr * cols + cc]:
                        continue
                    dist = cell_size * np.sqrt(dr * dr + dc * dc)
                    if dist >= h:
                        continue
                    t = dist / h
                    target = b + d0 * t * t * (3.0 - 2.0 * t)
                    if target < out[rr, cc]:
                        out[rr, cc] = target
    return out


@njit(cache=True)
def links_kernel(rcv, channel):
    """Channel links broken at junctions.

    Returns ``(cells, offsets)``: link ``k`` is ``cells[offsets[k]:offsets[k + 1]]``,
    from upstream to downstream. A link starts at a source (no channel donor) or at a
    junction (two or more channel donors) that has a channel receiver, and ends at the
    next junction (included), at an outlet, or where the channel stops. Links are in
    order of their first cell's flat index.
    """
    n = rcv.size
    ndon = np.zeros(n, dtype=np.int32)
    nchan = 0
    for i in range(n):
        if channel[i]:
            nchan += 1
            r = rcv[i]
            if r != i and channel[r]:
                ndon[r] += 1
    cells = np.empty(2 * nchan + 1, dtype=np.int64)
    offsets = np.empty(nchan + 2, dtype=np.int64)
    nl = 0
    pos = 0
    offsets[0] = 0
    for i in range(n):
        if not channel[i]:
            continue
        r = rcv[i]
        if ndon[i] == 1 or (ndon[i] >= 2 and (r == i or not channel[r])):
            continue
        cells[pos] = i
        pos += 1
        cur = i
        steps = 0
        while steps < n:
            steps += 1
            r = rcv[cur]
            if r == cur or not channel[r]:
                break
            cells[pos] = r
            pos += 1
            if ndon[r] >= 2:
                break
            cur = r
        nl += 1
        offsets[nl] = pos
    return cells[:pos].copy(), offsets[: nl + 1].copy()
