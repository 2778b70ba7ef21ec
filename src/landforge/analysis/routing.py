"""The flow routing the statistics are computed on, made once by :func:`route`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Routing", "route"]


@dataclass(frozen=True)
class Routing:
    """D8 routing of a heightmap, as :mod:`landforge.hydrology` computes it.

    Attributes
    ----------
    filled : ndarray of float
        Heights with depressions filled (no epsilon), NaN kept.
    receivers : ndarray of int64
        Flat receiver of every cell (``receivers[i] == i`` for an outlet).
    stack : ndarray of int64
        Every cell, receivers before donors.
    area : ndarray of float64
        Drainage area of every cell in m² (no-data cells contribute nothing).
    """

    filled: NDArray[np.floating] = field(repr=False)
    receivers: NDArray[np.int64] = field(repr=False)
    stack: NDArray[np.int64] = field(repr=False)
    area: NDArray[np.float64] = field(repr=False)


def route(elevation: ArrayLike, *, cell_size: float) -> Routing:
    """Fill depressions, route D8 (flats resolved) and accumulate drainage area.

    Uses :func:`~landforge.hydrology.fill.fill_depressions` (``epsilon = 0``),
    :func:`~landforge.hydrology.routing.d8_receivers` on the filled surface (domain edges
    and no-data cells are outlets), :func:`~landforge.hydrology.routing.topological_order`
    and :func:`~landforge.hydrology.routing.flow_accumulation` weighted by the valid cells.

    Examples
    --------
    >>> z = np.add.outer(np.arange(5.0), np.arange(5.0))
    >>> r = route(z, cell_size=10.0)
    >>> float(r.area.max()) >= 100.0
    True
    """
    from landforge.hydrology.fill import fill_depressions
    from landforge.hydrology.routing import d8_receivers, flow_accumulation, topological_order

    z = np.asarray(elevation, dtype=np.float32)
    filled = fill_depressions(z, cell_size=cell_size)
    rcv = np.asarray(d8_receivers(filled, cell_size=cell_size), dtype=np.int64).ravel()
    stack = np.asarray(topological_order(rcv), dtype=np.int64).ravel()
    valid = np.isfinite(z).ravel().astype(np.float64)
    area = flow_accumulation(
        rcv, stack=stack, cell_area=float(cell_size) ** 2, weights=valid, shape=None
    )
    return Routing(filled, rcv, stack, np.asarray(area, dtype=np.float64).ravel())
