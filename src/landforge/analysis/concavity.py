"""Channel concavity θ: from the slope-area relation and from the χ method.

Detachment-limited stream-power erosion in steady state gives channel slopes
``S = ks * A**-θ`` with concavity ``θ = m / n`` ≈ 0.3-0.6 in real rivers (Whipple &
Tucker 1999). Integrating ``dz = ks (A0/A)**θ dx`` upstream from a basin outlet makes
elevation a straight line of ``χ = ∫ (A0/A)**θ dx`` (Perron & Royden 2013); the θ that
makes z against χ most linear within every basin is the χ-concavity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from landforge.analysis import _collinearity as _collinearity_kernels
from landforge.analysis import _kernels
from landforge.analysis._fit import line_fit, log_bins
from landforge.core.errors import ParameterError

__all__ = [
    "CHI_METHODS",
    "CHI_THETAS",
    "COLLINEARITY_SIGMA",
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
        The concavity of the chosen ``method``: the joint maximum-likelihood θ of all
        basins (``"collinearity"``) or the θ of the highest pooled R² (``"r2"``).
    r2 : float
        Pooled R² of the regression through the origin at ``theta``.
    thetas, r2_curve : ndarray
        Every scanned θ and its pooled R² (1 - Σ RSS / Σ TSS over the basins).
    n_basins : int
        Basins used by ``method``.
    method : str
        ``"collinearity"`` or ``"r2"``.
    theta_r2 : float
        The θ of the highest pooled R² (whatever ``method``).
    theta_collinearity : float
        The collinearity θ (NaN for ``method="r2"``, where it is not computed).
    log_likelihood : ndarray
        ``ln L`` summed over the basins at every scanned θ, with σ = ``sigma`` times the
        relief of the basins (NaN for ``method="r2"``).
    basin_thetas : ndarray
        The maximum-likelihood θ of every basin used (empty for ``method="r2"``).
    """

    @property
    def theta_basin_median(self) -> float:
        """Median of :attr:`basin_thetas` (NaN when empty)."""
        return float(np.median(self.basin_thetas)) if self.basin_thetas.size else float("nan")

    theta: float
    r2: float
    thetas: NDArray[np.float64]
    r2_curve: NDArray[np.float64]
    n_basins: int
    method: str = "collinearity"
    theta_r2: float = float("nan")
    theta_collinearity: float = float("nan")
    log_likelihood: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    basin_thetas: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))


CHI_METHODS = ("collinearity", "r2")
"""The χ-concavity estimators of :func:`chi_concavity`."""
COLLINEARITY_SIGMA = 0.01
"""σ of the collinearity likelihood as a fraction of the basins' relief (only scales ln L)."""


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
    method: str = "collinearity",
    sigma: float = COLLINEARITY_SIGMA,
) -> ChiFit:
    """The concavity θ that makes the channel network most collinear in χ.

    For each θ in ``thetas`` χ is computed on every channel cell. Basins are the channel
    cells draining to one outlet, kept if the outlet's area is at least
    ``min_basin_fraction`` of the valid area and it has at least 10 channel cells.

    ``method="collinearity"`` (default) is the maximum-likelihood collinearity test of
    Mudd et al. (2018): in each basin the trunk is the longest channel (by channel flow
    length) from the outlet to a channel head, and every other channel cell belongs to a
    tributary (a channel head's path down to a longer channel). At each tributary cell
    the residual ``r`` is its elevation minus the trunk's elevation interpolated
    linearly at its χ (cells with χ beyond the trunk's head are not compared). The
    likelihood is ``L = Π exp(-r² / 2σ²)``; its argmax over θ is that of ``-Σ r²`` and so
    does not depend on σ (``sigma`` times the relief of the basins only scales the
    reported ``log_likelihood``). Basins with no compared tributary cell at some θ are
    left out. One θ is assumed for the whole landscape: ``theta`` maximises the joint
    likelihood of all basins (the sum of their ``ln L``). The per-basin maximum-likelihood
    θ, which Mudd et al. map and summarise by their median, are in ``basin_thetas``; with
    the few basins of a small DEM their median is much less stable than the joint θ.

    ``method="r2"`` regresses ``z - z_outlet`` on χ through the origin in each basin, as
    the integrated stream-power law predicts, and chooses the θ with the highest pooled
    R², ``1 - Σ RSS / Σ TSS`` over the basins. It assumes uniform uplift and erodibility
    (a straight χ-z profile); collinearity does not. The pooled R² curve is computed for
    both methods. Neither depends on the reference area (it only scales χ).

    Examples
    --------
    >>> a = np.r_[np.logspace(6, 2, 200), np.logspace(4, 2, 50)]  # outlet first
    >>> rcv = np.r_[0, np.arange(199), 100, np.arange(200, 249)]  # a tributary joins at 100
    >>> from landforge.analysis import chi
    >>> c = chi(rcv, stack=np.arange(250), area=a, channel_mask=np.ones(250, bool), cols=250,
    ...         cell_size=1.0, theta=0.4)
    >>> fit = chi_concavity((5.0 * c)[None, :], rcv, stack=np.arange(250), area=a,
    ...                     channel_mask=np.ones(250, bool), cell_size=1.0)
    >>> float(fit.theta), fit.method
    (0.4, 'collinearity')
    """
    if method not in CHI_METHODS:
        raise ParameterError(f"method {method!r} must be one of {CHI_METHODS}")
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
    nan = float("nan")
    if nb == 0:
        return ChiFit(nan, nan, th, np.full(th.size, np.nan), 0, method)
    cells = np.flatnonzero(members)[keep]
    y = zf[cells] - zf[basin[cells]]
    syy = np.bincount(label, weights=y * y, minlength=big.size)
    sy = np.bincount(label, weights=y, minlength=big.size)
    n = np.bincount(label, minlength=big.size).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        tss = float(np.nansum(syy - np.where(n > 0, sy * sy / n, 0.0)))
    curve = np.full(th.size, np.nan)
    for t in range(th.size):
        x = values[t][cells]
        sxx = np.bincount(label, weights=x * x, minlength=big.size)
        sxy = np.bincount(label, weights=x * y, minlength=big.size)
        with np.errstate(invalid="ignore", divide="ignore"):
            rss = syy - np.where(sxx > 0, sxy * sxy / sxx, 0.0)
        if tss > 0:
            curve[t] = 1.0 - float(rss.sum()) / tss
    theta_r2 = float(th[int(np.nanargmax(curve))]) if np.isfinite(curve).any() else nan

    def r2_at(theta: float) -> float:
        return float(curve[int(np.flatnonzero(th == theta)[0])]) if math.isfinite(theta) else nan

    if method == "r2":
        return ChiFit(theta_r2, r2_at(theta_r2), th, curve, nb, method, theta_r2)

    theta_c, loglik, basin_best, n_used = _collinearity(
        zf,
        receivers,
        stack,
        chan,
        cols,
        cell_size,
        values,
        big[keep_b],
        cells,
        label,
        th,
        sigma,
    )
    return ChiFit(
        theta_c, r2_at(theta_c), th, curve, n_used, method, theta_r2, theta_c, loglik, basin_best
    )


def _collinearity(
    zf: NDArray[np.float64],
    receivers: ArrayLike,
    stack: ArrayLike,
    chan: NDArray[np.bool_],
    cols: int,
    cell_size: float,
    values: NDArray[np.float64],
    outlets: NDArray[np.int64],
    cells: NDArray[np.int64],
    label: NDArray[np.int64],
    th: NDArray[np.float64],
    sigma: float,
) -> tuple[float, NDArray[np.float64], NDArray[np.float64], int]:
    """Joint ML θ (argmax of summed ln L), summed ln L, per-basin ML θ, basins used."""
    nan = float("nan")
    rcv = _flat(receivers, np.int64)
    stk = _flat(stack, np.int64)
    links = _kernels.link_lengths(rcv, int(cols), float(cell_size))
    # longest flow length up the channel network only: hillslope links count zero
    length = _kernels.longest_upstream_length(rcv, stk, links * chan)
    donor = _collinearity_kernels.main_donors(rcv, stk, links, length, chan)
    trunk_cells, trunk_start = _collinearity_kernels.trunks(outlets, donor)
    # renumber basin labels to the kept outlets
    kept_index = np.full(int(label.max()) + 1 if label.size else 0, -1, dtype=np.int64)
    kept_index[np.unique(label)] = np.arange(np.unique(label).size)
    node_basin = kept_index[label]
    on_trunk = np.zeros(zf.size, dtype=bool)
    on_trunk[trunk_cells] = True
    trib = ~on_trunk[cells]
    sse, count = _collinearity_kernels.trunk_residuals(
        values, zf, trunk_cells, trunk_start, cells[trib], node_basin[trib]
    )
    used = (count > 0).all(axis=0)
    if not used.any():
        return nan, np.full(th.size, np.nan), np.empty(0), 0
    relief = float(zf[cells].max() - zf[cells].min())
    s = sigma * relief if relief > 0 else 1.0
    loglik = -sse[:, used].sum(axis=1) / (2.0 * s * s)
    basin_best = th[np.argmin(sse[:, used], axis=0)]
    return float(th[int(np.argmax(loglik))]), loglik, basin_best, int(used.sum())
