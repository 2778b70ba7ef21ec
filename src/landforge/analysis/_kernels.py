"""Numba kernels of :mod:`landforge.analysis` (private; the public functions validate)."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True)
def link_lengths(receivers: NDArray[np.int64], cols: int, cell_size: float) -> NDArray[np.float64]:
    """Length in metres of each cell's link to its receiver (0 for an outlet)."""
    n = receivers.size
    out = np.zeros(n, dtype=np.float64)
    for i in range(n):
        j = receivers[i]
        if j != i:
            dr = j // cols - i // cols
            dc = j % cols - i % cols
            out[i] = cell_size * np.sqrt(dr * dr + dc * dc)
    return out


@njit(cache=True)
def longest_upstream_length(
    receivers: NDArray[np.int64], stack: NDArray[np.int64], links: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Longest flow path from any divide down to each cell, in metres."""
    n = receivers.size
    length = np.zeros(n, dtype=np.float64)
    for k in range(stack.size - 1, -1, -1):
        i = stack[k]
        j = receivers[i]
        if j != i:
            cand = length[i] + links[i]
            if cand > length[j]:
                length[j] = cand
    return length


@njit(cache=True)
def chi_and_basins(
    receivers: NDArray[np.int64],
    stack: NDArray[np.int64],
    links: NDArray[np.float64],
    area: NDArray[np.float64],
    channel: NDArray[np.bool_],
    thetas: NDArray[np.float64],
    ref_area: float,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """chi of every channel cell for every theta (trapezoid rule) and its basin outlet.

    A channel cell whose receiver is itself or not a channel cell is a basin outlet
    (chi 0). Non-channel cells get NaN and basin -1.
    """
    n = receivers.size
    m = thetas.size
    chi = np.full((m, n), np.nan)
    basin = np.full(n, -1, dtype=np.int64)
    for k in range(stack.size):
        i = stack[k]
        if not channel[i]:
            continue
        j = receivers[i]
        if j == i or not channel[j]:
            basin[i] = i
            for t in range(m):
                chi[t, i] = 0.0
            continue
        basin[i] = basin[j]
        for t in range(m):
            fi = (ref_area / area[i]) ** thetas[t]
            fj = (ref_area / area[j]) ** thetas[t]
            chi[t, i] = chi[t, j] + 0.5 * (fi + fj) * links[i]
    return chi, basin


@njit(cache=True)
def stream_statistics(
    receivers: NDArray[np.int64],
    order: NDArray[np.int32],
    links: NDArray[np.float64],
    area: NDArray[np.float64],
    max_order: int,
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Per Strahler order: number of streams, total stream length, summed outlet area.

    A stream of order w is a maximal chain of cells of order w; it ends at the cell whose
    receiver has a different order (or is itself).
    """
    n = receivers.size
    count = np.zeros(max_order + 1, dtype=np.int64)
    length = np.zeros(max_order + 1, dtype=np.float64)
    end_area = np.zeros(max_order + 1, dtype=np.float64)
    for i in range(n):
        w = order[i]
        if w <= 0:
            continue
        length[w] += links[i]
        j = receivers[i]
        if j == i or order[j] != w:
            count[w] += 1
            end_area[w] += area[i]
    return count, length, end_area
