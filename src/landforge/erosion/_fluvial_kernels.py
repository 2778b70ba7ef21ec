"""Numba kernels of the stream-power fluvial solver (private).

Arrays are flat (``row * cols + col``) float64 state unless noted; ``base`` is a
uint8 mask of base-level cells (never uplifted, eroded or diffused).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def base_mask(z, fixed, use_sea, sea_level, rows, cols, base):
    """Write ``base``: domain edge, ``fixed`` cells and (``use_sea``) cells at or below
    ``sea_level``. Returns nothing."""
    for r in prange(rows):
        b = r * cols
        edge_row = r == 0 or r == rows - 1
        for c in range(cols):
            i = b + c
            v = fixed[i]
            if edge_row or c == 0 or c == cols - 1 or (use_sea and z[i] <= sea_level):
                v = 1
            base[i] = v


@njit(cache=True)
def count_pits(rcv, base):
    """Number of non-base cells that are their own receiver (undrained pits)."""
    k = 0
    for i in range(rcv.size):
        if rcv[i] == i and not base[i]:
            k += 1
    return k


@njit(cache=True)
def any_raised(filled, z):
    """True if some cell of ``filled`` (float32) is above ``z`` rounded to float32."""
    found = False
    for i in range(z.size):
        if filled[i] > np.float32(z[i]):
            found = True
            break
    return found


@njit(cache=True, parallel=True)
def spl_factor(area, rcv, kk, k_scalar, has_k, m, n, dt, cs, cols, fac):
    """``fac = K dt A^m / L^n`` per cell (L: distance to the receiver)."""
    diag = cs * math.sqrt(2.0)
    ln_cs = cs**n
    ln_dg = diag**n
    for i in prange(area.size):
        d = i - rcv[i]
        ln = ln_cs if (d == 1 or d == -1 or d == cols or d == -cols) else ln_dg
        kv = kk[i] if has_k else k_scalar
        fac[i] = kv * dt * area[i] ** m / ln


@njit(cache=True)
def stream_power(z, rcv, stack, fac, base, u, u_scalar, has_u, dt, raised, n, tol):
    """Uplift plus implicit stream power (Braun & Willett 2013), in place on ``z``.

    Visits the stack receivers first, so each receiver already holds its new height:
    ``z_i = (z_i + U dt + F z_r) / (1 + F)`` for ``n == 1``; otherwise Newton
    iterations on ``h + F h^n = h0`` (``h = z_i - z_r``), safeguarded to stay in
    ``(0, h0]``. A cell not above its receiver's new height (a depression floor) is
    only uplifted. Base cells are left as they are. Returns the largest number of
    Newton iterations used.
    """
    maxit = 0
    lin = n == 1.0
    for j in range(stack.size):
        i = stack[j]
        if base[i]:
            continue
        dz = (u[i] if has_u else u_scalar) * dt
        raised[i] += dz
        zi = z[i] + dz
        rr = rcv[i]
        zr = z[rr]
        h0 = zi - zr
        f = fac[i]
        if rr == i or h0 <= 0.0 or f <= 0.0:
            z[i] = zi
            continue
        if lin:
            z[i] = (zi + f * zr) / (1.0 + f)
            continue
        h = h0
        it = 0
        while it < 100:
            it += 1
            hn1 = h ** (n - 1.0)
            g = h + f * hn1 * h - h0
            dg = 1.0 + n * f * hn1
            hnew = h - g / dg
            if hnew <= 0.0:
                hnew = 0.5 * h
            elif hnew > h0:
                hnew = h0
            if abs(hnew - h) <= tol * h0:
                h = hnew
                break
            h = hnew
        if it > maxit:
            maxit = it
        z[i] = zr + h
    return maxit


@njit(cache=True, parallel=True)
def _sweep_rows(z, base, rows, cols, g):
    """Solve ``(1 - g dxx) z' = z`` along every row (Thomas), base cells fixed."""
    b1 = 1.0 + 2.0 * g
    for r in prange(1, rows - 1):
        o = r * cols
        cp = np.empty(cols)
        dp = np.empty(cols)
        cp[0] = 0.0
        dp[0] = z[o]
        for c in range(1, cols):
            i = o + c
            if base[i]:
                cp[c] = 0.0
                dp[c] = z[i]
            else:
                den = b1 + g * cp[c - 1]
                cp[c] = -g / den
                dp[c] = (z[i] + g * dp[c - 1]) / den
        x = dp[cols - 1]
        z[o + cols - 1] = x
        for c in range(cols - 2, -1, -1):
            x = dp[c] - cp[c] * x
            z[o + c] = x


@njit(cache=True, parallel=True)
def _sweep_cols(z, base, rows, cols, g, cp, dp):
    """Solve ``(1 - g dyy) z' = z`` along every column, in column blocks (row-major
    access); ``cp``/``dp`` are scratch of ``z``'s size."""
    b1 = 1.0 + 2.0 * g
    width = 64
    nblk = (cols + width - 1) // width
    for blk in prange(nblk):
        c0 = blk * width
        c1 = min(cols, c0 + width)
        for c in range(c0, c1):
            cp[c] = 0.0
            dp[c] = z[c]
        for r in range(1, rows):
            o = r * cols
            for c in range(c0, c1):
                i = o + c
                if base[i]:
                    cp[i] = 0.0
                    dp[i] = z[i]
                else:
                    den = b1 + g * cp[i - cols]
                    cp[i] = -g / den
                    dp[i] = (z[i] + g * dp[i - cols]) / den
        o = (rows - 1) * cols
        for c in range(c0, c1):
            z[o + c] = dp[o + c]
        for r in range(rows - 2, -1, -1):
            o = r * cols
            for c in range(c0, c1):
                i = o + c
                z[i] = dp[i] - cp[i] * z[i + cols]


@njit(cache=True)
def diffuse_implicit(z, base, rows, cols, g, cp, dp):
    """One time step of linear diffusion, in place: backward Euler split by direction,
    ``(1 - g dxx)(1 - g dyy) z' = z`` with ``g = D dt / dx^2`` (first order in time,
    unconditionally stable and monotone: no new extrema along a sweep). Base cells
    (the domain edge must be among them) are fixed."""
    _sweep_rows(z, base, rows, cols, g)
    _sweep_cols(z, base, rows, cols, g, cp, dp)


@njit(cache=True, parallel=True)
def finish(z, z0, raised, out, ero, dep, n):
    """Float32 result plus net erosion/deposition relative to input + uplift."""
    for i in prange(n):
        out[i] = np.float32(z[i])
        d = z[i] - (z0[i] + raised[i])
        if d < 0.0:
            ero[i] = np.float32(-d)
            dep[i] = 0.0
        else:
            ero[i] = 0.0
            dep[i] = np.float32(d)
