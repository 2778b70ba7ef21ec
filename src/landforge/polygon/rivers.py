"""Rivers and lakes of a polygon map, routed along the Voronoi edges.

Water moves between Voronoi vertices (the Delaunay triangles ``t`` of a
:class:`~landforge.core.mesh.DualMesh`) along the Voronoi edges that join them, as in
Amit Patel's mapgen4 and in "From Chaos to Continents" (the issue's seed paper). That
paper links every vertex to its lowest neighbour, which leaves pits and loops; here the
links come from a priority-flood (Barnes, Lehman & Mulla 2014) over the triangle graph
instead, so **every land vertex drains to the sea** (or, on a map with no sea at all,
to the floor of a closed basin) along a path that never revisits a vertex:

1. :func:`route_mesh` floods inwards from the coast in order of rising (filled) height.
   Each vertex's receiver ``downslope_t`` is the neighbour it was reached from, its
   ``filled_t`` the level at which water leaves it. Depressions fill to their spill
   level and become flat lakes, each with exactly one outlet.
2. :func:`accumulate` sums rainfall times catchment area down the receiver tree in one
   reversed sweep of the flood's order.
3. :func:`river_widths` turns flow into width with Leopold & Maddock's hydraulic
   geometry ``w = a Q^b`` (b about 0.5); :func:`river_segments` lists the Voronoi edges
   that carry a river for drawing and export.

:func:`mesh_rivers` runs all three and returns a :class:`MeshRivers`.

Which triangles take part
-------------------------
Only *solid* triangles (``mesh.is_solid_t``: at least one corner is a real site) are
routed; triangles made only of ghost regions lie outside the map and are inert (no
receiver, no flow). Among the solid ones ``ocean_t`` marks the sea (the outlets) and the
rest is land.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from landforge.core.errors import ParameterError
from landforge.core.mesh import DualMesh
from landforge.polygon._river_kernels import (
    accumulate_kernel,
    catchment_kernel,
    check_tree,
    label_components,
    priority_flood,
)

__all__ = [
    "MeshRivers",
    "accumulate",
    "lake_t_from_fill",
    "mesh_rivers",
    "river_regions",
    "river_segments",
    "river_widths",
    "route_mesh",
    "vertex_catchment_area",
]

DEFAULT_EPSILON = 1e-6
DEFAULT_THRESHOLD = 1e6
DEFAULT_WIDTH_SCALE = 5.0


# ---- checks ------------------------------------------------------------------------------


def _per_triangle(mesh: DualMesh, value: object, key: str, dtype: type) -> NDArray[np.generic]:
    a = np.asarray(value)
    if a.shape != (mesh.num_triangles,):
        raise ParameterError(
            f"must hold one value per triangle, shape ({mesh.num_triangles},); got {a.shape}",
            key=key,
        )
    if dtype is np.bool_:
        if a.dtype != np.bool_:
            raise ParameterError(f"must be a boolean array; got dtype {a.dtype}", key=key)
        return np.ascontiguousarray(a)
    a = np.ascontiguousarray(a, dtype=np.float64)
    if not np.isfinite(a).all():
        bad = a[~np.isfinite(a)][0]
        raise ParameterError(f"must be finite everywhere; got {bad!r}", key=key)
    return a


def _number(value: float, key: str, *, low: float = 0.0, strict: bool = False) -> float:
    v = float(value)
    ok = np.isfinite(v) and (v > low if strict else v >= low)
    if not ok:
        rel = ">" if strict else ">="
        raise ParameterError(f"must be a finite number {rel} {low:g}; got {value!r}", key=key)
    return v


# ---- geometry ----------------------------------------------------------------------------


def vertex_catchment_area(mesh: DualMesh) -> NDArray[np.float64]:
    """Catchment area of every Voronoi vertex (triangle), in m².

    Each solid region's Voronoi cell is the fan of triangles (site, vertex, next vertex)
    over its edges; half of every fan triangle goes to each of the two vertices at the
    ends of its Voronoi edge. This splits the map exactly: the areas sum to the total
    cell area of the solid regions (ghost regions have no area), vertex by vertex the
    share of each cell nearest that corner of the cell. A vertex on the map border gets
    only the part inside the map; vertices made of ghosts only get 0.

    Parameters
    ----------
    mesh : DualMesh
        The map's mesh.

    Returns
    -------
    ndarray of float64, shape (T,)
        Area per triangle, m².

    Examples
    --------
    >>> from landforge.polygon.rivers import _demo_mesh
    >>> mesh = _demo_mesh()
    >>> a = vertex_catchment_area(mesh)
    >>> bool(np.isclose(a.sum(), mesh.area_r[: mesh.num_solid_regions].sum()))
    True
    """
    return catchment_kernel(
        mesh.points_r, mesh.vertex_t, mesh.triangles_s, mesh.halfedges_s, mesh.num_solid_regions
    )


# ---- routing -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Routing:
    downslope_t: NDArray[np.int32]
    filled_t: NDArray[np.float64]
    order_t: NDArray[np.int32]
    lake_id_t: NDArray[np.int32]
    lake_outlet: NDArray[np.int32]
    lake_level: NDArray[np.float64]
    num_terminals: int


def _route(
    mesh: DualMesh,
    elevation_t: NDArray[np.floating],
    ocean_t: NDArray[np.bool_],
    lake_t: NDArray[np.bool_] | None,
    epsilon: float,
) -> _Routing:
    elev = _per_triangle(mesh, elevation_t, "elevation_t", np.float64)
    ocean = _per_triangle(mesh, ocean_t, "ocean_t", np.bool_)
    eps = _number(epsilon, "epsilon")
    active = np.ascontiguousarray(mesh.is_solid_t)
    nbr = np.ascontiguousarray(mesh.t_neighbors)
    if lake_t is None:
        comp = np.full(mesh.num_triangles, -1, dtype=np.int32)
        comp_max = np.zeros(0, dtype=np.float64)
    else:
        lake = _per_triangle(mesh, lake_t, "lake_t", np.bool_) & active & ~ocean
        comp, count = label_components(nbr, lake)
        comp_max = np.full(count, -np.inf)
        np.maximum.at(comp_max, comp[lake], elev[lake])
    down, filled, order, lake_id, outlet, level, nl, nterm = priority_flood(
        nbr, elev, ocean, active, comp, comp_max, eps
    )
    return _Routing(down, filled, order, lake_id, outlet[:nl].copy(), level[:nl].copy(), int(nterm))


def route_mesh(
    mesh: DualMesh,
    elevation_t: NDArray[np.floating],
    ocean_t: NDArray[np.bool_],
    *,
    lake_t: NDArray[np.bool_] | None = None,
    epsilon: float = DEFAULT_EPSILON,
) -> tuple[NDArray[np.int32], NDArray[np.float64], NDArray[np.int32]]:
    """Route water between Voronoi vertices by priority-flood, so that all land drains.

    The flood starts from the sea triangles next to land, at their own heights, and
    repeatedly takes the lowest triangle ``c`` reached so far (ties by index, so the
    result is bit-identical run to run) and claims each unreached neighbour ``u``:
    ``downslope_t[u] = c`` and

    - ``u`` is *dry* when its height is at least the water level at ``c`` (``c``'s own
      height, or its lake's level if ``c`` is under water):
      ``filled_t[u] = max(elevation_t[u], filled_t[c] + epsilon)``, where, should
      ``filled_t[c] + epsilon`` round back to ``filled_t[c]`` (a tiny epsilon on a large
      height), the next float64 above ``filled_t[c]`` is used instead, so the descent
      is strict in float64 whatever the epsilon;
    - ``u`` is *submerged* when it is strictly lower than that water level: it joins
      ``c``'s lake, or starts the lake that ``c`` spills, at exactly
      ``filled_t[c]``. Lake surfaces are flat and the whole lake drains, breadth
      first, to a single outlet: the dry vertex on its shore where it spills (its
      lowest spill point, which the flood reaches first).

    So along every receiver link ``filled_t`` falls strictly from a dry land vertex and
    stays equal from a lake vertex, ``filled_t >= elevation_t`` everywhere, and every
    receiver path ends in the sea without repeating a vertex. Because the flood pops
    vertices in order of rising ``filled_t``, each vertex's receiver is its *lowest
    neighbour in filled height* (the paper's rule, applied after filling); only inside a
    caller's lake (``lake_t``) does a vertex drain to a lake neighbour instead, so that
    the lake keeps one outlet. Cost: O(T log F) for a flood front of F vertices
    (a binary heap in numba; submerged vertices go through a plain FIFO instead).

    Parameters
    ----------
    mesh : DualMesh
        The map's mesh; only solid triangles are routed.
    elevation_t : (T,) array of float
        Height of every Voronoi vertex in metres (float32 or float64, finite); typically
        the mean of its three regions' heights.
    ocean_t : (T,) array of bool
        Sea vertices: the outlets. Their receiver is -1 and their ``filled_t`` is their
        own height. With no sea at all, the lowest vertex of each part of the land that
        the sea cannot reach becomes a terminal basin (receiver -1).
    lake_t : (T,) array of bool, optional
        Lakes known in advance. Each connected group of lake vertices becomes one flat
        lake at the highest of its vertices' heights (or at its spill level, when that is
        higher), so ``filled_t >= elevation_t`` still holds; flatten lake heights
        beforehand for a lower surface. Land around it that is lower than its level is
        flooded into it. It gets one outlet like any other lake: the shore vertex that
        the flood first reaches it from.
    epsilon : float, optional
        Height step in metres (>= 0) added from a receiver to a dry donor that would
        otherwise be level with it (a flat, or a vertex just above a lake). Flats of k
        vertices rise by about ``k * epsilon``; 0 gives the smallest float64 steps.

    Returns
    -------
    downslope_t : ndarray of int32, shape (T,)
        Receiver of every triangle; -1 for the sea, terminal basins and non-solid ones.
    filled_t : ndarray of float64, shape (T,)
        Filled height in metres (lakes at their level, flats tilted by ``epsilon``).
    order_t : ndarray of int32, shape (T,)
        Every triangle once: sea and non-solid triangles first (by index), then in the
        order the flood reached them, so each receiver comes before its donors; iterate
        it reversed to accumulate.

    Examples
    --------
    >>> from landforge.polygon.rivers import _demo_mesh, _demo_terrain
    >>> mesh = _demo_mesh()
    >>> elev, ocean = _demo_terrain(mesh)
    >>> down, filled, order = route_mesh(mesh, elev, ocean)
    >>> land = mesh.is_solid_t & ~ocean
    >>> bool((down[land] >= 0).all() and (filled >= elev).all())
    True
    >>> bool((filled[land] >= filled[down[land]]).all())
    True
    """
    r = _route(mesh, elevation_t, ocean_t, lake_t, epsilon)
    return r.downslope_t, r.filled_t, r.order_t


def accumulate(
    mesh: DualMesh,
    downslope_t: NDArray[np.integer],
    order_t: NDArray[np.integer],
    weights_t: NDArray[np.floating],
) -> NDArray[np.float64]:
    """Accumulate ``weights_t`` down the receiver tree.

    ``flow_t[t]`` is ``weights_t[t]`` plus the flow of every triangle whose receiver is
    ``t``: one sweep over ``order_t`` reversed (donors before receivers), O(T).

    Parameters
    ----------
    mesh : DualMesh
        The map's mesh (for sizes).
    downslope_t : (T,) array of int
        Receivers from :func:`route_mesh` (-1 where water leaves).
    order_t : (T,) array of int
        A permutation of the triangles with every receiver before its donors.
    weights_t : (T,) array of float
        Water each triangle contributes (e.g. rain times catchment area), finite.

    Returns
    -------
    ndarray of float64, shape (T,)
        Accumulated flow, in the units of ``weights_t``.

    Raises
    ------
    ParameterError
        If ``order_t`` is not a permutation with receivers first.

    Examples
    --------
    >>> from landforge.polygon.rivers import _demo_mesh, _demo_terrain
    >>> mesh = _demo_mesh()
    >>> elev, ocean = _demo_terrain(mesh)
    >>> down, filled, order = route_mesh(mesh, elev, ocean)
    >>> w = (mesh.is_solid_t & ~ocean).astype(float)
    >>> flow = accumulate(mesh, down, order, w)
    >>> bool(np.isclose(flow[ocean].sum(), w.sum()))
    True
    """
    nt = mesh.num_triangles
    down = np.asarray(downslope_t)
    order = np.asarray(order_t)
    if down.shape != (nt,) or order.shape != (nt,):
        raise ParameterError(
            f"downslope_t and order_t must have shape ({nt},); got {down.shape} and {order.shape}",
            key="downslope_t",
        )
    down = np.ascontiguousarray(down, dtype=np.int32)
    order = np.ascontiguousarray(order, dtype=np.int32)
    w = _per_triangle(mesh, weights_t, "weights_t", np.float64)
    if not check_tree(down, order):
        raise ParameterError(
            "must list every triangle once, each receiver before its donors", key="order_t"
        )
    return accumulate_kernel(down, order, w)


def river_widths(
    flow_t: NDArray[np.floating],
    *,
    threshold: float = DEFAULT_THRESHOLD,
    width_scale_m: float = DEFAULT_WIDTH_SCALE,
    exponent: float = 0.5,
    max_width: float | None = None,
) -> NDArray[np.float32]:
    """River width from flow by hydraulic geometry (Leopold & Maddock 1953).

    ``w = width_scale_m * (Q / threshold) ** exponent`` where ``Q >= threshold`` and
    ``Q > 0``, else 0: the power law ``w = a Q^b`` with ``a = width_scale_m /
    threshold^b``, written so that the narrowest river (at the threshold) is
    ``width_scale_m`` wide whatever the units of flow. Non-decreasing in ``Q``.

    Parameters
    ----------
    flow_t : array of float
        Accumulated flow (e.g. from :func:`accumulate`), >= 0.
    threshold : float, optional
        Smallest flow that makes a river (> 0), in the units of ``flow_t``: with rain
        weight 1 this is an upstream catchment area in m² (default 1e6 = 1 km²).
    width_scale_m : float, optional
        Width in metres of a river at the threshold (> 0).
    exponent : float, optional
        The exponent b (> 0); about 0.5 in Leopold & Maddock's data.
    max_width : float, optional
        Cap in metres (> 0).

    Returns
    -------
    ndarray of float32, same shape as ``flow_t``
        Widths in metres.

    Examples
    --------
    >>> river_widths(np.array([0.0, 1.0, 4.0, 16.0]), threshold=4.0, width_scale_m=2.0)
    array([0., 0., 2., 4.], dtype=float32)
    """
    q = np.asarray(flow_t, dtype=np.float64)
    thr = _number(threshold, "threshold", strict=True)
    k = _number(width_scale_m, "width_scale_m", strict=True)
    b = _number(exponent, "exponent", strict=True)
    if not np.isfinite(q).all():
        raise ParameterError("must be finite everywhere", key="flow_t")
    on = q >= thr
    w = np.zeros(q.shape, dtype=np.float64)
    w[on] = k * (q[on] / thr) ** b
    if max_width is not None:
        cap = _number(max_width, "max_width", strict=True)
        np.minimum(w, cap, out=w)
    return w.astype(np.float32)


def lake_t_from_fill(
    elevation_t: NDArray[np.floating],
    filled_t: NDArray[np.floating],
    *,
    tolerance: float = 1e-3,
) -> NDArray[np.bool_]:
    """Vertices under water: filled more than ``tolerance`` metres above their height.

    :attr:`MeshRivers.lake_id_t` already marks every submerged vertex exactly; this is
    the depth-thresholded view (``tolerance`` > 0 hides lakes shallower than it, and the
    ``epsilon`` tilt of flats is far below the default of 1 mm).

    Parameters
    ----------
    elevation_t, filled_t : (T,) arrays of float
        Heights before and after :func:`route_mesh`, metres.
    tolerance : float, optional
        Minimum water depth in metres (>= 0).

    Returns
    -------
    ndarray of bool, shape (T,)

    Examples
    --------
    >>> lake_t_from_fill(np.array([0.0, 1.0, 2.0]), np.array([0.5, 1.0, 2.0]))
    array([ True, False, False])
    """
    e = np.asarray(elevation_t, dtype=np.float64)
    f = np.asarray(filled_t, dtype=np.float64)
    if e.shape != f.shape:
        raise ParameterError(
            f"must have the shape of elevation_t {e.shape}; got {f.shape}", key="filled_t"
        )
    tol = _number(tolerance, "tolerance")
    return (f - e) > tol


# ---- everything at once ------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class MeshRivers:
    """Routing, flow, rivers and lakes of a polygon map (per triangle = Voronoi vertex).

    Attributes
    ----------
    downslope_t : ndarray of int32, shape (T,)
        Receiver triangle; -1 for the sea, terminal basins and non-solid triangles.
    filled_t : ndarray of float64, shape (T,)
        Priority-flood filled height, metres: strictly above the receiver's for dry land,
        equal to it inside lakes (lakes are flat), never below ``elevation``.
    order_t : ndarray of int32, shape (T,)
        Topological order: sea first, then upstream; reversed, it accumulates.
    weight_t : ndarray of float64, shape (T,)
        Water each land vertex contributes: ``rain_t * area_t`` (0 on the sea).
    flow_t : ndarray of float64, shape (T,)
        Accumulated ``weight_t``: with rain as a dimensionless weight, the upstream
        catchment area in m²; with rain in m/yr, the discharge in m³/yr.
    width_t : ndarray of float32, shape (T,)
        River width in metres on the Voronoi edge ``t -> downslope_t[t]`` (0 below the
        threshold).
    lake_id_t : ndarray of int32, shape (T,)
        Lake of every submerged vertex, -1 elsewhere.
    lake_outlet : ndarray of int32, shape (L,)
        Per lake, the dry vertex through which all its water leaves (on its shore at the
        lake's level for filled depressions; -1 for a closed basin with no outlet).
    lake_level : ndarray of float64, shape (L,)
        Per lake, its water level (the ``filled_t`` of all its vertices), metres.
    lake_area : ndarray of float64, shape (L,)
        Per lake, the catchment area of its vertices, m².
    lake_size : ndarray of int64, shape (L,)
        Per lake, its number of vertices.
    num_terminals : int
        Closed basins made outlets because no sea reaches them (0 when there is a sea).

    The arrays are made read-only.
    """

    downslope_t: NDArray[np.int32]
    filled_t: NDArray[np.float64]
    order_t: NDArray[np.int32]
    weight_t: NDArray[np.float64]
    flow_t: NDArray[np.float64]
    width_t: NDArray[np.float32]
    lake_id_t: NDArray[np.int32]
    lake_outlet: NDArray[np.int32]
    lake_level: NDArray[np.float64]
    lake_area: NDArray[np.float64]
    lake_size: NDArray[np.int64]
    num_terminals: int = 0

    def __post_init__(self) -> None:
        for value in vars(self).values():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    @property
    def num_lakes(self) -> int:
        """Number of lakes."""
        return int(self.lake_outlet.size)

    @property
    def lake_t(self) -> NDArray[np.bool_]:
        """True on submerged vertices."""
        return self.lake_id_t >= 0

    @property
    def river_t(self) -> NDArray[np.bool_]:
        """True on vertices whose outgoing edge carries a river."""
        return self.width_t > 0


def mesh_rivers(
    mesh: DualMesh,
    elevation_t: NDArray[np.floating],
    ocean_t: NDArray[np.bool_],
    *,
    rain_t: NDArray[np.floating] | None = None,
    lake_t: NDArray[np.bool_] | None = None,
    area_t: NDArray[np.floating] | None = None,
    epsilon: float = DEFAULT_EPSILON,
    threshold: float = DEFAULT_THRESHOLD,
    width_scale_m: float = DEFAULT_WIDTH_SCALE,
    exponent: float = 0.5,
    max_width: float | None = None,
) -> MeshRivers:
    """Route, accumulate and size the rivers and lakes of a polygon map.

    :func:`route_mesh`, then :func:`accumulate` of ``rain_t * area_t`` over land, then
    :func:`river_widths`. See those for the rules and parameters.

    Parameters
    ----------
    mesh : DualMesh
        The map's mesh.
    elevation_t, ocean_t, lake_t, epsilon
        As in :func:`route_mesh`.
    rain_t : (T,) array of float, optional
        Rainfall weight per vertex (>= 0; default 1 everywhere), e.g. m/yr.
    area_t : (T,) array of float, optional
        Catchment area per vertex in m² (>= 0); default :func:`vertex_catchment_area`,
        which sums to the land area.
    threshold, width_scale_m, exponent, max_width
        As in :func:`river_widths`.

    Returns
    -------
    MeshRivers

    Examples
    --------
    >>> from landforge.polygon.rivers import _demo_mesh, _demo_terrain
    >>> mesh = _demo_mesh()
    >>> elev, ocean = _demo_terrain(mesh)
    >>> rv = mesh_rivers(mesh, elev, ocean, threshold=500.0)
    >>> land_area = vertex_catchment_area(mesh)[mesh.is_solid_t & ~ocean].sum()
    >>> bool(np.isclose(rv.flow_t[ocean].sum(), land_area)), bool(rv.river_t.any())
    (True, True)
    """
    rt = _route(mesh, elevation_t, ocean_t, lake_t, epsilon)
    land = np.asarray(mesh.is_solid_t) & ~np.asarray(ocean_t)
    area = (
        vertex_catchment_area(mesh)
        if area_t is None
        else _per_triangle(mesh, area_t, "area_t", np.float64)
    )
    if (area < 0).any():
        raise ParameterError(f"must be >= 0; got {area.min()!r}", key="area_t")
    weight = np.where(land, area, 0.0)
    if rain_t is not None:
        rain = _per_triangle(mesh, rain_t, "rain_t", np.float64)
        if (rain < 0).any():
            raise ParameterError(f"must be >= 0; got {rain.min()!r}", key="rain_t")
        weight = weight * rain
    flow = accumulate_kernel(rt.downslope_t, rt.order_t, weight)
    width = river_widths(
        flow,
        threshold=threshold,
        width_scale_m=width_scale_m,
        exponent=exponent,
        max_width=max_width,
    )
    width[rt.downslope_t < 0] = 0.0
    nl = rt.lake_outlet.size
    wet = rt.lake_id_t >= 0
    lake_area = np.bincount(rt.lake_id_t[wet], weights=area[wet], minlength=nl)
    lake_size = np.bincount(rt.lake_id_t[wet], minlength=nl).astype(np.int64)
    return MeshRivers(
        downslope_t=rt.downslope_t,
        filled_t=rt.filled_t,
        order_t=rt.order_t,
        weight_t=weight,
        flow_t=flow,
        width_t=width,
        lake_id_t=rt.lake_id_t,
        lake_outlet=rt.lake_outlet,
        lake_level=rt.lake_level,
        lake_area=lake_area,
        lake_size=lake_size,
        num_terminals=rt.num_terminals,
    )


# ---- vector output -----------------------------------------------------------------------


def _river_edges(rivers: MeshRivers, min_width: float, include_lakes: bool) -> NDArray[np.intp]:
    mw = _number(min_width, "min_width")
    w = rivers.width_t
    keep = (w > 0) & (w >= mw) & (rivers.downslope_t >= 0)
    if not include_lakes:
        keep &= rivers.lake_id_t < 0
    return np.flatnonzero(keep)


def river_segments(
    mesh: DualMesh, rivers: MeshRivers, *, min_width: float = 0.0, include_lakes: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float32], NDArray[np.float64]]:
    """The Voronoi edges that carry a river, for rasterising and vector export.

    One segment per river vertex ``t``, from ``mesh.vertex_t[t]`` to the vertex of its
    receiver (a river reaching the sea ends on the coast vertex), in triangle order.

    Parameters
    ----------
    mesh : DualMesh
        The map's mesh.
    rivers : MeshRivers
        From :func:`mesh_rivers`.
    min_width : float, optional
        Keep only segments at least this wide, metres (>= 0).
    include_lakes : bool, optional
        Also list the edges that leave submerged vertices (the river's course across a
        lake, to its outlet); by default a river stops where it enters a lake and starts
        again at the lake's outlet.

    Returns
    -------
    xy0, xy1 : ndarray of float64, shape (K, 2)
        Segment ends, world (x, y) metres (upstream end first).
    width : ndarray of float32, shape (K,)
        Width in metres.
    flow : ndarray of float64, shape (K,)
        Flow through the segment.

    Examples
    --------
    >>> from landforge.polygon.rivers import _demo_mesh, _demo_terrain
    >>> mesh = _demo_mesh()
    >>> elev, ocean = _demo_terrain(mesh)
    >>> rv = mesh_rivers(mesh, elev, ocean, threshold=500.0)
    >>> xy0, xy1, width, flow = river_segments(mesh, rv)
    >>> xy0.shape == xy1.shape == (width.size, 2), bool((width > 0).all())
    (True, True)
    """
    t = _river_edges(rivers, min_width, include_lakes)
    d = rivers.downslope_t[t]
    return (
        mesh.vertex_t[t].copy(),
        mesh.vertex_t[d].copy(),
        rivers.width_t[t].copy(),
        rivers.flow_t[t].copy(),
    )


def river_regions(
    mesh: DualMesh, rivers: MeshRivers, *, min_width: float = 0.0, include_lakes: bool = False
) -> NDArray[np.bool_]:
    """Regions whose cell boundary carries a river: the two cells on either bank.

    The edge ``t -> downslope_t[t]`` is the Voronoi edge dual to the Delaunay side that
    the two triangles share; its two end regions are the banks.

    Parameters
    ----------
    mesh : DualMesh
        The map's mesh.
    rivers : MeshRivers
        From :func:`mesh_rivers`.
    min_width : float, optional
        Only rivers at least this wide, metres (>= 0).
    include_lakes : bool, optional
        Count river edges across lakes too, as in :func:`river_segments`.

    Returns
    -------
    ndarray of bool, shape (R,)
        Per region, ghosts included (slice ``[:mesh.num_solid_regions]`` for the map).

    Examples
    --------
    >>> from landforge.polygon.rivers import _demo_mesh, _demo_terrain
    >>> mesh = _demo_mesh()
    >>> elev, ocean = _demo_terrain(mesh)
    >>> rv = mesh_rivers(mesh, elev, ocean, threshold=500.0)
    >>> banks = river_regions(mesh, rv)
    >>> banks.shape == (mesh.num_regions,), bool(banks.any())
    (True, True)
    """
    t = _river_edges(rivers, min_width, include_lakes)
    d = rivers.downslope_t[t]
    k = np.argmax(mesh.t_neighbors[t] == d[:, None], axis=1)
    s = 3 * t + k
    out = np.zeros(mesh.num_regions, dtype=bool)
    out[mesh.triangles_s[s]] = True
    out[mesh.triangles_s[mesh.next_s(s)]] = True
    return out


# ---- small demo inputs for the examples ----------------------------------------------------


def _demo_mesh(n: int = 12, size: float = 120.0, seed: int = 0) -> DualMesh:
    """A jittered ``n x n`` grid of sites on a square, no ghosts (for the examples only)."""
    from landforge.polygon._triangulate import triangulate_qhull

    g = np.random.default_rng(seed)
    step = size / n
    gx, gy = np.meshgrid(np.arange(n) + 0.5, np.arange(n) + 0.5)
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1) * step
    pts += g.uniform(-0.3, 0.3, pts.shape) * step
    tri, half = triangulate_qhull(pts)
    centre = pts[tri.reshape(-1, 3)].mean(axis=1)
    return DualMesh(pts, tri, half, pts.shape[0], centre, (size, size))


def _demo_terrain(mesh: DualMesh, seed: int = 1) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """A bumpy dome with pits (per triangle) and the sea around it."""
    g = np.random.default_rng(seed)
    xy = mesh.vertex_t / np.asarray(mesh.extent) - 0.5
    dome = 50.0 * (0.5 - np.hypot(xy[:, 0], xy[:, 1]))
    elev = dome + g.uniform(0.0, 8.0, mesh.num_triangles)
    return elev, elev < 5.0
