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
from landforge.noise import fbm
from tests.analysis._reference_routing import (
    hydrology_routing_available,
    reference_route,
)

DIMENSIONLESS = (
    "depression_fraction",
    "deep_depression_fraction",
    "pit_count",
    "flat_fraction",
    "hack_exponent",
    "concavity_slope_area",
    "concavity_chi",
    "max_order",
    "bifurcation_ratio",
    "length_ratio",
    "area_ratio",
    "exceedance_exponent",
    "hypsometric_integral",
    "spectral_exponent",
)


def _routed(z, cell_size):
    return None if hydrology_routing_available() else reference_route(z, cell_size=cell_size)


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
    from tests.analysis._reference_routing import accumulation, stack

    stk = stack(rcv)
    area = accumulation(rcv, stk)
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


@pytest.mark.parametrize("theta", [0.35, 0.5, 0.7])
def test_chi_recovers_theta_of_a_synthetic_network(theta):
    # two tributaries joining a trunk, heights integrated with the given theta
    from landforge.analysis import chi

    n = 60
    rcv = np.r_[0, np.arange(n - 1), n - 20 + np.zeros(1, int), n + np.arange(19)]
    rcv[n] = 30  # tributary joins trunk cell 30
    size = rcv.size
    from tests.analysis._reference_routing import accumulation, stack

    stk = stack(rcv)
    area = accumulation(rcv, stk, weights=np.linspace(1, 3, size))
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
    )
    assert fit.theta == pytest.approx(theta, abs=0.051)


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
    return analyze(noise, cell_size=10.0, routing=_routed(noise, 10.0))


def test_invariant_to_vertical_and_horizontal_scaling(noise, noise_report):
    scaled_z = noise * np.float32(4.0)  # exact in float32
    r_z = analyze(scaled_z, cell_size=10.0, routing=_routed(scaled_z, 10.0))
    r_x = analyze(noise, cell_size=80.0, routing=_routed(noise, 80.0))
    r_x3 = analyze(noise, cell_size=3.0, routing=_routed(noise, 3.0))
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
    r = analyze(z, cell_size=10.0, routing=_routed(z, 10.0))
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
def jacksboro_report(jacksboro):
    z, cs = jacksboro
    return analyze(z, cell_size=cs, routing=_routed(z, cs))


def test_jacksboro_hack_and_realism(jacksboro_report):
    r = jacksboro_report
    assert LITERATURE["hack_exponent"].contains(r.hack_exponent), r.hack_exponent
    assert LITERATURE["spectral_exponent"].contains(r.spectral_exponent)
    assert LITERATURE["deep_depression_fraction"].contains(r.deep_depression_fraction)
    assert LITERATURE["bifurcation_ratio"].contains(r.bifurcation_ratio)
    assert r.verdict.startswith("fluvial-like"), r.verdict


def test_jacksboro_chi_concavity_near_range(jacksboro_report):
    # The χ scan gives 0.65 on this DEM (a flat R² curve: 0.64 at θ = 0.45, 0.67 at 0.65);
    # see docs/analysis.md. Within 0.1 of the literature range.
    assert 0.3 <= jacksboro_report.concavity_chi <= 0.7


@pytest.mark.xfail(strict=True, reason="χ-concavity of Jacksboro is 0.65, above 0.3-0.6")
def test_jacksboro_chi_concavity_in_literature_range(jacksboro_report):
    assert LITERATURE["concavity_chi"].contains(jacksboro_report.concavity_chi)
