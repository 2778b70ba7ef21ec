"""The dual mesh of a polygon map: Delaunay triangles and their Voronoi cells.

Naming follows mapgen4's dual mesh: *regions* ``r`` are the sites (Voronoi cells),
*triangles* ``t`` are the Delaunay triangles (their Voronoi vertices), and *sides*
``s`` are the half-edges, three per triangle, ``s = 3 t + k``. Side ``s`` runs from
region ``triangles_s[s]`` to region ``triangles_s[next_s(s)]``; ``halfedges_s[s]``
is the opposite side in the neighbouring triangle, or -1 on the convex hull.
Triangles are counter-clockwise in (x, y).

Regions ``0 .. num_solid_regions - 1`` are the map's real sites; the others are
*ghost* regions (mirror images of sites near the border) that close the mesh, so
every solid region's Voronoi cell is a whole polygon clipped exactly to the map
rectangle and no solid region lies on the hull. A triangle is *solid* when at
least one corner is a solid region; the Voronoi polygon of solid region ``r`` is
the ring of ``vertex_t`` of the triangles around it, in counter-clockwise order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from landforge.core import _mesh_kernels as _mk
from landforge.core.errors import ShapeError

__all__ = ["DualMesh"]


def _frozen(a: NDArray[np.generic]) -> NDArray[np.generic]:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False, repr=False)
class DualMesh:
    """A Delaunay triangulation with its Voronoi dual, as flat arrays.

    Parameters
    ----------
    points_r : ndarray of float64, shape (R, 2)
        ``(x, y)`` of every region's site in metres relative to the map's lower-left
        corner (``origin`` places it in the world); solid regions first.
    triangles_s : ndarray of int32, shape (S,)
        Region at the start of each side; ``S = 3 T``.
    halfedges_s : ndarray of int32, shape (S,)
        Opposite side, or -1 where the side is on the hull.
    num_solid_regions : int
        Number of real (non-ghost) regions.
    vertex_t : ndarray of float64, shape (T, 2)
        Voronoi vertex of each triangle (circumcentre or centroid).
    extent : tuple of float
        Map ``(width, height)`` in metres; solid sites lie in ``[0, width] x [0, height]``
        relative to ``origin``.
    origin : tuple of float
        World ``(x, y)`` of the map's lower-left corner, metres.
    source_r : ndarray of int32, shape (R,), optional
        The solid region each region copies its values from: itself for solid
        regions, the mirrored site for ghosts (so ``values_r[source_r]`` extends any
        per-region field over the ghosts). Default: every region is its own source.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    >>> m = DualMesh(pts, np.array([0, 1, 2], np.int32), np.array([-1, -1, -1], np.int32),
    ...              3, np.array([[0.5, 0.5]]), (1.0, 1.0))
    >>> m.num_triangles, m.num_sides, [int(m.r_end_s(s)) for s in range(3)]
    (1, 3, [1, 2, 0])
    """

    points_r: NDArray[np.float64]
    triangles_s: NDArray[np.int32]
    halfedges_s: NDArray[np.int32]
    num_solid_regions: int
    vertex_t: NDArray[np.float64]
    extent: tuple[float, float]
    origin: tuple[float, float] = (0.0, 0.0)
    source_r: NDArray[np.int32] | None = None
    _cache: dict[str, NDArray[np.generic]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        pts = np.asarray(self.points_r, dtype=np.float64)
        tri = np.asarray(self.triangles_s, dtype=np.int32)
        half = np.asarray(self.halfedges_s, dtype=np.int32)
        vert = np.asarray(self.vertex_t, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ShapeError(f"points_r must have shape (R, 2); got {pts.shape}")
        if tri.ndim != 1 or tri.size % 3 or half.shape != tri.shape:
            raise ShapeError(
                f"triangles_s and halfedges_s must be equal 1-D arrays of 3T sides; "
                f"got {tri.shape} and {half.shape}"
            )
        if vert.shape != (tri.size // 3, 2):
            raise ShapeError(f"vertex_t must have shape ({tri.size // 3}, 2); got {vert.shape}")
        ns = int(self.num_solid_regions)
        if not 0 <= ns <= pts.shape[0]:
            raise ShapeError(f"num_solid_regions {ns} is outside 0..{pts.shape[0]}")
        src = (
            np.arange(pts.shape[0], dtype=np.int32)
            if self.source_r is None
            else np.asarray(self.source_r, dtype=np.int32)
        )
        if src.shape != (pts.shape[0],) or (
            src.size and (src.min() < 0 or src.max() >= pts.shape[0])
        ):
            raise ShapeError(f"source_r must hold {pts.shape[0]} region indices")
        object.__setattr__(self, "source_r", _frozen(src))
        object.__setattr__(self, "points_r", _frozen(pts))
        object.__setattr__(self, "triangles_s", _frozen(tri))
        object.__setattr__(self, "halfedges_s", _frozen(half))
        object.__setattr__(self, "vertex_t", _frozen(vert))
        object.__setattr__(self, "num_solid_regions", ns)
        object.__setattr__(self, "extent", (float(self.extent[0]), float(self.extent[1])))
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))

    def __repr__(self) -> str:
        w, h = self.extent
        return (
            f"DualMesh({self.num_solid_regions} solid + "
            f"{self.num_regions - self.num_solid_regions} ghost regions, "
            f"{self.num_triangles} triangles, {w:g} x {h:g} m)"
        )

    # ---- sizes -----------------------------------------------------------------------

    @property
    def num_regions(self) -> int:
        """Number of regions, ghosts included."""
        return int(self.points_r.shape[0])

    @property
    def num_sides(self) -> int:
        """Number of sides (half-edges)."""
        return int(self.triangles_s.size)

    @property
    def num_triangles(self) -> int:
        """Number of triangles."""
        return int(self.triangles_s.size // 3)

    # ---- side arithmetic (scalars or arrays) -------------------------------------------

    @staticmethod
    def t_of_s(s: NDArray[np.integer] | int) -> NDArray[np.integer] | int:
        """Triangle of side ``s``."""
        return s // 3

    @staticmethod
    def next_s(s: NDArray[np.integer] | int) -> NDArray[np.integer] | int:
        """Next side counter-clockwise in the same triangle."""
        return s - s % 3 + (s + 1) % 3

    @staticmethod
    def prev_s(s: NDArray[np.integer] | int) -> NDArray[np.integer] | int:
        """Previous side in the same triangle."""
        return s - s % 3 + (s + 2) % 3

    def r_begin_s(self, s: NDArray[np.integer] | int) -> NDArray[np.int32] | np.int32:
        """Region where side ``s`` starts."""
        return self.triangles_s[s]

    def r_end_s(self, s: NDArray[np.integer] | int) -> NDArray[np.int32] | np.int32:
        """Region where side ``s`` ends."""
        return self.triangles_s[self.next_s(s)]

    # ---- derived arrays (computed once, cached, read-only) -----------------------------

    def _cached(self, key: str, make: object) -> NDArray[np.generic]:
        got = self._cache.get(key)
        if got is None:
            got = _frozen(make())  # type: ignore[operator]
            self._cache[key] = got
        return got

    @property
    def r_t(self) -> NDArray[np.int32]:
        """The three regions of every triangle, shape (T, 3)."""
        return self._cached("r_t", lambda: self.triangles_s.reshape(-1, 3))  # type: ignore[return-value]

    @property
    def is_solid_t(self) -> NDArray[np.bool_]:
        """True for triangles with at least one solid corner."""
        return self._cached(  # type: ignore[return-value]
            "is_solid_t", lambda: (self.r_t < self.num_solid_regions).any(axis=1)
        )

    @property
    def t_neighbors(self) -> NDArray[np.int32]:
        """Triangle across each side of every triangle, shape (T, 3); -1 on the hull."""

        def make() -> NDArray[np.int32]:
            h = self.halfedges_s
            out = np.where(h >= 0, h // 3, -1).astype(np.int32)
            return out.reshape(-1, 3)

        return self._cached("t_neighbors", make)  # type: ignore[return-value]

    @property
    def s_of_r(self) -> NDArray[np.int32]:
        """One side starting at each region (the lowest-numbered), shape (R,); -1 if none."""

        def make() -> NDArray[np.int32]:
            out = np.full(self.num_regions, np.iinfo(np.int32).max, dtype=np.int64)
            np.minimum.at(out, self.triangles_s, np.arange(self.num_sides))
            out[out == np.iinfo(np.int32).max] = -1
            return out.astype(np.int32)

        return self._cached("s_of_r", make)  # type: ignore[return-value]

    def _region_csr(self) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
        # every side s gives the neighbour pair (begin, end); interior edges appear once
        # per direction, hull edges once, so those are added reversed too
        ptr, idx = _mk.region_csr(self.triangles_s, self.halfedges_s, self.num_regions)
        return ptr, idx

    @property
    def neighbors_indptr_r(self) -> NDArray[np.int32]:
        """CSR row pointers of region adjacency, shape (R + 1,)."""
        if "nbr_ptr" not in self._cache:
            ptr, idx = self._region_csr()
            self._cache["nbr_ptr"], self._cache["nbr_idx"] = _frozen(ptr), _frozen(idx)
        return self._cache["nbr_ptr"]  # type: ignore[return-value]

    @property
    def neighbors_r(self) -> NDArray[np.int32]:
        """CSR column indices of region adjacency (sorted per region)."""
        _ = self.neighbors_indptr_r
        return self._cache["nbr_idx"]  # type: ignore[return-value]

    @property
    def is_border_r(self) -> NDArray[np.bool_]:
        """True for solid regions next to a ghost region (their cells touch the map edge)."""

        def make() -> NDArray[np.bool_]:
            ptr, idx = self.neighbors_indptr_r, self.neighbors_r
            owner = np.repeat(np.arange(self.num_regions), np.diff(ptr))
            ghost_nbr = idx >= self.num_solid_regions
            out = np.zeros(self.num_regions, dtype=bool)
            out[owner[ghost_nbr]] = True
            out[self.num_solid_regions :] = False
            return out

        return self._cached("is_border_r", make)  # type: ignore[return-value]

    @property
    def area_r(self) -> NDArray[np.float64]:
        """Area of every region's Voronoi cell in m² (0 for ghost regions).

        The cell of solid region ``r`` is the fan of triangles (site, vertex of the
        triangle of side ``s``, vertex of the triangle across ``s``) over the sides
        ``s`` starting at ``r``.
        """

        return self._moments()[0]

    @property
    def centroid_r(self) -> NDArray[np.float64]:
        """Centroid of every solid region's Voronoi cell, shape (R, 2); ghosts keep their site."""

        return self._moments()[1]

    def _moments(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(area_r, centroid_r)``, computed together once."""
        if "area_r" not in self._cache:
            area, moment = _cell_moments(self)
            centroid = self.points_r.copy()
            ok = area > 0
            centroid[ok] = moment[ok] / area[ok, None]
            self._cache["area_r"] = _frozen(area)
            self._cache["centroid_r"] = _frozen(centroid)
        return self._cache["area_r"], self._cache["centroid_r"]  # type: ignore[return-value]

    def polygon_r(self, r: int) -> NDArray[np.float64]:
        """The Voronoi polygon of solid region ``r``, counter-clockwise, shape (k, 2)."""
        if not 0 <= r < self.num_solid_regions:
            raise ShapeError(f"region {r} is not a solid region (0..{self.num_solid_regions - 1})")
        s0 = int(self.s_of_r[r])
        ring = []
        s = s0
        while True:
            ring.append(int(self.t_of_s(s)))
            # the side entering r in the same triangle, then across to the next triangle
            opp = int(self.halfedges_s[int(self.prev_s(s))])
            if opp < 0:
                raise ShapeError(f"region {r} lies on the hull; its cell is not closed")
            s = opp
            if s == s0:
                break
        return self.vertex_t[np.array(ring)]


def _cell_moments(mesh: DualMesh) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact area and first moment of every region's cell (ghost regions get 0).

    Side ``s`` starts at ``r``; the Voronoi edge dual to ``s`` runs from the vertex of
    the triangle across ``s`` to the vertex of ``s``'s own triangle, counter-clockwise
    about ``r``, so the cell is the fan of triangles (site, that edge).
    """
    area, moment = _mk.cell_moments(
        mesh.points_r,
        mesh.vertex_t,
        mesh.triangles_s,
        mesh.halfedges_s,
        mesh.num_solid_regions,
        mesh.num_regions,
    )
    return np.asarray(area, dtype=np.float64), np.asarray(moment, dtype=np.float64)
