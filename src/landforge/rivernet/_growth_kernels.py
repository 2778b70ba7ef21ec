"""numba kernels of the river network growth (:mod:`landforge.rivernet.growth`).

One call of :func:`step` commits the children proposed by the previous call (compatibility
tests of rules 3.1/3.2, instantiation, priority adjustment), then selects the next candidate
(paper section 4.2.1) and proposes its children (Table 1): rule, priorities and, for every
child, ``attempts`` trial points at distance ``e`` from the parent. The caller evaluates the
domain and the scalar fields at the trial points between two calls (they are Python
callables). Everything is sequential; random numbers come from a block the caller draws
with its :class:`numpy.random.Generator`.

Spatial queries use two hash grids of square cells (``inv_cell`` = 1 / cell size): nodes
hashed by position and edges hashed by their midpoint (an edge is identified by its child
node). Buckets are linked lists (``head`` per bucket, ``next`` per node); a bucket may hold
items of several cells (hash collisions), which only costs time since every test uses exact
distances.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# ---- integer state slots (``ints``) ----------------------------------------------------
I_N = 0  # number of nodes
I_NCAND = 1  # size of the candidate set X
I_PTR = 2  # next unused random number
I_MAXFILL = 3
I_ATTEMPTS = 4
I_MAXNODES = 5
I_STAMP = 6  # stamp counter for the topological-neighbourhood marks
I_FULL = 7  # 1 once max_nodes was reached
I_MASK = 8  # hash bucket mask (n_buckets - 1)
I_CUR = 9  # candidate proposed by the last call (-1: none)
I_NCH = 10  # number of children proposed
I_RULE = 11  # rule code of the proposal (1, 21, 22, 23)
# statistics
I_R1 = 12
I_R21 = 13
I_R22 = 14
I_R23 = 15
I_SKETCH_EXP = 16  # expansions of sketched (side-branch only) candidates
I_PROPOSED = 17  # children proposed
I_PLACED = 18  # children instantiated (rule 3.1)
I_REJECTED = 19  # children rejected after all attempts (rule 3.2)
I_F_DOMAIN = 20  # failed attempts by first failing test
I_F_EDGE = 21
I_F_SIBLING = 22
I_F_LIPSCHITZ = 23
I_ADJUST = 24  # priority adjustments
I_EXPANSIONS = 25
I_TERMINAL = 26  # candidates that became terminal without a child
N_INTS = 27

# ---- float parameter slots (``fl``) ----------------------------------------------------
F_E = 0
F_SIGMA = 1
F_GROWTH = 2
F_ZETA = 3
F_PC = 4
F_PS = 5
F_LIPR = 6
F_RATIO = 7
F_TURN = 8  # radians
F_BRANCH = 9  # radians
F_INVCELL = 10
F_MAXLEN = 11  # longest edge so far
N_FL = 12


@njit(cache=True)
def _bucket(ix, iy, mask):  # pragma: no cover - numba
    return ((ix * 73856093) ^ (iy * 19349663)) & mask


@njit(cache=True)
def _cell(v, inv_cell):  # pragma: no cover - numba
    return np.int64(np.floor(v * inv_cell))


@njit(cache=True)
def _pt_seg2(px, py, ax, ay, bx, by):  # pragma: no cover - numba
    """Squared distance from point p to segment ab."""
    dx = bx - ax
    dy = by - ay
    ll = dx * dx + dy * dy
    t = 0.0
    if ll > 0.0:
        t = ((px - ax) * dx + (py - ay) * dy) / ll
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    qx = ax + t * dx - px
    qy = ay + t * dy - py
    return qx * qx + qy * qy


@njit(cache=True)
def _orient(ax, ay, bx, by, cx, cy):  # pragma: no cover - numba
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True)
def seg_seg_dist(ax, ay, bx, by, cx, cy, dx, dy):  # pragma: no cover - numba
    """Euclidean distance between segments ab and cd (0 when they cross)."""
    o1 = _orient(ax, ay, bx, by, cx, cy)
    o2 = _orient(ax, ay, bx, by, dx, dy)
    o3 = _orient(cx, cy, dx, dy, ax, ay)
    o4 = _orient(cx, cy, dx, dy, bx, by)
    if ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)) and (
        (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)
    ):
        return 0.0
    d = _pt_seg2(ax, ay, cx, cy, dx, dy)
    d = min(d, _pt_seg2(bx, by, cx, cy, dx, dy))
    d = min(d, _pt_seg2(cx, cy, ax, ay, bx, by))
    d = min(d, _pt_seg2(dx, dy, ax, ay, bx, by))
    return np.sqrt(d)


@njit(cache=True)
def hash_insert(head, nxt, i, x, y, inv_cell, mask):  # pragma: no cover - numba
    """Push item ``i`` at point (x, y) on its bucket's list."""
    b = _bucket(_cell(x, inv_cell), _cell(y, inv_cell), mask)
    nxt[i] = head[b]
    head[b] = i


@njit(cache=True)
def register_node(i, xy, parent, first_child, next_sib, head_n, next_n, head_e, next_e, fl, ints):
    """Register node ``i`` (already written in the arrays) in the hashes and child lists."""
    inv_cell = fl[F_INVCELL]
    mask = ints[I_MASK]
    hash_insert(head_n, next_n, i, xy[i, 0], xy[i, 1], inv_cell, mask)
    first_child[i] = -1
    p = parent[i]
    next_sib[i] = -1
    if p >= 0:
        next_sib[i] = first_child[p]
        first_child[p] = i
        mx = 0.5 * (xy[i, 0] + xy[p, 0])
        my = 0.5 * (xy[i, 1] + xy[p, 1])
        hash_insert(head_e, next_e, i, mx, my, inv_cell, mask)
        dx = xy[i, 0] - xy[p, 0]
        dy = xy[i, 1] - xy[p, 1]
        ln = np.sqrt(dx * dx + dy * dy)
        if ln > fl[F_MAXLEN]:
            fl[F_MAXLEN] = ln


@njit(cache=True)
def _mark_near(q, hmax, parent, first_child, next_sib, stamp, st, work):  # pragma: no cover
    """Stamp every node within ``hmax`` hops of ``q`` in the (undirected) tree."""
    stamp[q] = st
    work[0] = q
    head = 0
    tail = 1
    level_end = 1
    level = 0
    while head < tail and level < hmax:
        while head < level_end:
            u = work[head]
            head += 1
            v = parent[u]
            if v >= 0 and stamp[v] != st:
                stamp[v] = st
                work[tail] = v
                tail += 1
            c = first_child[u]
            while c >= 0:
                if stamp[c] != st:
                    stamp[c] = st
                    work[tail] = c
                    tail += 1
                c = next_sib[c]
        level_end = tail
        level += 1


@njit(cache=True)
def _edges_clear(px, py, q, r, xy, parent, head_e, next_e, stamp, st, fl, mask):  # pragma: no cover
    """True when segment (p, q) is farther than ``r`` from every edge whose end nodes are
    both unstamped (not in the topological neighbourhood of ``q``) and does not touch the
    stamped edges that do not end at ``q``."""
    inv_cell = fl[F_INVCELL]
    qx = xy[q, 0]
    qy = xy[q, 1]
    mx = 0.5 * (px + qx)
    my = 0.5 * (py + qy)
    lx = px - qx
    ly = py - qy
    rad = r + 0.5 * np.sqrt(lx * lx + ly * ly) + 0.5 * fl[F_MAXLEN]
    x0 = _cell(mx - rad, inv_cell)
    x1 = _cell(mx + rad, inv_cell)
    y0 = _cell(my - rad, inv_cell)
    y1 = _cell(my + rad, inv_cell)
    for ix in range(x0, x1 + 1):
        for iy in range(y0, y1 + 1):
            k = head_e[_bucket(ix, iy, mask)]
            while k >= 0:
                pk = parent[k]
                if stamp[k] != st and stamp[pk] != st:
                    d = seg_seg_dist(px, py, qx, qy, xy[k, 0], xy[k, 1], xy[pk, 0], xy[pk, 1])
                    if d <= r:
                        return False
                elif k != q and pk != q:
                    # the river's own neighbourhood: the new edge must still not touch it
                    d = seg_seg_dist(px, py, qx, qy, xy[k, 0], xy[k, 1], xy[pk, 0], xy[pk, 1])
                    if d <= 0.0:
                        return False
                k = next_e[k]
    return True


@njit(cache=True)
def _incident_clear(px, py, q, r, xy, parent, first_child, next_sib):  # pragma: no cover
    """True when p is farther than ``r`` from the far end of every edge incident to ``q``."""
    r2 = r * r
    g = parent[q]
    if g >= 0:
        dx = px - xy[g, 0]
        dy = py - xy[g, 1]
        if dx * dx + dy * dy <= r2:
            return False
    c = first_child[q]
    while c >= 0:
        dx = px - xy[c, 0]
        dy = py - xy[c, 1]
        if dx * dx + dy * dy <= r2:
            return False
        c = next_sib[c]
    return True


@njit(cache=True)
def _lipschitz_ok(px, py, zp, kap, xy, z, head_n, next_n, fl, mask):  # pragma: no cover
    """True when |zp - z_i| < kap * |p - p_i| for every node within the Lipschitz radius."""
    inv_cell = fl[F_INVCELL]
    rad = fl[F_LIPR]
    rad2 = rad * rad
    x0 = _cell(px - rad, inv_cell)
    x1 = _cell(px + rad, inv_cell)
    y0 = _cell(py - rad, inv_cell)
    y1 = _cell(py + rad, inv_cell)
    for ix in range(x0, x1 + 1):
        for iy in range(y0, y1 + 1):
            k = head_n[_bucket(ix, iy, mask)]
            while k >= 0:
                dx = px - xy[k, 0]
                dy = py - xy[k, 1]
                d2 = dx * dx + dy * dy
                if d2 <= rad2 and abs(zp - z[k]) >= kap * np.sqrt(d2):
                    return False
                k = next_n[k]
    return True


@njit(cache=True)
def _cand_add(i, cand, cand_pos, ints):  # pragma: no cover - numba
    k = ints[I_NCAND]
    cand[k] = i
    cand_pos[i] = k
    ints[I_NCAND] = k + 1


@njit(cache=True)
def _cand_remove(i, cand, cand_pos, ints):  # pragma: no cover - numba
    k = cand_pos[i]
    last = ints[I_NCAND] - 1
    j = cand[last]
    cand[k] = j
    cand_pos[j] = k
    cand_pos[i] = -1
    ints[I_NCAND] = last


@njit(cache=True)
def cand_add(i, cand, cand_pos, ints):
    """Insert node ``i`` in the candidate set."""
    _cand_add(i, cand, cand_pos, ints)


@njit(cache=True)
def _commit(
    xy, z, parent, pri, curpri, mode, base, basin, esig, first_child, next_sib,
    head_n, next_n, head_e, next_e, cand, cand_pos, stamp, work,
    ch_pri, pts, valid, slope, kap, fl, ints,
):  # pragma: no cover - numba  # fmt: skip
    c = ints[I_CUR]
    nch = ints[I_NCH]
    att = ints[I_ATTEMPTS]
    mask = ints[I_MASK]
    e = fl[F_E]
    placed = 0
    for j in range(nch):
        s = ch_pri[j]
        r = fl[F_SIGMA] * (1.0 + fl[F_GROWTH] * (s - 1))
        # edges with an end node fewer than r / e hops from the parent are the river's own
        # neighbourhood: no segment test against them (always at distance <= e otherwise)
        hmax = max(0, np.int64(np.ceil(r / e)) - 1)
        ints[I_STAMP] += 1
        st = ints[I_STAMP]
        _mark_near(c, hmax, parent, first_child, next_sib, stamp, st, work)
        dz = e / fl[F_RATIO] ** (s - 1)
        ok = False
        for a in range(att):
            idx = j * att + a
            if not valid[idx]:
                ints[I_F_DOMAIN] += 1
                continue
            px = pts[idx, 0]
            py = pts[idx, 1]
            if not _edges_clear(px, py, c, r, xy, parent, head_e, next_e, stamp, st, fl, mask):
                ints[I_F_EDGE] += 1
                continue
            if not _incident_clear(px, py, c, r, xy, parent, first_child, next_sib):
                ints[I_F_SIBLING] += 1
                continue
            zp = z[c] + slope[idx] * dz
            if not _lipschitz_ok(px, py, zp, kap[idx], xy, z, head_n, next_n, fl, mask):
                ints[I_F_LIPSCHITZ] += 1
                continue
            if ints[I_N] >= ints[I_MAXNODES]:
                ints[I_FULL] = 1
                break
            i = ints[I_N]
            xy[i, 0] = px
            xy[i, 1] = py
            z[i] = zp
            parent[i] = c
            pri[i] = s
            curpri[i] = s
            mode[i] = 0
            ux = px - xy[c, 0]
            uy = py - xy[c, 1]
            un = np.sqrt(ux * ux + uy * uy)
            base[i, 0] = ux / un
            base[i, 1] = uy / un
            basin[i] = basin[c]
            esig[i] = r
            stamp[i] = -1
            ints[I_N] = i + 1
            register_node(
                i, xy, parent, first_child, next_sib, head_n, next_n, head_e, next_e, fl, ints
            )
            _cand_add(i, cand, cand_pos, ints)
            placed += 1
            ok = True
            break
        if ints[I_FULL] == 1:
            break
        if not ok:
            ints[I_REJECTED] += 1
    ints[I_PLACED] += placed
    if placed == 0 and mode[c] == 0 and curpri[c] > 1 and ints[I_FULL] == 0:
        curpri[c] -= 1  # priority adjustment: stays in X one level lower
        ints[I_ADJUST] += 1
    else:
        if placed == 0:
            ints[I_TERMINAL] += 1
        _cand_remove(c, cand, cand_pos, ints)
    ints[I_CUR] = -1
    ints[I_NCH] = 0


@njit(cache=True)
def _select(z, curpri, cand, ints, zeta):  # pragma: no cover - numba
    nc = ints[I_NCAND]
    if nc == 0:
        return -1
    zmin = np.inf
    for k in range(nc):
        v = z[cand[k]]
        if v < zmin:
            zmin = v
    lim = zmin + zeta
    best = -1
    bp = -1
    bz = np.inf
    for k in range(nc):
        i = cand[k]
        zi = z[i]
        if zi <= lim:
            pi = curpri[i]
            if pi > bp or (pi == bp and (zi < bz or (zi == bz and i < best))):
                best = i
                bp = pi
                bz = zi
    return best


@njit(cache=True)
def _propose(c, xy, curpri, mode, base, ch_pri, pts, rnd, fl, ints):  # pragma: no cover
    """Rule choice and trial points of candidate ``c``; rows [0, k) of ``pts`` get the trial
    points and rows [k, 2k) the edge midpoints (k = children * attempts)."""
    n = curpri[c]
    att = ints[I_ATTEMPTS]
    maxfill = ints[I_MAXFILL]
    pc = fl[F_PC]
    ps = fl[F_PS]
    turn = fl[F_TURN]
    branch = fl[F_BRANCH]
    ptr = ints[I_PTR]
    u = rnd[ptr]
    ptr += 1
    nch = 0
    rule = 0
    # kind: 0 continuation (+-turn), 1 junction on side `side`, 2 filling slot, 3 sketch side
    kind0 = 0
    side = 1.0
    if rnd[ptr] < 0.5:
        side = -1.0
    ptr += 1
    if mode[c] == 0:
        if n == 1:
            rule = 1
            nch = 1 + np.int64(rnd[ptr] * maxfill)
            ptr += 1
            if nch > maxfill:
                nch = maxfill
            for j in range(nch):
                ch_pri[j] = 1
            kind0 = 0 if nch == 1 else 2
        elif u < pc:
            rule = 21
            nch = 1
            ch_pri[0] = n
            kind0 = 0
        elif u < pc + ps:
            rule = 22
            nch = 2
            ch_pri[0] = n - 1
            ch_pri[1] = n - 1
            kind0 = 1
        else:
            rule = 23
            nch = 2
            m = 1 + np.int64(rnd[ptr] * (n - 1))
            ptr += 1
            if m > n - 1:
                m = n - 1
            ch_pri[0] = n
            ch_pri[1] = m
            kind0 = 1
    else:
        # sketched node with the sketch as its continuation: side branches only
        ints[I_SKETCH_EXP] += 1
        kind0 = 3
        if u < pc:
            rule = 21
            nch = 0
        elif n == 1:
            rule = 1
            nch = 1
            ch_pri[0] = 1
        elif u < pc + ps:
            rule = 22
            nch = 1
            ch_pri[0] = n - 1
        else:
            rule = 23
            nch = 1
            m = 1 + np.int64(rnd[ptr] * (n - 1))
            ptr += 1
            if m > n - 1:
                m = n - 1
            ch_pri[0] = m
    if rule == 1:
        ints[I_R1] += 1
    elif rule == 21:
        ints[I_R21] += 1
    elif rule == 22:
        ints[I_R22] += 1
    else:
        ints[I_R23] += 1
    bx = base[c, 0]
    by = base[c, 1]
    e = fl[F_E]
    k = nch * att
    spread = branch + turn
    for j in range(nch):
        for a in range(att):
            v = rnd[ptr]
            ptr += 1
            if kind0 == 0:
                th = (2.0 * v - 1.0) * turn
            elif kind0 == 1:
                sg = side if j == 0 else -side
                th = sg * (branch + (v - 0.5) * turn)
            elif kind0 == 2:
                th = -spread + (j + v) * (2.0 * spread / nch)
            else:
                w = rnd[ptr]
                ptr += 1
                sg = 1.0 if w < 0.5 else -1.0
                th = sg * (branch + v * turn)
            ca = np.cos(th)
            sa = np.sin(th)
            dx = ca * bx - sa * by
            dy = sa * bx + ca * by
            idx = j * att + a
            pts[idx, 0] = xy[c, 0] + e * dx
            pts[idx, 1] = xy[c, 1] + e * dy
            pts[k + idx, 0] = xy[c, 0] + 0.5 * e * dx
            pts[k + idx, 1] = xy[c, 1] + 0.5 * e * dy
    ints[I_PTR] = ptr
    ints[I_CUR] = c
    ints[I_NCH] = nch
    ints[I_RULE] = rule
    ints[I_PROPOSED] += nch
    ints[I_EXPANSIONS] += 1


@njit(cache=True)
def step(
    do_commit, xy, z, parent, pri, curpri, mode, base, basin, esig, first_child, next_sib,
    head_n, next_n, head_e, next_e, cand, cand_pos, stamp, work,
    ch_pri, pts, valid, slope, kap, rnd, fl, ints,
):  # fmt: skip
    """Commit the pending proposal (if ``do_commit``), then select and propose the next
    candidate. Returns the selected node, or -1 when X is empty or max_nodes was reached."""
    if do_commit and ints[I_CUR] >= 0:
        _commit(
            xy, z, parent, pri, curpri, mode, base, basin, esig, first_child, next_sib,
            head_n, next_n, head_e, next_e, cand, cand_pos, stamp, work,
            ch_pri, pts, valid, slope, kap, fl, ints,
        )  # fmt: skip
    if ints[I_FULL] == 1 or ints[I_N] >= ints[I_MAXNODES]:
        ints[I_FULL] = 1
        return -1
    c = _select(z, curpri, cand, ints, fl[F_ZETA])
    if c < 0:
        return -1
    _propose(c, xy, curpri, mode, base, ch_pri, pts, rnd, fl, ints)
    return c
