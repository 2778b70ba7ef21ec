"""Tests of the analytical stream-power solution (erosion.analytic)."""

from __future__ import annotations

import numpy as np
import pytest

from landforge.core import Context, Terrain
from landforge.core.errors import LayerError, ParameterError, ShapeError
from landforge.core.registry import get_stage
from landforge.erosion.analytic import erode_analytic
from landforge.erosion.fluvial import FILL_EPSILON, erode_fluvial
from landforge.hydrology.fill import fill_depressions
from landforge.hydrology.routing import d8_receivers, flow_accumulation
from landforge.noise import fbm

CS = 100.0
U = 1e-3
K = 2e-5
M = 0.45


def _channel(cols: int = 60) -> np.ndarray:
    """A 3-row strip: the middle row is one flow path draining west to (1, 0); the
    edge rows are high base-level walls."""
    x = np.arange(cols, dtype=np.float64)
    z = np.full((3, cols), 1e4)
    z[1] = 0.02 * x**2 + 5.0 * x  # rises upstream (east), convex
    z[1, -1] = 1e4  # the east end is a wall too
    return z


def _exact_channel(z0row: np.ndarray, t: float) -> np.ndarray:
    cols = z0row.size
    interior = np.arange(1, cols - 1)
    area = (cols - 1 - interior) * CS * CS
    tau = np.concatenate([[0.0], np.cumsum(CS / (K * area**M))])  # nodes 0..cols-2
    zpath = z0row[: cols - 1]
    out = z0row.copy()
    for c in interior:
        tx = tau[c]
        if tx <= t:
            out[c] = zpath[0] + U * tx
        else:
            out[c] = np.interp(tx - t, tau, zpath) + U * t
    return out


def _fbm(n: int, seed: int = 1, relief: float = 200.0) -> np.ndarray:
    z = fbm((n, n), wavelength=n / 2, seed=seed).astype(np.float64)
    return ((z - z.min()) * relief / (z.max() - z.min())).astype(np.float32)


@pytest.mark.parametrize("t", [0.0, 5e4, 2e5, 1e6, 1e8])
def test_single_path_equals_exact_advection(t: float) -> None:
    z0 = _channel()
    r = erode_analytic(z0, cell_size=CS, uplift=U, erodibility=K, m=M, time=t)
    expect = _exact_channel(z0[1], t)
    got = r.elevation[1].astype(np.float64)
    np.testing.assert_allclose(got, expect, rtol=2e-6, atol=1e-3)
    assert r.converged


def test_steady_state_slope_area() -> None:
    z0 = _fbm(96)
    # the flow-tree fixed point converges slowly (receivers changed between the last
    # two trees: 3978 after 2 passes, 627 after 5, 132 after 20)
    r = erode_analytic(z0, cell_size=CS, uplift=U, erodibility=K, m=M, time=1e9, iterations=40)
    z = r.elevation.astype(np.float64)
    filled = fill_depressions(z, epsilon=FILL_EPSILON)
    rcv = d8_receivers(filled)
    area = flow_accumulation(rcv, cell_area=CS * CS)
    cols = z.shape[1]
    i = np.arange(z.size)
    ch = (rcv != i) & (area >= 20 * CS * CS)
    r_, c_ = np.divmod(i, cols)
    rr, rc = np.divmod(rcv, cols)
    length = np.where((r_ != rr) & (c_ != rc), CS * np.sqrt(2), CS)
    slope = (z.ravel() - z.ravel()[rcv]) / length
    expect = (U / K) * area ** (-M)
    rel = np.abs(slope[ch] / expect[ch] - 1)
    assert ch.sum() > 100
    assert np.median(rel) < 0.01
    assert np.mean(rel < 0.03) > 0.85


def test_agrees_with_erode_fluvial() -> None:
    z0 = _fbm(96)
    t = 1e5
    kw = dict(cell_size=CS, uplift=U, erodibility=K, m=M)
    a = erode_analytic(z0, time=t, **kw).elevation
    # the analytic solution routes over the filled surface, as erode_fluvial's "fill"
    f = erode_fluvial(z0, dt=t / 400, steps=400, depressions="fill", **kw).elevation
    relief = float(f.max() - f.min())
    mad = float(np.abs(a - f).mean()) / relief
    assert mad < 0.03, mad
    s = erode_analytic(z0, time=t, segments=8, **kw).elevation
    assert float(np.abs(s - f).mean()) / relief < 0.01


@pytest.mark.parametrize("seed", [1, 2])
def test_long_times_agree_with_erode_fluvial_in_distribution(seed: int) -> None:
    """Past ~0.3 Myr the two solvers pick different divides, as erode_fluvial does against
    itself with fewer steps (16 instead of 400 steps: 8.7 % of relief cell by cell at 1 Myr),
    so what must agree is the landscape: its height distribution (hypsometry) and relief."""
    z0 = _fbm(96, seed=seed)
    kw = dict(cell_size=CS, uplift=U, erodibility=K, m=M)
    for t in (1e6, 3e6):
        f = erode_fluvial(z0, dt=t / 400, steps=400, depressions="fill", **kw).elevation
        relief = float(f.max() - f.min())
        a = erode_analytic(z0, time=t, segments=4, iterations=2, **kw).elevation
        hyps = np.abs(np.sort(a, axis=None) - np.sort(f, axis=None)).mean() / relief
        assert hyps < 0.02, (t, hyps)
        # enough segments also place the highest divides where erode_fluvial does
        s = erode_analytic(z0, time=t, segments=16, iterations=1, **kw).elevation
        assert abs(float(s.max() - s.min()) / relief - 1) < 0.04, (t, s.max() - s.min(), relief)


def test_never_above_uplifted_input_and_base_fixed() -> None:
    z0 = _fbm(64, seed=4)
    t = 3e5
    for kw in ({}, {"critical_slope": 0.05}):
        r = erode_analytic(z0, cell_size=CS, uplift=U, erodibility=K, time=t, **kw)
        z = r.elevation
        inner = (slice(1, -1), slice(1, -1))
        assert (z[inner] <= z0[inner] + np.float32(U * t)).all()
        edge = np.ones(z.shape, bool)
        edge[inner] = False
        np.testing.assert_array_equal(z[edge], z0[edge])
        assert (r.deposition_amount == 0).all()
        np.testing.assert_allclose(
            z[inner], (z0 + U * t - r.erosion_amount)[inner], rtol=1e-6, atol=1e-3
        )


def test_multigrid_invariants() -> None:
    z0 = _fbm(100, seed=8)  # even and odd halvings: 100 -> 50 -> 25
    t = 1e6
    kw = dict(cell_size=CS, uplift=U, erodibility=K, time=t, multigrid=2)
    r = erode_analytic(z0, **kw)
    z = r.elevation
    inner = (slice(1, -1), slice(1, -1))
    assert (z[inner] <= z0[inner] + np.float32(U * t)).all()
    np.testing.assert_array_equal(z[0], z0[0])
    np.testing.assert_array_equal(z, erode_analytic(z0, **kw).elevation)
    assert r.passes >= 1


def test_interior_base_mask_fixed() -> None:
    z0 = _fbm(48, seed=2)
    mask = np.zeros(z0.shape, bool)
    mask[20:24, 20:24] = True
    r = erode_analytic(z0, cell_size=CS, uplift=U, erodibility=K, time=1e5, boundary=mask)
    np.testing.assert_array_equal(r.elevation[mask], z0[mask])


def test_critical_slope_clamps() -> None:
    z0 = _fbm(64, seed=5, relief=2000.0)
    sc = 0.1
    r = erode_analytic(z0, cell_size=CS, uplift=U, erodibility=K, time=1e5, critical_slope=sc)
    z = r.elevation.astype(np.float64)[1:-1, 1:-1]  # base-level edge cells stay as they are
    tol = 1e-3
    assert np.abs(np.diff(z, axis=0)).max() <= sc * CS + tol
    assert np.abs(np.diff(z, axis=1)).max() <= sc * CS + tol
    assert np.abs(z[1:, 1:] - z[:-1, :-1]).max() <= sc * CS * np.sqrt(2) + tol
    assert r.talus_sweeps > 0


def test_diffusion_smooths() -> None:
    z0 = _fbm(64, seed=6)
    kw = dict(cell_size=CS, uplift=U, erodibility=K, time=1e5)
    a = erode_analytic(z0, **kw).elevation
    d = erode_analytic(z0, diffusivity=1.0, **kw)
    assert d.diffusion_steps > 0
    rough = lambda z: float(np.abs(np.diff(z, 2, axis=0)).mean())  # noqa: E731
    assert rough(d.elevation) < rough(a)


def test_deterministic_and_input_untouched() -> None:
    z0 = _fbm(64, seed=7)
    before = z0.copy()
    kw = dict(cell_size=CS, uplift=U, erodibility=K, time=2e5, diffusivity=0.5)
    a = erode_analytic(z0, **kw).elevation
    b = erode_analytic(z0, **kw).elevation
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(z0, before)
    out = np.empty_like(z0)
    r = erode_analytic(z0, out=out, **kw)
    assert r.elevation is out
    np.testing.assert_array_equal(out, a)


def test_erodibility_array() -> None:
    z0 = _channel()
    r1 = erode_analytic(z0, cell_size=CS, uplift=U, erodibility=K, time=2e5)
    r2 = erode_analytic(z0, cell_size=CS, uplift=U, erodibility=np.full(z0.shape, K), time=2e5)
    np.testing.assert_array_equal(r1.elevation, r2.elevation)
    r0 = erode_analytic(z0, cell_size=CS, uplift=U, erodibility=0.0, time=2e5)
    np.testing.assert_allclose(r0.elevation[1, 1:-1], z0[1, 1:-1] + U * 2e5, rtol=1e-6)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("cell_size", 0.0),
        ("uplift", -1.0),
        ("erodibility", -1.0),
        ("time", -1.0),
        ("m", -0.1),
        ("n", 0.0),
        ("iterations", 0),
        ("segments", 0),
        ("multigrid", -1),
        ("diffusivity", -1.0),
        ("critical_slope", 0.0),
        ("boundary", "sea"),
    ],
)
def test_function_rejects(key: str, value: object) -> None:
    kw: dict[str, object] = dict(cell_size=CS, uplift=U, erodibility=K, time=1e5)
    kw[key] = value
    with pytest.raises(ParameterError) as err:
        erode_analytic(_fbm(16), **kw)  # type: ignore[arg-type]
    assert err.value.key == key


def test_function_rejects_shapes() -> None:
    with pytest.raises(ShapeError):
        erode_analytic(np.zeros((2, 5)), cell_size=CS, uplift=U, erodibility=K, time=1.0)
    with pytest.raises(ShapeError):
        erode_analytic(
            np.zeros((5, 5)), cell_size=CS, uplift=U, erodibility=np.ones((4, 4)), time=1.0
        )
    z = np.zeros((5, 5))
    z[2, 2] = np.nan
    with pytest.raises(LayerError):
        erode_analytic(z, cell_size=CS, uplift=U, erodibility=K, time=1.0)


def test_stage_registered_and_runs() -> None:
    cls = get_stage("erosion.analytic")
    z0 = _fbm(32)
    t = Terrain.empty(z0.shape, cell_size=CS).with_layers(elevation=z0)
    st = cls.from_params({"time": 2e5, "critical_slope": 0.5, "diffusivity": 0.1})
    out = st.apply(t, Context.for_step(0, "a"))
    for name in ("elevation", "erosion_amount", "deposition_amount"):
        assert out[name].dtype == np.float32
    ref = erode_analytic(
        z0,
        cell_size=CS,
        uplift=1e-3,
        erodibility=2e-5,
        time=2e5,
        critical_slope=0.5,
        diffusivity=0.1,
        segments=4,  # the stage's defaults
        iterations=2,
    )
    np.testing.assert_array_equal(out["elevation"], ref.elevation)


@pytest.mark.parametrize(
    "key",
    ["uplift", "erodibility", "m", "n", "time", "iterations", "diffusivity", "critical_slope"],
)
def test_stage_rejects_negative(key: str) -> None:
    with pytest.raises(ParameterError) as err:
        get_stage("erosion.analytic").from_params({key: -1})
    assert err.value.key == key


def test_stage_accepts_n_not_one() -> None:
    st = get_stage("erosion.analytic").from_params({"n": 1.5, "time": 1e5})
    st.check()
    z0 = _fbm(16)
    out = st.apply(
        Terrain.empty(z0.shape, cell_size=CS).with_layers(elevation=z0), Context.for_step(0, "a")
    )
    assert np.isfinite(out["elevation"]).all()
