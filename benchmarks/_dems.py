"""The test DEMs of the hydrology benchmark, the same arrays for every tool.

``fbm`` is a landforge 8-octave fBm surface on a 10 m grid (500 m relief around
500 m). ``jacksboro`` is matplotlib's Jacksboro-fault sample DEM (344 x 403 cells of
3 arc-seconds, int16 metres, around 36.6 N) resampled to n x n by
``scipy.ndimage.zoom`` (order 1: bilinear, no overshoot). Its cell is taken square,
with the side that keeps the sample's ground area: the 3" cell is about 92.5 m
north-south by 74.4 m east-west at that latitude, a 31.8 km x 30.0 km extent, so
the cell is sqrt(31.8 km x 30.0 km) / n, about 30.2 m at 1024² and 7.5 m at 4096².
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FBM_CELL = 10.0
"""Cell size (m) of the fBm DEM."""


def fbm_dem(n: int) -> tuple[NDArray[np.float32], float]:
    """(elevation, cell size in m) of the n x n fBm surface."""
    from landforge.noise import fbm

    z = fbm((n, n), cell_size=FBM_CELL, wavelength=3000.0, octaves=8, seed=1) * 500 + 500
    return np.ascontiguousarray(z, dtype=np.float32), FBM_CELL


def _jacksboro() -> tuple[NDArray[np.int16], float]:
    """The sample DEM and the side (m) of a square cell of the same ground area."""
    from matplotlib.cbook import get_sample_data

    with get_sample_data("jacksboro_fault_dem.npz") as data:
        elev = np.asarray(data["elevation"])
        dx, dy = float(data["dx"]), float(data["dy"])
        lat = math.radians(0.5 * (float(data["ymin"]) + float(data["ymax"])))
    # metres per degree on the WGS84 ellipsoid (series to the cos 2/4 phi terms)
    m_lat = 111_132.92 - 559.82 * math.cos(2 * lat) + 1.175 * math.cos(4 * lat)
    m_lon = 111_412.84 * math.cos(lat) - 93.5 * math.cos(3 * lat)
    rows, cols = elev.shape
    side = math.sqrt(rows * dy * m_lat * cols * dx * m_lon)  # sqrt of the ground area
    return elev, side


def jacksboro_dem(n: int) -> tuple[NDArray[np.float32], float]:
    """(elevation, cell size in m) of the Jacksboro DEM resampled to n x n."""
    from scipy.ndimage import zoom

    elev, side = _jacksboro()
    rows, cols = elev.shape
    z = zoom(elev.astype(np.float32), (n / rows, n / cols), order=1)
    assert z.shape == (n, n), z.shape
    return np.ascontiguousarray(z, dtype=np.float32), side / n


DEMS = {"fbm": fbm_dem, "jacksboro": jacksboro_dem}
"""DEM name -> maker ``n -> (elevation float32 (n, n), cell size m)``."""
