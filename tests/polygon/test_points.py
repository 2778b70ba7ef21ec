"""Site generators: ranges, counts, determinism, Poisson-disc spacing and coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from landforge.core.errors import ParameterError
from landforge.polygon import _points_kernels as kern
from landforge.polygon.points import (
    POISSON_K,
    PointMethod,
    generate_points,
    jittered_points,
    poisson_points,
    poisson_radius,
    uniform_points,
)

METHODS = [m.value for m in PointMethod]


def _in_extent(p, w, h):
    return bool(((p[:, 0] >= 0) & (p[:, 0] < w) & (p[:, 1] >= 0) & (p[:, 1] < h)).all())


@pytest.mark.parametrize("method", METHODS)
def test_shape_range_and_dtype(method):
    p = generate_points(500, (300.0, 100.0), np.random.default_rng(3), method=method)
    assert p.dtype == np.float64 and p.ndim == 2 and p.shape[1] == 2
    assert _in_extent(p, 300.0, 100.0)
    assert 450 <= len(p) <= 550


def test_uniform_count_is_exact():
    assert uniform_points(7, (1.0, 1.0), np.random.default_rng(0)).shape == (7, 2)


@pytest.mark.parametrize("method", METHODS)
def test_determinism(method):
    a = generate_points(800, (50.0, 80.0), np.random.default_rng(11), method=method)
    b = generate_points(800, (50.0, 80.0), np.random.default_rng(11), method=method)
    c = generate_points(800, (50.0, 80.0), np.random.default_rng(12), method=method)
    assert a.tobytes() == b.tobytes()
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_jitter_zero_is_exact_lattice():
    w, h = 30.0, 20.0
    p = jittered_points(600, (w, h), np.random.default_rng(0), jitter=0.0)
    nx, ny = 30, 20  # sqrt(600 * 1.5) = 30 columns, 20 rows of 1 m cells
    assert p.shape == (nx * ny, 2)
    xs = (np.arange(nx) + 0.5) * (w / nx)
    ys = (np.arange(ny) + 0.5) * (h / ny)
    gx, gy = np.meshgrid(xs, ys)
    np.testing.assert_array_equal(p[:, 0], gx.ravel())
    np.testing.assert_array_equal(p[:, 1], gy.ravel())


@pytest.mark.parametrize("jitter", [0.25, 1.0])
def test_jittered_points_stay_in_their_cell(jitter):
    w, h = 12.0, 6.0
    p = jittered_points(200, (w, h), np.random.default_rng(5), jitter=jitter)
    nx, ny = 20, 10
    assert p.shape == (nx * ny, 2)
    cw, ch = w / nx, h / ny
    i = np.tile(np.arange(nx), ny)
    j = np.repeat(np.arange(ny), nx)
    off_x = p[:, 0] / cw - (i + 0.5)
    off_y = p[:, 1] / ch - (j + 0.5)
    assert np.abs(off_x).max() <= jitter / 2 + 1e-12
    assert np.abs(off_y).max() <= jitter / 2 + 1e-12
    # jitter actually moves points (not a lattice)
    assert np.abs(off_x).max() > jitter / 4


@pytest.mark.parametrize(
    ("extent", "count"),
    [((1000.0, 1000.0), 5000), ((400.0, 100.0), 3000), ((10.0, 10.0), 20000)],
)
def test_poisson_min_distance_and_count(extent, count):
    r = poisson_radius(count, extent)
    p = poisson_points(count, extent, np.random.default_rng(1))
    assert _in_extent(p, *extent)
    d, _ = cKDTree(p).query(p, k=2)
    assert d[:, 1].min() >= r * (1 - 1e-12)
    assert abs(len(p) / count - 1) < 0.03


def test_poisson_fills_the_domain():
    extent, count = (200.0, 100.0), 4000
    r = poisson_radius(count, extent)
    p = poisson_points(count, extent, np.random.default_rng(2))
    q = np.random.default_rng(9).random((40_000, 2)) * extent
    d, _ = cKDTree(p).query(q)
    # no empty disc of diameter 2 r: every probe within 2 r of a point ...
    assert d.max() < 2 * r
    # ... and a maximal-ish sampling leaves few probes more than r from every point
    assert (d > r).mean() < 0.01


def test_poisson_explicit_radius():
    p = poisson_points(3, (50.0, 50.0), np.random.default_rng(0), radius=2.0)
    d, _ = cKDTree(p).query(p, k=2)
    assert d[:, 1].min() >= 2.0
    assert 0.55 < len(p) * 4.0 / 2500.0 < 0.7  # density ~0.615 / r^2


def test_poisson_kernel_resumes_over_small_batches():
    """The NEED_MORE path: many tiny batches still give a valid, reproducible sampling."""
    w, h, r = 40.0, 30.0, 1.0
    cell = r / math.sqrt(2)
    nx, ny = math.ceil(w / cell), math.ceil(h / cell)

    def run(seed, batch):
        pts = np.empty((nx * ny, 2))
        cells = np.full(((ny + 4) * (nx + 4), 2), kern._FAR)
        active = np.empty(nx * ny, np.int32)
        state = np.zeros(2, np.int64)
        bits = np.random.default_rng(seed).bit_generator
        calls = 0
        while kern.bridson(w, h, r, POISSON_K, bits.random_raw(batch), pts, cells, active, state):
            calls += 1
        return pts[: state[0]].copy(), calls

    a, calls = run(4, 40)
    b, _ = run(4, 40)
    assert calls > 100
    assert a.tobytes() == b.tobytes()
    d, _ = cKDTree(a).query(a, k=2)
    assert d[:, 1].min() >= r
    assert 0.55 < len(a) * r * r / (w * h) < 0.7


def test_direction_table_is_accurate():
    a = np.random.default_rng(0).integers(0, 2**32, 2000, dtype=np.uint64)
    a = np.concatenate([a, np.array([0, 1, 2**22 - 1, 2**22, 2**32 - 1], dtype=np.uint64)])
    theta = 2 * np.pi * a.astype(np.float64) / 2**32
    got = np.array([kern._direction(v) for v in a])
    np.testing.assert_allclose(got[:, 0], np.cos(theta), rtol=0, atol=2e-15)
    np.testing.assert_allclose(got[:, 1], np.sin(theta), rtol=0, atol=2e-15)


def test_thin_strip_count_is_corrected():
    p = poisson_points(200, (100.0, 1.0), np.random.default_rng(0))
    assert 0.9 < len(p) / 200 < 1.1


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"count": 2}, "count"),
        ({"count": 3.5}, "count"),
        ({"extent": (0.0, 1.0)}, "extent"),
        ({"extent": (1.0, math.inf)}, "extent"),
        ({"extent": (1.0, -2.0)}, "extent"),
        ({"extent": "ab"}, "extent"),
        ({"jitter": -0.1}, "jitter"),
        ({"jitter": 1.5}, "jitter"),
        ({"method": "hex"}, "method"),
    ],
)
def test_errors(kwargs, key):
    args = {"count": 10, "extent": (1.0, 1.0), "rng": np.random.default_rng(0)} | kwargs
    with pytest.raises(ParameterError) as e:
        generate_points(**args)
    assert e.value.key == key


def test_count_message_and_rng_type():
    with pytest.raises(ParameterError, match="count must be at least 3"):
        uniform_points(1, (1.0, 1.0), np.random.default_rng(0))
    with pytest.raises(ParameterError) as e:
        poisson_points(10, (1.0, 1.0), 42)  # type: ignore[arg-type]
    assert e.value.key == "rng"
    with pytest.raises(ParameterError) as e:
        poisson_points(10, (1.0, 1.0), np.random.default_rng(0), radius=-1.0)
    assert e.value.key == "radius"
    with pytest.raises(ParameterError) as e:
        jittered_points(10, (1.0, 1.0), np.random.default_rng(0), jitter=2.0)
    assert e.value.key == "jitter"


@settings(max_examples=25, deadline=None)
@given(
    count=st.integers(3, 1500),
    width=st.floats(0.5, 5000.0),
    aspect=st.floats(0.25, 4.0),
    method=st.sampled_from(METHODS),
    jitter=st.floats(0.0, 1.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_properties(count, width, aspect, method, jitter, seed):
    w, h = width, width * aspect
    p = generate_points(count, (w, h), np.random.default_rng(seed), method=method, jitter=jitter)
    assert p.ndim == 2 and p.shape[1] == 2 and len(p) >= 3
    assert np.isfinite(p).all() and _in_extent(p, w, h)
    if method == "uniform":
        assert len(p) == count
    elif method == "jittered":
        assert len(p) <= 2 * count + 2 and len(p) >= count / 2
    else:
        d, _ = cKDTree(p).query(p, k=2)
        assert d[:, 1].min() > 0
        if count >= 300:
            # the first radius tried is poisson_radius; a run more than 5 % off the
            # target is redone with a radius corrected by a few per cent
            r = poisson_radius(count, (w, h))
            assert d[:, 1].min() >= 0.9 * r
            assert abs(len(p) / count - 1) < 0.1
