"""Korteweg-de Vries: solitons, conservation, collisions, the ETDRK4 coefficients, layers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.fft as sfft

from landforge.core.errors import ParameterError, ShapeError
from landforge.hydrodynamics.kdv import (
    etdrk4_coefficients,
    kdv_layer,
    soliton,
    soliton_train,
    solve_kdv,
)


def _grid(length, n):
    return np.arange(n) * (length / n), length / n


def _fine(u, up=16):
    """Spectral interpolation of a periodic row onto an ``up`` times finer grid."""
    n = u.size
    v = sfft.rfft(np.asarray(u, dtype=np.float64))
    w = np.zeros(n * up // 2 + 1, dtype=complex)
    w[: v.size] = v
    return sfft.irfft(w, n=n * up) * up


def _peak(u, length, lo=None, hi=None):
    """(amplitude, position) of the highest crest, optionally within [lo, hi)."""
    f = _fine(u)
    x = np.arange(f.size) * (length / f.size)
    if lo is not None:
        f = np.where((x >= lo) & (x < hi), f, -np.inf)
    i = int(np.argmax(f))
    return float(f[i]), float(x[i])


def _wrap(d, length):
    return (d + length / 2) % length - length / 2


@pytest.mark.parametrize("c", [1.0, 0.5])
def test_soliton_keeps_amplitude_and_speed_over_one_traversal(c):
    length, n = 50.0, 256
    x, dx = _grid(length, n)
    u0 = soliton(x, c=c, x0=25.0)
    amp = c / 2.0
    half = solve_kdv(u0, dx=dx, time=0.5 * length / c)
    a, pos = _peak(half.u, length)
    assert abs(a - amp) < 0.01 * amp
    assert abs(_wrap(pos - 25.0 - 0.5 * length, length)) < 0.01 * 0.5 * length
    full = solve_kdv(u0, dx=dx, time=length / c)
    a, pos = _peak(full.u, length)
    assert abs(a - amp) < 0.01 * amp
    assert abs(_wrap(pos - 25.0, length)) < 0.01 * length  # travelled L at speed c
    assert np.abs(full.u - u0).max() < 0.01 * amp


def test_mass_and_momentum_are_conserved():
    length, n = 60.0, 256
    x, dx = _grid(length, n)
    u0 = np.vstack(
        [
            soliton(x, c=1.0, x0=15.0) + soliton(x, c=0.4, x0=40.0),
            0.3 * np.exp(-(((x - 30.0) / 4.0) ** 2)) - 0.1,  # disperses into a wave train
            0.2 * np.sin(2 * np.pi * 3 * x / length) + 0.1 * np.cos(2 * np.pi * 5 * x / length),
        ]
    )
    res = solve_kdv(u0, dx=dx, time=30.0)
    assert res.mass_drift < 1e-6 and res.momentum_drift < 1e-6
    u = res.u.astype(np.float64)
    assert np.all(np.abs(u.sum(1) - u0.sum(1)) <= 1e-6 * np.abs(u0).sum(1))
    assert np.all(np.abs((u**2).sum(1) - (u0**2).sum(1)) <= 1e-6 * (u0**2).sum(1))
    assert res.steps > 100 and math.isclose(res.steps * res.dt, 30.0)
    assert np.abs(u - u0).max() > 0.05  # it did evolve


def test_two_solitons_pass_through_each_other():
    length, n = 100.0, 512
    x, dx = _grid(length, n)
    c1, c2 = 1.0, 0.25
    x1, x2, t = 20.0, 40.0, 60.0  # the fast one catches up at t ~ 27
    u0 = soliton(x, c=c1, x0=x1) + soliton(x, c=c2, x0=x2)
    res = solve_kdv(u0, dx=dx, time=t)
    e1, e2 = x1 + c1 * t, x2 + c2 * t  # 80 and 55 without the interaction
    a1, p1 = _peak(res.u, length, e1 - 8, e1 + 8)
    a2, p2 = _peak(res.u, length, e2 - 10, e2 + 6)
    assert abs(a1 - c1 / 2) < 0.01 * c1 / 2
    assert abs(a2 - c2 / 2) < 0.02 * c2 / 2
    # the interaction shifts the fast one forward and the slow one back:
    # delta_i = ±(2 / sqrt(c_i)) ln((sqrt(c1) + sqrt(c2)) / (sqrt(c1) - sqrt(c2)))
    lg = math.log((math.sqrt(c1) + math.sqrt(c2)) / (math.sqrt(c1) - math.sqrt(c2)))
    assert p1 - e1 == pytest.approx(2 / math.sqrt(c1) * lg, abs=0.3)
    assert p2 - e2 == pytest.approx(-2 / math.sqrt(c2) * lg, abs=0.3)


@pytest.mark.parametrize(("alpha", "amplitude"), [(2.0, 0.75), (1.0, 3.0), (-3.0, -1.0)])
def test_soliton_speed_is_alpha_amplitude_over_three(alpha, amplitude):
    length, n = 60.0, 256
    x, dx = _grid(length, n)
    c = alpha * amplitude / 3.0
    u0 = soliton(x, c=c, x0=20.0, alpha=alpha)
    assert float(soliton(20.0, c=c, x0=20.0, alpha=alpha)) == pytest.approx(amplitude)
    t = 20.0 / c
    res = solve_kdv(u0, dx=dx, time=t, alpha=alpha)
    a, pos = _peak(np.sign(amplitude) * res.u, length)
    assert abs(a - abs(amplitude)) < 0.01 * abs(amplitude)
    assert abs(_wrap(pos - 40.0, length)) < 0.01 * 20.0  # speed within 1 %


def test_automatic_step_and_explicit_step():
    x, dx = _grid(40.0, 128)
    u0 = soliton(x, c=1.0, x0=20.0)
    auto = solve_kdv(u0, dx=dx, time=5.0)
    kmax = 2 * np.pi * (math.ceil(128 / 3) - 1) / 40.0
    assert auto.dt <= 0.5 / (6.0 * np.abs(u0).max() * kmax) * (1 + 1e-12)
    assert math.isclose(auto.dt * auto.steps, 5.0)
    given = solve_kdv(u0, dx=dx, time=5.0, dt=0.03)
    assert given.steps == 167 and given.dt <= 0.03
    assert np.abs(given.u - auto.u).max() < 1e-3
    linear = solve_kdv(np.zeros(16), dx=1.0, time=3.0)
    assert linear.steps == 1 and np.array_equal(linear.u, np.zeros(16, np.float32))


def test_linear_waves_disperse_exactly():
    # small amplitude: u_t + u_xxx = 0, a mode exp(ikx) moves at -k²
    length, n = 2 * np.pi, 64
    x, dx = _grid(length, n)
    k = 3.0
    u0 = 1e-7 * np.cos(k * x)
    res = solve_kdv(u0, dx=dx, time=0.4)
    assert np.allclose(res.u, 1e-7 * np.cos(k * (x + k**2 * 0.4)), atol=1e-12)


def test_rows_are_independent_problems():
    x, dx = _grid(40.0, 128)
    rows = np.vstack([soliton(x, c=c, x0=10.0 + 5 * c) for c in np.linspace(0.3, 1.2, 70)])
    batch = solve_kdv(rows, dx=dx, time=4.0, dt=0.02)
    one = solve_kdv(rows[33], dx=dx, time=4.0, dt=0.02)
    assert np.allclose(batch.u[33], one.u, atol=1e-6)
    again = solve_kdv(rows, dx=dx, time=4.0, dt=0.02)
    assert np.array_equal(batch.u, again.u)


def test_etdrk4_coefficients_match_closed_forms_and_limits():
    h = 0.7
    lin = np.array([5j, -50j, 3.0 - 2j, 200j])
    e, e2, q, f1, f2, f3 = etdrk4_coefficients(lin, h)
    z = h * lin
    assert np.allclose(e, np.exp(z)) and np.allclose(e2, np.exp(z / 2))
    assert np.allclose(q, h * (np.exp(z / 2) - 1) / z, rtol=1e-12)
    assert np.allclose(f1, h * (-4 - z + np.exp(z) * (4 - 3 * z + z * z)) / z**3, rtol=1e-10)
    assert np.allclose(f2, h * (2 + z + np.exp(z) * (z - 2)) / z**3, rtol=1e-10)
    assert np.allclose(f3, h * (-4 - 3 * z - z * z + np.exp(z) * (4 - z)) / z**3, rtol=1e-10)
    # near z = 0 the closed forms cancel; the contour means match the Taylor series
    tiny = np.array([1e-9j, -1e-6, 0.0])
    _, _, q, f1, f2, f3 = etdrk4_coefficients(tiny, 1.0)
    assert np.allclose(q, 0.5 + tiny / 8, rtol=1e-12)
    assert np.allclose(f1, 1 / 6 + tiny / 6, rtol=1e-12)
    assert np.allclose(f2, 1 / 6 + tiny / 12, rtol=1e-12)
    assert np.allclose(f3, 1 / 6, rtol=1e-5)


def test_soliton_train_places_crests_along_the_azimuth():
    u = soliton_train(
        (9, 101),
        cell_size=2.0,
        azimuth_deg=90,
        amplitudes=[1.0, 0.5, 0.25],
        spacing_m=40.0,
        length_scale=4.0,
    )
    crests = np.flatnonzero(np.diff(np.sign(np.diff(u[4]))) < 0) + 1
    assert crests.tolist() == [30, 50, 70]  # centre 50, 20 cells apart, largest east
    assert np.allclose(u[4, crests], [0.25, 0.5, 1.0], atol=2e-3)
    assert np.array_equal(u, np.repeat(u[:1], 9, axis=0))  # crests are straight N-S lines
    north = soliton_train(
        (101, 9), cell_size=2.0, azimuth_deg=0, amplitudes=[1.0], spacing_m=1.0, length_scale=4.0
    )
    assert int(np.argmax(north[:, 4])) == 50
    # a transverse shift moves each cell's crest along the direction
    shift = np.zeros((9, 101))
    shift[5:] = 10.0
    bent = soliton_train(
        (9, 101),
        cell_size=2.0,
        azimuth_deg=90,
        amplitudes=[1.0],
        spacing_m=1.0,
        length_scale=4.0,
        transverse=shift,
    )
    assert int(np.argmax(bent[0])) == 50 and int(np.argmax(bent[8])) == 55


def test_kdv_layer_moves_a_soliton_along_the_azimuth():
    ls, t = 3.0, 5.0  # speed 1: 5 units = 15 m
    kw = {"cell_size": 1.0, "amplitudes": [0.5], "spacing_m": 1.0, "length_scale": ls}
    u0 = soliton_train((80, 80), azimuth_deg=90, **kw)
    east = kdv_layer(u0, cell_size=1.0, azimuth_deg=90, time=t, length_scale=ls)
    moved = soliton_train((80, 80), azimuth_deg=90, transverse=np.full((80, 80), 15.0), **kw)
    assert east.dtype == np.float32
    assert np.abs(east - moved).max() < 0.01
    west = kdv_layer(u0[:, ::-1], cell_size=1.0, azimuth_deg=270, time=t, length_scale=ls)
    assert np.array_equal(west, east[:, ::-1])
    for az in (30.0, 200.0):
        u0 = soliton_train((80, 80), azimuth_deg=az, **kw)
        out = kdv_layer(u0, cell_size=1.0, azimuth_deg=az, time=t, length_scale=ls)
        moved = soliton_train((80, 80), azimuth_deg=az, transverse=np.full((80, 80), 15.0), **kw)
        r, c = np.mgrid[0:80, 0:80]
        disc = (r - 39.5) ** 2 + (c - 39.5) ** 2 < 25**2
        assert np.abs(out - moved)[disc].max() < 0.03


def test_kdv_layer_waves_leave_without_wrapping_around():
    kw = {"cell_size": 1.0, "amplitudes": [0.5], "spacing_m": 1.0, "length_scale": 1.0}
    u0 = np.roll(soliton_train((4, 128), azimuth_deg=90, **kw), 40, axis=1)  # crest at col ~104
    out = kdv_layer(u0, cell_size=1.0, azimuth_deg=90, time=60.0, length_scale=1.0)
    assert np.abs(out).max() < 0.005  # it left through the east edge and did not come back


def test_errors():
    x = np.zeros(16)
    cases = [
        ({"alpha": 0.0}, "alpha"),
        ({"time": -1.0}, "time"),
        ({"dx": -1.0}, "dx"),
        ({"dt": 0.0}, "dt"),
        ({"courant": 5.0}, "courant"),
    ]
    for extra, key in cases:
        kw = {"dx": 1.0, "time": 1.0, **extra}
        with pytest.raises(ParameterError) as e:
            solve_kdv(x, **kw)
        assert e.value.key == key
    with pytest.raises(ParameterError) as e:
        solve_kdv(np.ones(16), dx=1.0, time=1e3, dt=1e-3, max_steps=10)
    assert e.value.key == "time"
    with pytest.raises(ShapeError):
        solve_kdv(np.zeros(3), dx=1.0, time=1.0)
    with pytest.raises(ParameterError) as e:
        soliton(x, c=-1.0)
    assert e.value.key == "c"
    with pytest.raises(ParameterError) as e:
        soliton(x, c=1.0, alpha=0.0)
    assert e.value.key == "alpha"
    f = np.zeros((8, 8))
    for az in (360.0, -10.0):
        with pytest.raises(ParameterError) as e:
            kdv_layer(f, cell_size=1.0, azimuth_deg=az, time=1.0, length_scale=1.0)
        assert e.value.key == "azimuth_deg"
    for extra, key in [({"alpha": 0.0}, "alpha"), ({"length_scale": 0.0}, "length_scale")]:
        kw = {"cell_size": 1.0, "azimuth_deg": 0.0, "time": 1.0, "length_scale": 1.0, **extra}
        with pytest.raises(ParameterError) as e:
            kdv_layer(f, **kw)
        assert e.value.key == key
    train = {"cell_size": 1.0, "azimuth_deg": 0.0, "spacing_m": 5.0, "length_scale": 1.0}
    with pytest.raises(ParameterError) as e:
        soliton_train((8, 8), amplitudes=[1.0, -0.5], **train)  # wrong sign for alpha > 0
    assert e.value.key == "amplitudes"
    with pytest.raises(ParameterError) as e:
        soliton_train((8, 8), amplitudes=[], **train)
    assert e.value.key == "amplitudes"
    with pytest.raises(ShapeError):
        soliton_train((8, 8), amplitudes=[1.0], transverse=np.zeros((4, 4)), **train)
