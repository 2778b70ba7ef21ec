"""Numba kernels of flow routing, flats and accumulation (private).

Conventions (see :mod:`landforge.hydrology.routing`): receivers are flat indices, an
outlet is its own receiver; domain-edge, no-data (NaN) and masked outlet cells are
outlets; an interior cell next to a no-data cell drains into it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from landforge.hydrology.directions import DC, DR

_INV_SQRT2 = 1.0 / math.sqrt(2.0)
_KIND_FLAT = np.uint8(1)
_KIND_DRAINED = np.uint8(2)
_KIND_LOW = np.uint8(3)


@njit(cache=True, inline="always")
def _offsets(cols):
    return np.array([1, cols + 1, cols, cols - 1, -1, -cols - 1, -cols, -cols + 1], dtype=np.int64)


@njit(cache=True, parallel=True)
def d8_steepest(z2, outlet, has_outlet, has_nan):
    """Steepest-descent receiver of every cell; -1 where an interior cell has no lower
    neighbour (a flat cell or a pit). Returns ``(rcv, nflat)``."""
    rows, cols = z2.shape
    n = rows * cols
    z = z2.ravel()
    rcv = np.empty(n, dtype=np.int64)
    offs = _offsets(cols)
    counts = np.zeros(rows, dtype=np.int64)
    for r in prange(rows):
        cnt = 0
        for c in range(cols):
            i = r * cols + c
            zi = np.float64(z[i])
            if r == 0 or r == rows - 1 or c == 0 or c == cols - 1 or zi != zi:
                rcv[i] = i
                continue
            if has_outlet and outlet[i]:
                rcv[i] = i
                continue
            best = -1
            if has_nan:
                for k in range(8):
                    zj = z[i + offs[k]]
                    if zj != zj:
                        best = i + offs[k]
                        break
                if best >= 0:
                    rcv[i] = best
                    continue
            bs = 0.0
            for k in range(8):
                j = i + offs[k]
                d = zi - np.float64(z[j])
                if k & 1:
                    d *= _INV_SQRT2
                if d > bs:
                    bs = d
                    best = j
            if best < 0:
                cnt += 1
            rcv[i] = best
        counts[r] = cnt
    return rcv, counts.sum()


@njit(cache=True)
def flat_mask(z2, rcv, nflat):
    """Barnes, Lehman & Mulla (2014) flat resolution on the cells with ``rcv == -1``.

    Returns ``(flats, mask, kind)``: the flat cells, an int32 mask per cell (>= 2 on
    drainable flat cells, 0 elsewhere) and a uint8 kind per cell (1 undrainable flat,
    2 drainable flat, 3 low edge, 0 other).
    """
    rows, cols = z2.shape
    n = rows * cols
    z = z2.ravel()
    offs = _offsets(cols)
    flats = np.empty(nflat, dtype=np.int64)
    kind = np.zeros(n, dtype=np.uint8)
    mask = np.zeros(n, dtype=np.int32)
    nf = 0
    for i in range(n):
        if rcv[i] < 0:
            flats[nf] = i
            kind[i] = _KIND_FLAT
            nf += 1
    if nf == 0:
        return flats, mask, kind
    # low edges: cells with a receiver next to a flat cell of the same height
    queue = np.empty(n if n < 2 * nf + 16 else 2 * nf + 16, dtype=np.int64)
    nlow = 0
    for a in range(nf):
        f = flats[a]
        zf = z[f]
        for k in range(8):
            j = f + offs[k]  # flat cells are interior
            if kind[j] == 0 and z[j] == zf:
                kind[j] = _KIND_LOW
                if nlow >= queue.shape[0]:
                    q2 = np.empty(2 * queue.shape[0], dtype=np.int64)
                    q2[:nlow] = queue[:nlow]
                    queue = q2
                queue[nlow] = j
                nlow += 1
    if nlow == 0:
        return flats, mask, kind
    lows = queue[:nlow].copy()
    if queue.shape[0] < nf + nlow:
        queue = np.empty(nf + nlow, dtype=np.int64)
    # label each drainable flat (equal-height flat and low-edge cells connected to a low edge)
    labels = np.zeros(n, dtype=np.int32)
    nlab = 0
    for a in range(nlow):
        s = lows[a]
        if labels[s] != 0:
            continue
        nlab += 1
        labels[s] = nlab
        zs = z[s]
        queue[0] = s
        qt = 1
        qh = 0
        while qh < qt:
            p = queue[qh]
            qh += 1
            pr = p // cols
            pc = p - pr * cols
            for k in range(8):
                rr = pr + DR[k]
                cc = pc + DC[k]
                if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                    continue
                q = rr * cols + cc
                if labels[q] == 0 and kind[q] != 0 and z[q] == zs:
                    labels[q] = nlab
                    queue[qt] = q
                    qt += 1
    height = np.zeros(nlab + 1, dtype=np.int32)
    # away from higher terrain: BFS from the high edges of drainable flats
    qt = 0
    for a in range(nf):
        f = flats[a]
        if labels[f] == 0:
            continue
        zf = z[f]
        for k in range(8):
            if z[f + offs[k]] > zf:
                mask[f] = 1
                queue[qt] = f
                qt += 1
                break
    qh = 0
    level = 1
    while qh < qt:
        end = qt
        while qh < end:
            p = queue[qh]
            qh += 1
            if level > height[labels[p]]:
                height[labels[p]] = level
            zp = z[p]
            for k in range(8):
                q = p + offs[k]
                if kind[q] == _KIND_FLAT and mask[q] == 0 and z[q] == zp:
                    mask[q] = level + 1
                    queue[qt] = q
                    qt += 1
        level += 1
    # towards lower terrain: BFS from the low edges; combine the two gradients
    for a in range(nlow):
        queue[a] = lows[a]
    qt = nlow
    qh = 0
    level = 1
    while qh < qt:
        end = qt
        while qh < end:
            p = queue[qh]
            qh += 1
            zp = z[p]
            pr = p // cols
            pc = p - pr * cols
            interior = pr > 0 and pr < rows - 1 and pc > 0 and pc < cols - 1
            for k in range(8):
                if interior:
                    q = p + offs[k]
                else:
                    rr = pr + DR[k]
                    cc = pc + DC[k]
                    if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                        continue
                    q = rr * cols + cc
                if kind[q] == _KIND_FLAT and z[q] == zp:
                    kind[q] = _KIND_DRAINED
                    away = mask[q]
                    if away > 0:
                        mask[q] = 2 * level + (height[labels[q]] - away)
                    else:
                        mask[q] = 2 * level
                    queue[qt] = q
                    qt += 1
        level += 1
    for a in range(nf):
        f = flats[a]
        if kind[f] != _KIND_DRAINED:
            mask[f] = 0
    return flats, mask, kind


@njit(cache=True)
def route_flats(z2, rcv, flats, mask, kind):
    """Give every flat cell a receiver: the equal-height neighbour with the lowest mask
    (low edges count as 0); undrainable flat cells become their own receivers."""
    _rows, cols = z2.shape
    z = z2.ravel()
    offs = _offsets(cols)
    for a in range(flats.shape[0]):
        f = flats[a]
        if kind[f] != _KIND_DRAINED:
            rcv[f] = f
            continue
        zf = z[f]
        best = f
        bm = mask[f]
        for k in range(8):
            q = f + offs[k]
            kq = kind[q]
            if (kq in (_KIND_DRAINED, _KIND_LOW)) and z[q] == zf:
                m = mask[q] if kq == _KIND_DRAINED else 0
                if m < bm:
                    bm = m
                    best = q
        rcv[f] = best


@njit(cache=True)
def donor_counts(rcv):
    """Number of donors of every cell; -1 in ``bad`` if a receiver is out of range."""
    n = rcv.shape[0]
    nd = np.zeros(n, dtype=np.int32)
    for i in range(n):
        r = rcv[i]
        if r != i:
            nd[r] += 1
    return nd


@njit(cache=True)
def accumulate_chains(rcv, weights, has_weights, cell_area):
    """Drainage area by following chains of cells whose donors are all done (O(n)).

    Returns ``(acc, done)``; ``done < n`` means the receivers contain a cycle.
    """
    n = rcv.shape[0]
    nd = donor_counts(rcv)
    acc = np.empty(n, dtype=np.float64)
    if has_weights:
        for i in range(n):
            acc[i] = weights[i] * cell_area
    else:
        for i in range(n):
            acc[i] = cell_area
    done = 0
    for i in range(n):
        if nd[i] != 0:
            continue
        nd[i] = -1
        c = i
        while True:
            done += 1
            r = rcv[c]
            if r == c:
                break
            acc[r] += acc[c]
            nd[r] -= 1
            if nd[r] != 0:
                break
            nd[r] = -1
            c = r
    return acc, done


@njit(cache=True)
def stack_order(rcv):
    """Cells ordered receivers before donors (filled from the back). Returns
    ``(order, done)``; ``done < n`` means a cycle."""
    n = rcv.shape[0]
    nd = donor_counts(rcv)
    order = np.empty(n, dtype=np.int64)
    pos = n
    for i in range(n):
        if nd[i] != 0:
            continue
        nd[i] = -1
        c = i
        while True:
            pos -= 1
            order[pos] = c
            r = rcv[c]
            if r == c:
                break
            nd[r] -= 1
            if nd[r] != 0:
                break
            nd[r] = -1
            c = r
    return order, n - pos


@njit(cache=True)
def accumulate_stack(rcv, stack, weights, has_weights, cell_area):
    """Drainage area in reverse stack order."""
    n = rcv.shape[0]
    acc = np.empty(n, dtype=np.float64)
    if has_weights:
        for i in range(n):
            acc[i] = weights[i] * cell_area
    else:
        for i in range(n):
            acc[i] = cell_area
    for a in range(n - 1, -1, -1):
        c = stack[a]
        r = rcv[c]
        if r != c:
            acc[r] += acc[c]
    return acc


# ---- D-infinity ------------------------------------------------------------------------

# facets (Tarboton 1997): e1 cardinal, e2 diagonal, as D8 codes; angle = af * r + ac * pi/2
_F_E1 = np.array([0, 6, 6, 4, 4, 2, 2, 0], dtype=np.int64)
_F_E2 = np.array([7, 7, 5, 5, 3, 3, 1, 1], dtype=np.int64)
_F_AC = np.array([0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0])
_F_AF = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
# D8 code of the neighbour in each compass direction counter-clockwise from east
_CCW = np.array([0, 7, 6, 5, 4, 3, 2, 1], dtype=np.int64)


@njit(cache=True, parallel=True)
def dinf_angles(z2, cell_size):
    """D-infinity flow angle (radians counter-clockwise from east, north = row - 1);
    -1 on edge/no-data cells, cells next to no-data and cells with no downslope facet."""
    rows, cols = z2.shape
    n = rows * cols
    z = z2.ravel()
    out = np.empty(n, dtype=np.float32)
    offs = _offsets(cols)
    quarter = math.pi / 4.0
    for r in prange(rows):
        for c in range(cols):
            i = r * cols + c
            e0 = np.float64(z[i])
            out[i] = -1.0
            if r == 0 or r == rows - 1 or c == 0 or c == cols - 1 or e0 != e0:
                continue
            nan_nb = False
            for k in range(8):
                zk = z[i + offs[k]]
                if zk != zk:
                    nan_nb = True
            if nan_nb:
                continue
            smax = 0.0
            ang = -1.0
            for f in range(8):
                e1 = np.float64(z[i + offs[_F_E1[f]]])
                e2 = np.float64(z[i + offs[_F_E2[f]]])
                s1 = (e0 - e1) / cell_size
                s2 = (e1 - e2) / cell_size
                rr = math.atan2(s2, s1)
                s = math.sqrt(s1 * s1 + s2 * s2)
                if rr < 0.0:
                    rr = 0.0
                    s = s1
                elif rr > quarter:
                    rr = quarter
                    s = (e0 - e2) / (cell_size * math.sqrt(2.0))
                if s > smax:
                    smax = s
                    ang = _F_AF[f] * rr + _F_AC[f] * (math.pi / 2.0)
            if ang >= 2.0 * math.pi:
                ang -= 2.0 * math.pi
            out[i] = ang
    return out


@njit(cache=True)
def _kahn_multi(rows, cols, indeg, acc, z, angles, rcv8, mode, cell_size, exponent):
    """Topological accumulation over a multi-receiver graph (mode 0 D-inf, 1 MFD)."""
    n = rows * cols
    offs = _offsets(cols)
    queue = np.empty(n, dtype=np.int64)
    qt = 0
    for i in range(n):
        if indeg[i] == 0:
            queue[qt] = i
            qt += 1
    qh = 0
    w = np.empty(8, dtype=np.float64)
    while qh < qt:
        c = queue[qh]
        qh += 1
        a = acc[c]
        nr = _receivers_of(c, rows, cols, offs, z, angles, rcv8, mode, cell_size, exponent, w)
        for k in range(8):
            if w[k] > 0.0:
                j = c + offs[k]
                acc[j] += a * w[k]
        if nr < 0:
            j = rcv8[c]
            if j != c:
                acc[j] += a
        # decrement in-degrees of every receiver
        if nr < 0:
            j = rcv8[c]
            if j != c:
                indeg[j] -= 1
                if indeg[j] == 0:
                    queue[qt] = j
                    qt += 1
        else:
            for k in range(8):
                if w[k] > 0.0:
                    j = c + offs[k]
                    indeg[j] -= 1
                    if indeg[j] == 0:
                        queue[qt] = j
                        qt += 1
    return qt


@njit(cache=True, inline="always")
def _receivers_of(c, rows, cols, offs, z, angles, rcv8, mode, cell_size, exponent, w):
    """Fill ``w`` with the flow fractions of cell ``c`` to its 8 neighbours.

    Returns the number of receivers; 0 for an outlet, -1 when the D8 receiver
    (``rcv8[c]``, flats resolved) takes all the flow instead.
    """
    for k in range(8):
        w[k] = 0.0
    if rcv8[c] == c:
        return 0
    r = c // cols
    col = c - r * cols
    if r == 0 or r == rows - 1 or col == 0 or col == cols - 1:
        return 0
    if mode == 0:
        ang = np.float64(angles[c])
        if ang < 0.0:
            return -1
        quarter = math.pi / 4.0
        sector = int(ang / quarter)
        if sector > 7:
            sector = 7
        frac = (ang - sector * quarter) / quarter
        k1 = _CCW[sector]
        k2 = _CCW[(sector + 1) % 8]
        w[k1] += 1.0 - frac
        w[k2] += frac
        cnt = 0
        for k in range(8):
            if w[k] > 0.0:
                cnt += 1
        return cnt
    z0 = np.float64(z[c])
    tot = 0.0
    for k in range(8):
        zk = z[c + offs[k]]
        if zk != zk:
            for q in range(8):
                w[q] = 0.0
            return -1
        d = z0 - np.float64(zk)
        if d > 0.0:
            s = d / (cell_size * (math.sqrt(2.0) if k & 1 else 1.0))
            w[k] = s**exponent
            tot += w[k]
    if tot <= 0.0:
        return -1
    cnt = 0
    for k in range(8):
        if w[k] > 0.0:
            w[k] /= tot
            cnt += 1
    return cnt


@njit(cache=True)
def multi_accumulate(z2, angles, rcv8, mode, cell_size, exponent, weights, has_weights, area):
    """D-inf (mode 0) or MFD (mode 1) accumulation. Returns ``(acc, done)``."""
    rows, cols = z2.shape
    n = rows * cols
    z = z2.ravel()
    offs = _offsets(cols)
    indeg = np.zeros(n, dtype=np.int32)
    w = np.empty(8, dtype=np.float64)
    for c in range(n):
        nr = _receivers_of(c, rows, cols, offs, z, angles, rcv8, mode, cell_size, exponent, w)
        if nr < 0:
            j = rcv8[c]
            if j != c:
                indeg[j] += 1
        else:
            for k in range(8):
                if w[k] > 0.0:
                    indeg[c + offs[k]] += 1
    acc = np.empty(n, dtype=np.float64)
    for i in range(n):
        acc[i] = (weights[i] if has_weights else 1.0) * area
    done = _kahn_multi(rows, cols, indeg, acc, z, angles, rcv8, mode, cell_size, exponent)
    return acc, done
