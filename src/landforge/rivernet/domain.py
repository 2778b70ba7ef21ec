"""Inputs of the hydrology-first method (Génevaux et al. 2013, sections 3 and 4.1).

The user gives the domain Ω as a closed contour, optionally the river mouths on it and
a few sketched rivers, and two slope maps: the river slope, which sets how fast river
nodes climb away from the coast, and the terrain slope λ ∈ [0, 0.25], which sets how
high crests rise above the rivers (``q_z = max(a_z, b_z, c_z) + λ(q) d``).

* :class:`Contour` is Ω: one simple polygon in world metres, counter-clockwise, with
  fast point queries (inside, distance to the coast, projection onto the coast) for
  the network growth, which asks them tens of thousands of times.
* :func:`place_mouths` spreads random mouths along the contour; :func:`check_mouths`
  and :func:`check_sketch` validate and snap user-given mouths and rivers.
* :class:`ScalarField` is a slope map: a constant, a grid, a greyscale image or noise,
  sampled at any world point; :func:`check_range` validates its values.

Coordinates are world metres ``(x, y)``, ``x`` along grid columns and ``y`` along grid
rows: grid cell ``(r, c)`` is centred at ``(origin[0] + c * cell_size, origin[1] + r *
cell_size)``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from landforge.core.errors import InputFileError, ParameterError
from landforge.rivernet import _domain_kernels as _k

__all__ = [
    "RIVER_SLOPE_RANGE",
    "TERRAIN_SLOPE_RANGE",
    "Contour",
    "ScalarField",
    "check_mouths",
    "check_range",
    "check_sketch",
    "place_mouths",
]

TERRAIN_SLOPE_RANGE = (0.0, 0.25)
"""Allowed values of the terrain slope λ (closed interval, paper section 5.1)."""

RIVER_SLOPE_RANGE = (0.0, 1.0)
"""Allowed values of the river slope: the half-open interval ``(0, 1]``."""

_PARALLEL_MIN = 8192
"""Batches of at least this many points are queried in parallel."""

_EPS = 1e-9
"""Relative tolerance of the segment queries (ends touching the contour)."""


def _xy(x: float, y: float) -> str:
    return f"({x:.6g}, {y:.6g})"


def _metres(d: float) -> str:
    return f"{d:.0f}" if abs(d) >= 100 else f"{d:.3g}"


def _points(xy: ArrayLike, key: str = "xy") -> tuple[NDArray[np.float64], tuple[int, ...]]:
    """``xy`` of shape ``(..., 2)`` as a C-contiguous ``(m, 2)`` float64 array and ``...``."""
    a = np.asarray(xy, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != 2:
        raise ParameterError(f"{key} must have shape (..., 2); got {a.shape}", key=key)
    shape = a.shape[:-1]
    return np.ascontiguousarray(a.reshape(-1, 2)), shape


def _pair(value: Any, key: str, *, positive: bool) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ParameterError(f"{key} {value!r} must be a pair of numbers", key=key) from None
    if not (math.isfinite(a) and math.isfinite(b)) or (positive and (a <= 0 or b <= 0)):
        need = "finite numbers > 0" if positive else "finite numbers"
        raise ParameterError(f"{key} {value!r} must be two {need}", key=key)
    return a, b


def _positive(value: Any, key: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{key} {value!r} must be a number > 0", key=key) from None
    if not math.isfinite(v) or v <= 0:
        raise ParameterError(f"{key} {value!r} must be a finite number > 0", key=key)
    return v


# ---- the contour ----------------------------------------------------------------------


class _Index:
    """Segments of a ring, their hierarchy and bands, and the arc-length table."""

    def __init__(self, ring: NDArray[np.float64]) -> None:
        n = ring.shape[0]
        seg = np.empty((n, 4))
        seg[:, :2] = ring
        seg[:, 2:] = np.roll(ring, -1, axis=0)
        self.ring_seg = seg
        lengths = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
        self.lengths = lengths
        self.cum = np.concatenate([[0.0], np.cumsum(lengths)])
        self.length = float(self.cum[-1])
        perm, box, link = _k.build_bvh(seg)
        self.sid = perm
        self.seg = np.ascontiguousarray(seg[perm])
        self.box = box
        self.link = link
        self.arc = np.ascontiguousarray(np.column_stack([self.cum[perm], lengths[perm]]))
        y0 = float(ring[:, 1].min())
        y1 = float(ring[:, 1].max())
        nb = max(1, n)
        bh = (y1 - y0) / nb
        self.bands = np.array([y0, y1, bh, float(nb)])
        self.start, self.members = _k.build_bands(self.seg, y0, bh, nb)
        self.scale = float(np.ptp(ring, axis=0).max())


def _clean_ring(points: ArrayLike, name: str) -> NDArray[np.float64]:
    """A ring (closing vertex not repeated) as float64 without repeated neighbours."""
    a = np.asarray(points, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ParameterError(f"{name} must be a (k, 2) array of points; got {a.shape}", key=name)
    if not np.isfinite(a).all():
        raise ParameterError(f"{name} has non-finite coordinates", key=name)
    if a.shape[0]:
        keep = np.any(a != np.roll(a, 1, axis=0), axis=1)
        a = a[keep] if keep.any() else a[:1]
    # rings like A B A B with 3+ vertices but 2 distinct are caught as folding back
    distinct = a.shape[0] if a.shape[0] < 3 else 3
    if distinct < 3:
        raise ParameterError(
            f"{name} has {distinct} distinct vertices; a polygon needs at least 3", key=name
        )
    return np.ascontiguousarray(a)


def _signed_area(v: NDArray[np.float64]) -> float:
    x = v[:, 0] - v[0, 0]
    y = v[:, 1] - v[0, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


@dataclass(frozen=True, eq=False)
class Contour:
    """The domain Ω: one simple polygon in world metres.

    Build it with :meth:`from_points`, :meth:`from_geojson`, :meth:`from_mask` or
    :meth:`from_noise`. The direct constructor takes the ring without its closing
    vertex; it drops repeated neighbouring vertices, checks that the ring has at least
    3 distinct vertices, a non-zero area and no self-intersection, and orders it
    counter-clockwise (keeping the first vertex first).

    Point queries (:meth:`contains`, :meth:`distance`, :meth:`signed_distance`,
    :meth:`project`, :meth:`segment_inside`) run in numba over a bounding-volume
    hierarchy of the boundary segments and horizontal bands of them, built once;
    batches of 8192 points or more run in parallel. Points must be finite.

    Attributes
    ----------
    vertices : ndarray of float64, shape (k, 2)
        The ring, counter-clockwise, read-only; the closing vertex is not repeated.
    name : str
        The parameter name used in error messages.

    Examples
    --------
    >>> c = Contour.from_points([(0, 0), (0, 10), (20, 10), (20, 0), (0, 0)])
    >>> c.vertices.tolist()  # made counter-clockwise
    [[0.0, 0.0], [20.0, 0.0], [20.0, 10.0], [0.0, 10.0]]
    >>> c.area, c.length, c.bounds
    (200.0, 60.0, (0.0, 0.0, 20.0, 10.0))
    >>> c.contains([(5, 5), (25, 5)]).tolist()
    [True, False]
    >>> c.signed_distance([(5, 5), (25, 5)]).tolist()
    [5.0, -5.0]
    """

    vertices: NDArray[np.float64]
    name: str = "contour"

    def __post_init__(self) -> None:
        name = self.name
        v = _clean_ring(self.vertices, name)
        area = _signed_area(v)
        scale = float(np.ptp(v, axis=0).max())
        if abs(area) <= 1e-12 * scale * scale:
            d = v - v[0]
            far = d[np.argmax(np.hypot(d[:, 0], d[:, 1]))]
            cross = np.abs(d[:, 0] * far[1] - d[:, 1] * far[0])
            if cross.max() <= 1e-12 * scale * scale:
                raise ParameterError(f"{name} has zero area: its vertices are collinear", key=name)
        if area < 0:
            v = np.ascontiguousarray(np.roll(v[::-1], 1, axis=0))
        index = _Index(v)
        i, _j, x, y = _k.first_self_contact(index.seg, index.sid, index.box, index.link, len(v))
        if i >= 0:
            raise ParameterError(f"{name} intersects itself near {_xy(x, y)}", key=name)
        if abs(area) <= 1e-12 * scale * scale:  # pragma: no cover - a simple ring has area
            raise ParameterError(f"{name} has zero area", key=name)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "_index", index)

    def __repr__(self) -> str:
        return (
            f"Contour(name={self.name!r}, vertices={len(self.vertices)}, "
            f"area={self.area:.6g} m², length={self.length:.6g} m)"
        )

    # ---- constructors -----------------------------------------------------------------

    @classmethod
    def from_points(cls, points: ArrayLike, *, name: str = "contour") -> Contour:
        """The contour through ``points``, a closed ring (first point repeated at the end).

        Parameters
        ----------
        points : array_like, shape (k, 2)
            Vertices in world metres; the last must equal the first.
        name : str
            Parameter name for error messages.

        Returns
        -------
        Contour

        Raises
        ------
        ParameterError
            If the ring is open, has fewer than 3 distinct vertices, zero area, or
            intersects itself.

        Examples
        --------
        >>> Contour.from_points([(0, 0), (4, 0), (0, 3), (0, 0)]).area
        6.0
        >>> Contour.from_points([(0, 0), (4, 0), (0, 3)])  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        landforge.core.errors.ParameterError: key 'contour': contour is open: its first ...
        """
        a = np.asarray(points, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 1:
            raise ParameterError(
                f"{name} must be a (k, 2) array of points; got {a.shape}", key=name
            )
        if not np.isfinite(a).all():
            raise ParameterError(f"{name} has non-finite coordinates", key=name)
        first, last = a[0], a[-1]
        scale = float(np.ptp(a, axis=0).max()) if a.shape[0] > 1 else 0.0
        gap = float(np.hypot(*(first - last)))
        if a.shape[0] < 2 or (np.any(first != last) and gap > 1e-12 * scale):
            raise ParameterError(
                f"{name} is open: its first point {_xy(*first)} differs from its last "
                f"{_xy(*last)}; repeat the first point at the end",
                key=name,
            )
        return cls(a[:-1], name=name)

    @classmethod
    def from_geojson(
        cls, source: str | os.PathLike[str] | dict[str, Any], *, name: str = "contour"
    ) -> Contour:
        """The contour of a GeoJSON polygon, from a file or an already parsed object.

        Accepted: a ``Polygon`` (its exterior ring), a ``MultiPolygon`` (the exterior of
        its largest polygon), a ``Feature`` of either, or a ``FeatureCollection`` (its
        first polygon feature). A ``LineString`` ring is accepted when closed.
        Coordinates are world metres (no reprojection); a third coordinate is ignored.

        Parameters
        ----------
        source : str, path-like or dict
            A GeoJSON file, or the parsed GeoJSON object.
        name : str
            Parameter name for error messages.

        Returns
        -------
        Contour

        Raises
        ------
        InputFileError
            If the file cannot be read or is not JSON.
        ParameterError
            If it holds no polygon, or the ring is invalid (see :meth:`from_points`).

        Examples
        --------
        >>> g = {"type": "Polygon", "coordinates": [[[0, 0], [10, 0], [10, 10], [0, 0]]]}
        >>> Contour.from_geojson(g).area
        50.0
        >>> Contour.from_geojson(Contour.from_geojson(g).to_geojson()).area
        50.0
        """
        if isinstance(source, dict):
            obj = source
        else:
            path = Path(os.fspath(source))
            try:
                obj = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, ValueError) as exc:
                raise InputFileError(f"cannot read GeoJSON file '{path}': {exc}") from None
            if not isinstance(obj, dict):
                raise InputFileError(f"GeoJSON file '{path}' does not hold a JSON object")
        ring = _geojson_ring(obj, name)
        return cls.from_points(ring, name=name)

    @classmethod
    def from_mask(
        cls,
        mask: ArrayLike,
        *,
        cell_size: float,
        origin: Sequence[float] = (0.0, 0.0),
        level: float = 0.5,
        simplify: float | None = None,
        name: str = "contour",
    ) -> Contour:
        """The boundary of the largest region of ``mask`` above ``level``.

        The iso-line at ``level`` is traced by marching squares (contourpy) between cell
        centres; cells beyond the image count as below ``level``, so a region touching
        the border is closed along it. Holes are ignored.

        Parameters
        ----------
        mask : array_like, shape (rows, cols)
            Boolean or numeric image; cell ``(r, c)`` is centred at ``(origin[0] + c *
            cell_size, origin[1] + r * cell_size)``.
        cell_size : float
            Cell spacing in metres.
        origin : (float, float)
            World position of the centre of cell ``(0, 0)``.
        level : float
            Iso-value separating land (above) from sea.
        simplify : float, optional
            Douglas-Peucker tolerance in metres (topology preserving); default half a
            cell, 0 keeps every traced vertex.
        name : str
            Parameter name for error messages.

        Returns
        -------
        Contour

        Examples
        --------
        >>> m = np.zeros((8, 8), bool)
        >>> m[2:6, 2:6] = True
        >>> c = Contour.from_mask(m, cell_size=10.0, simplify=0)
        >>> c.bounds, c.area
        ((15.0, 15.0, 55.0, 55.0), 1550.0)
        """
        import contourpy

        arr = np.asarray(mask)
        if arr.dtype == np.bool_:
            arr = arr.astype(np.float64)
        if arr.ndim != 2 or min(arr.shape) < 1 or not np.issubdtype(arr.dtype, np.number):
            raise ParameterError(
                f"mask must be a non-empty numeric 2-D image; got {arr.dtype} {arr.shape}",
                key="mask",
            )
        arr = arr.astype(np.float64)
        if not np.isfinite(arr).all():
            raise ParameterError("mask has non-finite values", key="mask")
        cs = _positive(cell_size, "cell_size")
        ox, oy = _pair(origin, "origin", positive=False)
        lv = float(level)
        if not math.isfinite(lv):
            raise ParameterError(f"level {level!r} must be a finite number", key="level")
        tol = 0.5 * cs if simplify is None else float(simplify)
        if not math.isfinite(tol) or tol < 0:
            raise ParameterError(f"simplify {simplify!r} must be a number >= 0", key="simplify")
        # a border below level that puts the iso-line half a cell beyond the edge cells
        padded = np.pad(arr, 1, mode="edge")
        inner = padded[1:-1, 1:-1].copy()
        padded = np.minimum(padded, 2.0 * lv - padded)
        padded[padded >= lv] = lv - 1.0
        padded[1:-1, 1:-1] = inner
        rows, cols = padded.shape
        xs = ox + cs * np.arange(-1, cols - 1, dtype=np.float64)
        ys = oy + cs * np.arange(-1, rows - 1, dtype=np.float64)
        gen = contourpy.contour_generator(xs, ys, padded, line_type="Separate")
        best, best_area = None, 0.0
        for line in gen.lines(lv):
            line = np.asarray(line, dtype=np.float64)
            if line.shape[0] < 4 or np.any(line[0] != line[-1]):
                continue
            a = abs(_signed_area(line[:-1]))
            if a > best_area:
                best, best_area = line, a
        if best is None:
            raise ParameterError(f"mask has no region above level {lv:g}", key="mask")
        if tol > 0:
            poly = shapely.simplify(shapely.Polygon(best), tol, preserve_topology=True)
            best = np.asarray(poly.exterior.coords, dtype=np.float64)
        return cls(best[:-1], name=name)

    @classmethod
    def from_noise(
        cls,
        extent: Sequence[float],
        rng: np.random.Generator,
        *,
        radius_fraction: float = 0.38,
        roughness: float = 0.35,
        wavelength: float | None = None,
        vertices: int = 512,
        origin: Sequence[float] = (0.0, 0.0),
        name: str = "contour",
    ) -> Contour:
        """An island-like star-shaped polygon centred in the rectangle ``extent``.

        Vertex ``i`` lies at angle ``θ_i = 2π i / vertices`` from the centre, at radius
        ``R (1 + roughness f(θ_i))`` with ``R = radius_fraction * min(width, height)``
        and ``f`` a periodic fractal (fBm-like) function of the angle scaled to ``[-1,
        1]``: a sum of sines of every integer frequency ``k`` from ``k0`` to
        ``vertices // 8``, of amplitude ``k^-β`` (``β`` drawn in ``[1, 1.5]``) and
        random phase. Radii are clipped to stay inside the rectangle. Every ray from the
        centre crosses the ring once, so it is always simple.

        Parameters
        ----------
        extent : (float, float)
            Width and height of the rectangle in metres.
        rng : numpy.random.Generator
            Source of the phases and the spectral slope; the result depends only on
            its state.
        radius_fraction : float
            Mean radius over ``min(width, height)``, in ``(0, 0.5]``.
        roughness : float
            Relative radius variation, in ``[0, 1)``.
        wavelength : float, optional
            Longest coastline wavelength in metres, measured along the mean circle
            (``k0 = max(2, round(2πR / wavelength))``); default ``k0 = 2``.
        vertices : int
            Number of vertices, at least 16.
        origin : (float, float)
            Lower-left corner of the rectangle.
        name : str
            Parameter name for error messages.

        Returns
        -------
        Contour

        Examples
        --------
        >>> c = Contour.from_noise((1000.0, 800.0), np.random.default_rng(1), vertices=64)
        >>> len(c.vertices), c.polygon.is_valid
        (64, True)
        >>> x0, y0, x1, y1 = c.bounds
        >>> bool(x0 > 0 and y0 > 0 and x1 < 1000 and y1 < 800)
        True
        """
        w, h = _pair(extent, "extent", positive=True)
        ox, oy = _pair(origin, "origin", positive=False)
        rf = float(radius_fraction)
        if not 0.0 < rf <= 0.5:
            raise ParameterError(
                f"radius_fraction {radius_fraction!r} is outside (0, 0.5]", key="radius_fraction"
            )
        rough = float(roughness)
        if not 0.0 <= rough < 1.0:
            raise ParameterError(f"roughness {roughness!r} is outside [0, 1)", key="roughness")
        if isinstance(vertices, bool) or int(vertices) != vertices or vertices < 16:
            raise ParameterError(f"vertices {vertices!r} must be an integer >= 16", key="vertices")
        nv = int(vertices)
        radius = rf * min(w, h)
        if wavelength is None:
            k0 = 2
        else:
            wl = _positive(wavelength, "wavelength")
            k0 = max(2, round(2.0 * math.pi * radius / wl))
        kmax = max(k0, nv // 8)
        ks = np.arange(k0, kmax + 1, dtype=np.float64)
        beta = rng.uniform(1.0, 1.5)
        phase = rng.uniform(0.0, 2.0 * math.pi, size=ks.size)
        theta = 2.0 * math.pi * np.arange(nv) / nv
        f = (ks ** (-beta))[None, :] * np.sin(theta[:, None] * ks[None, :] + phase[None, :])
        f = f.sum(axis=1)
        peak = np.abs(f).max()
        if peak > 0:
            f /= peak
        r = radius * (1.0 + rough * f)
        c, s = np.cos(theta), np.sin(theta)
        with np.errstate(divide="ignore"):
            reach = np.minimum(0.5 * w / np.abs(c), 0.5 * h / np.abs(s))
        r = np.minimum(r, 0.995 * reach)
        ring = np.column_stack([ox + 0.5 * w + r * c, oy + 0.5 * h + r * s])
        return cls(ring, name=name)

    def to_geojson(self) -> dict[str, Any]:
        """The contour as a GeoJSON ``Feature`` with a ``Polygon`` (ring closed).

        Examples
        --------
        >>> g = Contour.from_points([(0, 0), (1, 0), (0, 1), (0, 0)]).to_geojson()
        >>> g["geometry"]["coordinates"]
        [[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]]
        """
        ring = np.vstack([self.vertices, self.vertices[:1]]).tolist()
        return {
            "type": "Feature",
            "properties": {"name": self.name},
            "geometry": {"type": "Polygon", "coordinates": [ring]},
        }

    # ---- properties -------------------------------------------------------------------

    @property
    def _idx(self) -> _Index:
        return self.__dict__["_index"]

    @cached_property
    def area(self) -> float:
        """Area in square metres."""
        return abs(_signed_area(self.vertices))

    @property
    def length(self) -> float:
        """Perimeter in metres."""
        return self._idx.length

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` in metres."""
        lo = self.vertices.min(axis=0)
        hi = self.vertices.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @cached_property
    def polygon(self) -> shapely.Polygon:
        """The contour as a shapely polygon."""
        return shapely.Polygon(self.vertices)

    # ---- queries ----------------------------------------------------------------------

    def contains(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point lies inside Ω (crossing-number test).

        Parameters
        ----------
        xy : array_like, shape (..., 2)

        Returns
        -------
        ndarray of bool, shape (...)

        Examples
        --------
        >>> c = Contour.from_points([(0, 0), (4, 0), (0, 4), (0, 0)])
        >>> c.contains([[1, 1], [3, 3]]).tolist()
        [True, False]
        """
        pts, shape = _points(xy)
        ix = self._idx
        fn = _k.contains_parallel if pts.shape[0] >= _PARALLEL_MIN else _k.contains
        return fn(pts, ix.bands, ix.start, ix.members, ix.seg).reshape(shape)

    def distance(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Unsigned distance in metres from each point to the contour line.

        Examples
        --------
        >>> c = Contour.from_points([(0, 0), (4, 0), (4, 4), (0, 4), (0, 0)])
        >>> c.distance([[1, 2], [7, 8]]).tolist()
        [1.0, 5.0]
        """
        return self._distance(xy, False)

    def signed_distance(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Distance to the contour line, positive inside Ω and negative outside.

        Examples
        --------
        >>> c = Contour.from_points([(0, 0), (4, 0), (4, 4), (0, 4), (0, 0)])
        >>> c.signed_distance([[1, 2], [7, 8]]).tolist()
        [1.0, -5.0]
        """
        return self._distance(xy, True)

    def _distance(self, xy: ArrayLike, signed: bool) -> NDArray[np.float64]:
        pts, shape = _points(xy)
        ix = self._idx
        fn = _k.distance_parallel if pts.shape[0] >= _PARALLEL_MIN else _k.distance
        out = fn(pts, ix.box, ix.link, ix.seg, ix.bands, ix.start, ix.members, signed)
        return out.reshape(shape)

    def project(self, xy: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The nearest contour point of each point and its arc-length position.

        Parameters
        ----------
        xy : array_like, shape (..., 2)

        Returns
        -------
        s : ndarray of float64, shape (...)
            Arc length in ``[0, length)`` from the first vertex, counter-clockwise.
        foot : ndarray of float64, shape (..., 2)
            The nearest point on the contour (``point_at(s)``).

        Examples
        --------
        >>> c = Contour.from_points([(0, 0), (4, 0), (4, 4), (0, 4), (0, 0)])
        >>> s, foot = c.project([[5, 1], [1, -3]])
        >>> s.tolist(), foot.tolist()
        ([5.0, 1.0], [[4.0, 1.0], [1.0, 0.0]])
        """
        pts, shape = _points(xy)
        ix = self._idx
        fn = _k.project_parallel if pts.shape[0] >= _PARALLEL_MIN else _k.project
        s, foot = fn(pts, ix.box, ix.link, ix.seg, ix.arc, ix.length)
        return s.reshape(shape), foot.reshape((*shape, 2))

    def _locate(self, s: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.float64], tuple]:
        a = np.asarray(s, dtype=np.float64)
        ix = self._idx
        u = np.mod(a.reshape(-1), ix.length)
        i = np.clip(np.searchsorted(ix.cum, u, side="right") - 1, 0, len(ix.lengths) - 1)
        t = np.clip((u - ix.cum[i]) / ix.lengths[i], 0.0, 1.0)
        return i, t, a.shape

    def point_at(self, s: ArrayLike) -> NDArray[np.float64]:
        """The contour point at arc length ``s`` (taken modulo the length).

        Examples
        --------
        >>> c = Contour.from_points([(0, 0), (4, 0), (4, 4), (0, 4), (0, 0)])
        >>> c.point_at([0.0, 6.0, 17.0]).tolist()
        [[0.0, 0.0], [4.0, 2.0], [1.0, 0.0]]
        """
        i, t, shape = self._locate(s)
        seg = self._idx.ring_seg[i]
        xy = seg[:, :2] + t[:, None] * (seg[:, 2:] - seg[:, :2])
        return xy.reshape((*shape, 2))

    def normal_at(self, s: ArrayLike) -> NDArray[np.float64]:
        """The inward unit normal of the contour edge at arc length ``s``.

        At a vertex it is the normal of the edge that starts there.

        Examples
        --------
        >>> c = Contour.from_points([(0, 0), (4, 0), (4, 4), (0, 4), (0, 0)])
        >>> c.normal_at([1.0, 5.0]).tolist()
        [[-0.0, 1.0], [-1.0, 0.0]]
        """
        i, _t, shape = self._locate(s)
        ix = self._idx
        seg = ix.ring_seg[i]
        d = (seg[:, 2:] - seg[:, :2]) / ix.lengths[i][:, None]
        return np.column_stack([-d[:, 1], d[:, 0]]).reshape((*shape, 2))

    def segment_inside(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.bool_]:
        """Whether each segment ``a b`` lies inside Ω.

        A segment is inside when it meets the contour nowhere but possibly at its ends
        and its midpoint is inside; an end may lie on the contour (a river leaving a
        mouth), but a segment that touches the contour in between (or runs along it)
        is not inside.

        Parameters
        ----------
        a, b : array_like, shape (..., 2)
            End points; they broadcast against each other.

        Returns
        -------
        ndarray of bool, shape (...)

        Examples
        --------
        >>> c = Contour.from_points([(0, 0), (4, 0), (4, 4), (2, 1), (0, 4), (0, 0)])
        >>> c.segment_inside([[1, 0.5], [1, 2]], [[3, 0.5], [3, 2]]).tolist()
        [True, False]
        """
        pa = np.asarray(a, dtype=np.float64)
        pb = np.asarray(b, dtype=np.float64)
        if pa.shape != pb.shape:
            pa, pb = np.broadcast_arrays(pa, pb)
        pa, shape = _points(pa, "a")
        pb, _ = _points(pb, "b")
        ix = self._idx
        out = _k.segments_inside(
            pa, pb, ix.box, ix.link, ix.seg, ix.bands, ix.start, ix.members, _EPS
        )
        return out.reshape(shape)


def _geojson_ring(obj: Any, name: str) -> NDArray[np.float64]:
    """The exterior ring named by a GeoJSON object (see :meth:`Contour.from_geojson`)."""
    if not isinstance(obj, dict):
        raise ParameterError(f"{name}: GeoJSON object expected; got {type(obj).__name__}", key=name)
    kind = obj.get("type")
    if kind == "FeatureCollection":
        feats = [f for f in obj.get("features") or [] if isinstance(f, dict)]
        geoms = [f.get("geometry") for f in feats if isinstance(f.get("geometry"), dict)]
        for want in (("Polygon", "MultiPolygon"), ("LineString",)):
            for g in geoms:
                if g.get("type") in want:
                    return _geojson_ring(g, name)
        raise ParameterError(f"{name}: the FeatureCollection holds no polygon feature", key=name)
    if kind == "Feature":
        return _geojson_ring(obj.get("geometry"), name)
    coords = obj.get("coordinates")
    try:
        if kind == "Polygon":
            return _coords(coords[0])
        if kind == "MultiPolygon":
            rings = [_coords(p[0]) for p in coords]
            if not rings:
                raise ParameterError(f"{name}: the MultiPolygon is empty", key=name)
            return max(rings, key=lambda r: abs(_signed_area(r)) if len(r) > 2 else 0.0)
        if kind == "LineString":
            return _coords(coords)
    except (TypeError, IndexError, KeyError, ValueError):
        raise ParameterError(f"{name}: malformed GeoJSON {kind} coordinates", key=name) from None
    raise ParameterError(
        f"{name}: GeoJSON type {kind!r} is not a Polygon, MultiPolygon, LineString, "
        "Feature or FeatureCollection",
        key=name,
    )


def _coords(ring: Any) -> NDArray[np.float64]:
    a = np.array([[float(p[0]), float(p[1])] for p in ring], dtype=np.float64)
    if a.ndim != 2:
        raise ValueError("empty ring")
    return a


# ---- mouths and sketches --------------------------------------------------------------


def place_mouths(
    contour: Contour,
    count: int,
    rng: np.random.Generator,
    *,
    min_spacing: float | None = None,
) -> NDArray[np.float64]:
    """``count`` random river mouths on the contour, at least ``min_spacing`` apart.

    The gaps along the contour (arc length, the wrap-around gap included) are
    ``min_spacing`` plus a share of the free length ``length - count * min_spacing``
    drawn uniformly over all splits (a flat Dirichlet), from a uniform random start.

    Parameters
    ----------
    contour : Contour
    count : int
        Number of mouths, at least 1.
    rng : numpy.random.Generator
    min_spacing : float, optional
        Least arc-length gap in metres; default ``length / (2 * count)``.

    Returns
    -------
    ndarray of float64, shape (count, 2)
        Mouth positions, in counter-clockwise order along the contour.

    Raises
    ------
    ParameterError
        If ``count < 1`` or ``count * min_spacing`` exceeds the contour length.

    Examples
    --------
    >>> c = Contour.from_points([(0, 0), (100, 0), (100, 100), (0, 100), (0, 0)])
    >>> m = place_mouths(c, 4, np.random.default_rng(0), min_spacing=90.0)
    >>> m.shape, bool(np.allclose(c.distance(m), 0.0))
    ((4, 2), True)
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ParameterError(f"count {count!r} must be an integer >= 1", key="count")
    n = int(count)
    length = contour.length
    if min_spacing is None:
        gap = length / (2 * n)
    else:
        gap = float(min_spacing)
        if not math.isfinite(gap) or gap < 0:
            raise ParameterError(
                f"min_spacing {min_spacing!r} must be a finite number >= 0", key="min_spacing"
            )
    free = length - n * gap
    if free < 0:
        raise ParameterError(
            f"min_spacing {gap:g} m cannot be met by {n} mouths on a contour "
            f"{length:.6g} m long (at most {length / n:.6g} m)",
            key="min_spacing",
        )
    s0 = rng.uniform(0.0, length)
    if n == 1:
        s = np.array([s0])
    else:
        gaps = gap + free * rng.dirichlet(np.ones(n))
        s = s0 + np.concatenate([[0.0], np.cumsum(gaps[:-1])])
    return contour.point_at(s)


def check_mouths(contour: Contour, xy: ArrayLike, *, tolerance: float) -> NDArray[np.float64]:
    """Validate user-given mouths and snap them onto the contour.

    Parameters
    ----------
    contour : Contour
    xy : array_like, shape (m, 2)
        Mouth positions in metres.
    tolerance : float
        Largest allowed distance in metres from a mouth to the contour.

    Returns
    -------
    ndarray of float64, shape (m, 2)
        The nearest contour points, in the given order.

    Raises
    ------
    ParameterError
        If a mouth lies farther than ``tolerance`` from the contour, or two mouths
        snap onto the same point.

    Examples
    --------
    >>> c = Contour.from_points([(0, 0), (100, 0), (100, 100), (0, 100), (0, 0)])
    >>> check_mouths(c, [(50, 3), (101, 40)], tolerance=5.0).tolist()
    [[50.0, 0.0], [100.0, 40.0]]
    >>> check_mouths(c, [(50, 3), (50, 50)], tolerance=5.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    landforge.core.errors.ParameterError: key 'mouths': mouth 1 at (50, 50) is 50 m from ...
    """
    tol = float(tolerance)
    if not math.isfinite(tol) or tol < 0:
        raise ParameterError(f"tolerance {tolerance!r} must be a number >= 0", key="tolerance")
    a = np.asarray(xy, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 1:
        raise ParameterError(f"mouths must be a (m, 2) array, m >= 1; got {a.shape}", key="mouths")
    if not np.isfinite(a).all():
        raise ParameterError("mouths have non-finite coordinates", key="mouths")
    d = contour.distance(a)
    s, foot = contour.project(a)
    bad = np.flatnonzero(d > tol)
    if bad.size:
        i = int(bad[0])
        raise ParameterError(
            f"mouth {i} at {_xy(*a[i])} is {_metres(d[i])} m from the contour; "
            f"mouths must lie on it (within {tol:g} m)",
            key="mouths",
        )
    if a.shape[0] > 1:
        order = np.argsort(s, kind="stable")
        ss = s[order]
        gaps = np.diff(np.concatenate([ss, [ss[0] + contour.length]]))
        close = np.flatnonzero(gaps <= 1e-9 * contour.length)
        if close.size:
            k = int(close[0])
            i, j = sorted((int(order[k]), int(order[(k + 1) % len(order)])))
            raise ParameterError(
                f"mouths {i} and {j} coincide at {_xy(*foot[i])}; give each mouth its own place",
                key="mouths",
            )
    return foot


def check_sketch(
    contour: Contour, polyline: ArrayLike, *, index: int, eta: float
) -> NDArray[np.float64]:
    """Validate a sketched river and snap its mouth onto the contour.

    The polyline runs from its mouth upstream. Its first point must lie within ``eta``
    metres of the contour and is moved onto it; every later point must be inside Ω and
    every segment inside Ω (see :meth:`Contour.segment_inside`); the polyline must not
    cross itself. Repeated consecutive points are dropped.

    Parameters
    ----------
    contour : Contour
    polyline : array_like, shape (k, 2)
        Points in metres, mouth first, ``k >= 2``.
    index : int
        Number of the sketch, for messages.
    eta : float
        Snapping tolerance in metres for the mouth (the growth's η, 3/4 of the edge
        length in the paper, is a natural choice).

    Returns
    -------
    ndarray of float64, shape (k', 2)
        The polyline with its first point on the contour.

    Raises
    ------
    ParameterError
        (key ``sketches``) if the mouth is off the contour, the river leaves Ω or
        crosses itself.

    Examples
    --------
    >>> c = Contour.from_points([(0, 0), (100, 0), (100, 100), (0, 100), (0, 0)])
    >>> check_sketch(c, [(50, -2), (50, 40), (60, 80)], index=0, eta=5.0).tolist()
    [[50.0, 0.0], [50.0, 40.0], [60.0, 80.0]]
    >>> check_sketch(c, [(50, 0), (50, 40), (130, 50)], index=0, eta=5.0)
    Traceback (most recent call last):
    ...
    landforge.core.errors.ParameterError: key 'sketches': ... leaves the domain near (100, 46.25)
    """
    tol = float(eta)
    if not math.isfinite(tol) or tol < 0:
        raise ParameterError(f"eta {eta!r} must be a number >= 0", key="eta")
    a = np.asarray(polyline, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 2:
        raise ParameterError(
            f"sketched river {index} must be a (k, 2) polyline with k >= 2; got {a.shape}",
            key="sketches",
        )
    if not np.isfinite(a).all():
        raise ParameterError(f"sketched river {index} has non-finite points", key="sketches")
    keep = np.concatenate([[True], np.any(a[1:] != a[:-1], axis=1)])
    a = a[keep].copy()
    if a.shape[0] < 2:
        raise ParameterError(
            f"sketched river {index} has fewer than 2 distinct points", key="sketches"
        )
    d0 = float(contour.distance(a[0]))
    if d0 > tol:
        raise ParameterError(
            f"sketched river {index} starts at {_xy(*a[0])}, {_metres(d0)} m from the contour; "
            f"its first point is its mouth and must lie on the contour (within {tol:g} m)",
            key="sketches",
        )
    _s, foot = contour.project(a[0])
    a[0] = foot
    seg_ok = contour.segment_inside(a[:-1], a[1:])
    pt_ok = contour.contains(a[1:])
    for q in range(a.shape[0] - 1):
        if not (seg_ok[q] and pt_ok[q]):
            x, y = _leaving_point(contour, a[q], a[q + 1])
            raise ParameterError(
                f"sketched river {index} leaves the domain near {_xy(x, y)}", key="sketches"
            )
    line = shapely.LineString(a)
    if not shapely.is_simple(line):
        x, y = _self_crossing(a)
        raise ParameterError(
            f"sketched river {index} crosses itself near {_xy(x, y)}", key="sketches"
        )
    return a


def _leaving_point(contour: Contour, a: NDArray, b: NDArray) -> tuple[float, float]:
    """Where segment ``a b`` first meets the contour after ``a`` (for messages)."""
    hit = shapely.intersection(shapely.LineString([a, b]), contour.polygon.exterior)
    pts = shapely.get_coordinates(hit)
    if pts.size:
        d = np.hypot(pts[:, 0] - a[0], pts[:, 1] - a[1])
        far = d > 1e-9 * max(contour._idx.scale, 1.0)
        if far.any():
            p = pts[far][np.argmin(d[far])]
            return float(p[0]), float(p[1])
    return float(b[0]), float(b[1])


def _self_crossing(a: NDArray) -> tuple[float, float]:
    """A point where the polyline ``a`` meets itself (for messages)."""
    for i in range(a.shape[0] - 1):
        si = shapely.LineString(a[i : i + 2])
        for j in range(i + 2, a.shape[0] - 1):
            hit = shapely.intersection(si, shapely.LineString(a[j : j + 2]))
            if not hit.is_empty:
                p = shapely.get_coordinates(hit)[0]
                return float(p[0]), float(p[1])
    return float(a[0, 0]), float(a[0, 1])  # pragma: no cover - folds back on a neighbour


# ---- scalar fields --------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ScalarField:
    """A scalar map over the plane (river slope, terrain slope λ), sampled anywhere.

    Build it with :meth:`constant`, :meth:`from_grid`, :meth:`from_image` or
    :meth:`noise`; :meth:`coerce` turns a number into a constant field.

    Attributes
    ----------
    kind : str
        ``"constant"``, ``"grid"`` or ``"noise"``.
    value : float
        The value of a constant field.
    grid : ndarray of float64 or None
        Grid values (rows along ``y``), read-only.
    origin, spacing : (float, float)
        World position of the centre of grid cell ``(0, 0)`` and the cell spacing
        in ``x`` and ``y``.
    lo, hi, wavelength, seed, octaves
        Noise range and parameters.
    source : str
        Image path of a field read from a file.

    Examples
    --------
    >>> f = ScalarField.from_grid([[0.0, 1.0], [2.0, 3.0]], cell_size=10.0, origin=(0, 0))
    >>> f.sample([[5.0, 5.0], [-9.0, 0.0], [10.0, 99.0]]).tolist()
    [1.5, 0.0, 3.0]
    """

    kind: str
    value: float = 0.0
    grid: NDArray[np.float64] | None = field(default=None, repr=False)
    origin: tuple[float, float] = (0.0, 0.0)
    spacing: tuple[float, float] = (1.0, 1.0)
    lo: float = 0.0
    hi: float = 0.0
    wavelength: float = 0.0
    seed: int = 0
    octaves: int = 4
    source: str = ""

    @classmethod
    def constant(cls, value: float) -> ScalarField:
        """The same ``value`` everywhere.

        Examples
        --------
        >>> ScalarField.constant(0.1).sample([[0, 0], [5e4, 1e3]]).tolist()
        [0.1, 0.1]
        """
        v = float(value)
        if not math.isfinite(v):
            raise ParameterError(f"value {value!r} must be a finite number", key="value")
        return cls(kind="constant", value=v)

    @classmethod
    def coerce(cls, value: float | ScalarField) -> ScalarField:
        """``value`` itself if it is a field, else the constant field of the number.

        Examples
        --------
        >>> ScalarField.coerce(0.2).kind
        'constant'
        """
        return value if isinstance(value, ScalarField) else cls.constant(value)

    @classmethod
    def from_grid(
        cls,
        values: ArrayLike,
        *,
        cell_size: float,
        origin: Sequence[float] = (0.0, 0.0),
    ) -> ScalarField:
        """Bilinear interpolation of a grid, constant beyond its outer cell centres.

        Parameters
        ----------
        values : array_like, shape (rows, cols)
            Finite values; cell ``(r, c)`` is centred at ``(origin[0] + c * cell_size,
            origin[1] + r * cell_size)``.
        cell_size : float
            Cell spacing in metres.
        origin : (float, float)
            Centre of cell ``(0, 0)``.

        Examples
        --------
        >>> f = ScalarField.from_grid([[0.0, 1.0]], cell_size=2.0, origin=(1.0, 0.0))
        >>> f.sample([[2.0, 0.0]]).tolist()
        [0.5]
        """
        g = np.array(values, dtype=np.float64)
        if g.ndim != 2 or g.size == 0:
            raise ParameterError(
                f"values must be a non-empty 2-D grid; got {g.shape}", key="values"
            )
        if not np.isfinite(g).all():
            raise ParameterError("values must be finite", key="values")
        cs = _positive(cell_size, "cell_size")
        ox, oy = _pair(origin, "origin", positive=False)
        g.setflags(write=False)
        return cls(kind="grid", grid=g, origin=(ox, oy), spacing=(cs, cs))

    @classmethod
    def from_image(
        cls,
        path: str | os.PathLike[str],
        *,
        lo: float,
        hi: float,
        extent: Sequence[float],
        origin: Sequence[float] = (0.0, 0.0),
    ) -> ScalarField:
        """A greyscale image stretched over a rectangle, black ``lo`` and white ``hi``.

        The image is read as seen: its top row is the rectangle's north edge (largest
        ``y``). Pixel ``(row, col)`` covers its share of the rectangle ``origin ..
        origin + extent``; values are interpolated bilinearly between pixel centres.
        8- and 16-bit images are scaled by 255 and 65535; float images (TIFF, PIL mode
        ``F``) must lie in [0, 1]; colour images are converted to grey. PNG and other
        formats are read with pillow, TIFF with tifffile.

        Parameters
        ----------
        path : str or path-like
        lo, hi : float
            Values of black and white.
        extent : (float, float)
            Width and height of the rectangle in metres.
        origin : (float, float)
            Lower-left corner of the rectangle.

        Raises
        ------
        InputFileError
            If the file cannot be read as an image.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> from PIL import Image
        >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.png"
        >>> Image.fromarray(np.array([[255, 255], [0, 0]], np.uint8)).save(p)
        >>> f = ScalarField.from_image(p, lo=0.0, hi=0.2, extent=(100.0, 100.0))
        >>> f.sample([[50.0, 10.0], [50.0, 50.0], [50.0, 90.0]]).round(6).tolist()
        [0.0, 0.1, 0.2]
        """
        vlo, vhi = float(lo), float(hi)
        if not (math.isfinite(vlo) and math.isfinite(vhi)):
            raise ParameterError(f"lo {lo!r} and hi {hi!r} must be finite", key="lo")
        w, h = _pair(extent, "extent", positive=True)
        ox, oy = _pair(origin, "origin", positive=False)
        p = Path(os.fspath(path))
        grey = _read_grey(p)
        rows, cols = grey.shape
        g = vlo + grey[::-1] * (vhi - vlo)
        g = np.ascontiguousarray(g)
        g.setflags(write=False)
        dx, dy = w / cols, h / rows
        return cls(
            kind="grid",
            grid=g,
            origin=(ox + 0.5 * dx, oy + 0.5 * dy),
            spacing=(dx, dy),
            source=str(p),
        )

    @classmethod
    def noise(
        cls, lo: float, hi: float, *, wavelength: float, seed: int, octaves: int = 4
    ) -> ScalarField:
        """Perlin fBm (:func:`landforge.noise.fbm_points`) mapped from [-1, 1] onto
        [lo, hi].

        Parameters
        ----------
        lo, hi : float
            Range of the values, ``lo <= hi``.
        wavelength : float
            Wavelength of the first octave in metres.
        seed : int
            Noise seed.
        octaves : int
            Number of octaves, at least 1.

        Examples
        --------
        >>> f = ScalarField.noise(0.05, 0.2, wavelength=5000.0, seed=3)
        >>> v = f.sample(np.random.default_rng(0).uniform(0, 5e4, (100, 2)))
        >>> bool(v.min() >= 0.05 and v.max() <= 0.2 and v.std() > 0)
        True
        """
        vlo, vhi = float(lo), float(hi)
        if not (math.isfinite(vlo) and math.isfinite(vhi)) or vlo > vhi:
            raise ParameterError(
                f"noise range [{lo!r}, {hi!r}] must be finite with lo <= hi", key="lo"
            )
        wl = _positive(wavelength, "wavelength")
        if isinstance(octaves, bool) or int(octaves) != octaves or octaves < 1:
            raise ParameterError(f"octaves {octaves!r} must be an integer >= 1", key="octaves")
        return cls(
            kind="noise", lo=vlo, hi=vhi, wavelength=wl, seed=int(seed), octaves=int(octaves)
        )

    def sample(self, xy: ArrayLike) -> NDArray[np.float64]:
        """The field's values at points ``xy`` of shape ``(..., 2)``; shape ``(...)``.

        Examples
        --------
        >>> ScalarField.constant(2.0).sample([0.0, 0.0]).tolist()
        2.0
        """
        pts, shape = _points(xy)
        if self.kind == "constant":
            out = np.full(pts.shape[0], self.value)
        elif self.kind == "grid":
            assert self.grid is not None
            ox, oy = self.origin
            dx, dy = self.spacing
            out = _k.bilinear(self.grid, pts, ox, oy, dx, dy)
        else:
            from landforge.noise import fbm_points

            v = fbm_points(
                pts[:, 0],
                pts[:, 1],
                wavelength=self.wavelength,
                octaves=self.octaves,
                seed=self.seed,
            ).astype(np.float64)
            out = np.clip(self.lo + 0.5 * (v + 1.0) * (self.hi - self.lo), self.lo, self.hi)
        return out.reshape(shape)

    def validate(
        self,
        name: str,
        lo: float,
        hi: float,
        bounds: Sequence[float] | None = None,
        *,
        lo_open: bool = False,
        hi_open: bool = False,
    ) -> ScalarField:
        """Check that the field's values lie in the interval from ``lo`` to ``hi``.

        The values checked are: a constant's value; a grid's values; a noise field's
        declared range; and, when ``bounds = (xmin, ymin, xmax, ymax)`` is given, the
        field sampled on a 64 x 64 lattice over it.

        Parameters
        ----------
        name : str
            Parameter name for the message and the error key.
        lo, hi : float
            Interval ends.
        bounds : (float, float, float, float), optional
            Region to sample, e.g. :attr:`Contour.bounds`.
        lo_open, hi_open : bool
            Whether ``lo`` / ``hi`` themselves are excluded.

        Returns
        -------
        ScalarField
            ``self``, for chaining.

        Raises
        ------
        ParameterError
            Naming the value farthest outside the interval.

        Examples
        --------
        >>> ScalarField.constant(0.4).validate("terrain_slope", 0.0, 0.25)
        Traceback (most recent call last):
        ...
        landforge.core.errors.ParameterError: key 'terrain_slope': ... 0.4 is outside [0, 0.25]
        """
        vals = [np.array([self.value])] if self.kind == "constant" else []
        if self.grid is not None:
            vals.append(self.grid.reshape(-1))
        if self.kind == "noise":
            vals.append(np.array([self.lo, self.hi]))
        if bounds is not None:
            try:
                x0, y0, x1, y1 = (float(b) for b in bounds)
            except (TypeError, ValueError):
                raise ParameterError(
                    f"bounds {bounds!r} must be (xmin, ymin, xmax, ymax)", key="bounds"
                ) from None
            gx, gy = np.meshgrid(np.linspace(x0, x1, 64), np.linspace(y0, y1, 64))
            vals.append(self.sample(np.stack([gx, gy], axis=-1)).reshape(-1))
        v = np.concatenate(vals)
        interval = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        if not np.isfinite(v).all():
            raise ParameterError(f"{name} has non-finite values", key=name)
        vmin, vmax = float(v.min()), float(v.max())
        below = vmin < lo or (lo_open and vmin <= lo)
        above = vmax > hi or (hi_open and vmax >= hi)
        if below or above:
            if below and above:
                worst = vmin if (lo - vmin) >= (vmax - hi) else vmax
            else:
                worst = vmin if below else vmax
            raise ParameterError(f"{name} {worst:g} is outside {interval}", key=name)
        return self


def check_range(
    field: ScalarField | float,
    name: str,
    lo: float,
    hi: float,
    bounds: Sequence[float] | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> ScalarField:
    """:meth:`ScalarField.validate` on ``field`` (a number is made a constant field).

    The terrain slope λ must lie in ``[0, 0.25]`` (:data:`TERRAIN_SLOPE_RANGE`); the
    river slope in ``(0, 1]`` (``lo_open=True``).

    Examples
    --------
    >>> check_range(0.1, "terrain_slope", *TERRAIN_SLOPE_RANGE).value
    0.1
    >>> check_range(0.0, "river_slope", *RIVER_SLOPE_RANGE, lo_open=True)
    Traceback (most recent call last):
    ...
    landforge.core.errors.ParameterError: key 'river_slope': river_slope 0 is outside (0, 1]
    """
    f = ScalarField.coerce(field)
    return f.validate(name, lo, hi, bounds=bounds, lo_open=lo_open, hi_open=hi_open)


def _read_grey(path: Path) -> NDArray[np.float64]:
    """A greyscale image file as float64 in [0, 1], row 0 at the top of the picture."""
    if not path.is_file():
        raise InputFileError(f"cannot read image '{path}': no such file")
    arr: NDArray[Any]
    if path.suffix.lower() in (".tif", ".tiff"):
        import tifffile

        try:
            arr = np.asarray(tifffile.imread(path))
        except Exception as exc:  # tifffile raises many types on bad files
            raise InputFileError(f"cannot read TIFF image '{path}': {exc}") from None
        if arr.ndim == 3 and arr.shape[-1] in (3, 4):
            arr = arr[..., :3].astype(np.float64).mean(axis=-1).astype(arr.dtype)
    else:
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as img:
                img.load()
                if img.mode in ("I;16", "I;16B", "I;16L"):
                    arr = np.asarray(img, dtype=np.uint16)
                elif img.mode == "I":
                    arr = np.asarray(img, dtype=np.float64) / 65535.0
                elif img.mode == "F":
                    arr = np.asarray(img, dtype=np.float64)
                else:
                    arr = np.asarray(img.convert("L"))
        except (OSError, UnidentifiedImageError, ValueError) as exc:
            raise InputFileError(f"cannot read image '{path}': {exc}") from None
    if arr.ndim != 2 or arr.size == 0:
        raise ParameterError(f"image '{path}' must be greyscale; got shape {arr.shape}", key="path")
    if arr.dtype == np.uint8:
        out = arr.astype(np.float64) / 255.0
    elif arr.dtype == np.uint16:
        out = arr.astype(np.float64) / 65535.0
    elif np.issubdtype(arr.dtype, np.floating):
        out = arr.astype(np.float64)
        if not np.isfinite(out).all() or out.min() < 0.0 or out.max() > 1.0:
            raise ParameterError(
                f"image '{path}' holds float values outside [0, 1]; scale it to [0, 1]",
                key="path",
            )
    else:
        raise ParameterError(f"image '{path}' has unsupported type {arr.dtype}", key="path")
    return out
