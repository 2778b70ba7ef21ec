"""Numba kernels of the χ-collinearity concavity test (private; see :mod:`.concavity`).

Mudd et al. (2018, Earth Surf. Dynam. 6, 505-523) compare, in every basin, the χ-z
profile of each tributary with that of the trunk stream: the trunk elevation is
linearly interpolated at the χ of every tributary node and the residuals give a
Gaussian likelihood. These kernels split a channel network into trunk and tributaries
and sum the squared residuals for every scanned θ.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True)
def main_donors(
    receivers: NDArray[np.int64],
    stack: NDArray[np.int64],
    links: NDArray[np.float64],
    length: NDArray[np.float64],
    channel: NDArray[np.bool_],
) -> NDArray[np.int64]:
    """The channel donor of every channel cell on its longest upstream channel path.

    ``length`` is the longest channel flow length above each cell; the main donor of
    ``j`` is the channel donor ``i`` with the largest ``length[i] + links[i]`` (the first
    in ``stack`` order on ties), -1 for a channel head or a non-channel cell.
    """
    n = receivers.size
    donor = np.full(n, -1, dtype=np.int64)
    best = np.full(n, -1.0)
    for k in range(stack.size):
        i = stack[k]
        j = receivers[i]
        if j == i or not channel[i] or not channel[j]:
            continue
        cand = length[i] + links[i]
        if cand > best[j]:
            best[j] = cand
            donor[j] = i
    return donor


@njit(cache=True)
def trunks(
    outlets: NDArray[np.int64], donor: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The trunk of each basin, outlet first, up the main donors to its channel head.

    Returns the concatenated trunk cells and ``start`` offsets (``start[b]:start[b+1]``
    is basin ``b``'s trunk).
    """
    nb = outlets.size
    start = np.zeros(nb + 1, dtype=np.int64)
    for b in range(nb):
        c = outlets[b]
        m = 0
        while c >= 0:
            m += 1
            c = donor[c]
        start[b + 1] = start[b] + m
    cells = np.empty(start[nb], dtype=np.int64)
    for b in range(nb):
        c = outlets[b]
        k = start[b]
        while c >= 0:
            cells[k] = c
            k += 1
            c = donor[c]
    return cells, start


@njit(cache=True)
def trunk_residuals(
    chi: NDArray[np.float64],
    z: NDArray[np.float64],
    trunk_cells: NDArray[np.int64],
    trunk_start: NDArray[np.int64],
    nodes: NDArray[np.int64],
    node_basin: NDArray[np.int64],
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Per θ and basin: Σ r² over tributary nodes and how many nodes were compared.

    ``r = z[node] - z_trunk(χ[node])``, the trunk elevation interpolated linearly in χ
    (χ increases strictly up the trunk). Nodes with χ beyond the trunk's head are not
    compared (no extrapolation), as in Mudd et al. (2018).
    """
    m = chi.shape[0]
    nb = trunk_start.size - 1
    sse = np.zeros((m, nb))
    count = np.zeros((m, nb), dtype=np.int64)
    for t in range(m):
        for q in range(nodes.size):
            i = nodes[q]
            b = node_basin[q]
            lo = trunk_start[b]
            hi = trunk_start[b + 1] - 1
            x = chi[t, i]
            if hi <= lo or x > chi[t, trunk_cells[hi]]:
                continue
            # binary search for the trunk segment [lo, lo + 1] holding x
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if chi[t, trunk_cells[mid]] <= x:
                    lo = mid
                else:
                    hi = mid
            c0 = trunk_cells[lo]
            c1 = trunk_cells[lo + 1]
            x0 = chi[t, c0]
            x1 = chi[t, c1]
            w = (x - x0) / (x1 - x0) if x1 > x0 else 0.0
            r = z[i] - (z[c0] + w * (z[c1] - z[c0]))
            sse[t, b] += r * r
            count[t, b] += 1
    return sse, count
