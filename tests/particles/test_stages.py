"""The particles.* stages: volumes, modes, the deformer on a real DEM, and errors."""

from __future__ import annotations

import numpy as np
import pytest

from landforge.core import Context, Terrain
from landforge.core.errors import ParameterError
from landforge.particles.stages import EmitterTable, ParticleDeposit, ParticleErode, ParticleSettle

CS = 10.0


def _flat(n: int = 48, level: float = 0.0) -> Terrain:
    return Terrain.empty((n, n), CS).with_layers(elevation=np.full((n, n), level, np.float32))


def test_deposit_lays_down_the_requested_volume() -> None:
    em = (
        EmitterTable(size=60.0, count=3000),
        EmitterTable(name="b", position=(0.3, 0.3), size=60.0, count=500),
    )
    st = ParticleDeposit(emitters=em, total_volume=2e5, size=40.0)
    out = st.apply(_flat(), Context.for_step(1, "p"))
    got = float(out["deposition_amount"].astype(np.float64).sum()) * CS * CS
    assert got == pytest.approx(2e5, rel=1e-5)
    np.testing.assert_allclose(out["elevation"], out["deposition_amount"], atol=1e-5)
    assert (out["erosion_amount"] == 0).all()
    again = st.apply(_flat(), Context.for_step(1, "p"))
    np.testing.assert_array_equal(out["elevation"], again["elevation"])
    other = st.apply(_flat(), Context.for_step(2, "p"))
    assert not np.array_equal(out["elevation"], other["elevation"])


def test_erode_never_raises_and_hard_ground_resists() -> None:
    t = _flat(level=50.0)
    st = ParticleErode(emitters=(EmitterTable(count=2000, speed=30.0),), erosion_coefficient=1e-3)
    out = st.apply(t, Context.for_step(1, "e"))
    assert (out["elevation"] <= 50.0).all() and out["erosion_amount"].max() > 0
    hard = t.with_layers(hardness=np.ones(t.domain.shape, np.float32))
    held = ParticleErode(
        emitters=st.emitters, erosion_coefficient=1e-3, ground_hardness="hardness"
    ).apply(hard, Context.for_step(1, "e"))
    assert held["erosion_amount"].max() == 0


def test_settle_writes_its_layer_and_leaves_no_deposit_on_steep_slopes() -> None:
    n = 48
    yy, xx = np.mgrid[0:n, 0:n]
    cone = (400.0 - 15.0 * np.hypot(yy - n / 2, xx - n / 2)).astype(np.float32)  # ~56 degrees
    t = Terrain.empty((n, n), CS).with_layers(elevation=cone)
    st = ParticleSettle(emitters=(EmitterTable(size=200.0, count=3000),), total_volume=3e4)
    out = st.apply(t, Context.for_step(1, "s"))
    np.testing.assert_array_equal(out["snow_depth"], out["deposition_amount"])
    z = out["elevation"].astype(np.float64)
    dep = out["snow_depth"] > 1e-6
    assert dep.any()
    tan_a = np.tan(np.radians(st.settle_angle))
    pad = np.pad(z, 1, mode="edge")
    drop = np.zeros_like(z)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr or dc:
                nb = pad[1 + dr : 1 + dr + n, 1 + dc : 1 + dc + n]
                drop = np.maximum(drop, (z - nb) / (CS * np.hypot(dr, dc)))
    assert drop[dep].max() <= tan_a * (1 + 1e-6)


def test_deformer_respects_the_mask() -> None:
    t = _flat(level=100.0)
    m = np.zeros(t.domain.shape, np.float32)
    m[:, :24] = 1.0
    st = ParticleDeposit(emitters=(EmitterTable(size=200.0, count=2000),), mask="mask")
    out = st.apply(t.with_layers(mask=m), Context.for_step(1, "p"))
    assert out["deposition_amount"][:, 24:].max() == 0
    assert out["deposition_amount"][:, :24].max() > 0


def test_errors_name_the_emitter_and_the_field() -> None:
    with pytest.raises(ParameterError) as err:
        ParticleDeposit.from_params({"emitters": [{"name": "ridge", "size": -5.0}]})
    assert "ridge" in str(err.value) and "size" in str(err.value)
    with pytest.raises(ParameterError, match="emitters"):
        ParticleDeposit.from_params({"emitters": []})
    with pytest.raises(ParameterError, match="mass_spread"):
        ParticleDeposit.from_params({"mass_spread": -1.0})
    far = (EmitterTable(name="away", position=(5.0, 5.0), size=10.0),)
    with pytest.raises(ParameterError, match="away"):
        ParticleDeposit(emitters=far).apply(_flat(), Context.for_step(1, "p"))
    none = (EmitterTable(name="empty", count=0),)
    with pytest.raises(ParameterError, match="empty"):
        ParticleDeposit(emitters=none).apply(_flat(), Context.for_step(1, "p"))


def test_recipe_validation_rejects_an_emitter_outside_the_map_before_any_step_runs() -> None:
    from landforge.recipe.model import Recipe, Step
    from landforge.recipe.validate import validate

    far = {"emitters": [{"name": "away", "position": [3.0, 0.5], "size": 100.0}]}
    recipe = Recipe(steps=(Step("base", "noise.fbm"), Step("p", "particles.deposit", far)))
    with pytest.raises(ParameterError) as err:
        validate(recipe)
    assert err.value.step == "p" and "away" in str(err.value)
    empty = {"emitters": [{"name": "none", "count": 0}]}
    with pytest.raises(ParameterError, match="none"):
        validate(Recipe(steps=(Step("base", "noise.fbm"), Step("p", "particles.deposit", empty))))


def test_a_gust_shifts_each_landing_by_the_analytic_drift() -> None:
    """On flat ground the fall time T does not depend on the horizontal wind, so a gust g
    moves the landing point by g (T - (1 - e^(-kT)) / k) under linear drag k."""
    from landforge.particles.simulate import simulate_particles

    n, k, h0 = 5, 0.4, 300.0
    gust = np.array([0.0, 2.0, -3.0, 5.0, 1.5])
    kw = dict(cell_size=CS, y=np.full(n, 240.0), z=h0, vx=0.0, vy=0.0, vz=0.0, mass=1.0,
              radius=20.0, volume=1.0, lifetime=600.0, drag=k, dt=0.1)  # fmt: skip
    flat = np.zeros((64, 64), np.float32)
    r = simulate_particles(flat, x=np.full(n, 100.0), gust_x=gust, **kw)
    # fall time under drag: z(T) = h0 - g/k (T - (1 - e^(-kT)) / k) = 0
    g = 9.81
    t = 10.0
    for _ in range(60):
        f = h0 - g / k * (t - (1 - np.exp(-k * t)) / k)
        t -= f / (-g / k * (1 - np.exp(-k * t)))
    drift = t - (1 - np.exp(-k * t)) / k
    np.testing.assert_allclose(r.land_x - r.land_x[0], gust * drift, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(r.land_y, 240.0, atol=1e-9)


def test_gusts_scatter_the_deposit_and_zero_changes_nothing() -> None:
    em = (EmitterTable(size=20.0, count=2000),)
    base = ParticleDeposit(emitters=em, drag=0.5, size=30.0).apply(
        _flat(), Context.for_step(1, "p")
    )
    same = ParticleDeposit(emitters=em, drag=0.5, size=30.0, gusts=0.0)
    np.testing.assert_array_equal(same.apply(_flat(), Context.for_step(1, "p"))["elevation"],
                                  base["elevation"])  # fmt: skip
    windy = ParticleDeposit(emitters=em, drag=0.5, size=30.0, gusts=3.0)
    out = windy.apply(_flat(), Context.for_step(1, "p"))["deposition_amount"]
    assert np.count_nonzero(out > 1e-9) > 1.2 * np.count_nonzero(base["deposition_amount"] > 1e-9)
