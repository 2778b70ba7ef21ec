from __future__ import annotations

import itertools
import math

import numba
import numpy as np
import pytest

from landforge.core.errors import ParameterError, ShapeError
from landforge.hydrodynamics.euler import (
    EulerBoundary,
    EulerResult,
    divergence,
    project,
    simulate_euler,
    velocity_along,
    velocity_from_stream,
)

BOUNDARIES = ["periodic", "walls"]


# ---- independent oracles ------------------------------------------------------------------


def _ghosted(a, axis, *, periodic, flip):
    """``a`` with one ghost cell on each side along ``axis`` (wrapped, or mirrored)."""
    if periodic:
        pad = [(0, 0), (0, 0)]
        pad[axis] = (1, 1)
        return np.pad(a, pad, mode="wrap")
    pad = [(0, 0), (0, 0)]
    pad[axis] = (1, 1)
    p = np.pad(a, pad, mode="symmetric")
    if flip:
        idx = [slice(None), slice(None)]
        for end in (0, -1):
            idx[axis] = end
            p[tuple(idx)] *= -1.0
    return p


def central_divergence(u, v, cell, boundary):
    """Central-difference divergence with the documented ghosts (numpy, float64)."""
    periodic = boundary == "periodic"
    u = np.asarray(u, np.float64)
    v = np.asarray(v, np.float64)
    pu = _ghosted(u, 1, periodic=periodic, flip=True)
    pv = _ghosted(v, 0, periodic=periodic, flip=True)
    return ((pu[:, 2:] - pu[:, :-2]) + (pv[2:] - pv[:-2])) / (2.0 * cell)


def central_gradient(phi, cell, boundary):
    periodic = boundary == "periodic"
    px = _ghosted(phi, 1, periodic=periodic, flip=False)
    py = _ghosted(phi, 0, periodic=periodic, flip=False)
    return (px[:, 2:] - px[:, :-2]) / (2 * cell), (py[2:] - py[:-2]) / (2 * cell)


def relative_divergence(u, v, cell, boundary):
    peak = max(np.abs(u).max(), np.abs(v).max())
    return np.abs(central_divergence(u, v, cell, boundary)).max() * cell / peak


def energy(u, v):
    return float((np.asarray(u, np.float64) ** 2 + np.asarray(v, np.float64) ** 2).sum())


def smooth_noise(shape, seed, wavelength_cells=8.0):
    """Smooth random field (Gaussian-filtered white noise, periodic), max |.| = 1."""
    rng = np.random.default_rng(seed)
    ky = np.fft.fftfreq(shape[0])[:, None]
    kx = np.fft.fftfreq(shape[1])[None, :]
    filt = np.exp(-((ky**2 + kx**2) * wavelength_cells**2))
    f = np.real(np.fft.ifft2(np.fft.fft2(rng.normal(size=shape)) * filt))
    return f / np.abs(f).max()


def random_flow(shape, seed, boundary, cell=1.0, speed=1.0):
    u, v = velocity_from_stream(smooth_noise(shape, seed), cell_size=cell, boundary=boundary)
    s = speed / max(np.abs(u).max(), np.abs(v).max())
    return u * s, v * s


def taylor_green(n, *, walls=False):
    """u = sin x cos y, v = -cos x sin y on [0, 2 pi)^2 (or on the walled box [0, pi]^2)."""
    x = (np.arange(n) + 0.5) * np.pi / n if walls else np.arange(n) * 2 * np.pi / n
    u = np.sin(x)[None, :] * np.cos(x)[:, None]
    v = -np.cos(x)[None, :] * np.sin(x)[:, None]
    return u, v


# ---- projection ---------------------------------------------------------------------------


@pytest.mark.parametrize("boundary", BOUNDARIES)
@pytest.mark.parametrize("shape", [(32, 32), (33, 40), (8, 17)])
def test_project_random_field_is_divergence_free_and_idempotent(boundary, shape):
    rng = np.random.default_rng(sum(shape))
    u, v = rng.normal(size=(2, *shape)) * 3.0
    pu, pv, phi = project(u, v, cell_size=5.0, boundary=boundary)
    assert pu.dtype == pv.dtype == phi.dtype == np.float32
    assert relative_divergence(pu, pv, 5.0, boundary) < 1e-6
    # the solver's own divergence agrees with the oracle
    d = divergence(pu, pv, cell_size=5.0, boundary=boundary)
    np.testing.assert_allclose(d, central_divergence(pu, pv, 5.0, boundary), atol=1e-6)
    # orthogonal projection: removes energy, and u = P(u) + grad(phi)
    assert energy(pu, pv) < energy(u, v)
    gx, gy = central_gradient(phi.astype(np.float64), 5.0, boundary)
    scale = np.abs([u, v]).max()
    np.testing.assert_allclose(pu + gx, u, atol=1e-5 * scale)
    np.testing.assert_allclose(pv + gy, v, atol=1e-5 * scale)
    # idempotent
    qu, qv, _ = project(pu, pv, cell_size=5.0, boundary=boundary)
    np.testing.assert_allclose(qu, pu, atol=1e-6 * scale)
    np.testing.assert_allclose(qv, pv, atol=1e-6 * scale)


@pytest.mark.parametrize("boundary", BOUNDARIES)
def test_project_removes_a_pure_gradient_and_keeps_a_solenoidal_field(boundary):
    shape = (24, 36)
    phi = np.random.default_rng(3).normal(size=shape)
    gx, gy = central_gradient(phi, 2.0, boundary)
    pu, pv, _ = project(gx, gy, cell_size=2.0, boundary=boundary)
    assert np.abs([pu, pv]).max() < 1e-6 * np.abs([gx, gy]).max()

    u, v = random_flow(shape, 4, boundary, cell=2.0)
    pu, pv, phi = project(u, v, cell_size=2.0, boundary=boundary)
    np.testing.assert_allclose(pu, u, atol=1e-6)
    np.testing.assert_allclose(pv, v, atol=1e-6)
    assert np.abs(phi).max() < 1e-6


def test_uniform_flow_passes_periodic_projection_but_not_walls():
    u = np.ones((16, 16))
    v = np.full((16, 16), -0.5)
    pu, pv, _ = project(u, v, cell_size=1.0, boundary="periodic")
    np.testing.assert_array_equal(pu, 1.0)
    np.testing.assert_array_equal(pv, -0.5)
    # a uniform flow through the walls is a pure gradient: nothing of it survives
    pu, pv, phi = project(u, v, cell_size=1.0, boundary="walls")
    assert np.abs([pu, pv]).max() < 1e-6
    # u = grad(phi): phi rises eastward (u > 0) and falls southward (v < 0)
    assert phi[8, -1] > phi[8, 0] and phi[-1, 8] < phi[0, 8]


@pytest.mark.parametrize("boundary", BOUNDARIES)
def test_velocity_from_stream_is_divergence_free(boundary):
    psi = smooth_noise((30, 40), 7) * 100.0
    u, v = velocity_from_stream(psi, cell_size=3.0, boundary=boundary)
    assert u.dtype == v.dtype == np.float32
    assert relative_divergence(u, v, 3.0, boundary) < 1e-6


def test_velocity_from_stream_formula_and_sense_of_rotation():
    rows, cols = np.mgrid[0:40, 0:40].astype(float)
    psi = 50.0 * np.exp(-((rows - 20) ** 2 + (cols - 20) ** 2) / 20.0)  # a hill of psi
    for boundary in BOUNDARIES:
        u, v = velocity_from_stream(psi, cell_size=2.0, boundary=boundary)
        # psi and its gradient vanish at the edges, so walls change nothing
        np.testing.assert_allclose(u, (np.roll(psi, -1, 0) - np.roll(psi, 1, 0)) / 4.0, atol=1e-5)
        np.testing.assert_allclose(v, -(np.roll(psi, -1, 1) - np.roll(psi, 1, 1)) / 4.0, atol=1e-5)
    # clockwise on the grid drawn with row 0 on top: east above the hill, west below it
    assert u[15, 20] > 1.0 and u[25, 20] < -1.0
    assert v[20, 25] > 1.0 and v[20, 15] < -1.0


# ---- simulation: accuracy -----------------------------------------------------------------


def test_taylor_green_vortex_is_kept_steady():
    n = 256
    cell = 2.0  # the 2 pi box is 512 m wide, the peak speed 3 m/s
    u0, v0 = taylor_green(n)
    u0, v0 = 3.0 * u0, 3.0 * v0
    turnover = n * cell / 3.0  # a particle at peak speed crosses the box
    res = simulate_euler(np.ones((n, n)), u0, v0, cell_size=cell, time=turnover, cfl=0.5)
    assert res.time == turnover
    assert abs(res.steps - 512) <= 1
    e0 = energy(u0, v0)
    assert abs(energy(res.u, res.v) / e0 - 1.0) < 1e-3  # far within the 5 % asked for
    assert np.abs(res.u - u0).max() < 1e-3 * 3.0
    assert np.abs(res.v - v0).max() < 1e-3 * 3.0
    # a uniform density stays uniform in a divergence-free flow
    np.testing.assert_allclose(res.density, 1.0, atol=1e-9)
    assert res.max_divergence < 1e-6


def test_taylor_green_in_a_walled_box():
    n = 96
    u0, v0 = taylor_green(n, walls=True)
    res = simulate_euler(np.ones((n, n)), u0, v0, cell_size=1.0, time=n, boundary="walls")
    assert abs(energy(res.u, res.v) / energy(u0, v0) - 1.0) < 1e-3
    assert np.abs(res.u - u0).max() < 5e-3 and np.abs(res.v - v0).max() < 5e-3
    # no flow through the walls: u extrapolated onto the side walls, v onto the others
    assert np.abs(1.5 * res.u[:, 0] - 0.5 * res.u[:, 1]).max() < 1e-3
    assert np.abs(1.5 * res.u[:, -1] - 0.5 * res.u[:, -2]).max() < 1e-3
    assert np.abs(1.5 * res.v[0] - 0.5 * res.v[1]).max() < 1e-3
    assert np.abs(1.5 * res.v[-1] - 0.5 * res.v[-2]).max() < 1e-3


def test_uniform_flow_translates_the_density():
    n = 32
    rho = np.zeros((n, n))
    rho[10:14, 4:8] = 1.0
    # a quarter cell per step for 32 steps: 8 cells east, the shape roughly kept
    res = simulate_euler(
        rho, np.full((n, n), 2.0), np.zeros((n, n)), cell_size=4.0, time=16.0, cfl=0.25
    )
    assert res.steps == 32
    np.testing.assert_array_equal(res.u, 2.0)
    np.testing.assert_array_equal(res.v, 0.0)
    d = res.density.astype(np.float64)
    centre = (d.sum(axis=0) * np.arange(n)).sum() / d.sum()
    assert abs(centre - (5.5 + 8.0)) < 0.05
    assert d[:, :10].max() < 0.05 and d[11:13, 13:15].min() > 0.7
    assert d[:10].max() == 0.0 and d[14:].max() == 0.0  # nothing moves across the flow


# ---- simulation: invariants ---------------------------------------------------------------


@pytest.mark.parametrize("boundary", BOUNDARIES)
def test_divergence_stays_zero(boundary):
    u, v = random_flow((40, 48), 11, boundary, cell=10.0, speed=2.0)
    rng = np.random.default_rng(0)
    # a field that is far from divergence-free: the initial projection fixes it
    u = u + 0.5 * rng.normal(size=u.shape)
    res = simulate_euler(np.ones(u.shape), u, v, cell_size=10.0, time=400.0, boundary=boundary)
    assert res.steps > 20
    assert res.max_divergence < 1e-6
    assert relative_divergence(res.u, res.v, 10.0, boundary) < 1e-6


@pytest.mark.parametrize("boundary", BOUNDARIES)
@pytest.mark.parametrize("cfl", [0.5, 1.0])
def test_density_is_conserved_and_stays_non_negative(boundary, cfl):
    shape = (48, 40)
    u, v = random_flow(shape, 21, boundary, cell=5.0, speed=3.0)
    rng = np.random.default_rng(5)
    rho = (rng.random(shape) > 0.7) * rng.random(shape) * 10.0  # sharp, many zeros
    if boundary == "walls":  # mass against the walls, where the flow turns
        rho[:, :3] = 20.0
        rho[-2:, :] = 15.0
    res = simulate_euler(rho, u, v, cell_size=5.0, time=300.0, cfl=cfl, boundary=boundary)
    assert res.steps >= 20
    total = rho.sum()
    assert abs(res.density.sum(dtype=np.float64) / total - 1.0) < 1e-6
    assert res.density.min() >= 0.0
    assert res.density.dtype == np.float32
    assert not np.array_equal(res.density, rho.astype(np.float32))  # it did move


def test_signed_density_keeps_its_lower_bound():
    shape = (32, 32)
    u, v = random_flow(shape, 8, "periodic")
    rho = np.random.default_rng(2).random(shape) * 4.0 - 3.0  # in [-3, 1)
    res = simulate_euler(rho, u, v, cell_size=1.0, time=30.0, cfl=1.0)
    assert res.density.min() >= rho.min() - 1e-6
    assert abs(res.density.sum(dtype=np.float64) - rho.sum()) < 1e-6 * np.abs(rho).sum()


def test_time_steps_respect_the_cfl_bound():
    # uniform flow: every step has the same bound, so all of them equal it but the last
    n = 16
    u = np.full((n, n), 4.0)
    v = np.full((n, n), -1.0)
    res = simulate_euler(np.ones((n, n)), u, v, cell_size=2.0, time=10.1, cfl=0.8)
    bound = 0.8 * 2.0 / 4.0
    assert res.max_dt == pytest.approx(bound, rel=1e-12)
    assert res.cfl_dt_min == pytest.approx(bound, rel=1e-12)
    assert res.max_dt <= res.cfl_dt_min * (1 + 1e-12)
    assert res.steps == math.ceil(10.1 / bound)
    assert res.time == 10.1

    # a changing flow, one step at a time: each step's dt is at most its own bound
    uu, vv = random_flow((24, 24), 3, "walls", cell=3.0, speed=2.0)
    rho = np.ones((24, 24))
    for _ in range(12):
        peak = max(np.abs(uu).max(), np.abs(vv).max())
        r = simulate_euler(
            rho, uu, vv, cell_size=3.0, time=1e6, cfl=0.7, boundary="walls", max_steps=1
        )
        assert r.steps == 1 and r.time == r.max_dt < 1e6
        assert r.max_dt <= 0.7 * 3.0 / peak * (1 + 1e-6)
        assert r.cfl_dt_min >= r.max_dt
        rho, uu, vv = r.density, r.u, r.v


def test_max_steps_stops_the_run_short():
    u, v = random_flow((16, 16), 1, "periodic")
    res = simulate_euler(np.ones((16, 16)), u, v, cell_size=1.0, time=1e9, max_steps=7)
    assert res.steps == 7 and 0 < res.time < 1e9
    assert res.time <= 7 * res.max_dt + 1e-9


def test_rest_and_zero_time():
    rho = np.random.default_rng(0).random((12, 10))
    zero = np.zeros((12, 10))
    res = simulate_euler(rho, zero, zero, cell_size=1.0, time=50.0)
    assert res.steps == 0 and res.time == 50.0 and res.max_dt == 0.0
    assert res.cfl_dt_min == math.inf
    np.testing.assert_array_equal(res.density, rho.astype(np.float32))
    u, v = random_flow((12, 10), 2, "walls")
    res = simulate_euler(rho, u, v, cell_size=1.0, time=0.0, boundary="walls")
    assert res.steps == 0 and res.time == 0.0
    np.testing.assert_array_equal(res.density, rho.astype(np.float32))
    np.testing.assert_allclose(res.u, u, atol=1e-6)


def test_progress_is_reported_up_to_one():
    u, v = random_flow((16, 16), 5, "periodic")
    seen = []
    simulate_euler(np.ones((16, 16)), u, v, cell_size=1.0, time=20.0, progress=seen.append)
    assert len(seen) > 3
    assert all(0 < a <= b for a, b in itertools.pairwise(seen))
    assert seen[-1] == 1.0


def test_deterministic_and_independent_of_thread_count():
    shape = (40, 36)
    u, v = random_flow(shape, 9, "walls", speed=2.0)
    rho = np.random.default_rng(9).random(shape)

    def run():
        return simulate_euler(rho, u, v, cell_size=1.0, time=25.0, cfl=0.9, boundary="walls")

    a = run()
    b = run()
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        c = run()
    finally:
        numba.set_num_threads(threads)
    for other in (b, c):
        np.testing.assert_array_equal(a.density, other.density)
        np.testing.assert_array_equal(a.u, other.u)
        np.testing.assert_array_equal(a.v, other.v)
        assert (a.steps, a.time, a.max_dt) == (other.steps, other.time, other.max_dt)


def test_inputs_are_not_modified_and_result_is_frozen():
    u, v = random_flow((16, 16), 6, "periodic")
    u0, v0 = u.copy(), v.copy()
    rho = np.ones((16, 16), np.float32)
    res = simulate_euler(rho, u, v, cell_size=1.0, time=5.0)
    np.testing.assert_array_equal(u, u0)
    np.testing.assert_array_equal(v, v0)
    np.testing.assert_array_equal(rho, 1.0)
    assert isinstance(res, EulerResult)
    with pytest.raises(AttributeError):
        res.steps = 3  # type: ignore[misc]


# ---- velocity_along -----------------------------------------------------------------------


def test_velocity_along_compass_directions():
    rng = np.random.default_rng(1)
    u, v = rng.normal(size=(2, 5, 6))
    along = lambda az: velocity_along(u, v, azimuth_deg=az).astype(np.float64)  # noqa: E731
    np.testing.assert_array_equal(along(90), u.astype(np.float32))  # east = +col
    np.testing.assert_array_equal(along(0), (-v).astype(np.float32))  # north = -row
    np.testing.assert_array_equal(along(180), v.astype(np.float32))
    np.testing.assert_array_equal(along(270), (-u).astype(np.float32))
    np.testing.assert_allclose(along(135), (u + v) / np.sqrt(2), atol=1e-6)  # south-east
    np.testing.assert_allclose(along(-45), along(315), atol=1e-6)
    assert velocity_along(u, v, azimuth_deg=10).dtype == np.float32


# ---- errors -------------------------------------------------------------------------------


def _args(shape=(10, 12)):
    return np.ones(shape), np.zeros(shape), np.zeros(shape)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"cfl": 0.0}, "cfl"),
        ({"cfl": 1.5}, "cfl"),
        ({"cfl": float("nan")}, "cfl"),
        ({"time": -1.0}, "time"),
        ({"time": float("inf")}, "time"),
        ({"cell_size": 0.0}, "cell_size"),
        ({"cell_size": "a"}, "cell_size"),
        ({"boundary": "open"}, "boundary"),
        ({"max_steps": 0}, "max_steps"),
        ({"max_steps": 2.5}, "max_steps"),
        ({"progress": 3}, "progress"),
    ],
)
def test_bad_parameters_raise_with_the_key(kwargs, key):
    opts = {"cell_size": 1.0, "time": 1.0, **kwargs}
    with pytest.raises(ParameterError) as err:
        simulate_euler(*_args(), **opts)
    assert err.value.key == key
    assert "\n" not in str(err.value)


def test_bad_boundary_message_lists_the_choices():
    with pytest.raises(ParameterError, match="periodic, walls"):
        project(*_args()[1:], cell_size=1.0, boundary="open")
    assert EulerBoundary("walls") is EulerBoundary.WALLS


def test_non_finite_arrays_raise():
    rho, u, v = _args()
    u[3, 3] = np.nan
    with pytest.raises(ParameterError) as err:
        simulate_euler(rho, u, v, cell_size=1.0, time=1.0)
    assert err.value.key == "u"


@pytest.mark.parametrize(
    "shapes",
    [((10, 12), (10, 12), (12, 10)), ((10, 12), (10, 11), (10, 12)), ((7, 12),) * 3, ((12,),) * 3],
)
def test_bad_shapes_raise(shapes):
    arrays = [np.zeros(s) for s in shapes]
    with pytest.raises(ShapeError):
        simulate_euler(*arrays, cell_size=1.0, time=1.0)


def test_other_functions_validate():
    with pytest.raises(ShapeError):
        project(np.zeros((8, 8)), np.zeros((8, 9)), cell_size=1.0)
    with pytest.raises(ParameterError) as err:
        velocity_from_stream(np.zeros((8, 8)), cell_size=-1.0)
    assert err.value.key == "cell_size"
    with pytest.raises(ShapeError):
        velocity_from_stream(np.zeros((4, 8)), cell_size=1.0)
    with pytest.raises(ShapeError):
        velocity_along(np.zeros((3, 3)), np.zeros((3, 4)), azimuth_deg=0)
    with pytest.raises(ParameterError) as err:
        velocity_along(np.zeros((3, 3)), np.zeros((3, 3)), azimuth_deg=float("nan"))
    assert err.value.key == "azimuth_deg"
