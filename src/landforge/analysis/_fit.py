"""Regression helpers shared by the statistics (private)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class LineFit:
    """Least-squares line ``y = slope * x + intercept`` with its R² and point count."""

    slope: float
    intercept: float
    r2: float
    n: int


NAN_FIT = LineFit(float("nan"), float("nan"), float("nan"), 0)


def line_fit(x: ArrayLike, y: ArrayLike) -> LineFit:
    """Ordinary least squares over the finite pairs; NaN fit if fewer than 2 distinct x."""
    xa = np.asarray(x, dtype=np.float64).ravel()
    ya = np.asarray(y, dtype=np.float64).ravel()
    ok = np.isfinite(xa) & np.isfinite(ya)
    xa, ya = xa[ok], ya[ok]
    if xa.size < 2 or np.ptp(xa) == 0:
        return LineFit(float("nan"), float("nan"), float("nan"), int(xa.size))
    xm, ym = xa.mean(), ya.mean()
    sxx = float(((xa - xm) ** 2).sum())
    sxy = float(((xa - xm) * (ya - ym)).sum())
    syy = float(((ya - ym) ** 2).sum())
    slope = sxy / sxx
    r2 = (sxy * sxy) / (sxx * syy) if syy > 0 else 1.0
    return LineFit(slope, float(ym - slope * xm), float(r2), int(xa.size))


def log_bins(
    x: ArrayLike, y: ArrayLike, *, lo: float, hi: float, n_bins: int, min_count: int = 3
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Geometric-mean x and mean log10 y in ``n_bins`` log-spaced bins of x over [lo, hi].

    The bin edges scale with ``lo`` and ``hi``, so multiplying x and the bounds by a
    constant moves every point into the same bin. Bins with fewer than ``min_count``
    points are dropped. Returns (log10 x centre, mean log10 y, count).
    """
    xa = np.asarray(x, dtype=np.float64).ravel()
    ya = np.asarray(y, dtype=np.float64).ravel()
    ok = np.isfinite(xa) & np.isfinite(ya) & (xa > 0) & (ya > 0)
    xa, ya = xa[ok], ya[ok]
    empty = np.empty(0)
    if not (hi > lo > 0) or xa.size == 0:
        return empty, empty, np.empty(0, dtype=np.int64)
    lx, ly = np.log10(xa), np.log10(ya)
    edges = np.linspace(np.log10(lo), np.log10(hi), n_bins + 1)
    idx = np.searchsorted(edges, lx, side="right") - 1
    idx[lx == edges[-1]] = n_bins - 1
    keep = (idx >= 0) & (idx < n_bins)
    idx, lx, ly = idx[keep], lx[keep], ly[keep]
    count = np.bincount(idx, minlength=n_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        cx = np.bincount(idx, weights=lx, minlength=n_bins) / count
        cy = np.bincount(idx, weights=ly, minlength=n_bins) / count
    good = count >= min_count
    return cx[good], cy[good], count[good].astype(np.int64)
