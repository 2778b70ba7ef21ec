"""The hydro.* stages: what each writes, what its blend does, and its errors."""

from __future__ import annotations

import numpy as np
import pytest

from landforge.core import Context, Terrain
from landforge.core.errors import LayerError, ParameterError
from landforge.hydrodynamics.stages import (
    BurgersLayer,
    EulerLayer,
    KdVLayer,
    ShallowWater,
    breaking_time,
)
from landforge.recipe import load_preset

CS = 20.0


def _terrain(rows: int = 48, cols: int = 64, **layers: np.ndarray) -> Terrain:
    yy, xx = np.mgrid[0:rows, 0:cols]
    z = (100 + 40 * np.sin(xx / 7.0) * np.cos(yy / 9.0)).astype(np.float32)
    return Terrain.empty((rows, cols), CS).with_layers(elevation=z, **layers)


def _ctx(name: str = "s") -> Context:
    return Context.for_step(5, name)


def test_euler_density_is_conserved_and_blended() -> None:
    t = _terrain()
    rho = np.zeros(t.domain.shape, np.float32)
    rho[10:30, 20:40] = 0.8
    t = t.with_layers(mask=rho)
    st = EulerLayer(time=400.0, vortex_wavelength=400.0, density_layer="mask", height=50.0)
    out = st.apply(t, _ctx())
    c = out["euler_layer"].astype(np.float64)
    # the density is carried conservatively: its total and bounds are kept
    assert c.sum() == pytest.approx(50.0 * rho.sum(dtype=np.float64), rel=1e-5)
    assert c.min() >= -1e-4 and c.max() <= 50 * 0.8 + 1e-3
    assert not np.allclose(c, 50.0 * rho)  # and it moved
    np.testing.assert_allclose(out["elevation"], t["elevation"] + out["euler_layer"], atol=1e-4)
    assert any("max relative divergence" in h for h in out.history)


def test_euler_velocity_interpretation_is_bounded_by_height() -> None:
    st = EulerLayer(time=300.0, vortex_wavelength=500.0, interpretation="velocity", blend="none")
    t = _terrain()
    out = st.apply(t, _ctx())
    c = out["euler_layer"]
    assert np.abs(c).max() <= st.height * 1.5  # |u . d| stays near the initial peak speed
    assert np.abs(c).max() > 0.1 * st.height
    np.testing.assert_array_equal(out["elevation"], t["elevation"])


def test_burgers_zero_time_returns_the_source_and_fronts_face_the_azimuth() -> None:
    x = np.arange(128) * CS
    u0 = np.tile(60 * np.sin(2 * np.pi * x / (64 * CS)), (8, 1)).astype(np.float32)
    t = Terrain.empty(u0.shape, CS).with_layers(elevation=np.zeros_like(u0), detail=u0)
    still = BurgersLayer(source="detail", breaking_times=0.0).apply(t, _ctx())
    np.testing.assert_allclose(still["burgers_layer"], u0, atol=1e-4)
    for az, sign in ((90.0, 1), (270.0, -1)):
        out = BurgersLayer(source="detail", azimuth=az, breaking_times=2.0).apply(t, _ctx())
        g = np.diff(out["burgers_layer"][4].astype(np.float64)) / CS
        g0 = np.diff(u0[4].astype(np.float64)) / CS
        # the steepest descent toward the azimuth has become a front (a shock)
        assert (sign * g).min() < 4 * (sign * g0).min()
        # and the rise against it stays gentle
        assert (sign * g).max() <= (sign * g0).max() * 1.01


def test_breaking_time_is_minus_one_over_the_steepest_descent() -> None:
    z = np.add.outer(np.zeros(6), -0.5 * np.arange(10) * CS).astype(np.float32)  # falls east
    assert breaking_time(z, cell_size=CS, azimuth=90.0) == pytest.approx(2.0)
    assert breaking_time(z, cell_size=CS, azimuth=270.0) == float("inf")


def test_kdv_solitons_travel_toward_the_azimuth() -> None:
    t = Terrain.empty((8, 256), 10.0).with_layers(elevation=np.zeros((8, 256), np.float32))
    kw = dict(amplitudes=(20.0,), height=20.0, length_scale=40.0, transverse=0.0, blend="none")
    a = KdVLayer(time=0.0, **kw).apply(t, _ctx())["kdv_layer"]
    b = KdVLayer(time=5.0, **kw).apply(t, _ctx())["kdv_layer"]
    # amplitude 1 unit, alpha 6: c = 2 units per unit time, 5 units of time = 400 m = 40 cells
    shift = int(np.argmax(b[4])) - int(np.argmax(a[4]))
    assert abs(shift - 40) <= 1
    # the crest sits half a cell off the grid in both (the train is centred on the map)
    assert a.max() == pytest.approx(20.0, rel=0.01)
    assert b.max() == pytest.approx(a.max(), rel=0.01)


def test_lerp_with_a_mask_layer() -> None:
    t = _terrain()
    m = np.zeros(t.domain.shape, np.float32)
    m[:, :32] = 1.0
    out = EulerLayer(time=100.0, blend="lerp", mask="mask").apply(t.with_layers(mask=m), _ctx())
    np.testing.assert_allclose(out["elevation"][:, :32], out["euler_layer"][:, :32], atol=1e-4)
    np.testing.assert_array_equal(out["elevation"][:, 32:], t["elevation"][:, 32:])


def test_shallow_water_stage_layers_and_hardness() -> None:
    t = _terrain()
    hard = np.ones(t.domain.shape, np.float32)
    out = ShallowWater(iterations=60, dt=2.0, rain=5.0).apply(t, _ctx())
    for name in ("water_depth", "sediment", "flow_speed", "erosion_amount", "deposition_amount"):
        assert name in out and np.isfinite(out[name]).all()
    assert out["water_depth"].max() > 0 and out["erosion_amount"].max() > 0
    held = ShallowWater(iterations=60, dt=2.0, rain=5.0, hardness="hardness")
    res = held.apply(t.with_layers(hardness=hard), _ctx())
    assert res["erosion_amount"].max() == 0


def test_errors_before_compute() -> None:
    with pytest.raises(ParameterError, match="azimuth"):
        BurgersLayer.from_params({"azimuth": 360.0})
    with pytest.raises(ParameterError, match="alpha"):
        KdVLayer.from_params({"alpha": 0.0})
    with pytest.raises(ParameterError, match="source"):
        KdVLayer.from_params({"init": "layer"})
    with pytest.raises(ParameterError, match="rain"):
        ShallowWater.from_params({"rain": -1.0})
    with pytest.raises(ParameterError, match="output"):
        EulerLayer.from_params({"output": "elevation"})
    with pytest.raises(LayerError, match="density_layer"):
        EulerLayer(density_layer="nope").apply(_terrain(), _ctx())


@pytest.mark.parametrize("name", ["hydro-hills", "hydro-rocky", "hydro-basins", "hydro-plateaus"])
def test_presets_use_hydro_layers(name: str) -> None:
    recipe = load_preset(name)
    assert recipe.domain.shape == (1025, 1025)
    assert any(s.use.startswith("hydro.") and s.use != "hydro.shallow_water" for s in recipe.steps)


def test_kdv_crest_cut_by_an_upstream_edge_sheds_no_plateau() -> None:
    """At an oblique azimuth a crest is cut by the upstream edges near the corners. Held
    there as a plateau it would shed solitons taller than itself behind the train (1.34
    of the amplitude when measured without the upstream taper); eased to the mean it stays
    a cut crest."""
    from landforge.hydrodynamics.kdv import kdv_layer, soliton_train

    shape, cs, ls = (96, 96), 10.0, 20.0
    u0 = soliton_train(
        shape, cell_size=cs, azimuth_deg=30.0, amplitudes=[1.0], spacing_m=100.0, length_scale=ls
    )
    u = kdv_layer(u0, cell_size=cs, azimuth_deg=30.0, time=10.0, length_scale=ls, courant=2.0)
    r, c = np.mgrid[0:96, 0:96]
    along = ((c - 47.5) * np.sin(np.radians(30)) - (r - 47.5) * np.cos(np.radians(30))) * cs
    crest = 2.0 * 10.0 * ls  # c = 2 units per unit time, 10 units of time
    assert u.max() <= 1.02
    assert np.abs(u[along < crest - 300]).max() < 0.4
