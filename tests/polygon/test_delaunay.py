"""Tests of the numba sweep-hull Delaunay triangulation, with scipy (Qhull) as oracle."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, Delaunay, cKDTree

from landforge.core.errors import ParameterError
from landforge.polygon._delaunay import delaunay

# ---------------------------------------------------------------------------- helpers


def next_side(s: np.ndarray) -> np.ndarray:
    return s - s % 3 + (s + 1) % 3


def triangle_set(tri: np.ndarray) -> set[tuple[int, ...]]:
    return {tuple(sorted(t)) for t in np.asarray(tri).reshape(-1, 3).tolist()}


def scipy_triangle_set(pts: np.ndarray) -> set[tuple[int, ...]]:
    return triangle_set(Delaunay(pts).simplices)


def signed_area2(pts: np.ndarray, tri: np.ndarray) -> np.ndarray:
    t = tri.reshape(-1, 3)
    a, b, c = pts[t[:, 0]], pts[t[:, 1]], pts[t[:, 2]]
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])


def exact_orientations(pts: np.ndarray, tri: np.ndarray) -> list[int]:
    """Exact sign of each triangle's orientation (rational arithmetic)."""
    signs = []
    for i, j, k in tri.reshape(-1, 3).tolist():
        (ax, ay), (bx, by), (cx, cy) = (tuple(map(Fraction, pts[v])) for v in (i, j, k))
        det = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
        signs.append((det > 0) - (det < 0))
    return signs


def check_structure(pts: np.ndarray, tri: np.ndarray, half: np.ndarray, hull: np.ndarray) -> None:
    """Types, halfedge symmetry and direction, hull = the boundary sides, counts."""
    assert tri.dtype == np.int32 and half.dtype == np.int32 and hull.dtype == np.int32
    assert tri.ndim == half.ndim == hull.ndim == 1
    assert tri.size == half.size and tri.size % 3 == 0
    assert tri.min() >= 0 and tri.max() < len(pts)
    s = np.arange(tri.size)
    paired = half >= 0
    assert (half[half[paired]] == s[paired]).all(), "halfedges not symmetric"
    assert (half[paired] != s[paired]).all()
    # Paired sides run in opposite directions.
    assert (tri[half[paired]] == tri[next_side(s[paired])]).all()
    assert (tri[next_side(half[paired])] == tri[s[paired]]).all()
    # The boundary sides form one counter-clockwise cycle through the hull points.
    boundary = s[~paired]
    assert boundary.size == hull.size
    start_to_end = dict(zip(tri[boundary].tolist(), tri[next_side(boundary)].tolist(), strict=True))
    assert len(start_to_end) == hull.size
    for i in range(hull.size):
        assert start_to_end[int(hull[i])] == int(hull[(i + 1) % hull.size])
    # Euler: T = 2 N' - 2 - h over the N' points used.
    used = np.unique(tri).size
    assert tri.size // 3 == 2 * used - 2 - hull.size


def check_valid(pts: np.ndarray, tri: np.ndarray, half: np.ndarray, hull: np.ndarray) -> None:
    """Structure, positive areas and union of triangles = convex hull."""
    check_structure(pts, tri, half, hull)
    area2 = signed_area2(pts, tri)
    assert (area2 > 0).all(), "a triangle is not counter-clockwise"
    hull_area = ConvexHull(pts).volume
    assert abs(area2.sum() / 2 - hull_area) <= 1e-9 * hull_area
    # Every distinct point is used (none is skipped except exact duplicates).
    assert np.unique(tri).size == np.unique(pts, axis=0).shape[0]


def check_empty_circumcircles(
    pts: np.ndarray, tri: np.ndarray, rel_tol: float = 1e-9, sample: np.ndarray | None = None
) -> None:
    """No point strictly inside a triangle's circumcircle beyond ``rel_tol`` of r²."""
    t = tri.reshape(-1, 3)
    if sample is not None:
        t = t[sample]
    a, b, c = pts[t[:, 0]], pts[t[:, 1]], pts[t[:, 2]]
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    ex, ey = c[:, 0] - a[:, 0], c[:, 1] - a[:, 1]
    bl, cl = dx * dx + dy * dy, ex * ex + ey * ey
    d = 0.5 / (dx * ey - dy * ex)
    ux, uy = (ey * bl - dy * cl) * d, (dx * cl - ex * bl) * d
    r2 = ux * ux + uy * uy
    centres = np.c_[a[:, 0] + ux, a[:, 1] + uy]
    inside = cKDTree(pts).query_ball_point(
        centres, np.sqrt(r2 * (1.0 - rel_tol)), return_length=True
    )
    assert (inside == 0).all(), f"{int((inside > 0).sum())} circumcircles contain a point"


def lattice(nx: int, ny: int, spacing: float, origin=(0.0, 0.0)) -> np.ndarray:
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    return np.c_[ix.ravel() * spacing + origin[0], iy.ravel() * spacing + origin[1]]


def mirrored(points: np.ndarray, width: float, height: float) -> np.ndarray:
    """Points plus their mirror images across the 4 sides of [0, width] x [0, height]."""
    x, y = points[:, 0], points[:, 1]
    return np.concatenate(
        [
            points,
            np.c_[-x, y],
            np.c_[2 * width - x, y],
            np.c_[x, -y],
            np.c_[x, 2 * height - y],
        ]
    )


# ----------------------------------------------------------------- general position


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(3, 300),
    seed=st.integers(0, 2**32 - 1),
    scale=st.sampled_from([1e-3, 1.0, 1e3, 1e6]),
    offset=st.sampled_from([0.0, -5.0, 1e3]),
)
def test_random_points_match_scipy(n, seed, scale, offset):
    pts = (np.random.default_rng(seed).random((n, 2)) + offset) * scale
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    assert triangle_set(tri) == scipy_triangle_set(pts)
    assert set(hull.tolist()) == set(ConvexHull(pts).vertices.tolist())
    assert tri.size // 3 == 2 * n - 2 - hull.size


def test_thin_strip_matches_scipy():
    pts = np.random.default_rng(3).random((400, 2)) * [1000.0, 1e-3]
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    assert triangle_set(tri) == scipy_triangle_set(pts)


def test_random_points_are_delaunay():
    pts = np.random.default_rng(11).random((3000, 2))
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    check_empty_circumcircles(pts, tri)


# -------------------------------------------------------------- degenerate inputs


@settings(max_examples=25, deadline=None)
@given(
    nx=st.integers(2, 25),
    ny=st.integers(2, 25),
    spacing=st.sampled_from([1.0, 0.1, 1.0 / 3.0, 7.3, 2.0**-10, 1e5]),
    shuffle_seed=st.one_of(st.none(), st.integers(0, 1000)),
)
def test_lattice_is_valid_delaunay(nx, ny, spacing, shuffle_seed):
    pts = lattice(nx, ny, spacing, origin=(-3.0, 2.5))
    if shuffle_seed is not None:
        pts = np.random.default_rng(shuffle_seed).permutation(pts)
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    check_empty_circumcircles(pts, tri)
    # Every lattice point on the rectangle's border is on the hull (collinear ones too).
    xmin, ymin = pts.min(axis=0)
    xmax, ymax = pts.max(axis=0)
    border = (pts[:, 0] == xmin) | (pts[:, 0] == xmax) | (pts[:, 1] == ymin) | (pts[:, 1] == ymax)
    assert set(hull.tolist()) == set(np.nonzero(border)[0].tolist())
    assert tri.size // 3 == 2 * (nx - 1) * (ny - 1)


@pytest.mark.parametrize("kind", ["lattice", "random", "jittered"])
def test_points_mirrored_across_rectangle(kind):
    width, height = 50.0, 30.0
    rng = np.random.default_rng(7)
    if kind == "lattice":
        pts = lattice(10, 6, 5.0, origin=(2.5, 2.5))
    elif kind == "random":
        pts = rng.random((300, 2)) * [width, height]
    else:
        pts = lattice(10, 6, 5.0, origin=(2.5, 2.5)) + rng.uniform(-1, 1, (60, 2))
    allpts = mirrored(pts, width, height)
    tri, half, hull = delaunay(allpts)
    check_valid(allpts, tri, half, hull)
    check_empty_circumcircles(allpts, tri)


def test_cocircular_points():
    theta = np.linspace(0.0, 2.0 * np.pi, 257, endpoint=False)
    pts = np.c_[np.cos(theta), np.sin(theta)] * 10.0
    pts = np.concatenate([pts, [[0.0, 0.0]]])
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    check_empty_circumcircles(pts, tri)


def test_poisson_like_points():
    """Rejection-sampled points with a minimum spacing (dart throwing)."""
    rng = np.random.default_rng(2)
    cand = rng.random((6000, 2)) * 100.0
    kept: list[np.ndarray] = []
    grid: dict[tuple[int, int], list[int]] = {}
    r = 1.2
    for p in cand:
        ci, cj = int(p[0] // r), int(p[1] // r)
        ok = True
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                for k in grid.get((ci + di, cj + dj), ()):
                    if np.hypot(*(kept[k] - p)) < r:
                        ok = False
        if ok:
            grid.setdefault((ci, cj), []).append(len(kept))
            kept.append(p)
    pts = np.array(kept)
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    check_empty_circumcircles(pts, tri)
    assert triangle_set(tri) == scipy_triangle_set(pts)


@pytest.mark.parametrize("eps", [1e-15, 1e-12, 1e-9])
def test_near_duplicates_all_placed(eps):
    """Points within rounding of others still get triangles of exactly positive area."""
    rng = np.random.default_rng(int(-np.log10(eps)))
    base = np.concatenate([rng.random((60, 2)), lattice(6, 5, 0.2)])
    pts = np.concatenate([base, base[:40] + rng.normal(size=(40, 2)) * eps])
    tri, half, hull = delaunay(pts)
    check_structure(pts, tri, half, hull)
    assert np.unique(tri).size == np.unique(pts, axis=0).shape[0]
    assert set(exact_orientations(pts, tri)) == {1}


def test_nearly_collinear_line():
    """Points rounded off a line are not collinear: slivers of exactly positive area."""
    pts = np.c_[np.linspace(0.1, 1.3, 40), np.linspace(3.0, -1.7, 40)]
    tri, half, hull = delaunay(pts)
    check_structure(pts, tri, half, hull)
    assert np.unique(tri).size == 40
    assert set(exact_orientations(pts, tri)) == {1}


# ----------------------------------------------------------- duplicates and errors


def test_duplicates_are_skipped():
    rng = np.random.default_rng(5)
    base = rng.random((200, 2))
    extra = rng.integers(0, 200, 150)
    pts = np.concatenate([base, base[extra]])
    order = rng.permutation(len(pts))
    pts = pts[order]
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    # The first occurrence of each point is the one used.
    _, first = np.unique(pts, axis=0, return_index=True)
    assert set(np.unique(tri).tolist()) == set(first.tolist())
    # Same triangles as the triangulation of the distinct points.
    sub = pts[np.sort(first)]
    expected = {tuple(sorted(np.sort(first)[list(t)])) for t in scipy_triangle_set(sub)}
    assert triangle_set(tri) == expected


def test_duplicates_of_a_lattice():
    pts = lattice(8, 8, 0.25)
    pts = np.concatenate([pts, pts[::3], pts[::5]])
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    check_empty_circumcircles(pts, tri)
    assert np.unique(tri).max() < 64


def test_duplicates_of_cocircular_integer_points():
    """48 integer points with x² + y² = 5525, exactly cocircular, many copies: the
    sweep meets one long run of equal distances."""
    ring = np.array(
        [(x, y) for x in range(-75, 76) for y in range(-75, 76) if x * x + y * y == 5525], float
    )
    assert len(ring) == 48
    pts = np.concatenate([ring, ring[::2], ring[::3], ring[5:9]])
    tri, half, hull = delaunay(pts)
    check_valid(pts, tri, half, hull)
    check_empty_circumcircles(pts, tri)
    assert set(np.unique(tri).tolist()) == set(range(48))
    assert hull.size == 48 and tri.size // 3 == 46


def test_three_points():
    pts = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    tri, half, hull = delaunay(pts)
    assert tri.size == 3
    assert (half == -1).all()
    assert signed_area2(pts, tri)[0] > 0
    assert sorted(hull.tolist()) == [0, 1, 2]
    check_structure(pts, tri, half, hull)


@pytest.mark.parametrize(
    "pts",
    [
        np.zeros((0, 2)),
        np.array([[0.0, 0.0], [1.0, 1.0]]),
        np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]),
        np.c_[np.arange(50) * 0.25, 3.0 - 0.5 * np.arange(50)],
        np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0], [1.0, 1.0]]),
        np.ones((10, 2)),
    ],
    ids=["empty", "two", "diagonal", "line", "two-duplicated", "one-repeated"],
)
def test_too_few_or_collinear_raises(pts):
    with pytest.raises(ParameterError, match="need at least 3 points not all on one line") as err:
        delaunay(pts)
    assert err.value.key == "points"


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_raises(bad):
    pts = np.random.default_rng(0).random((10, 2))
    pts[4, 1] = bad
    with pytest.raises(ParameterError) as err:
        delaunay(pts)
    assert err.value.key == "points"


@pytest.mark.parametrize("shape", [(10,), (10, 3), (2, 5, 2)])
def test_wrong_shape_raises(shape):
    with pytest.raises(ParameterError) as err:
        delaunay(np.zeros(shape))
    assert err.value.key == "points"


# --------------------------------------------------------- determinism and scale


def test_deterministic():
    rng = np.random.default_rng(9)
    for pts in (rng.random((2000, 2)), lattice(30, 20, 0.5), mirrored(lattice(5, 5, 1.0), 5, 5)):
        first = delaunay(pts)
        second = delaunay(pts.copy())
        for x, y in zip(first, second, strict=True):
            np.testing.assert_array_equal(x, y)


def test_input_order_does_not_change_triangles():
    rng = np.random.default_rng(4)
    pts = rng.random((1000, 2))
    perm = rng.permutation(1000)
    tri_a, _, _ = delaunay(pts)
    tri_b, _, _ = delaunay(pts[perm])
    assert triangle_set(perm[tri_b]) == triangle_set(tri_a)


def test_accepts_lists_and_float32():
    pts = np.random.default_rng(1).random((50, 2))
    ref = delaunay(pts)[0]
    np.testing.assert_array_equal(delaunay(pts.tolist())[0], ref)
    pts32 = pts.astype(np.float32)
    np.testing.assert_array_equal(delaunay(pts32)[0], delaunay(pts32.astype(np.float64))[0])


def test_large_run_is_valid():
    n = 200_000
    rng = np.random.default_rng(123)
    pts = rng.random((n, 2)) * [4000.0, 3000.0]
    tri, half, hull = delaunay(pts)
    check_structure(pts, tri, half, hull)
    assert tri.size // 3 == 2 * n - 2 - hull.size
    assert (signed_area2(pts, tri) > 0).all()
    sample = rng.choice(tri.size // 3, 5000, replace=False)
    check_empty_circumcircles(pts, tri, sample=sample)
