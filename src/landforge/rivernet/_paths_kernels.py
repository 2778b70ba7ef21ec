"""numba kernels of :mod:`landforge.rivernet.paths`: path refinement, arc lengths, knot
interpolation of elevations and flows, and the segment crossing check."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

MODE_STRAIGHT = 0
MODE_STEPS = 1
MODE_WIND = 2
MODE_MEANDER = 3


@njit(cache=True)
def _smooth(t):  # pragma: no cover - numba
    if t <= 0.0:
        return 0.0
    if t >= 1.0:
        return 1.0
    return t * t * (3.0 - 2.0 * t)


@njit(cache=True)
def refine_middle(x0, y0, x1, y1, m, mode, omega, lam, arc, acap, normals, phases, out, o):
    """Write ``m + 1`` vertices from ``(x0, y0)`` to ``(x1, y1)`` into ``out[o:o + m + 1]``.

    The direction angle along the arc is a smooth random process of ``mode`` (steps,
    winding or sine-generated meander) of amplitude ``omega`` and wavelength ``lam``,
    tapered to zero at both ends; the integrated curve is mapped onto the chord by a
    similarity, and its angle is scaled down until its lateral excursion is below
    ``acap``. ``normals`` holds ``m`` standard normals, ``phases`` four uniforms.
    """
    dx = x1 - x0
    dy = y1 - y0
    chord = math.hypot(dx, dy)
    if chord <= 0.0:
        for i in range(m + 1):
            out[o + i, 0] = x0
            out[o + i, 1] = y0
        return
    ux = dx / chord
    uy = dy / chord
    if mode == MODE_STRAIGHT or omega <= 0.0 or m < 3:
        for i in range(m + 1):
            t = i / m
            out[o + i, 0] = x0 + dx * t
            out[o + i, 1] = y0 + dy * t
        out[o + m, 0] = x1
        out[o + m, 1] = y1
        return
    h = arc / m
    taper = min(0.35 * lam, arc / 3.0)
    theta = np.empty(m)
    tp = 2.0 * math.pi
    p0 = tp * phases[0]
    p1 = tp * phases[1]
    p2 = tp * phases[2]
    flip = 1.0 if phases[3] < 0.5 else -1.0
    for k in range(m):
        s = (k + 0.5) * h
        env = _smooth(min(s, arc - s) / taper)
        if mode == MODE_STEPS:
            g = normals[k]
            if g > 2.5:
                g = 2.5
            elif g < -2.5:
                g = -2.5
            theta[k] = omega * env * g
        elif mode == MODE_WIND:
            v = (
                math.sin(tp * s / lam + p0)
                + 0.6 * math.sin(tp * s / (1.7 * lam) + p1)
                + 0.4 * math.sin(tp * s / (2.9 * lam) + p2)
            )
            theta[k] = omega * env * v * 1.1471  # unit rms: sqrt(2 / (1 + 0.36 + 0.16))
        else:
            ph = (
                tp * s / lam
                + 0.3 * (p0 - math.pi) / math.pi
                + 0.35 * math.sin(tp * s / (3.3 * lam) + p1)
            )
            theta[k] = flip * omega * env * math.cos(ph)
    px = np.empty(m + 1)
    py = np.empty(m + 1)
    scale = 1.0
    ca = 1.0
    sa = 0.0
    f = 1.0
    for _it in range(8):
        px[0] = 0.0
        py[0] = 0.0
        for k in range(m):
            a = scale * theta[k]
            px[k + 1] = px[k] + h * math.cos(a)
            py[k + 1] = py[k] + h * math.sin(a)
        ex = px[m]
        ey = py[m]
        el = math.hypot(ex, ey)
        if el < 0.25 * arc:
            scale *= 0.5
            continue
        ca = ex / el
        sa = ey / el
        f = chord / el
        ymax = 0.0
        for k in range(m + 1):
            yl = f * (-sa * px[k] + ca * py[k])
            if abs(yl) > ymax:
                ymax = abs(yl)
        if ymax <= acap:
            break
        scale *= 0.92 * acap / ymax
    # map local (px, py) -> chord frame (xl, yl) -> world
    for k in range(m + 1):
        xl = f * (ca * px[k] + sa * py[k])
        yl = f * (-sa * px[k] + ca * py[k])
        out[o + k, 0] = x0 + ux * xl - uy * yl
        out[o + k, 1] = y0 + uy * xl + ux * yl
    out[o, 0] = x0
    out[o, 1] = y0
    out[o + m, 0] = x1
    out[o + m, 1] = y1


@njit(cache=True, parallel=True)
def fill_pairs(anchors, pair_a, pair_v, pair_m, pair_mode, pair_par, normals, nrm_off, phases, out):
    """Vertices of every anchor pair ``anchors[pair_a[j]] -> anchors[pair_a[j] + 1]``: ``pair_m[j]``
    sub-segments written from vertex ``pair_v[j]`` (straight, or refined by
    :func:`refine_middle` with ``pair_par[j] = (omega, lam, arc, acap)``)."""
    for j in prange(pair_a.size):
        a = pair_a[j]
        refine_middle(
            anchors[a, 0], anchors[a, 1], anchors[a + 1, 0], anchors[a + 1, 1],
            pair_m[j], pair_mode[j], pair_par[j, 0], pair_par[j, 1], pair_par[j, 2],
            pair_par[j, 3], normals[nrm_off[j]:nrm_off[j] + pair_m[j]], phases[j], out,
            pair_v[j],
        )  # fmt: skip


@njit(cache=True)
def arclength(xy, indptr):
    """Cumulative arc length of every vertex along its polyline (0 at each start)."""
    s = np.zeros(xy.shape[0])
    for k in range(indptr.size - 1):
        for i in range(indptr[k] + 1, indptr[k + 1]):
            s[i] = s[i - 1] + math.hypot(xy[i, 0] - xy[i - 1, 0], xy[i, 1] - xy[i - 1, 1])
    return s


@njit(cache=True)
def fill_z(s, indptr, order, kptr, kv, kval, kref, kcap, z):
    """Elevations of the polylines, processed in ``order``.

    Polyline ``k``'s knots are ``kptr[k]:kptr[k + 1]`` (vertex ``kv``, sorted along the
    polyline; the first and last are its end vertices). A knot's value is ``kval`` or,
    where ``kref >= 0``, ``z[kref]`` (a vertex of a polyline processed before); inner
    knots with ``kcap`` set take ``min(linear, kval)``. Values are then made strictly
    decreasing and interpolated by arc length.
    """
    for q in range(order.size):
        k = order[q]
        a = kptr[k]
        b = kptr[k + 1]
        vals = np.empty(b - a)
        for j in range(a, b):
            vals[j - a] = z[kref[j]] if kref[j] >= 0 else kval[j]
        z0 = vals[0]
        z1 = vals[b - a - 1]
        s0 = s[kv[a]]
        s1 = s[kv[b - 1]]
        span = max(s1 - s0, 1e-12)
        for j in range(a + 1, b - 1):
            if kcap[j]:
                lin = z0 + (z1 - z0) * (s[kv[j]] - s0) / span
                vals[j - a] = min(lin, kval[j])
        for j in range(1, b - a - 1):
            lim = z1 + 0.999 * (vals[j - 1] - z1)
            if vals[j] > lim:
                vals[j] = lim
            if vals[j] <= z1:
                vals[j] = z1 + 0.5 * (vals[j - 1] - z1)
        for j in range(a, b - 1):
            va = kv[j]
            vb = kv[j + 1]
            za = vals[j - a]
            zb = vals[j + 1 - a]
            d = max(s[vb] - s[va], 1e-12)
            for i in range(va + 1, vb):
                z[i] = za + (zb - za) * (s[i] - s[va]) / d
            z[va] = za
            z[vb] = zb


@njit(cache=True)
def fill_flow(s, indptr, f0, df, jptr, jv, jamt, out):
    """Flow at every vertex: ``f0 + df * s / S`` plus the jumps at or before the vertex."""
    for k in range(indptr.size - 1):
        a = indptr[k]
        b = indptr[k + 1]
        tot = max(s[b - 1], 1e-12)
        acc = 0.0
        j = jptr[k]
        for i in range(a, b):
            while j < jptr[k + 1] and jv[j] <= i:
                acc += jamt[j]
                j += 1
            out[i] = f0[k] + df[k] * s[i] / tot + acc


@njit(cache=True)
def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True)
def _seg_hit(ax, ay, bx, by, cx, cy, dx, dy):
    """Whether closed segments ab and cd meet somewhere other than at a shared end point."""
    shared = (
        (ax == cx and ay == cy)
        or (ax == dx and ay == dy)
        or (bx == cx and by == cy)
        or (bx == dx and by == dy)
    )
    if max(ax, bx) < min(cx, dx) or max(cx, dx) < min(ax, bx):
        return False
    if max(ay, by) < min(cy, dy) or max(cy, dy) < min(ay, by):
        return False
    d1 = _orient(cx, cy, dx, dy, ax, ay)
    d2 = _orient(cx, cy, dx, dy, bx, by)
    d3 = _orient(ax, ay, bx, by, cx, cy)
    d4 = _orient(ax, ay, bx, by, dx, dy)
    if shared:
        # touching at the shared end point is allowed; collinear overlap is not
        if d1 == 0.0 and d2 == 0.0:
            # collinear: overlap beyond a single point?
            if abs(bx - ax) >= abs(by - ay):
                lo1, hi1 = min(ax, bx), max(ax, bx)
                lo2, hi2 = min(cx, dx), max(cx, dx)
            else:
                lo1, hi1 = min(ay, by), max(ay, by)
                lo2, hi2 = min(cy, dy), max(cy, dy)
            return min(hi1, hi2) > max(lo1, lo2)
        return False
    if ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)) and (
        (d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)
    ):
        return True
    eps = 0.0
    if d1 == eps and min(cx, dx) <= ax <= max(cx, dx) and min(cy, dy) <= ay <= max(cy, dy):
        return True
    if d2 == eps and min(cx, dx) <= bx <= max(cx, dx) and min(cy, dy) <= by <= max(cy, dy):
        return True
    if d3 == eps and min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by):
        return True
    return d4 == eps and min(ax, bx) <= dx <= max(ax, bx) and min(ay, by) <= dy <= max(ay, by)


@njit(cache=True)
def crossings(xy, indptr, group, cell):
    """Flag every polyline one of whose segments meets a segment of a polyline of another
    ``group`` (other than at a shared end point); segments are bucketed in a grid of
    ``cell`` metres. Returns a bool per polyline."""
    npl = indptr.size - 1
    nseg = xy.shape[0] - npl
    sa = np.empty(nseg, dtype=np.int64)
    sp = np.empty(nseg, dtype=np.int64)
    q = 0
    for k in range(npl):
        for i in range(indptr[k], indptr[k + 1] - 1):
            sa[q] = i
            sp[q] = k
            q += 1
    nseg = q
    flag = np.zeros(npl, dtype=np.bool_)
    if nseg == 0:
        return flag
    xmin = xy[:, 0].min()
    ymin = xy[:, 1].min()
    nx = int((xy[:, 0].max() - xmin) / cell) + 1
    ny = int((xy[:, 1].max() - ymin) / cell) + 1
    # count entries per cell
    cnt = np.zeros(nx * ny + 1, dtype=np.int64)
    for q in range(nseg):
        i = sa[q]
        i0 = int((min(xy[i, 0], xy[i + 1, 0]) - xmin) / cell)
        i1 = int((max(xy[i, 0], xy[i + 1, 0]) - xmin) / cell)
        j0 = int((min(xy[i, 1], xy[i + 1, 1]) - ymin) / cell)
        j1 = int((max(xy[i, 1], xy[i + 1, 1]) - ymin) / cell)
        for ii in range(i0, i1 + 1):
            for jj in range(j0, j1 + 1):
                cnt[ii * ny + jj + 1] += 1
    for c in range(nx * ny):
        cnt[c + 1] += cnt[c]
    fillp = cnt[:-1].copy()
    members = np.empty(cnt[-1], dtype=np.int64)
    for q in range(nseg):
        i = sa[q]
        i0 = int((min(xy[i, 0], xy[i + 1, 0]) - xmin) / cell)
        i1 = int((max(xy[i, 0], xy[i + 1, 0]) - xmin) / cell)
        j0 = int((min(xy[i, 1], xy[i + 1, 1]) - ymin) / cell)
        j1 = int((max(xy[i, 1], xy[i + 1, 1]) - ymin) / cell)
        for ii in range(i0, i1 + 1):
            for jj in range(j0, j1 + 1):
                c = ii * ny + jj
                members[fillp[c]] = q
                fillp[c] += 1
    for c in range(nx * ny):
        for u in range(cnt[c], cnt[c + 1]):
            qa = members[u]
            ka = sp[qa]
            ga = group[ka]
            ia = sa[qa]
            for w in range(u + 1, cnt[c + 1]):
                qb = members[w]
                kb = sp[qb]
                if group[kb] == ga:
                    continue
                if flag[ka] and flag[kb]:
                    continue
                ib = sa[qb]
                if _seg_hit(
                    xy[ia, 0], xy[ia, 1], xy[ia + 1, 0], xy[ia + 1, 1],
                    xy[ib, 0], xy[ib, 1], xy[ib + 1, 0], xy[ib + 1, 1],
                ):  # fmt: skip
                    flag[ka] = True
                    flag[kb] = True
    return flag
