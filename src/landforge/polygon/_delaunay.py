"""Fast 2-D Delaunay triangulation (sweep-hull, numba), in mapgen4-style flat arrays.

The algorithm is a sweep over the points in order of distance from the circumcentre
of a seed triangle, growing a convex hull and restoring the Delaunay property by edge
flips; kernels and the notes on robustness are in ``_delaunay_kernels.py``. The output
format is the one of :func:`landforge.polygon._triangulate.triangulate_qhull`, plus the
hull.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from landforge.core.errors import ParameterError
from landforge.polygon._delaunay_kernels import seed_kernel, sweep_kernel

__all__ = ["delaunay"]


def delaunay(
    points: NDArray[np.float64],
) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """Delaunay triangulation of 2-D points as ``(triangles_s, halfedges_s, hull)``.

    Parameters
    ----------
    points : ndarray of float64, shape (N, 2)
        Point coordinates ``(x, y)``, finite. At least 3 distinct points not all on
        one line.

    Returns
    -------
    triangles_s : ndarray of int32, shape (3 T,)
        Point (region) indices, three per triangle, each triangle counter-clockwise
        in (x, y) (positive signed area). Side ``s`` runs from ``triangles_s[s]`` to
        ``triangles_s[s - s % 3 + (s + 1) % 3]``.
    halfedges_s : ndarray of int32, shape (3 T,)
        The opposite side of each side (running the other way), or -1 on the hull.
    hull : ndarray of int32, shape (h,)
        The boundary points counter-clockwise, including points lying on a straight
        stretch of the convex hull; ``T = 2 N' - 2 - h`` with ``N'`` the points used.

    Raises
    ------
    ParameterError
        If ``points`` is not of shape (N, 2), has non-finite coordinates, or has fewer
        than 3 distinct points not all on one line.

    Notes
    -----
    Exact duplicate points are skipped: only the first copy (the lowest index) is
    used, the others belong to no triangle. Distinct points, however close, are all
    used. Orientation tests are exact in sign (filtered,
    with an exact fallback) and edge flips are made only when the incircle test is
    certain, so degenerate inputs (lattices, cocircular points, collinear rows) give a
    valid triangulation that is Delaunay up to rounding; where four points are
    cocircular either diagonal may be chosen. Single-threaded; deterministic.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.1]])
    >>> tri, half, hull = delaunay(pts)
    >>> sorted(tuple(sorted(t)) for t in tri.reshape(-1, 3).tolist())
    [(0, 1, 2), (1, 2, 3)]
    >>> int((half >= 0).sum()), sorted(hull.tolist())
    (2, [0, 1, 2, 3])
    """
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ParameterError(f"points must have shape (N, 2), got {pts.shape}", key="points")
    pts = np.ascontiguousarray(pts, dtype=np.float64)
    if not np.isfinite(pts).all():
        raise ParameterError("points must be finite, got NaN or infinite coordinates", key="points")
    i0, i1, i2, ccx, ccy, dist = seed_kernel(pts)
    if i2 < 0:
        raise ParameterError(
            f"points: got {pts.shape[0]} points, need at least 3 points not all on one line",
            key="points",
        )
    order = np.argsort(dist).astype(np.int64, copy=False)
    tri, half, hull, skipped = sweep_kernel(pts, i0, i1, i2, ccx, ccy, order)
    if skipped:  # pragma: no cover - not observed; would be a bug in the sweep
        raise RuntimeError(f"delaunay: {skipped} points could not be placed by the sweep")
    return tri, half, hull
