"""Tests of landforge.analysis: kernels on hand-made inputs, invariances, real and noise DEMs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from landforge.analysis import (
    LITERATURE,
    analyze,
    chi_concavity,
    depression_statistics,
    hack_exponent,
    horton_ratios,
    plot_report,
    spectral_exponent,
)
from landforge.core.errors import ParameterError, ShapeError
from landforge.hydrology.routing import flow_accumulation, topological_order
from landforge.noise import fbm

DIMENSIONLESS = (
    "depression_fraction",
    "deep_depression_fraction",
    "pit_count",
    "flat_fraction",
    "hack_exponent",
    "concavity_slope_area",
    "concavity_chi",
    "concavity_chi_linear",
    "max_order",
    "bifurcation_ratio",
    "length_ratio",
    "area_ratio",
    "exceedance_exponent",
    "hypsometric_integral",
    "spectral_exponent",
)


def _surface(beta, n=128, seed=0):
    """A random-phase surface whose radial PSD falls exactly as f**-beta."""
    rng = np.random.default_rng(seed)
    f = np.sqrt(np.fft.fftfreq(n)[:, None] ** 2 + np.fft.fftfreq(n)[None, :] ** 2)
    f[0, 0] = 1.0
    amp = f ** (-beta / 2)
    amp[0, 0] = 0
    spec = amp * np.exp(2j * np.pi * rng.random((n, n)))
    return np.real(np.fft.ifft2(spec)).astype(np.float32)


# ---- kernels on known answers --------------------------------------------------------


def test_depressions_pits_flats_and_nan():
    z = np.full((5, 5), 10.0)
    z[2, 2] = 1.0  # a pit, and the only depression
    z[0, :] = np.nan  # no-data row: ignored
    f = z.copy()
    f[2, 2] = 10.0
    s = depression_statistics(z, f)
    assert s.pit_count == 1
    assert s.fraction == pytest.approx(1 / 20)
    assert s.deep_fraction == pytest.approx(1 / 20)
    # flats: every valid cell whose valid neighbours are all equal (not the pit's ring)
    assert s.flat_fraction == pytest.approx((20 - 1 - 8) / 20)


def test_hack_on_comb():
    # a trunk along row 0 with a side channel of equal length at each column: L ~ A**0.5ish
    n = 40
    rows, cols = n + 1, n
    rcv = np.arange(rows * cols)
    for c in range(1, cols):
        rcv[c] = c - 1  # trunk drains west to outlet (0, 0)
    for r in range(1, rows):
        for c in range(cols):
            rcv[r * cols + c] = (r - 1) * cols + c  # columns drain north to the trunk
    stk = topological_order(rcv)
    area = flow_accumulation(rcv, stack=stk)
    fit = hack_exponent(rcv, stack=stk, area=area, channel_mask=area >= 1, cols=cols, cell_size=1.0)
    assert 0.4 < fit.h < 1.0 and fit.r2 > 0.8


def test_horton_ratios_of_a_binary_tree():
    # a perfect binary tree of depth 3 has R_b = 2 exactly
    rcv = np.array([0, 0, 0, 1, 1, 2, 2])
    order = np.array([3, 2, 2, 1, 1, 1, 1], dtype=np.int32)
    h = horton_ratios(
        rcv, order=order, area=np.array([7, 3, 3, 1, 1, 1, 1.0]), cols=7, cell_size=1.0
    )
    assert h.counts.tolist() == [4, 2, 1]
    assert h.bifurcation == pytest.approx(2.0)


@pytest.mark.parametrize("method", ["collinearity", "r2"])
@pytest.mark.parametrize("theta", [0.35, 0.5, 0.7])
def test_chi_recovers_theta_of_a_synthetic_network(theta, method):
    # two tributaries joining a trunk, heights integrated with the given theta
    from landforge.analysis import chi

    n = 60
    rcv = np.r_[0, np.arange(n - 1), n - 20 + np.zeros(1, int), n + np.arange(19)]
    rcv[n] = 30  # tributary joins trunk cell 30
    size = rcv.size
    stk = topological_order(rcv)
    area = flow_accumulation(rcv, stack=stk, weights=np.linspace(1, 3, size))
    c = chi(
        rcv,
        stack=stk,
        area=area,
        channel_mask=np.ones(size, bool),
        cols=size,
        cell_size=1.0,
        theta=theta,
    )
    fit = chi_concavity(
        (3.0 * c)[None, :],
        rcv,
        stack=stk,
        area=area,
        channel_mask=np.ones(size, bool),
        cell_size=1.0,
        method=method,
    )
    assert fit.method == method
    assert fit.theta == pytest.approx(theta, abs=0.051)


def _comb(n_trunk=200, n_tribs=6, trib_len=60):
    """A trunk along row 0 draining west to (0, 0), ``n_tribs`` tributaries down columns.

    Returns receivers, stack, area and the channel mask of the ``(trib_len + 1, n_trunk)``
    grid (cells off the comb are isolated non-channel outlets).
    """
    cols = n_trunk
    rcv = np.arange((trib_len + 1) * cols)
    chan = np.zeros(rcv.size, bool)
    rcv[1:cols] = np.arange(cols - 1)
    chan[:cols] = True
    for k in range(n_tribs):
        col = (k + 1) * n_trunk // (n_tribs + 1)
        cells = col + cols * np.arange(1, trib_len + 1)
        rcv[cells] = cells - cols
        chan[cells] = True
    stk = topological_order(rcv)
    rng = np.random.default_rng(1)
    area = flow_accumulation(rcv, stack=stk, weights=rng.uniform(1, 4, rcv.size))
    return rcv, stk, area, chan


@pytest.mark.parametrize("theta", [0.25, 0.4, 0.55])
def test_collinearity_recovers_theta_when_chi_z_is_not_straight(theta):
    # z a convex-up function of χ (non-uniform uplift history): every channel still lies
    # on the same χ-z curve, so collinearity finds θ; a straight-line fit does not
    from landforge.analysis import chi

    rcv, stk, area, chan = _comb()
    c = chi(rcv, stack=stk, area=area, channel_mask=chan, cols=200, cell_size=1.0, theta=theta)
    c = np.nan_to_num(c) / np.nanmax(c)
    z = (c**2 * 500.0 + 30.0 * np.sqrt(c)).reshape(-1, 200)
    kw = dict(stack=stk, area=area, channel_mask=chan, cell_size=1.0)
    fit = chi_concavity(z, rcv, **kw)
    assert fit.theta == pytest.approx(theta, abs=1e-9)
    assert fit.basin_thetas.tolist() == pytest.approx([theta])
    assert fit.theta_r2 != pytest.approx(theta, abs=0.051)
    assert chi_concavity(z, rcv, method="r2", **kw).theta == fit.theta_r2


def test_collinearity_recovers_theta_on_a_routed_network(noise):
    # a real D8 tree (routed fBm); channel heights set to 2·χ(θ = 0.4) plus 0.5 m noise
    from landforge.analysis import chi, route

    r = route(noise, cell_size=10.0)
    n = noise.shape[1]
    chan = r.area >= 0.001 * noise.size * 100.0
    kw = dict(stack=r.stack, area=r.area, channel_mask=chan, cell_size=10.0)
    c = chi(r.receivers, cols=n, theta=0.4, **kw)
    z = np.where(chan, 2.0 * np.nan_to_num(c), 0.0)
    z += np.random.default_rng(0).normal(0.0, 0.5, z.shape) * chan
    fit = chi_concavity(z.reshape(noise.shape), r.receivers, **kw)
    assert fit.n_basins >= 2
    assert fit.theta == pytest.approx(0.4)
    # σ only scales the log-likelihood, never moves its argmax
    other = chi_concavity(z.reshape(noise.shape), r.receivers, sigma=1e-4, **kw)
    assert other.theta == fit.theta
    assert other.log_likelihood == pytest.approx(fit.log_likelihood * 1e4, rel=1e-9)


def test_chi_concavity_rejects_unknown_method():
    with pytest.raises(ParameterError):
        chi_concavity(
            np.zeros((1, 3)),
            np.array([0, 0, 1]),
            stack=np.arange(3),
            area=np.ones(3),
            channel_mask=np.ones(3, bool),
            cell_size=1.0,
            method="disorder",
        )


@pytest.mark.parametrize("beta", [2.0, 3.0, 4.0])
def test_spectral_exponent_of_synthetic_surfaces(beta):
    fit = spectral_exponent(_surface(beta), cell_size=5.0)
    assert fit.beta == pytest.approx(beta, abs=0.3)


# ---- analyze -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def noise():
    z = fbm((128, 128), cell_size=10.0, wavelength=800.0, octaves=7, seed=5) * 300.0
    return z.astype(np.float32)


@pytest.fixture(scope="module")
def noise_report(noise):
    return analyze(noise, cell_size=10.0)


def test_invariant_to_vertical_and_horizontal_scaling(noise, noise_report):
    scaled_z = noise * np.float32(4.0)  # exact in float32
    r_z = analyze(scaled_z, cell_size=10.0)
    r_x = analyze(noise, cell_size=80.0)
    r_x3 = analyze(noise, cell_size=3.0)
    for key in DIMENSIONLESS:
        a = getattr(noise_report, key)
        for other in (r_z, r_x, r_x3):
            assert getattr(other, key) == pytest.approx(a, rel=1e-6, abs=1e-9), key
    # dimensional values scale as they should
    assert r_x.drainage_density == pytest.approx(noise_report.drainage_density / 8)
    assert r_z.slope_mean == pytest.approx(noise_report.slope_mean * 4, rel=1e-5)


def test_fbm_fails_depression_check(noise_report):
    checks = noise_report.checks()
    assert not checks["deep_depression_fraction"]
    assert noise_report.deep_depression_fraction > 0.05
    assert noise_report.verdict.startswith("not fluvial")


def test_nan_cells_are_left_out(noise):
    z = noise.copy()
    z[40:60, 50:90] = np.nan
    z[:, :3] = np.nan
    r = analyze(z, cell_size=10.0)
    assert r.valid_fraction == pytest.approx(1 - (20 * 40 + 128 * 3) / 128**2)
    for key in ("hack_exponent", "concavity_chi", "hypsometric_integral", "spectral_exponent"):
        assert math.isfinite(getattr(r, key)), key


def test_report_dict_table_and_plot(noise_report, tmp_path):
    d = json.loads(json.dumps(noise_report.as_dict()))
    assert set(d) == {"values", "ranges", "checks", "verdict"}
    assert set(d["checks"]) == {k for k, r in LITERATURE.items() if r.checked}
    assert len(noise_report.table()) >= len(LITERATURE)
    out = tmp_path / "fig.png"
    plot_report(noise_report, out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["fig.png"]


def test_bad_input():
    with pytest.raises(ShapeError):
        analyze(np.zeros(5), cell_size=1.0)
    with pytest.raises(ParameterError):
        analyze(np.zeros((5, 5)), cell_size=0.0)
    with pytest.raises(ShapeError):
        analyze(np.full((5, 5), np.nan), cell_size=1.0)


# ---- a real DEM ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def jacksboro_routing(jacksboro):
    from landforge.analysis import route

    z, cs = jacksboro
    return route(z, cell_size=cs)


@pytest.fixture(scope="module")
def jacksboro_report(jacksboro, jacksboro_routing):
    z, cs = jacksboro
    return analyze(z, cell_size=cs, routing=jacksboro_routing)


def test_jacksboro_hack_and_realism(jacksboro_report):
    r = jacksboro_report
    assert LITERATURE["hack_exponent"].contains(r.hack_exponent), r.hack_exponent
    assert LITERATURE["spectral_exponent"].contains(r.spectral_exponent)
    assert LITERATURE["deep_depression_fraction"].contains(r.deep_depression_fraction)
    assert LITERATURE["bifurcation_ratio"].contains(r.bifurcation_ratio)
    assert r.verdict.startswith("fluvial-like"), r.verdict


def test_jacksboro_chi_concavity_in_literature_range(jacksboro_report):
    # collinearity (Mudd et al. 2018) gives 0.55; the straight-line R² fit gives 0.65
    assert LITERATURE["concavity_chi"].contains(jacksboro_report.concavity_chi)
    assert 0.6 <= jacksboro_report.concavity_chi_linear <= 0.7


@pytest.mark.parametrize("min_basin_fraction", [0.01, 0.05])
def test_jacksboro_collinearity_is_stable_across_thresholds(
    jacksboro, jacksboro_routing, min_basin_fraction
):
    # 0.50-0.55 for channel thresholds 0.05 %-1 % of the area (R² fit: 0.65-0.80)
    z, cs = jacksboro
    r = jacksboro_routing
    filled = np.asarray(r.filled, dtype=np.float64)
    thetas = []
    for frac in (0.0005, 0.001, 0.002, 0.005, 0.01):
        chan = r.area >= frac * z.size * cs * cs
        fit = chi_concavity(
            filled,
            r.receivers,
            stack=r.stack,
            area=r.area,
            channel_mask=chan,
            cell_size=cs,
            min_basin_fraction=min_basin_fraction,
        )
        thetas.append(fit.theta)
    assert max(thetas) - min(thetas) <= 0.1, thetas
    assert all(LITERATURE["concavity_chi"].contains(t) for t in thetas), thetas
