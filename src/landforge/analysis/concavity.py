"""Channel concavity θ: from the slope-area relation and from the χ method.

Detachment-limited stream-power erosion in steady state gives channel slopes
``S = ks * A**-θ`` with concavity ``θ = m / n`` ≈ 0.3-0.6 in real rivers (Whipple &
Tucker 1999). Integrating ``dz = ks (A0/A)**θ dx`` upstream from a basin outlet makes
elevation a straight line of ``χ = ∫ (A0/A)**θ dx`` (Perron & Royden 2013); the θ that
makes z against χ most linear within every basin is the χ-concavity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from landforge.analysis import _kernels
from landforge.analysis._fit import line_fit, log_bins

__all__ = [
    "CHI_THETAS",
    "ChiFit",
    "SlopeAreaFit",
    "channel_slopes",
    "chi",
    "chi_concavity",
    "slope_area_concavity",
]

CHI_THETAS = np.round(np.arange(0.05, 1.0001, 0.05), 2)
"""The concavities scanned by :func:`chi_concavity`: 0.05, 0.10, ..., 1.00."""
SLOPE_AREA_BINS = 12
"""Log-spaced drainage-area bins of the slope-area regression."""


def _flat(x: ArrayLike, dtype: type) -> NDArray[np.generic]:
    return np.ascontiguousarray(np.asarray(x, dtype=dtype).ravel())


def channel_slopes(
    elevation: ArrayLike, receivers: ArrayLike, *, cell_size: float
) -> NDArray[np.float64]:
    """Slope (m/m) from every cell down its D8 link to its receiver; NaN at outlets.

    Examples
    --------
    >>> z = np.array([[3.0, 2.0, 0.0]])
    >>> channel_slopes(z, np.array([1, 2, 2]), cell_size=2.0).tolist()
    [0.5, 1.0, nan]
    """
    z = np.asarray(elevation, dtype=np.float64)
    cols = z.shape[-1]
    zf = z.ravel()
    rcv = _flat(receivers, np.int64)
    links = _kernels.link_lengths(rcv, int(cols), float(cell_size))
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (zf - zf[rcv]) / links
    s[links == 0] = np.nan
    return s


@dataclass(frozen=True)
class SlopeAreaFit:
    """``S = ks * A**-θ`` fitted to log-binned channel slopes.

    Attributes
    ----------
    theta : float
        Concavity.
    ks : float
        Steepness index (m^(2θ)).
    r2 : float
        R² of the binned regression.
    log_area, log_slope : ndarray
        The binned points (log10 m², mean log10 m/m).
    """

    theta: float
    ks: float
    r2: float
    log_area: NDArray[np.float64]
    log_slope: NDArray[np.float64]


def slope_area_concavity(
    elevation: ArrayLike,
    receivers: ArrayLike,
    *,
    area: ArrayLike,
    channel_mask: ArrayLike,
    cell_size: float,
) -> SlopeAreaFit:
    """Concavity from the slope-area relation of channel cells.

    Slope is taken down each channel cell's D8 link on ``elevation`` (give the filled
    surface, without epsilon); cells with no downhill slope (flats, filled lakes) are
    left out. Channel cells are grouped in 12 log-spaced bins of drainage area between
    the smallest and the largest channel area; the mean ``log10 S`` of each bin (at
    least 3 cells) is regressed on ``log10 A``, and ``θ`` is minus the slope.

    Examples
    --------
    >>> a = np.logspace(2, 6, 400)  # a channel whose slope falls as A**-0.5
    >>> z = np.concatenate([[0.0], np.cumsum((a[::-1] ** -0.5)[:-1])])[::-1]
    >>> rcv = np.r_[np.arange(1, 400), 399]
    >>> fit = slope_area_concavity(z[None, :], rcv, area=a, channel_mask=np.ones(400, bool),
    ...                            cell_size=1.0)
    >>> round(fit.theta, 2)
    0.5
    """
    s = channel_slopes(elevation, receivers, cell_size=cell_size)
    a = _flat(area, np.float64)
    chan = _flat(channel_mask, bool)
    sel = chan & np.isfinite(s) & (s > 0) & (a > 0)
    nan = float("nan")
    if sel.sum() < 3:
        return SlopeAreaFit(nan, nan, nan, np.empty(0), np.empty(0))
    lo, hi = float(a[chan & (a > 0)].min()), float(a[chan].max())
    lx, ly, _ = log_bins(a[sel], s[sel], lo=lo, hi=hi, n_bins=SLOPE_AREA_BINS, min_count=3)
    fit = line_fit(lx, ly)
    return SlopeAreaFit(-fit.slope, float(10.0**fit.intercept), fit.r2, lx, ly)


def chi(
    receivers: ArrayLike,
    *,
    stack: ArrayLike,
    area: ArrayLike,
    channel_mask: ArrayLike,
    cols: int,
    cell_size: float,
    theta: float = 0.45,
    ref_area: float = 1.0,
) -> NDArray[np.float64]:
    """χ (metres) of every channel cell: ``∫ (ref_area / A)**θ dx`` up from its basin outlet.

    A basin outlet is a channel cell that drains to itself or off the channel network;
    χ is integrated with the trapezoid rule along D8 links. Non-channel cells are NaN.

    Examples
    --------
    >>> rcv = np.array([0, 0, 1])
    >>> chi(rcv, stack=np.array([0, 1, 2]), area=np.array([4.0, 4.0, 1.0]),
    ...     channel_mask=np.ones(3, bool), cols=3, cell_size=1.0, theta=0.5,
    ...     ref_area=4.0).tolist()
    [0.0, 1.0, 2.5]
    """
    values, _ = _chi_all(
        receivers, stack, area, channel_mask, cols, cell_size, np.array([theta]), ref_area
    )
    return values[0]


def _chi_all(
    receivers: ArrayLike,
    stack: ArrayLike,
    area: ArrayLike,
    channel_mask: ArrayLike,
    cols: int,
    cell_size: float,
    thetas: NDArray[np.float64],
    ref_area: float,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    rcv = _flat(receivers, np.int64)
    links = _kernels.link_lengths(rcv, int(cols), float(cell_size))
    return _kernels.chi_and_basins(
        rcv,
        _flat(stack, np.int64),
        links,
        _flat(area, np.float64),
        _flat(channel_mask, bool),
        np.ascontiguousarray(thetas, dtype=np.float64),
        float(ref_area),
    )


@dataclass(frozen=True)
class ChiFit:
    """Result of the χ-concavity scan.

    Attributes
    ----------
    theta : float
        The scanned θ with the highest pooled R².
    r2 : float
        Its pooled R² (1 - Σ residual / Σ total sum of squares over the basins).
    thetas, r2_curve : ndarray
        Every scanned θ and its pooled R².
    n_basins : int
        Basins used.
    """

    theta: float
    r2: float
    thetas: NDArray[np.float64]
    r2_curve: NDArray[np.float64]
    n_basins: int


def chi_concavity(
    elevation: ArrayLike,
    receivers: ArrayLike,
    *,
    stack: ArrayLike,
    area: ArrayLike,
    channel_mask: ArrayLike,
    cell_size: float,
    thetas: ArrayLike = CHI_THETAS,
    min_basin_fraction: float = 0.01,
    ref_area: float = 1.0,
) -> ChiFit:
    """The concavity θ that makes elevation most linear in χ across the channel network.

    For each θ in ``thetas`` χ is computed on every channel cell; within each basin (the
    channel cells draining to one outlet, kept if the outlet's area is at least
    ``min_basin_fraction`` of the valid area and it has at least 10 channel cells)
    ``z - z_outlet`` is regressed on χ through the origin, as the integrated
    stream-power law predicts. The pooled R², ``1 - Σ RSS / Σ TSS`` over the basins,
    measures how collinear the network is; the θ with the highest pooled R² is chosen.
    R² does not depend on the reference area (it only scales χ).

    Examples
    --------
    >>> a = np.logspace(6, 2, 200)  # outlet first; z built with θ = 0.4
    >>> rcv = np.r_[0, np.arange(199)]
    >>> dz = 0.5 * ((1 / a[1:]) ** 0.4 + (1 / a[:-1]) ** 0.4)
    >>> z = np.r_[0.0, np.cumsum(dz)]
    >>> fit = chi_concavity(z[None, :], rcv, stack=np.arange(200), area=a,
    ...                     channel_mask=np.ones(200, bool), cell_size=1.0)
    >>> float(fit.theta)
    0.4
    """
    z = np.asarray(elevation, dtype=np.float64)
    cols = z.shape[-1]
    zf = z.ravel()
    th = np.asarray(thetas, dtype=np.float64).ravel()
    a = _flat(area, np.float64)
    chan = _flat(channel_mask, bool) & np.isfinite(zf)
    values, basin = _chi_all(receivers, stack, a, chan, cols, cell_size, th, ref_area)
    n_valid = int(np.isfinite(zf).sum())
    outlets = np.flatnonzero(chan & (basin == np.arange(basin.size)))
    big = outlets[a[outlets] >= min_basin_fraction * n_valid * float(cell_size) ** 2]
    members = chan & np.isin(basin, big)
    label = np.searchsorted(big, basin[members])
    sizes = np.bincount(label, minlength=big.size)
    keep_b = sizes >= 10
    keep = keep_b[label]
    label = label[keep]
    nb = int(keep_b.sum())
    if nb == 0:
        nan = float("nan")
        return ChiFit(nan, nan, th, np.full(th.size, np.nan), 0)
    y = zf[members][keep] - zf[basin[members][keep]]
    syy = np.bincount(label, weights=y * y, minlength=big.size)
    sy = np.bincount(label, weights=y, minlength=big.size)
    n = np.bincount(label, minlength=big.size).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        tss = float(np.nansum(syy - np.where(n > 0, sy * sy / n, 0.0)))
    curve = np.full(th.size, np.nan)
    for t in range(th.size):
        x = values[t][members][keep]
        sxx = np.bincount(label, weights=x * x, minlength=big.size)
        sxy = np.bincount(label, weights=x * y, minlength=big.size)
        with np.errstate(invalid="ignore", divide="ignore"):
            rss = syy - np.where(sxx > 0, sxy * sxy / sxx, 0.0)
        if tss > 0:
            curve[t] = 1.0 - float(rss.sum()) / tss
    if not np.isfinite(curve).any():
        return ChiFit(float("nan"), float("nan"), th, curve, nb)
    best = int(np.nanargmax(curve))
    return ChiFit(float(th[best]), float(curve[best]), th, curve, nb)
