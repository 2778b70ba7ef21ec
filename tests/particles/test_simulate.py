"""Tests of the particle-system kernel (landforge.particles.simulate)."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from landforge.core.errors import ParameterError, ShapeError
from landforge.particles.simulate import ParticleResult, simulate_particles

G = 9.81


def _one(elev, cell, **kw):
    base = dict(vx=0.0, vy=0.0, vz=0.0, mass=1.0, radius=3 * cell, volume=1.0, lifetime=60.0)
    base.update(kw)
    return simulate_particles(elev, cell_size=cell, **base)


# ---------------------------------------------------------------- trajectories


@pytest.mark.parametrize("dt", [0.01, 0.05, 0.1, 0.37])
def test_parabola_flat_ground(dt):
    cell = 10.0
    elev = np.full((51, 61), 5.0, np.float32)
    rng = np.random.default_rng(1)
    n = 20
    x0 = rng.uniform(100, 300, n)
    y0 = rng.uniform(100, 300, n)
    z0 = rng.uniform(50, 400, n)
    vx = rng.uniform(-10, 10, n)
    vy = rng.uniform(-10, 10, n)
    vz = rng.uniform(-5, 20, n)
    r = _one(elev, cell, x=x0, y=y0, z=z0, vx=vx, vy=vy, vz=vz, dt=dt)
    t = (vz + np.sqrt(vz**2 + 2 * G * (z0 - 5.0))) / G
    size = 60 * cell
    assert r.landed == n
    assert np.max(np.abs(r.land_x - (x0 + vx * t))) < 1e-6 * size
    assert np.max(np.abs(r.land_y - (y0 + vy * t))) < 1e-6 * size


@pytest.mark.parametrize("dt", [0.02, 0.1, 0.25])
def test_parabola_tilted_plane(dt):
    cell = 5.0
    rows, cols = 81, 81
    yy, xx = np.mgrid[0:rows, 0:cols] * cell
    a, b, c = 0.3, -0.2, 100.0  # z = a x + b y + c (bilinear is exact on a plane)
    elev = (a * xx + b * yy + c).astype(np.float64)
    elev32 = elev.astype(np.float32)
    rng = np.random.default_rng(2)
    n = 15
    x0 = rng.uniform(100, 300, n)
    y0 = rng.uniform(100, 300, n)
    z0 = rng.uniform(300, 500, n)
    vx = rng.uniform(-8, 8, n)
    vy = rng.uniform(-8, 8, n)
    vz = rng.uniform(-5, 10, n)
    r = _one(elev32, cell, x=x0, y=y0, z=z0, vx=vx, vy=vy, vz=vz, dt=dt)
    # plane of the float32 samples: fit from three corner samples (exact for a plane)
    c_ = float(elev32[0, 0])
    a_ = (float(elev32[0, -1]) - c_) / ((cols - 1) * cell)
    b_ = (float(elev32[-1, 0]) - c_) / ((rows - 1) * cell)
    t = np.empty(n)
    for i in range(n):

        def f(s, i=i):
            px = x0[i] + vx[i] * s
            py = y0[i] + vy[i] * s
            return z0[i] + vz[i] * s - 0.5 * G * s * s - (a_ * px + b_ * py + c_)

        t[i] = brentq(f, 0.0, 60.0, xtol=1e-14)
    size = (cols - 1) * cell
    # the float32 samples are only a plane to ~1e-5 m; that bounds the match
    assert r.landed == n
    assert np.max(np.abs(r.land_x - (x0 + vx * t))) < 1e-6 * size
    assert np.max(np.abs(r.land_y - (y0 + vy * t))) < 1e-6 * size


def test_wind_drag_drift_is_analytic():
    cell = 5.0
    elev = np.zeros((101, 161), np.float32)
    k, w, z0 = 0.5, 6.0, 200.0
    x0, y0 = 100.0, 250.0
    r = _one(elev, cell, x=[x0], y=[y0], z=[z0], drag=k, wind=(w, -2.0), dt=0.07, radius=30.0)

    # vz(0) = 0: z(t) = z0 - g (t - (1 - e^{-kt}) / k) / k ; x(t) = x0 + w (t - (1 - e^{-kt}) / k)
    def zt(t):
        return z0 - G * (t - (1 - math.exp(-k * t)) / k) / k

    t = brentq(zt, 0.0, 100.0, xtol=1e-14)
    drift = t - (1 - math.exp(-k * t)) / k
    assert r.landed == 1
    assert abs(r.land_x[0] - (x0 + w * drift)) < 1e-6 * 800
    assert abs(r.land_y[0] - (y0 - 2.0 * drift)) < 1e-6 * 800
    # the deposit's centroid follows (the discrete kernel is centred to a small fraction of a cell)
    yy, xx = np.mgrid[0:101, 0:161] * cell
    d = r.deposition.astype(np.float64)
    assert abs((d * xx).sum() / d.sum() - (x0 + w * drift)) < 0.05 * cell
    assert abs((d * yy).sum() / d.sum() - (y0 - 2.0 * drift)) < 0.05 * cell


def test_wind_field_constant_equals_constant_wind():
    elev = np.zeros((41, 41), np.float32)
    kw = dict(x=[100.0, 150.0], y=[100.0, 120.0], z=[150.0, 90.0], drag=0.3, dt=0.05)
    a = _one(elev, 10.0, wind=(3.0, 1.0), **kw)
    b = _one(elev, 10.0, wind_x=np.full((41, 41), 3.0), wind_y=np.full((41, 41), 1.0), **kw)
    np.testing.assert_allclose(a.land_x, b.land_x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.land_y, b.land_y, rtol=0, atol=1e-9)


# ---------------------------------------------------------------- volumes and kernels


@pytest.mark.parametrize("kernel", ["paraboloid", "gaussian", "cone"])
def test_volume_conserved_and_resolution_independent(kernel):
    rng = np.random.default_rng(3)
    n = 200
    x0 = rng.uniform(0, 1000, n)  # some kernels hang over the edges
    y0 = rng.uniform(0, 600, n)
    vol = rng.uniform(1, 50, n)
    maps = {}
    for cell in (10.0, 5.0):
        rows, cols = int(600 / cell) + 1, int(1000 / cell) + 1
        elev = np.zeros((rows, cols), np.float32)
        r = _one(
            elev, cell, x=x0, y=y0, z=np.full(n, 100.0), volume=vol, radius=40.0, kernel=kernel
        )
        assert r.landed == n
        assert r.volume == pytest.approx(vol.sum(), rel=1e-12)
        assert float(r.deposition.astype(np.float64).sum()) * cell**2 == pytest.approx(
            vol.sum(), rel=1e-5
        )
        maps[cell] = r.deposition.astype(np.float64)
    coarse, fine = maps[10.0], maps[5.0][::2, ::2]
    assert np.abs(coarse - fine).sum() / coarse.sum() < 0.01


def test_paraboloid_matches_eq1_on_fine_grid():
    cell = 1.0
    elev = np.zeros((81, 81), np.float32)
    lam, vol, x0, y0 = 20.0, 1000.0, 40.3, 39.6
    r = _one(elev, cell, x=[x0], y=[y0], z=[10.0], radius=lam, volume=vol)
    yy, xx = np.mgrid[0:81, 0:81] * cell
    d2 = (xx - x0) ** 2 + (yy - y0) ** 2
    eq1 = np.where(d2 < lam**2, lam**2 - d2, 0.0)
    # continuous normalisation: integral of (lam^2 - d^2) over the disc = pi lam^4 / 2
    expected = eq1 * vol / (math.pi * lam**4 / 2)
    err = np.abs(r.deposition - expected).max() / expected.max()
    assert err < 1e-3
    assert np.all(r.deposition[d2 >= lam**2] == 0)


def test_gaussian_and_cone_shapes():
    elev = np.zeros((81, 81), np.float32)
    yy, xx = np.mgrid[0:81, 0:81]
    d = np.hypot(xx - 40, yy - 40)
    for kernel, shape in [("cone", 20 - d), ("gaussian", np.exp(-0.5 * (d / 10) ** 2))]:
        r = _one(elev, 1.0, x=[40.0], y=[40.0], z=[5.0], radius=20.0, volume=1.0, kernel=kernel)
        ref = np.where(d < 20, shape, 0.0)
        ref = ref / ref.sum()
        np.testing.assert_allclose(r.deposition, ref, rtol=1e-5, atol=1e-12)


def test_small_kernel_goes_bilinear():
    elev = np.zeros((11, 11), np.float32)
    r = _one(elev, 10.0, x=[32.5], y=[47.5], z=[5.0], radius=2.0, volume=100.0)
    d = r.deposition
    assert np.count_nonzero(d) == 4
    np.testing.assert_allclose(
        d[4:6, 3:5] * 100.0,
        100.0 * np.array([[0.75 * 0.25, 0.25 * 0.25], [0.75 * 0.75, 0.25 * 0.75]]),
    )


def test_mask_reduces_volume():
    elev = np.zeros((41, 41), np.float32)
    mask = np.zeros((41, 41))
    mask[:, 20:] = 1.0
    r = _one(elev, 10.0, x=[200.0], y=[200.0], z=[50.0], radius=60.0, volume=10.0, mask=mask)
    assert np.all(r.deposition[:, :20] == 0)
    assert 0 < r.volume < 10.0
    assert float(r.deposition.astype(np.float64).sum()) * 100 == pytest.approx(r.volume, rel=1e-5)


# ---------------------------------------------------------------- bounds, lifetime


def test_absorb_reflect_wrap():
    cell = 10.0
    elev = np.zeros((21, 21), np.float32)  # workspace [0, 200]^2
    # thrown east hard enough to leave the workspace before landing
    kw = dict(x=[150.0], y=[100.0], z=[200.0], vx=[30.0], dt=0.05)
    t = math.sqrt(2 * 200 / G)
    free_x = 150.0 + 30.0 * t  # about 341 m: past the east edge
    a = _one(elev, cell, bounds="absorb", **kw)
    assert (a.landed, a.lost, a.expired) == (0, 1, 0)
    assert a.volume == 0 and not a.deposition.any() and np.isnan(a.land_x[0])
    r = _one(elev, cell, bounds="reflect", **kw)
    assert r.landed == 1 and r.deposition.any()
    assert r.land_x[0] == pytest.approx(2 * 200.0 - free_x, abs=1e-6)
    w = _one(elev, cell, bounds="wrap", **kw)
    assert w.landed == 1
    assert w.land_x[0] == pytest.approx(free_x - 200.0, abs=1e-6)
    assert w.land_y[0] == pytest.approx(100.0, abs=1e-9)


def test_lifetime_expiry():
    elev = np.zeros((21, 21), np.float32)
    t_fall = math.sqrt(2 * 100 / G)  # 4.5 s
    r = _one(elev, 10.0, x=[100.0, 100.0], y=[100.0, 100.0], z=[100.0, 100.0], lifetime=[4.0, 5.0])
    assert t_fall > 4.0
    assert (r.landed, r.lost, r.expired) == (1, 0, 1)
    assert np.isnan(r.land_x[0]) and not np.isnan(r.land_x[1])
    assert r.volume == pytest.approx(1.0)


# ---------------------------------------------------------------- determinism


def _workload(rows=60, cols=80, n=3000, seed=4):
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:rows, 0:cols]
    elev = (10 * np.sin(xx / 7.0) * np.cos(yy / 5.0)).astype(np.float32)
    cell = 5.0
    kw = dict(
        cell_size=cell,
        x=rng.uniform(0, (cols - 1) * cell, n),
        y=rng.uniform(0, (rows - 1) * cell, n),
        z=rng.uniform(50, 200, n),
        vx=rng.normal(0, 3, n),
        vy=rng.normal(0, 3, n),
        vz=rng.normal(0, 3, n),
        mass=rng.uniform(0.5, 2, n),
        radius=rng.uniform(10, 25, n),
        volume=rng.uniform(0.5, 3, n),
        lifetime=60.0,
        drag=0.1,
        wind=(2.0, -1.0),
        batch=512,
    )
    return elev, kw


@pytest.mark.parametrize("mode", ["deposit", "erode"])
def test_bit_identical_across_threads(mode):
    elev, kw = _workload()
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        a = simulate_particles(elev, mode=mode, erosion_coefficient=1e-3, **kw)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        b = simulate_particles(elev, mode=mode, erosion_coefficient=1e-3, **kw)
    finally:
        numba.set_num_threads(old)
    assert a.elevation.tobytes() == b.elevation.tobytes()
    assert a.deposition.tobytes() == b.deposition.tobytes()
    assert a.erosion.tobytes() == b.erosion.tobytes()
    assert np.array_equal(a.land_x, b.land_x, equal_nan=True)
    assert a.volume == b.volume


def test_quadratic_runs_equal_node_by_node_splats():
    """The plain paraboloid deposit adds per-row quadratics to difference arrays
    (``deposit_chunks``); a mask of ones takes the node-by-node strip path instead: both
    must give the same deposit, node for node, up to rounding, and the same landings."""
    elev, kw = _workload()
    runs = simulate_particles(elev, **kw)
    nodes = simulate_particles(elev, mask=np.ones_like(elev), **kw)
    assert runs.landed == nodes.landed > 100
    # later batches land on surfaces that differ by rounding only
    np.testing.assert_allclose(runs.land_x, nodes.land_x, rtol=1e-9, equal_nan=True)
    scale = float(nodes.deposition.max())
    np.testing.assert_allclose(runs.deposition, nodes.deposition, rtol=0, atol=1e-5 * scale)
    assert runs.volume == pytest.approx(nodes.volume, rel=1e-12)


def test_quadratic_runs_give_up_over_budget():
    from landforge.particles import _kernels as k

    h = np.zeros((64, 64))
    n = 3
    status = np.full(n, k.LANDED, np.int64)
    xy = np.array([50.0, 300.0, 600.0])
    args = (h, k.block_max(h), 10.0, status, xy, xy[::-1].copy(), np.full(n, 30.0),
            np.ones(n), np.zeros(n), np.zeros((n, 4), np.int64))  # fmt: skip
    assert k.deposit_chunks(*args, 10).size == 0
    assert not h.any()  # nothing written when it gives up
    order = k.deposit_chunks(*args, 10**7)
    assert order.tolist() == [0, 1, 2]
    assert h.sum() * 100.0 == pytest.approx(3.0, rel=1e-12)


# ---------------------------------------------------------------- erosion


def test_erosion_never_raises_and_hardness_one_erodes_nothing():
    elev, kw = _workload(n=1500)
    r = simulate_particles(elev, mode="erode", erosion_coefficient=1e-3, **kw)
    assert isinstance(r, ParticleResult)
    assert np.all(r.elevation <= elev)
    assert np.all(r.erosion >= 0) and r.erosion.any()
    assert not r.deposition.any()
    assert r.volume > 0
    hard = simulate_particles(
        elev, mode="erode", erosion_coefficient=1e-3, ground_hardness=np.ones(elev.shape), **kw
    )
    assert not hard.erosion.any() and np.array_equal(hard.elevation, elev)
    soft_particles = simulate_particles(
        elev, mode="erode", erosion_coefficient=1e-3, hardness=0.0, **kw
    )
    assert not soft_particles.erosion.any()


def test_erosion_volume_is_impact_energy():
    elev = np.zeros((41, 41), np.float32)
    z0, m, k = 80.0, 2.0, 1e-3
    r = _one(elev, 10.0, x=[200.0], y=[200.0], z=[z0], vx=[3.0], mass=m, mode="erode",
             erosion_coefficient=k, ground_hardness=np.full((41, 41), 0.25))  # fmt: skip
    energy = 0.5 * m * (9.0 + 2 * G * z0)
    assert r.volume == pytest.approx(k * energy * 0.75, rel=1e-9)
    assert float(r.erosion.astype(np.float64).sum()) * 100 == pytest.approx(r.volume, rel=1e-5)


# ---------------------------------------------------------------- settling


def _max_slope_on_deposit(elev, dep, cell):
    rows, cols = elev.shape
    worst = 0.0
    h = elev.astype(np.float64)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == 0 and dc == 0:
                continue
            dist = cell * math.hypot(dr, dc)
            src = h[max(0, -dr) : rows - max(0, dr), max(0, -dc) : cols - max(0, dc)]
            dst = h[max(0, dr) : rows - max(0, -dr), max(0, dc) : cols - max(0, -dc)]
            held = dep[max(0, -dr) : rows - max(0, dr), max(0, -dc) : cols - max(0, dc)] > 0
            if held.any():
                worst = max(worst, float(((src - dst) / dist)[held].max()))
    return worst


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    angle=st.floats(15.0, 45.0),
    rough=st.floats(0.0, 3.0),
    n=st.integers(1, 60),
)
def test_settling_respects_angle_of_repose(seed, angle, rough, n):
    rng = np.random.default_rng(seed)
    rows, cols, cell = 14, 17, 1.0
    elev = (rough * rng.random((rows, cols))).astype(np.float32)
    r = simulate_particles(
        elev,
        cell_size=cell,
        x=rng.uniform(0, cols - 1, n),
        y=rng.uniform(0, rows - 1, n),
        z=rng.uniform(5, 20, n),
        vx=0.0,
        vy=0.0,
        vz=0.0,
        mass=1.0,
        radius=rng.uniform(0.5, 3.0, n),
        volume=rng.uniform(0.5, 4.0, n),
        lifetime=60.0,
        settle_angle=angle,
        batch=16,
    )
    assert r.volume == pytest.approx(float(r.deposition.astype(np.float64).sum()), rel=1e-5)
    slope = _max_slope_on_deposit(r.elevation, r.deposition, cell)
    assert slope <= math.tan(math.radians(angle)) + 1e-4


def test_settling_rolls_downhill():
    cell = 1.0
    _, xx = np.mgrid[0:21, 0:21]
    elev = (2.0 * xx).astype(np.float32)  # 63 degree slope, down toward the west
    r = _one(elev, cell, x=[15.0], y=[10.0], z=[100.0], radius=0.5, volume=0.01, settle_angle=30)
    assert r.land_x[0] == 0.0 and r.land_y[0] == 10.0


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("kw", "key"),
    [
        ({"radius": 0.0}, "radius"),
        ({"mass": -1.0}, "mass"),
        ({"volume": [-1.0]}, "volume"),
        ({"lifetime": 0.0}, "lifetime"),
        ({"hardness": 1.5}, "hardness"),
        ({"dt": 0.0}, "dt"),
        ({"drag": -0.1}, "drag"),
        ({"cell_size": 0.0}, "cell_size"),
        ({"gravity": math.nan}, "gravity"),
        ({"settle_angle": 90.0}, "settle_angle"),
        ({"z": [math.inf]}, "z"),
        ({"bounds": "bounce"}, "bounds"),
        ({"mode": "melt"}, "mode"),
        ({"kernel": "box"}, "kernel"),
        ({"batch": 0}, "batch"),
        ({"ground_hardness": np.full((5, 5), 2.0)}, "ground_hardness"),
        ({"mask": np.full((5, 5), -1.0)}, "mask"),
        ({"wind_x": np.zeros((5, 5))}, "wind_y"),
        ({"wind": (1.0,)}, "wind"),
    ],
)
def test_parameter_errors(kw, key):
    base = dict(
        cell_size=1.0, x=[1.0], y=[1.0], z=[3.0], vx=0.0, vy=0.0, vz=0.0, mass=1.0,
        radius=1.0, volume=1.0, lifetime=10.0,
    )  # fmt: skip
    base.update(kw)
    with pytest.raises(ParameterError) as e:
        simulate_particles(np.zeros((5, 5), np.float32), **base)
    assert e.value.key == key
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    ("elev", "kw"),
    [
        (np.zeros((1, 5)), {}),
        (np.zeros(5), {}),
        (np.zeros((5, 5)), {"y": [1.0, 2.0]}),
        (np.zeros((5, 5)), {"x": []}),
        (np.zeros((5, 5)), {"mask": np.ones((4, 5))}),
        (np.zeros((5, 5)), {"wind_x": np.ones((5, 4)), "wind_y": np.ones((5, 4))}),
    ],
)
def test_shape_errors(elev, kw):
    base = dict(
        cell_size=1.0, x=[1.0], y=[1.0], z=[3.0], vx=0.0, vy=0.0, vz=0.0, mass=1.0,
        radius=1.0, volume=1.0, lifetime=10.0,
    )  # fmt: skip
    base.update(kw)
    with pytest.raises(ShapeError):
        simulate_particles(elev, **base)
