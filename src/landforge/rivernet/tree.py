"""The construction tree of the hydrology-first terrain and its evaluation (seed 002, §6.2, §7).

The terrain is a continuous function ``h(p)`` defined by a tree whose leaves are sets of
primitives and whose inner nodes combine ``(h, w)`` pairs, ``w`` being an influence weight in
[0, 1]:

* :class:`TerrainPrimitives`, a set of terrain primitives ``T_i`` with a centre ``c``, a
  radius ``r``, a height, a gradient and a roughness amplitude:
  ``h_i(p) = height_i + gradient_i . (p - c_i)`` (the paper's plateau ``c_z`` is gradient 0;
  a plane lets the blend follow the slope from river to ridge instead of terracing) and the
  paper's compact weight ``w_i(p) = (1 - d^2 / r^2)^2`` for ``d = |p - c_i| < r``, else 0.
* :class:`RiverPrimitives`, river segments ``R_j`` from ``a`` to ``b`` whose surface
  elevation runs linearly from ``za`` to ``zb``: with ``d`` the distance to the segment and
  ``t`` the clamped projection parameter, ``u_z = za + t (zb - za)`` and the paper's
  ``h = u_z + delta(d)`` with ``delta(d) = -depth * P_kind(d / half_width)`` in the bed
  (``d < half_width``), 0 beyond. The weight is 1 over the bed (it is carved fully) and the
  compact weight of the distance beyond the bed, ``(1 - ((d - hw) / (R - hw))^2)^2``, out to
  the support radius ``R``.
* :class:`Blend`, the paper's ``B(A, B)``: ``h = (wA hA + wB hB) / (wA + wB)``,
  ``w = (wA + wB) / 2`` (for ``k`` children: ``sum w h / sum w`` and the mean weight).
* :class:`Replace`, the paper's ``C(A, B)``: ``h = (1 - wB^2) hA + wB^2 hB``,
  ``w = (1 - wB) wA + wB``.

A primitive *set* is evaluated as one n-ary blend ``B({T_i})``: ``h = sum w_i h_i / sum w_i``
and ``w = 1 - prod (1 - w_i)``. This is our reading of the paper's blend of many primitives:
a lone primitive keeps its own weight, and a river bed stays fully carved (``w = 1``) where
segments overlap, whereas folding the binary mean ``(wA + wB) / 2`` would halve a river's
weight wherever only one segment reaches. A :class:`Blend` whose single child is a set is that
same n-ary blend. Where a set (or a blend) has zero total weight its height is the tree's
``background`` (the open sea floor).

Terrain sets add the roughness noise ``n(p)`` of the tree (:class:`NoiseSpec`, fBm from
:func:`landforge.noise.fbm_points`) as ``amplitude_scale * (sum w_i roughness_i / sum w_i) *
n(p)``: the paper's per-primitive ``h = c_z + n(p)`` with the amplitude blended, one noise
evaluation per point.

River cross-section profiles ``P(s)``, ``s = d / half_width``, ``P(0) = 1``, ``P(1) = 0``:

=================  =============  ==============================
Rosgen type        profile        ``P(s)``
=================  =============  ==============================
A+, A, G           V-shaped       ``1 - s``
B                  trapezoid      ``min(1, 2 (1 - s))``
C, E               rounded        ``1 - s^2``
D, DA              flat, wide     ``1 - s^4``
F                  box            ``1 - s^8``
=================  =============  ==============================

Evaluation is exact and local: coordinates are first snapped to multiples of ``2**-10`` m
(as the noise module does), every set sums its primitives in increasing index order through
a spatial index, and only primitives with a non-zero weight change the sums, so a point's
value does not depend on the region or resolution it is evaluated with: :func:`evaluate_grid`
gives, cell for cell, the float32 of what :func:`evaluate_points` gives at the cell centres,
and a window of a grid equals that window evaluated alone. Kernels run in parallel (numba)
and give the same bits for any thread count.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import zipfile
from dataclasses import dataclass, field
from functools import singledispatch
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from landforge.core.errors import InputFileError, ParameterError
from landforge.noise import fbm, fbm_points
from landforge.noise.generators import SNAP
from landforge.rivernet import _tree_kernels as _k
from landforge.rivernet.types import RosgenType

__all__ = [
    "PROFILE_OF_KIND",
    "Blend",
    "ConstructionTree",
    "Node",
    "NoiseSpec",
    "Replace",
    "RiverPrimitives",
    "TerrainPrimitives",
    "evaluate",
    "evaluate_grid",
    "evaluate_points",
    "load_tree",
    "node_count",
    "primitive_counts",
    "save_tree",
    "tree_size_bytes",
    "trees_equal",
]

FORMAT = "landforge.rivernet.tree"
VERSION = 1

PROFILE_OF_KIND = np.array(
    [
        _k.V_SHAPE,  # A_PLUS
        _k.V_SHAPE,  # A
        _k.TRAPEZOID,  # B
        _k.ROUNDED,  # C
        _k.FLAT,  # D
        _k.FLAT,  # DA
        _k.ROUNDED,  # E
        _k.BOX,  # F
        _k.V_SHAPE,  # G
    ],
    dtype=np.int8,
)
"""Cross-section profile code of each :class:`RosgenType` code (see the module table)."""

_N_KINDS = len(RosgenType)
_TILE_POINTS = 1 << 18  # cells per band of rows in evaluate_grid
_MAX_FULL_NOISE = 1 << 26  # grids up to this many cells take the noise from one fbm call


# ---- validation helpers ------------------------------------------------------------------


def _arr(value: Any, name: str, dtype: Any, shape: tuple[int, ...]) -> NDArray[Any]:
    try:
        a = np.array(value, dtype=np.float64 if dtype in (np.float32,) else None)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a numeric array", key=name) from None
    if a.shape != shape:
        raise ParameterError(f"{name} must have shape {shape}, got {a.shape}", key=name)
    if a.dtype.kind == "f" and not np.isfinite(a).all():
        raise ParameterError(f"{name} must be finite", key=name)
    if dtype is np.float32 and a.size and np.abs(a).max() > 1e30:
        raise ParameterError(f"{name} must be finite in float32 (|value| <= 1e30)", key=name)
    if dtype is not np.float32:
        if (
            a.size
            and a.dtype.kind not in "iub"
            and (a.dtype.kind != "f" or not np.array_equal(a, np.round(a)))
        ):
            raise ParameterError(f"{name} must hold integers", key=name)
        if a.size and (a.min() < np.iinfo(dtype).min or a.max() > np.iinfo(dtype).max):
            raise ParameterError(f"{name} does not fit {np.dtype(dtype).name}", key=name)
    return np.ascontiguousarray(a.astype(dtype))


def _len0(value: Any, name: str) -> int:
    a = np.asarray(value)
    if a.ndim < 1:
        raise ParameterError(f"{name} must be an array with one row per primitive", key=name)
    return int(a.shape[0])


def _freeze(obj: object, name: str, value: NDArray[Any]) -> None:
    value.setflags(write=False)
    object.__setattr__(obj, name, value)


# ---- nodes -------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class TerrainPrimitives:
    """A set of terrain primitives ``T_i`` (a leaf of the tree), stored as float32 arrays.

    Parameters
    ----------
    center : array_like, shape (n, 2)
        Centres ``c_i``, world metres.
    radius : array_like, shape (n,)
        Support radii ``r_i > 0``, metres.
    height : array_like, shape (n,)
        Elevation at the centre, metres.
    gradient : array_like, shape (n, 2), optional
        Slope ``(dh/dx, dh/dy)`` of the primitive's plane; zeros (plateaus) by default.
    roughness : array_like, shape (n,), optional
        Amplitude (metres, >= 0) of the tree's roughness noise; zeros by default.

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0], gradient=[[0.125, 0.0]])
    >>> h, w = evaluate(t, np.array([40.0, 500.0]), np.array([0.0, 0.0]))
    >>> h.tolist(), w.round(6).tolist()
    ([15.0, 0.0], [0.7056, 0.0])
    """

    center: NDArray[np.float32]
    radius: NDArray[np.float32]
    height: NDArray[np.float32]
    gradient: NDArray[np.float32] | None = None
    roughness: NDArray[np.float32] | None = None

    def __post_init__(self) -> None:
        n = _len0(self.center, "center")
        _freeze(self, "center", _arr(self.center, "center", np.float32, (n, 2)))
        _freeze(self, "radius", _arr(self.radius, "radius", np.float32, (n,)))
        _freeze(self, "height", _arr(self.height, "height", np.float32, (n,)))
        g = np.zeros((n, 2)) if self.gradient is None else self.gradient
        _freeze(self, "gradient", _arr(g, "gradient", np.float32, (n, 2)))
        ro = np.zeros(n) if self.roughness is None else self.roughness
        _freeze(self, "roughness", _arr(ro, "roughness", np.float32, (n,)))
        if n and not (self.radius > 0).all():
            i = int(np.argmin(self.radius))
            raise ParameterError(
                f"radius must be > 0 m; primitive {i} has {float(self.radius[i])}", key="radius"
            )
        if n and not (self.roughness >= 0).all():
            raise ParameterError("roughness must be >= 0 m", key="roughness")

    def __len__(self) -> int:
        return int(self.radius.size)


@dataclass(frozen=True, eq=False)
class RiverPrimitives:
    """A set of river segments ``R_j`` (a leaf of the tree), stored as float32 arrays.

    Parameters
    ----------
    a, b : array_like, shape (m, 2)
        Ends of each skeleton segment, world metres.
    za, zb : array_like, shape (m,)
        River surface elevation at ``a`` and ``b``, metres.
    half_width : array_like, shape (m,)
        Half width of the bed, metres, > 0.
    depth : array_like, shape (m,)
        Depth of the bed below the surface on the skeleton, metres, >= 0.
    radius : array_like, shape (m,)
        Support radius ``R > half_width``, metres.
    kind : array_like of int, shape (m,), optional
        :class:`~landforge.rivernet.types.RosgenType` code selecting the cross-section
        profile (module table); ``C`` by default.
    path : array_like of int, shape (m,), optional
        Polyline id of each segment (for the ``river_path`` layer); 0 by default.

    Examples
    --------
    >>> r = RiverPrimitives([[0.0, 0.0]], [[100.0, 0.0]], [5.0], [3.0], [10.0], [2.0], [50.0])
    >>> h, w = evaluate(r, np.array([50.0, 50.0]), np.array([0.0, 30.0]))
    >>> h.tolist(), w.tolist()
    ([2.0, 4.0], [1.0, 0.5625])
    """

    a: NDArray[np.float32]
    b: NDArray[np.float32]
    za: NDArray[np.float32]
    zb: NDArray[np.float32]
    half_width: NDArray[np.float32]
    depth: NDArray[np.float32]
    radius: NDArray[np.float32]
    kind: NDArray[np.int8] | None = None
    path: NDArray[np.int32] | None = None

    def __post_init__(self) -> None:
        m = _len0(self.a, "a")
        for name in ("a", "b"):
            _freeze(self, name, _arr(getattr(self, name), name, np.float32, (m, 2)))
        for name in ("za", "zb", "half_width", "depth", "radius"):
            _freeze(self, name, _arr(getattr(self, name), name, np.float32, (m,)))
        kind = np.full(m, int(RosgenType.C)) if self.kind is None else self.kind
        _freeze(self, "kind", _arr(kind, "kind", np.int8, (m,)))
        path = np.zeros(m) if self.path is None else self.path
        _freeze(self, "path", _arr(path, "path", np.int32, (m,)))
        if m:
            if not (self.half_width > 0).all():
                raise ParameterError("half_width must be > 0 m", key="half_width")
            if not (self.depth >= 0).all():
                raise ParameterError("depth must be >= 0 m", key="depth")
            if not (self.radius > self.half_width).all():
                i = int(np.argmin(self.radius - self.half_width))
                raise ParameterError(
                    f"radius must exceed half_width; segment {i} has radius "
                    f"{float(self.radius[i])} <= half_width {float(self.half_width[i])}",
                    key="radius",
                )
            if self.kind.min() < 0 or self.kind.max() >= _N_KINDS:
                raise ParameterError(
                    f"kind must be a RosgenType code in 0..{_N_KINDS - 1}", key="kind"
                )

    def __len__(self) -> int:
        return int(self.radius.size)


@dataclass(frozen=True, eq=False)
class Blend:
    """The paper's blend ``B(A, B, ...)`` of subtrees (n-ary: weighted mean, mean weight).

    Examples
    --------
    >>> a = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0])
    >>> b = TerrainPrimitives([[0.0, 0.0]], [200.0], [40.0])
    >>> h, w = evaluate(Blend((a, b)), np.array([0.0]), np.array([0.0]))
    >>> h.tolist(), w.tolist()
    ([25.0], [1.0])
    """

    children: tuple[Node, ...]

    def __post_init__(self) -> None:
        kids = tuple(self.children)
        if not kids:
            raise ParameterError("a Blend needs at least one child, got 0", key="children")
        for c in kids:
            _check_node(c, "children")
        object.__setattr__(self, "children", kids)


@dataclass(frozen=True, eq=False)
class Replace:
    """The paper's replacement ``C(base, top)``: ``top`` continuously replaces ``base``.

    Examples
    --------
    >>> ground = TerrainPrimitives([[0.0, 0.0]], [1000.0], [20.0])
    >>> river = RiverPrimitives([[-500.0, 0.0]], [[500.0, 0.0]], [5.0], [5.0], [10.0], [2.0],
    ...                         [100.0])
    >>> h, w = evaluate(Replace(ground, river), np.array([0.0, 0.0]), np.array([0.0, 500.0]))
    >>> h.round(6).tolist()
    [3.0, 20.0]
    """

    base: Node
    top: Node

    def __post_init__(self) -> None:
        _check_node(self.base, "base")
        _check_node(self.top, "top")


Node = TerrainPrimitives | RiverPrimitives | Blend | Replace
_NODE_TYPES = (TerrainPrimitives, RiverPrimitives, Blend, Replace)


def _check_node(node: object, key: str) -> None:
    if not isinstance(node, _NODE_TYPES):
        raise ParameterError(
            f"{key} must be a tree node (TerrainPrimitives, RiverPrimitives, Blend, Replace), "
            f"got {type(node).__name__}",
            key=key,
        )


@dataclass(frozen=True, eq=False, kw_only=True)
class NoiseSpec:
    """Roughness noise ``n(p)`` of a tree: fBm (Perlin basis) in [-1, 1], world metres.

    Parameters
    ----------
    amplitude_scale : float
        Factor on every terrain primitive's roughness amplitude.
    wavelength : float
        Wavelength of the first octave, metres, > 0.
    octaves : int
        Number of octaves, 1..32.
    seed : int
        Noise seed.
    lacunarity, gain : float
        Frequency and amplitude ratios between octaves.

    Examples
    --------
    >>> NoiseSpec(wavelength=800.0, octaves=5, seed=3).gain
    0.5
    """

    amplitude_scale: float = 1.0
    wavelength: float = 1000.0
    octaves: int = 6
    seed: int = 0
    lacunarity: float = 2.0
    gain: float = 0.5

    def __post_init__(self) -> None:
        for name in ("amplitude_scale", "wavelength", "lacunarity", "gain"):
            v = getattr(self, name)
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise ParameterError(f"{name} must be a number, got {v!r}", key=name) from None
            if not math.isfinite(v):
                raise ParameterError(f"{name} must be finite, got {v!r}", key=name)
            object.__setattr__(self, name, v)
        if self.wavelength <= 0:
            raise ParameterError(
                f"wavelength must be > 0 m, got {self.wavelength!r}", key="wavelength"
            )
        if self.lacunarity <= 0:
            raise ParameterError(
                f"lacunarity must be > 0, got {self.lacunarity!r}", key="lacunarity"
            )
        if isinstance(self.octaves, bool) or int(self.octaves) != self.octaves:
            raise ParameterError(f"octaves must be an integer, got {self.octaves!r}", key="octaves")
        if not 1 <= int(self.octaves) <= 32:
            raise ParameterError(f"octaves must be in 1..32, got {self.octaves!r}", key="octaves")
        object.__setattr__(self, "octaves", int(self.octaves))
        if isinstance(self.seed, bool) or int(self.seed) != self.seed:
            raise ParameterError(f"seed must be an integer, got {self.seed!r}", key="seed")
        object.__setattr__(self, "seed", int(self.seed))

    def sample(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float32]:
        """The noise at world points (float32, shape of ``x``)."""
        return fbm_points(
            x,
            y,
            wavelength=self.wavelength,
            octaves=self.octaves,
            lacunarity=self.lacunarity,
            gain=self.gain,
            seed=self.seed,
        )

    def as_dict(self) -> dict[str, Any]:
        """The parameters as a JSON-able dict."""
        return {
            "amplitude_scale": self.amplitude_scale,
            "wavelength": self.wavelength,
            "octaves": self.octaves,
            "seed": self.seed,
            "lacunarity": self.lacunarity,
            "gain": self.gain,
        }


@dataclass(frozen=True, eq=False)
class ConstructionTree:
    """A construction tree: its root node, the background height, the roughness noise.

    Parameters
    ----------
    root : Node
        Root of the tree, typically ``Replace(Blend((terrain,)), Blend((rivers,)))``.
    background : float
        Height where nothing has support (the open sea floor), metres.
    noise : NoiseSpec or None
        Roughness noise of the terrain sets; None for none.
    bounds : (xmin, ymin, xmax, ymax), optional
        The domain; by default the union of the supports of every primitive.
    info : dict
        JSON-able statistics and provenance.

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0])
    >>> tree = ConstructionTree(Blend((t,)), background=-50.0)
    >>> tree.bounds
    (-100.0, -100.0, 100.0, 100.0)
    >>> evaluate_points(tree, [0.0, 300.0], [0.0, 0.0])["elevation"].tolist()
    [10.0, -50.0]
    """

    root: Node
    background: float = 0.0
    noise: NoiseSpec | None = None
    bounds: tuple[float, float, float, float] | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _check_node(self.root, "root")
        try:
            bg = float(self.background)
        except (TypeError, ValueError):
            raise ParameterError(
                f"background must be a number, got {self.background!r}", key="background"
            ) from None
        if not math.isfinite(bg):
            raise ParameterError(f"background must be finite, got {bg!r}", key="background")
        object.__setattr__(self, "background", bg)
        if self.noise is not None and not isinstance(self.noise, NoiseSpec):
            raise ParameterError(
                f"noise must be a NoiseSpec or None, got {type(self.noise).__name__}", key="noise"
            )
        if self.bounds is None:
            object.__setattr__(self, "bounds", _union_bounds(self.root))
        else:
            b = tuple(float(v) for v in self.bounds)
            if len(b) != 4 or not all(math.isfinite(v) for v in b) or b[2] < b[0] or b[3] < b[1]:
                raise ParameterError(
                    f"bounds must be finite (xmin, ymin, xmax, ymax), got {self.bounds!r}",
                    key="bounds",
                )
            object.__setattr__(self, "bounds", b)
        if not isinstance(self.info, dict):
            raise ParameterError("info must be a dict", key="info")


# ---- traversal helpers -------------------------------------------------------------------


def _nodes(root: Node) -> list[Node]:
    """Distinct nodes below ``root``, children before parents (post-order)."""
    out: list[Node] = []
    seen: set[int] = set()
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in seen:
            continue
        if done:
            seen.add(id(node))
            out.append(node)
            continue
        stack.append((node, True))
        if isinstance(node, Blend):
            for c in reversed(node.children):
                stack.append((c, False))
        elif isinstance(node, Replace):
            stack.append((node.top, False))
            stack.append((node.base, False))
    return out


def _sets(root: Node) -> list[TerrainPrimitives | RiverPrimitives]:
    return [n for n in _nodes(root) if isinstance(n, (TerrainPrimitives, RiverPrimitives))]


def _top_river_set(root: Node) -> RiverPrimitives | None:
    """The river set reached first from the root (a Replace's top before its base)."""
    stack: list[Node] = [root]
    while stack:
        node = stack.pop()
        if isinstance(node, RiverPrimitives):
            return node
        if isinstance(node, Replace):
            stack.append(node.base)
            stack.append(node.top)
        elif isinstance(node, Blend):
            stack.extend(reversed(node.children))
    return None


def _set_boxes(node: TerrainPrimitives | RiverPrimitives) -> tuple[NDArray[np.float64], ...]:
    """Support boxes (xlo, xhi, ylo, yhi) of every primitive, slightly enlarged."""
    if isinstance(node, TerrainPrimitives):
        c = node.center.astype(np.float64)
        lo = hi = c
        rad = node.radius.astype(np.float64)
    else:
        a = node.a.astype(np.float64)
        b = node.b.astype(np.float64)
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        rad = node.radius.astype(np.float64)
    rm = rad * (1.0 + 2 * _k.REL) + 2 * _k.ABS
    slack_x = 1e-9 * (np.abs(lo[:, 0]) + np.abs(hi[:, 0]) + rad + 1.0)
    slack_y = 1e-9 * (np.abs(lo[:, 1]) + np.abs(hi[:, 1]) + rad + 1.0)
    return (
        lo[:, 0] - rm - slack_x,
        hi[:, 0] + rm + slack_x,
        lo[:, 1] - rm - slack_y,
        hi[:, 1] + rm + slack_y,
    )


def _union_bounds(root: Node) -> tuple[float, float, float, float]:
    xs0, ys0, xs1, ys1 = [], [], [], []
    for s in _sets(root):
        if len(s) == 0:
            continue
        if isinstance(s, TerrainPrimitives):
            lo = s.center.astype(np.float64) - s.radius[:, None]
            hi = s.center.astype(np.float64) + s.radius[:, None]
        else:
            r = s.radius.astype(np.float64)[:, None]
            lo = np.minimum(s.a, s.b).astype(np.float64) - r
            hi = np.maximum(s.a, s.b).astype(np.float64) + r
        xs0.append(lo[:, 0].min())
        ys0.append(lo[:, 1].min())
        xs1.append(hi[:, 0].max())
        ys1.append(hi[:, 1].max())
    if not xs0:
        return (0.0, 0.0, 0.0, 0.0)
    return (float(min(xs0)), float(min(ys0)), float(max(xs1)), float(max(ys1)))


# ---- packed forms and spatial index (cached on the set) ----------------------------------


@dataclass(frozen=True)
class _Index:
    x0: float
    y0: float
    s: float
    nbx: int
    nby: int
    start: NDArray[np.int64]
    items: NDArray[np.int32]
    band_start: NDArray[np.int64]
    band_items: NDArray[np.int32]


def _index(node: TerrainPrimitives | RiverPrimitives) -> _Index:
    """The bucket grid of a set, built once and cached on the object.

    The bucket size is a quarter of the median support diameter (at least), grown until the
    grid has at most ``max(64, 4 n)`` buckets; each bucket lists, in increasing index, the
    primitives whose (slightly enlarged) support box meets it. ``band_*`` lists the same for
    whole rows of buckets (used by the grid kernels).
    """
    cached = node.__dict__.get("_index_cache")
    if cached is not None:
        return cached
    n = len(node)
    if n == 0:
        z64 = np.zeros(2, dtype=np.int64)
        z32 = np.zeros(0, dtype=np.int32)
        idx = _Index(0.0, 0.0, 1.0, 1, 1, z64, z32, z64, z32)
    else:
        xlo, xhi, ylo, yhi = _set_boxes(node)
        x0 = float(xlo.min())
        y0 = float(ylo.min())
        s = max(float(np.median(node.radius.astype(np.float64))) * 0.5, 1e-6)
        cap = max(64, 4 * n)
        while True:
            nbx = math.floor((float(xhi.max()) - x0) / s) + 1
            nby = math.floor((float(yhi.max()) - y0) / s) + 1
            if nbx * nby <= cap:
                break
            s *= max(1.25, math.sqrt(nbx * nby / cap))
        start, items = _k.bucket_lists(xlo, xhi, ylo, yhi, x0, y0, s, nbx, nby)
        bstart, bitems = _k.band_lists(ylo, yhi, y0, s, nby)
        idx = _Index(x0, y0, s, nbx, nby, start, items, bstart, bitems)
    object.__setattr__(node, "_index_cache", idx)
    return idx


def _packed(node: TerrainPrimitives | RiverPrimitives) -> NDArray[np.float64]:
    """The float64 rows the kernels read (see :mod:`._tree_kernels`), cached on the object."""
    cached = node.__dict__.get("_packed_cache")
    if cached is not None:
        return cached
    if isinstance(node, TerrainPrimitives):
        r = node.radius.astype(np.float64)
        r2 = r * r
        P = np.empty((len(node), 9))
        P[:, 0:2] = node.center
        P[:, 2] = r
        P[:, 3] = r2
        P[:, 4] = 1.0 / r2
        P[:, 5] = node.height
        P[:, 6:8] = node.gradient
        P[:, 8] = node.roughness
    else:
        a = node.a.astype(np.float64)
        ab = node.b.astype(np.float64) - a
        len2 = ab[:, 0] * ab[:, 0] + ab[:, 1] * ab[:, 1]
        hw = node.half_width.astype(np.float64)
        R = node.radius.astype(np.float64)
        P = np.empty((len(node), 14))
        P[:, 0:2] = a
        P[:, 2:4] = ab
        with np.errstate(divide="ignore"):
            P[:, 4] = np.where(len2 > 0, 1.0 / np.where(len2 > 0, len2, 1.0), 0.0)
        P[:, 5] = node.za
        P[:, 6] = node.zb.astype(np.float64) - node.za.astype(np.float64)
        P[:, 7] = hw
        P[:, 8] = 1.0 / hw
        P[:, 9] = node.depth
        P[:, 10] = R
        P[:, 11] = R * R
        P[:, 12] = 1.0 / (R - hw)
        P[:, 13] = PROFILE_OF_KIND[node.kind]
    P = np.ascontiguousarray(P)
    object.__setattr__(node, "_packed_cache", P)
    return P


# ---- evaluation --------------------------------------------------------------------------


def _samples(
    x: ArrayLike, y: ArrayLike, grid: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[int, ...]]:
    X = np.ascontiguousarray(x, dtype=np.float64)
    Y = np.ascontiguousarray(y, dtype=np.float64)
    if grid:
        if X.ndim != 1 or Y.ndim != 1 or X.size == 0 or Y.size == 0:
            raise ParameterError(
                "with grid=True, x and y must be non-empty 1-D column and row coordinates",
                key="x",
            )
        if X.size > 1 and not (np.diff(X) > 0).all():
            raise ParameterError("with grid=True, x must be strictly increasing", key="x")
        shape: tuple[int, ...] = (Y.size, X.size)
    else:
        if X.shape != Y.shape:
            raise ParameterError(
                f"x and y must have equal shapes, got {X.shape} and {Y.shape}", key="x"
            )
        shape = X.shape
        X = X.reshape(-1)
        Y = Y.reshape(-1)
    if not (np.isfinite(X).all() and np.isfinite(Y).all()):
        raise ParameterError("x and y must be finite", key="x")
    return X, Y, shape


@singledispatch
def evaluate(
    node: Any,
    x: ArrayLike,
    y: ArrayLike,
    *,
    background: float = 0.0,
    noise: NoiseSpec | None = None,
    grid: bool = False,
    noise_values: NDArray[np.float32] | None = None,
    layers: dict[Any, Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Height ``h`` and weight ``w`` of a tree node at world points (float64 arrays).

    Parameters
    ----------
    node : Node or ConstructionTree
        What to evaluate; a :class:`ConstructionTree` supplies its own background and noise.
    x, y : array_like of float
        World coordinates, metres, of equal shapes; with ``grid=True`` the 1-D column
        (strictly increasing) and row coordinates of a grid of shape ``(len(y), len(x))``.
        They are used as given (:func:`evaluate_points` snaps them first).
    background : float
        Height of a set or blend where its total weight is zero.
    noise : NoiseSpec, optional
        Roughness noise of the terrain sets.
    grid : bool
        Evaluate on the outer-product grid of ``y`` (rows) and ``x`` (columns).
    noise_values : ndarray of float32, optional
        The noise already sampled at every point (shape of the result); by default it is
        sampled where some roughness is non-zero.
    layers : dict, optional
        If given, every river set evaluated stores ``(w, best)`` under itself as the key:
        its weight and the index of its segment of largest weight (-1 where none).

    Returns
    -------
    h, w : ndarray of float64
        Of the shape of ``x`` (or ``(len(y), len(x))`` with ``grid=True``).

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0], [100.0, 0.0]], [100.0, 100.0], [10.0, 20.0])
    >>> h, w = evaluate(t, np.array([0.0, 50.0]), np.array([0.0, 0.0]))
    >>> h.tolist(), w.tolist()
    ([10.0, 15.0], [1.0, 0.80859375])
    """
    raise ParameterError(
        f"cannot evaluate a {type(node).__name__}; expected a construction-tree node",
        key="node",
    )


@evaluate.register
def _(
    node: ConstructionTree,
    x: ArrayLike,
    y: ArrayLike,
    *,
    background: float = 0.0,
    noise: NoiseSpec | None = None,
    grid: bool = False,
    noise_values: NDArray[np.float32] | None = None,
    layers: dict[Any, Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return evaluate(
        node.root,
        x,
        y,
        background=node.background,
        noise=node.noise,
        grid=grid,
        noise_values=noise_values,
        layers=layers,
    )


def _noise_on(noise: NoiseSpec | None, node: TerrainPrimitives) -> bool:
    return bool(
        noise is not None
        and noise.amplitude_scale != 0.0
        and len(node)
        and bool((node.roughness != 0).any())
    )


@evaluate.register
def _(
    node: TerrainPrimitives,
    x: ArrayLike,
    y: ArrayLike,
    *,
    background: float = 0.0,
    noise: NoiseSpec | None = None,
    grid: bool = False,
    noise_values: NDArray[np.float32] | None = None,
    layers: dict[Any, Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    X, Y, shape = _samples(x, y, grid)
    P = _packed(node)
    ix = _index(node)
    bg = float(background)
    use = _noise_on(noise, node)
    amp = noise.amplitude_scale if (use and noise is not None) else 0.0
    if noise_values is not None:
        nv = np.ascontiguousarray(noise_values, dtype=np.float32)
        if nv.shape != shape:
            raise ParameterError(
                f"noise_values must have shape {shape}, got {nv.shape}", key="noise_values"
            )
    if grid:
        h = np.empty(shape)
        w = np.empty(shape)
        swr = np.empty(shape)
        if not use or noise_values is not None:
            nz = nv if noise_values is not None else np.zeros((1, 1), np.float32)
            _k.terrain_grid(
                X, Y, P, ix.y0, ix.s, ix.nby, ix.band_start, ix.band_items,
                nz, use, amp, bg, h, w, swr,
            )  # fmt: skip
            return h, w
        # noise not given: find where it is needed, sample it there, evaluate again
        _k.terrain_grid(
            X, Y, P, ix.y0, ix.s, ix.nby, ix.band_start, ix.band_items,
            np.zeros((1, 1), np.float32), False, 0.0, bg, h, w, swr,
        )  # fmt: skip
        nz = np.zeros(shape, np.float32)
        rr, cc = np.nonzero(swr)
        if rr.size:
            nz[rr, cc] = noise.sample(X[cc], Y[rr])  # type: ignore[union-attr]
        _k.terrain_grid(
            X, Y, P, ix.y0, ix.s, ix.nby, ix.band_start, ix.band_items,
            nz, True, amp, bg, h, w, swr,
        )  # fmt: skip
        return h, w
    n = X.size
    sw = np.empty(n)
    swh = np.empty(n)
    swr = np.empty(n)
    q = np.empty(n)
    _k.terrain_points(X, Y, P, ix.x0, ix.y0, ix.s, ix.nbx, ix.nby, ix.start, ix.items,
                      sw, swh, swr, q)  # fmt: skip
    if use:
        if noise_values is not None:
            nz = nv.reshape(-1)
        else:
            nz = np.zeros(n, np.float32)
            m = swr != 0.0
            if m.any():
                nz[m] = noise.sample(X[m], Y[m])  # type: ignore[union-attr]
    else:
        nz = np.zeros(1, np.float32)
    h = np.empty(n)
    w = np.empty(n)
    _k.terrain_finish_points(sw, swh, swr, q, nz, use, amp, bg, h, w)
    return h.reshape(shape), w.reshape(shape)


@evaluate.register
def _(
    node: RiverPrimitives,
    x: ArrayLike,
    y: ArrayLike,
    *,
    background: float = 0.0,
    noise: NoiseSpec | None = None,
    grid: bool = False,
    noise_values: NDArray[np.float32] | None = None,
    layers: dict[Any, Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    X, Y, shape = _samples(x, y, grid)
    Q = _packed(node)
    ix = _index(node)
    h = np.empty(shape)
    w = np.empty(shape)
    best = np.empty(shape, dtype=np.int32)
    if grid:
        want = layers is not None
        if not want:
            best = np.empty((1, 1), dtype=np.int32)
        _k.river_grid(X, Y, Q, ix.y0, ix.s, ix.nby, ix.band_start, ix.band_items,
                      float(background), want, h, w, best)  # fmt: skip
    else:
        _k.river_points(X, Y, Q, ix.x0, ix.y0, ix.s, ix.nbx, ix.nby, ix.start, ix.items,
                        float(background), h.reshape(-1), w.reshape(-1),
                        best.reshape(-1))  # fmt: skip
    if layers is not None:
        layers[node] = (w.copy(), best)
    return h, w


@evaluate.register
def _(
    node: Blend,
    x: ArrayLike,
    y: ArrayLike,
    *,
    background: float = 0.0,
    noise: NoiseSpec | None = None,
    grid: bool = False,
    noise_values: NDArray[np.float32] | None = None,
    layers: dict[Any, Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    opts = dict(background=background, noise=noise, grid=grid, noise_values=noise_values,
                layers=layers)  # fmt: skip
    if len(node.children) == 1:
        return evaluate(node.children[0], x, y, **opts)
    sw = swh = None
    for child in node.children:
        h, w = evaluate(child, x, y, **opts)
        if sw is None:
            sw = np.zeros(h.shape)
            swh = np.zeros(h.shape)
        _k.blend_accumulate(sw.reshape(-1), swh.reshape(-1), h.reshape(-1), w.reshape(-1))
    assert sw is not None and swh is not None
    _k.blend_finish(sw.reshape(-1), swh.reshape(-1), len(node.children), float(background))
    return swh, sw


@evaluate.register
def _(
    node: Replace,
    x: ArrayLike,
    y: ArrayLike,
    *,
    background: float = 0.0,
    noise: NoiseSpec | None = None,
    grid: bool = False,
    noise_values: NDArray[np.float32] | None = None,
    layers: dict[Any, Any] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    opts = dict(background=background, noise=noise, grid=grid, noise_values=noise_values,
                layers=layers)  # fmt: skip
    ha, wa = evaluate(node.base, x, y, **opts)
    hb, wb = evaluate(node.top, x, y, **opts)
    ha = np.ascontiguousarray(ha)
    wa = np.ascontiguousarray(wa)
    _k.replace(ha.reshape(-1), wa.reshape(-1), hb.reshape(-1), wb.reshape(-1))
    return ha, wa


def _snap(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.round(v * SNAP) / SNAP


def _river_layers(
    tree: ConstructionTree, sink: dict[Any, Any], shape: tuple[int, ...]
) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.int32]]:
    top = _top_river_set(tree.root)
    if top is None or top not in sink:
        return np.zeros(shape), np.full(shape, -1, np.int32), np.full(shape, -1, np.int32)
    w, best = sink[top]
    has = best >= 0
    b = np.where(has, best, 0)
    kind = np.where(has, top.kind[b], -1).astype(np.int32) if len(top) else best.copy()
    path = np.where(has, top.path[b], -1).astype(np.int32) if len(top) else best.copy()
    return w, kind, path


def evaluate_points(
    tree: ConstructionTree, x: ArrayLike, y: ArrayLike, *, layers: bool = False
) -> dict[str, NDArray[Any]]:
    """Evaluate a tree at world points (snapped to multiples of ``2**-10`` m).

    Parameters
    ----------
    tree : ConstructionTree
        The terrain.
    x, y : array_like of float
        World coordinates, metres, of equal shapes.
    layers : bool
        Also return the river layers of the top river set (see Returns).

    Returns
    -------
    dict
        ``"elevation"`` (float64, shape of ``x``); with ``layers=True`` also
        ``"river_weight"`` (float64, the top river set's ``w``), ``"river_kind"`` and
        ``"river_path"`` (int32: kind code and path id of the river segment of largest
        weight, -1 where no segment reaches). The top river set is the one reached first
        from the root, visiting a Replace's top before its base.

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0]], [1000.0], [20.0])
    >>> r = RiverPrimitives([[-500.0, 0.0]], [[500.0, 0.0]], [5.0], [5.0], [10.0], [2.0],
    ...                     [100.0], kind=[7], path=[4])
    >>> out = evaluate_points(ConstructionTree(Replace(t, r)), [0.0, 0.0], [0.0, 500.0],
    ...                       layers=True)
    >>> out["elevation"].tolist(), out["river_kind"].tolist(), out["river_path"].tolist()
    ([3.0, 20.0], [7, -1], [4, -1])
    """
    if not isinstance(tree, ConstructionTree):
        raise ParameterError(
            f"tree must be a ConstructionTree, got {type(tree).__name__}", key="tree"
        )
    X, Y, shape = _samples(x, y, False)
    X = _snap(X)
    Y = _snap(Y)
    sink: dict[Any, Any] | None = {} if layers else None
    h, _w = evaluate(tree, X, Y, layers=sink)
    out: dict[str, NDArray[Any]] = {"elevation": h.reshape(shape)}
    if sink is not None:
        rw, rk, rp = _river_layers(tree, sink, (X.size,))
        out["river_weight"] = rw.reshape(shape)
        out["river_kind"] = rk.reshape(shape)
        out["river_path"] = rp.reshape(shape)
    return out


def _needs_noise(tree: ConstructionTree, window: tuple[float, float, float, float]) -> bool:
    if tree.noise is None or tree.noise.amplitude_scale == 0.0:
        return False
    x0, y0, x1, y1 = window
    for s in _sets(tree.root):
        if isinstance(s, TerrainPrimitives) and len(s):
            m = s.roughness != 0
            if not m.any():
                continue
            c = s.center[m].astype(np.float64)
            r = s.radius[m].astype(np.float64) + 1.0
            hit = (c[:, 0] + r >= x0) & (c[:, 0] - r <= x1) & (c[:, 1] + r >= y0)
            if (hit & (c[:, 1] - r <= y1)).any():
                return True
    return False


def evaluate_grid(
    tree: ConstructionTree,
    *,
    origin: tuple[float, float],
    cell_size: float,
    shape: tuple[int, int],
    layers: bool = False,
) -> dict[str, NDArray[np.float32]]:
    """Evaluate a tree on a grid: cell ``(r, c)`` at ``(origin[0] + c*cell_size, origin[1] +
    r*cell_size)``.

    Every cell holds the float32 of what :func:`evaluate_points` gives at its centre, so any
    region at any resolution can be evaluated alone and windows agree exactly.

    Parameters
    ----------
    tree : ConstructionTree
        The terrain.
    origin : (float, float)
        World position of cell (0, 0), metres.
    cell_size : float
        Cell spacing, metres, > 0.
    shape : (int, int)
        ``(rows, cols)``, each >= 1.
    layers : bool
        Also return ``river_weight``, ``river_kind`` and ``river_path`` (as float32).

    Returns
    -------
    dict of ndarray, float32, shape ``(rows, cols)``
        ``"elevation"`` and, with ``layers=True``, the river layers.

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0], gradient=[[0.125, 0.0]])
    >>> tree = ConstructionTree(t, background=-5.0)
    >>> evaluate_grid(tree, origin=(-100.0, 0.0), cell_size=40.0, shape=(1, 6))["elevation"]
    array([[-5. ,  2.5,  7.5, 12.5, 17.5, -5. ]], dtype=float32)
    """
    if not isinstance(tree, ConstructionTree):
        raise ParameterError(
            f"tree must be a ConstructionTree, got {type(tree).__name__}", key="tree"
        )
    try:
        rows, cols = (int(v) for v in shape)
    except (TypeError, ValueError):
        raise ParameterError(f"shape must be (rows, cols), got {shape!r}", key="shape") from None
    if rows < 1 or cols < 1:
        raise ParameterError(f"shape must be (rows, cols), each >= 1, got {shape!r}", key="shape")
    cs = float(cell_size)
    if not math.isfinite(cs) or cs <= 0:
        raise ParameterError(f"cell_size must be a finite number > 0, got {cell_size!r}",
                             key="cell_size")  # fmt: skip
    try:
        ox, oy = (float(v) for v in origin)
    except (TypeError, ValueError):
        raise ParameterError(f"origin must be (x, y), got {origin!r}", key="origin") from None
    if not (math.isfinite(ox) and math.isfinite(oy)):
        raise ParameterError(f"origin must be finite, got {origin!r}", key="origin")
    xs = _snap(ox + np.arange(cols, dtype=np.float64) * cs)
    ys = _snap(oy + np.arange(rows, dtype=np.float64) * cs)
    if cols > 1 and not (np.diff(xs) > 0).all():
        raise ParameterError(f"cell_size {cs!r} is below the 2**-10 m resolution",
                             key="cell_size")  # fmt: skip
    noise_full = None
    needed = _needs_noise(tree, (float(xs[0]), float(ys.min()), float(xs[-1]), float(ys.max())))
    if needed and rows * cols <= _MAX_FULL_NOISE:
        nspec = tree.noise
        assert nspec is not None
        # the grid kernel of fbm: same snapped coordinates, same values as fbm_points
        noise_full = fbm(
            (rows, cols),
            cell_size=cs,
            origin=(ox, oy),
            wavelength=nspec.wavelength,
            octaves=nspec.octaves,
            lacunarity=nspec.lacunarity,
            gain=nspec.gain,
            seed=nspec.seed,
        )
    out = {"elevation": np.empty((rows, cols), np.float32)}
    if layers:
        for name in ("river_weight", "river_kind", "river_path"):
            out[name] = np.empty((rows, cols), np.float32)
    band = max(1, min(rows, _TILE_POINTS // cols))
    for r0 in range(0, rows, band):
        r1 = min(rows, r0 + band)
        sink: dict[Any, Any] | None = {} if layers else None
        if noise_full is not None:
            nv: NDArray[np.float32] | None = noise_full[r0:r1]
        elif needed:  # a very large grid: each band samples its noise where it is needed
            nv = None
        else:  # no roughness reaches the window: the noise term is never used
            nv = np.zeros((r1 - r0, cols), np.float32)
        h, _w = evaluate(tree, xs, ys[r0:r1], grid=True, noise_values=nv, layers=sink)
        out["elevation"][r0:r1] = h
        if sink is not None:
            rw, rk, rp = _river_layers(tree, sink, (r1 - r0, cols))
            out["river_weight"][r0:r1] = rw
            out["river_kind"][r0:r1] = rk
            out["river_path"][r0:r1] = rp
    return out


# ---- statistics --------------------------------------------------------------------------


def node_count(tree: ConstructionTree | Node) -> int:
    """Number of distinct nodes (primitive sets included) of a tree.

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0])
    >>> node_count(ConstructionTree(Replace(Blend((t,)), t)))
    3
    """
    root = tree.root if isinstance(tree, ConstructionTree) else tree
    return len(_nodes(root))


def primitive_counts(tree: ConstructionTree | Node) -> dict[str, int]:
    """Numbers of terrain and river primitives over the distinct sets of a tree.

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0], [9.0, 9.0]], [100.0, 50.0], [10.0, 3.0])
    >>> primitive_counts(ConstructionTree(Blend((t,))))
    {'terrain': 2, 'river': 0}
    """
    root = tree.root if isinstance(tree, ConstructionTree) else tree
    out = {"terrain": 0, "river": 0}
    for s in _sets(root):
        out["terrain" if isinstance(s, TerrainPrimitives) else "river"] += len(s)
    return out


# ---- serialisation -----------------------------------------------------------------------

_TERRAIN_FIELDS = ("center", "radius", "height", "gradient", "roughness")
_RIVER_FIELDS = ("a", "b", "za", "zb", "half_width", "depth", "radius", "kind", "path")


def _encode(tree: ConstructionTree) -> dict[str, NDArray[Any]]:
    nodes = _nodes(tree.root)
    pos = {id(n): i for i, n in enumerate(nodes)}
    arrays: dict[str, NDArray[Any]] = {}
    desc: list[dict[str, Any]] = []
    for i, n in enumerate(nodes):
        if isinstance(n, TerrainPrimitives):
            desc.append({"type": "terrain"})
            for f in _TERRAIN_FIELDS:
                arrays[f"n{i}.{f}"] = getattr(n, f)
        elif isinstance(n, RiverPrimitives):
            desc.append({"type": "river"})
            for f in _RIVER_FIELDS:
                arrays[f"n{i}.{f}"] = getattr(n, f)
        elif isinstance(n, Blend):
            desc.append({"type": "blend", "children": [pos[id(c)] for c in n.children]})
        else:
            desc.append({"type": "replace", "base": pos[id(n.base)], "top": pos[id(n.top)]})
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "nodes": desc,
        "root": pos[id(tree.root)],
        "background": tree.background,
        "noise": None if tree.noise is None else tree.noise.as_dict(),
        "bounds": list(tree.bounds) if tree.bounds is not None else None,
        "info": tree.info,
    }
    try:
        text = json.dumps(meta, allow_nan=False, separators=(",", ":"))
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"tree.info must be JSON-able: {exc}", key="info") from None
    arrays["structure"] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    return arrays


def _write(tree: ConstructionTree, fh: Any) -> None:
    if not isinstance(tree, ConstructionTree):
        raise ParameterError(
            f"tree must be a ConstructionTree, got {type(tree).__name__}", key="tree"
        )
    np.savez_compressed(fh, **_encode(tree))


def save_tree(tree: ConstructionTree, path: str | os.PathLike[str]) -> Path:
    """Write a tree to one compressed ``.npz`` file (arrays plus a JSON node structure).

    The file is written under a temporary name in the same folder, then renamed.

    Parameters
    ----------
    tree : ConstructionTree
        The tree.
    path : path-like
        Destination file.

    Returns
    -------
    Path
        The path written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> t = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0])
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = save_tree(ConstructionTree(Blend((t,))), pathlib.Path(d) / "tree.npz")
    ...     node_count(load_tree(p))
    2
    """
    dest = Path(path)
    tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            _write(tree, fh)
        os.replace(tmp, dest)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise InputFileError(f"cannot write tree file {str(dest)!r}: {exc}") from None
    return dest


def tree_size_bytes(tree: ConstructionTree) -> int:
    """Size in bytes of the file :func:`save_tree` writes for ``tree``.

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0])
    >>> tree_size_bytes(ConstructionTree(Blend((t,)))) > 0
    True
    """
    buf = io.BytesIO()
    _write(tree, buf)
    return buf.getbuffer().nbytes


def load_tree(path: str | os.PathLike[str]) -> ConstructionTree:
    """Read a tree written by :func:`save_tree`; it evaluates to bit-identical values.

    Raises
    ------
    InputFileError
        If the file is missing, unreadable, not a tree file or of an unknown version.

    Examples
    --------
    >>> load_tree("/nonexistent/tree.npz")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    landforge.core.errors.InputFileError: cannot read tree file '/nonexistent/tree.npz': ...
    """
    src = str(path)
    try:
        with np.load(src, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise InputFileError(f"cannot read tree file {src!r}: {exc}") from None
    try:
        return _decode(data)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, ParameterError) as exc:
        msg = str(exc).replace("\n", " ")
        raise InputFileError(f"{src!r} is not a valid tree file: {msg}") from None


def _decode(data: dict[str, NDArray[Any]]) -> ConstructionTree:
    if "structure" not in data:
        raise ValueError("no structure entry")
    meta = json.loads(bytes(data["structure"].astype(np.uint8)).decode("utf-8"))
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError(f"format is not {FORMAT!r}")
    if meta.get("version") != VERSION:
        raise ValueError(f"unknown version {meta.get('version')!r}, expected {VERSION}")
    built: list[Node] = []
    for i, d in enumerate(meta["nodes"]):
        t = d["type"]

        def ref(j: Any, i: int = i) -> Node:
            if not isinstance(j, int) or not 0 <= j < len(built):
                raise ValueError(f"node {i} refers to node {j!r}")
            return built[j]

        if t == "terrain":
            built.append(TerrainPrimitives(*(data[f"n{i}.{f}"] for f in _TERRAIN_FIELDS)))
        elif t == "river":
            built.append(RiverPrimitives(*(data[f"n{i}.{f}"] for f in _RIVER_FIELDS)))
        elif t == "blend":
            built.append(Blend(tuple(ref(j) for j in d["children"])))
        elif t == "replace":
            built.append(Replace(ref(d["base"]), ref(d["top"])))
        else:
            raise ValueError(f"unknown node type {t!r}")
    root = built[meta["root"]] if isinstance(meta["root"], int) else None
    if root is None:
        raise ValueError("bad root")
    noise = None if meta["noise"] is None else NoiseSpec(**meta["noise"])
    bounds = None if meta["bounds"] is None else tuple(meta["bounds"])
    return ConstructionTree(root, meta["background"], noise, bounds, dict(meta["info"]))


def trees_equal(a: ConstructionTree, b: ConstructionTree) -> bool:
    """Whether two trees have the same structure, arrays (bit for bit) and parameters.

    Examples
    --------
    >>> t = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0])
    >>> u = TerrainPrimitives([[0.0, 0.0]], [100.0], [10.0])
    >>> trees_equal(ConstructionTree(t), ConstructionTree(u))
    True
    """
    if not (isinstance(a, ConstructionTree) and isinstance(b, ConstructionTree)):
        return False
    if a.background != b.background or a.bounds != b.bounds or a.info != b.info:
        return False
    if (a.noise is None) != (b.noise is None):
        return False
    if a.noise is not None and b.noise is not None and a.noise.as_dict() != b.noise.as_dict():
        return False
    na, nb = _nodes(a.root), _nodes(b.root)
    if len(na) != len(nb):
        return False
    pa = {id(n): i for i, n in enumerate(na)}
    pb = {id(n): i for i, n in enumerate(nb)}
    if pa[id(a.root)] != pb[id(b.root)]:
        return False
    for x, y in zip(na, nb, strict=True):
        if type(x) is not type(y):
            return False
        if isinstance(x, (TerrainPrimitives, RiverPrimitives)):
            fields = _TERRAIN_FIELDS if isinstance(x, TerrainPrimitives) else _RIVER_FIELDS
            for f in fields:
                u, v = getattr(x, f), getattr(y, f)
                if u.dtype != v.dtype or u.shape != v.shape or u.tobytes() != v.tobytes():
                    return False
        elif isinstance(x, Blend):
            assert isinstance(y, Blend)
            if [pa[id(c)] for c in x.children] != [pb[id(c)] for c in y.children]:
                return False
        else:
            assert isinstance(x, Replace) and isinstance(y, Replace)
            if (pa[id(x.base)], pa[id(x.top)]) != (pb[id(y.base)], pb[id(y.top)]):
                return False
    return True
