"""Statistics of the drainage network: Hack's law, Horton ratios, area exceedance, density.

Every function takes D8 flow routing as flat receiver indices (``receivers[i] == i`` for
an outlet, see :mod:`landforge.hydrology.directions`), a receivers-before-donors
``stack`` and the drainage area of every cell in m². Lengths are metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from landforge.analysis import _kernels
from landforge.analysis._fit import line_fit, log_bins

__all__ = [
    "HackFit",
    "HortonRatios",
    "drainage_density",
    "exceedance_exponent",
    "hack_exponent",
    "horton_ratios",
    "link_lengths",
    "upstream_length",
]

HACK_BINS = 12
"""Log-spaced drainage-area bins of the Hack regression."""


def _rcv(receivers: ArrayLike) -> NDArray[np.int64]:
    return np.ascontiguousarray(np.asarray(receivers, dtype=np.int64).ravel())


def link_lengths(receivers: ArrayLike, *, cols: int, cell_size: float) -> NDArray[np.float64]:
    """Length in metres of every cell's D8 link to its receiver (0 for outlets).

    Examples
    --------
    >>> link_lengths(np.array([1, 1, 1, 3]), cols=2, cell_size=10.0).round(2).tolist()
    [10.0, 0.0, 14.14, 0.0]
    """
    return _kernels.link_lengths(_rcv(receivers), int(cols), float(cell_size))


def upstream_length(
    receivers: ArrayLike, *, stack: ArrayLike, cols: int, cell_size: float
) -> NDArray[np.float64]:
    """Longest flow path (metres) from any divide down to each cell.

    Examples
    --------
    >>> rcv = np.array([1, 2, 2])  # a row of three cells draining east
    >>> upstream_length(rcv, stack=np.array([2, 1, 0]), cols=3, cell_size=5.0).tolist()
    [0.0, 5.0, 10.0]
    """
    rcv = _rcv(receivers)
    links = _kernels.link_lengths(rcv, int(cols), float(cell_size))
    return _kernels.longest_upstream_length(rcv, _rcv(stack), links)


@dataclass(frozen=True)
class HackFit:
    """Hack's law ``L = c * A**h`` fitted over channel cells.

    Attributes
    ----------
    h : float
        Hack's exponent.
    coefficient : float
        ``c`` in metres / m^(2h).
    r2 : float
        R² of the binned log-log regression.
    log_area, log_length : ndarray
        The binned points (log10 m², mean log10 m) the line was fitted to.
    """

    h: float
    coefficient: float
    r2: float
    log_area: NDArray[np.float64]
    log_length: NDArray[np.float64]


def hack_exponent(
    receivers: ArrayLike,
    *,
    stack: ArrayLike,
    area: ArrayLike,
    channel_mask: ArrayLike,
    cols: int,
    cell_size: float,
) -> HackFit:
    """Hack's exponent ``h`` in ``L ∝ A**h``.

    ``L`` is the longest upstream flow length to a channel cell and ``A`` its drainage
    area: every channel cell stands for the sub-basin draining to it (Rigon et al. 1996).
    Cells are grouped in 12 log-spaced area bins from the smallest to the largest
    channel area, and ``log10 L`` (bin mean) is regressed on ``log10 A``; binning gives
    each scale the same weight instead of letting the many small sub-basins dominate.

    Examples
    --------
    >>> n = 64  # one straight channel of unit-area cells: L = A (h = 1)
    >>> rcv = np.maximum(np.arange(n) - 1, 0)
    >>> fit = hack_exponent(rcv, stack=np.arange(n), area=np.arange(n - 1, -1, -1) * 1.0,
    ...                     channel_mask=np.ones(n, bool), cols=n, cell_size=1.0)
    >>> round(fit.h, 2)
    1.0
    """
    rcv = _rcv(receivers)
    a = np.asarray(area, dtype=np.float64).ravel()
    chan = np.asarray(channel_mask, dtype=bool).ravel()
    length = upstream_length(rcv, stack=stack, cols=cols, cell_size=cell_size)
    sel = chan & (length > 0) & (a > 0)
    if sel.sum() < 3:
        return HackFit(float("nan"), float("nan"), float("nan"), np.empty(0), np.empty(0))
    lo, hi = float(a[sel].min()), float(a[sel].max())
    lx, ly, _ = log_bins(a[sel], length[sel], lo=lo, hi=hi, n_bins=HACK_BINS, min_count=1)
    fit = line_fit(lx, ly)
    return HackFit(fit.slope, float(10.0**fit.intercept), fit.r2, lx, ly)


@dataclass(frozen=True)
class HortonRatios:
    """Horton's ratios of a Strahler-ordered channel network.

    Attributes
    ----------
    bifurcation, length, area : float
        ``R_b``, ``R_l``, ``R_a``: ``exp`` of the slope of ``ln N``, ``ln mean length``
        and ``ln mean area`` against order (``R_b`` with the sign turned).
    orders : ndarray of int
        The orders present, 1..max.
    counts : ndarray of int
        Number of streams of each order.
    mean_lengths : ndarray of float
        Mean stream length of each order (m).
    mean_areas : ndarray of float
        Mean drainage area at the downstream end of the streams of each order (m²).
    """

    bifurcation: float
    length: float
    area: float
    orders: NDArray[np.int64]
    counts: NDArray[np.int64]
    mean_lengths: NDArray[np.float64]
    mean_areas: NDArray[np.float64]


def horton_ratios(
    receivers: ArrayLike,
    *,
    order: ArrayLike,
    area: ArrayLike,
    cols: int,
    cell_size: float,
) -> HortonRatios:
    """Bifurcation, length and area ratios from Strahler orders (0 off the network).

    A stream of order ``w`` is a maximal chain of cells of order ``w``; its length is the
    sum of its cells' links (the last one reaching the junction) and its area is the
    drainage area of its last cell. The ratios come from least-squares lines of the log
    of count, mean length and mean area against order over every order present
    (at least two are needed, else NaN).

    Examples
    --------
    >>> # two order-1 streams of 2 cells join into an order-2 stream of 2 cells
    >>> rcv = np.array([1, 4, 3, 4, 5, 5])
    >>> order = np.array([1, 1, 1, 1, 2, 2], dtype=np.int32)
    >>> h = horton_ratios(rcv, order=order, area=np.array([1, 2, 1, 2, 5, 6.0]),
    ...                   cols=6, cell_size=1.0)
    >>> h.counts.tolist(), round(h.bifurcation, 2)
    ([2, 1], 2.0)
    """
    rcv = _rcv(receivers)
    o = np.ascontiguousarray(np.asarray(order, dtype=np.int32).ravel())
    a = np.ascontiguousarray(np.asarray(area, dtype=np.float64).ravel())
    max_order = int(o.max()) if o.size else 0
    nan = float("nan")
    if max_order < 1:
        e = np.empty(0)
        return HortonRatios(nan, nan, nan, e.astype(np.int64), e.astype(np.int64), e, e)
    links = _kernels.link_lengths(rcv, int(cols), float(cell_size))
    count, length, end_area = _kernels.stream_statistics(rcv, o, links, a, max_order)
    orders = np.arange(1, max_order + 1)
    count, length, end_area = count[1:], length[1:], end_area[1:]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_l = length / count
        mean_a = end_area / count
        ok = count > 0
        w = orders[ok].astype(np.float64)
        rb = float(np.exp(-line_fit(w, np.log(count[ok])).slope))
        rl = float(np.exp(line_fit(w, np.log(mean_l[ok])).slope))
        ra = float(np.exp(line_fit(w, np.log(mean_a[ok])).slope))
    return HortonRatios(rb, rl, ra, orders, count.astype(np.int64), mean_l, mean_a)


def exceedance_exponent(
    area: ArrayLike,
    *,
    cell_area: float,
    valid: ArrayLike | None = None,
    lo_cells: float = 10.0,
    hi_fraction: float = 0.01,
) -> float:
    """Exponent ``τ`` of the drainage-area exceedance probability ``P(A >= a) ∝ a**-τ``.

    ``P`` is the fraction of valid cells whose drainage area is at least ``a``; the slope
    of ``log P`` against ``log a`` is fitted at 20 log-spaced values of ``a`` from
    ``lo_cells`` cells to ``hi_fraction`` of the valid area (beyond it the finite domain
    cuts the distribution off). Rodríguez-Iturbe & Rinaldo (1997) report τ ≈ 0.43-0.45.

    Examples
    --------
    >>> a = 1.0 / np.random.default_rng(0).random(200_000) ** 2  # P(A >= a) = a**-0.5
    >>> round(exceedance_exponent(a, cell_area=1.0, hi_fraction=0.05), 1)
    0.5
    """
    a = np.asarray(area, dtype=np.float64).ravel()
    ok = np.isfinite(a) & (a > 0)
    if valid is not None:
        ok &= np.asarray(valid, dtype=bool).ravel()
    a = np.sort(a[ok])
    if a.size < 2:
        return float("nan")
    lo = lo_cells * cell_area
    hi = hi_fraction * a.size * cell_area
    if not hi > lo:
        return float("nan")
    grid = np.logspace(np.log10(lo), np.log10(hi), 20)
    p = (a.size - np.searchsorted(a, grid * (1 - 1e-12), side="left")) / a.size
    good = p > 0
    if good.sum() < 2:
        return float("nan")
    return float(-line_fit(np.log10(grid[good]), np.log10(p[good])).slope)


def drainage_density(
    receivers: ArrayLike,
    *,
    channel_mask: ArrayLike,
    cols: int,
    cell_size: float,
    valid: ArrayLike | None = None,
) -> float:
    """Total channel length (sum of channel cells' D8 links, m) per valid area (m²), in 1/m.

    Examples
    --------
    >>> rcv = np.array([1, 2, 2, 3])
    >>> drainage_density(rcv, channel_mask=np.array([1, 1, 1, 0], bool), cols=4,
    ...                  cell_size=10.0)
    0.05
    """
    rcv = _rcv(receivers)
    chan = np.asarray(channel_mask, dtype=bool).ravel()
    ok = np.ones(rcv.size, bool) if valid is None else np.asarray(valid, dtype=bool).ravel()
    links = _kernels.link_lengths(rcv, int(cols), float(cell_size))
    n = int(ok.sum())
    return float(links[chan & ok].sum() / (n * cell_size * cell_size)) if n else float("nan")
