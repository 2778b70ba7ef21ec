"""Tests of particle emitters: schedule, windows, cone, mobility, distributions, validation."""

from __future__ import annotations

import itertools
import math
from dataclasses import fields

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landforge.core.errors import ParameterError
from landforge.particles.emitters import (
    DEFAULT_COUNT,
    Distribution,
    DistributionKind,
    Emitter,
    Mobility,
    Particles,
    ParticleSpec,
    Window,
    birth_times,
    check_emitter,
    check_spec,
    emit,
    emitter_track,
    particle_count,
)

W, H = 2000.0, 1000.0


def _emit(*emitters, seed=0, spec=None, ground=None):
    return emit(
        list(emitters),
        spec if spec is not None else ParticleSpec(),
        rng=np.random.default_rng(seed),
        width=W,
        height=H,
        ground=ground,
    )


def _dirs(p: Particles) -> np.ndarray:
    v = np.stack([p.vx, p.vy, p.vz], axis=1)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


# --------------------------------------------------------------------------- determinism, order


def test_same_seed_gives_identical_arrays_and_other_seed_differs():
    es = [
        Emitter(name="a", mobility="random_walk", count=200, spread=30.0),
        Emitter(name="b", window="rectangle", rate=15.0, duration=8.0, start=1.0),
    ]
    spec = ParticleSpec(mass=Distribution(kind="lognormal", mu=0.0, sigma=0.5))
    p1, p2, p3 = _emit(*es, spec=spec), _emit(*es, spec=spec), _emit(*es, spec=spec, seed=1)
    for f in fields(Particles):
        np.testing.assert_array_equal(getattr(p1, f.name), getattr(p2, f.name))
    assert not np.array_equal(p1.x, p3.x)


def test_rng_may_be_an_int_seed():
    e = Emitter(count=10)
    a = emit([e], rng=7, width=W, height=H)
    b = emit([e], rng=np.random.default_rng(7), width=W, height=H)
    np.testing.assert_array_equal(a.x, b.x)


@settings(max_examples=25, deadline=None)
@given(
    starts=st.lists(st.floats(0.0, 20.0), min_size=1, max_size=4),
    counts=st.lists(st.integers(1, 40), min_size=4, max_size=4),
    seed=st.integers(0, 2**32 - 1),
)
def test_emission_order_is_by_birth_then_emitter_then_index(starts, counts, seed):
    es = [
        Emitter(name=f"e{i}", start=s, duration=5.0, count=counts[i]) for i, s in enumerate(starts)
    ]
    p = _emit(*es, seed=seed)
    assert len(p) == sum(counts[: len(starts)])
    assert np.all(np.diff(p.birth) >= 0)
    same = np.diff(p.birth) == 0
    assert np.all(np.diff(p.emitter)[same] >= 0)
    for f in fields(Particles):
        arr = getattr(p, f.name)
        assert arr.shape == (len(p),)
        assert arr.dtype == (np.int64 if f.name == "emitter" else np.float64)


# --------------------------------------------------------------------------- counts and times


def test_count_is_exact_and_rate_gives_rate_times_duration():
    assert len(_emit(Emitter(count=37))) == 37
    assert particle_count(Emitter(rate=12.5, duration=4.0)) == 50
    assert particle_count(Emitter(rate=0.1, duration=30.0)) == 3  # float product 3.0000000000000004
    assert particle_count(Emitter()) == DEFAULT_COUNT
    p = _emit(Emitter(rate=12.5, duration=4.0), Emitter(count=5))
    assert len(p) == 55
    assert np.bincount(p.emitter).tolist() == [50, 5]


@given(n=st.integers(1, 300), start=st.floats(-10.0, 10.0), duration=st.floats(0.0, 100.0))
def test_birth_times_are_evenly_spaced_within_the_span(n, start, duration):
    t = birth_times(Emitter(count=n, start=start, duration=duration))
    assert t.size == n
    assert t[0] == start
    assert np.all(t >= start) and np.all(t <= start + duration + 1e-9)
    if n > 1:
        np.testing.assert_allclose(np.diff(t), duration / n, atol=1e-9)


# --------------------------------------------------------------------------- windows


def test_disk_window_starts_inside_and_uniform_over_area():
    R = 300.0
    p = _emit(Emitter(window="disk", size=R, count=20000))
    r2 = (p.x - 0.5 * W) ** 2 + (p.y - 0.5 * H) ** 2
    assert np.all(r2 <= R * R * (1 + 1e-12))
    assert abs(r2.mean() / (R * R) - 0.5) < 0.01  # uniform over area: E[r²] = R²/2
    # and over angle: the centroid is the centre
    assert abs(p.x.mean() - 0.5 * W) < 0.02 * R and abs(p.y.mean() - 0.5 * H) < 0.02 * R


def test_rectangle_window_starts_inside_and_fills_it():
    p = _emit(Emitter(window="rectangle", size=200.0, size_y=50.0, count=5000))
    dx, dy = p.x - 0.5 * W, p.y - 0.5 * H
    assert np.all(np.abs(dx) <= 200.0) and np.all(np.abs(dy) <= 50.0)
    assert dx.max() > 190.0 and dx.min() < -190.0 and dy.max() > 45.0
    square = _emit(Emitter(window="rectangle", size=80.0, count=2000))
    assert np.abs(square.y - 0.5 * H).max() > 75.0  # size_y None: a square


@settings(max_examples=30, deadline=None)
@given(azimuth=st.floats(-720.0, 720.0), size=st.floats(0.0, 400.0))
def test_segment_window_lies_across_the_azimuth(azimuth, size):
    p = _emit(Emitter(window="segment", size=size, azimuth=azimuth, count=200))
    dx, dy = p.x - 0.5 * W, p.y - 0.5 * H
    a = math.radians(azimuth)
    forward = dx * math.sin(a) - dy * math.cos(a)  # component along the azimuth
    along = dx * math.cos(a) + dy * math.sin(a)
    np.testing.assert_allclose(forward, 0.0, atol=1e-9)
    assert np.all(np.abs(along) <= size + 1e-9)


def test_segment_at_azimuth_zero_runs_east_west():
    p = _emit(Emitter(window="segment", size=100.0, azimuth=0.0, count=100))
    np.testing.assert_allclose(p.y, 0.5 * H)
    assert np.ptp(p.x) > 150.0


def test_point_window_and_heights():
    g = _emit(
        Emitter(window="point", height=100.0, count=5),
        ground=lambda x, y: 0.01 * x + 0.0 * y,
    )
    np.testing.assert_array_equal(g.x, 0.5 * W)
    np.testing.assert_allclose(g.z, 0.01 * 0.5 * W + 100.0)
    a = _emit(Emitter(window="point", height=100.0, absolute=True, count=5), ground=lambda x, y: x)
    np.testing.assert_array_equal(a.z, 100.0)
    assert np.all(_emit(Emitter(height=150.0, count=5)).z == 150.0)  # no ground = 0


def test_ground_is_queried_at_the_emitter_clamped_into_the_workspace():
    seen = {}

    def ground(x, y):
        seen["x"], seen["y"] = x.copy(), y.copy()
        return np.zeros_like(x)

    e = Emitter(position=(1.1, -0.1), window="disk", size=400.0, count=20)
    _emit(e, ground=ground)
    np.testing.assert_array_equal(seen["x"], W)
    np.testing.assert_array_equal(seen["y"], 0.0)


# --------------------------------------------------------------------------- directions


@settings(max_examples=30, deadline=None)
@given(
    azimuth=st.floats(0.0, 360.0),
    elevation=st.floats(-90.0, 90.0),
    spread=st.floats(0.0, 180.0),
)
def test_every_direction_lies_within_the_cone(azimuth, elevation, spread):
    e = Emitter(azimuth=azimuth, elevation=elevation, spread=spread, count=300, speed=3.0)
    p = _emit(e)
    a, el = math.radians(azimuth), math.radians(elevation)
    d0 = np.array([math.cos(el) * math.sin(a), -math.cos(el) * math.cos(a), math.sin(el)])
    np.testing.assert_allclose(np.sqrt(p.vx**2 + p.vy**2 + p.vz**2), 3.0)
    angle = np.degrees(np.arccos(np.clip(_dirs(p) @ d0, -1.0, 1.0)))
    # arccos near 1 turns one ulp of the dot product (2e-16) into 1.2e-6 degrees
    assert np.all(angle <= spread + 1e-5)


def test_spread_zero_is_the_exact_direction_and_azimuth_convention():
    east = _emit(Emitter(azimuth=90.0, elevation=0.0, spread=0.0, speed=2.0, count=4))
    np.testing.assert_allclose(east.vx, 2.0)
    np.testing.assert_allclose(east.vy, 0.0, atol=1e-12)
    np.testing.assert_allclose(east.vz, 0.0, atol=1e-12)
    north = _emit(Emitter(azimuth=0.0, elevation=0.0, spread=0.0, count=2))
    np.testing.assert_allclose(north.vy, -5.0)  # north is -y
    down = _emit(Emitter(spread=0.0, count=2))
    np.testing.assert_allclose(down.vz, -5.0)
    up30 = _emit(Emitter(azimuth=180.0, elevation=30.0, spread=0.0, speed=1.0, count=1))
    np.testing.assert_allclose([up30.vy[0], up30.vz[0]], [math.cos(math.pi / 6), 0.5])


def test_cone_is_uniform_over_its_cap():
    spread = 60.0
    p = _emit(Emitter(spread=spread, count=20000))
    cos_t = -_dirs(p)[:, 2]  # angle from straight down
    cmax = math.cos(math.radians(spread))
    assert abs(cos_t.mean() - 0.5 * (1 + cmax)) < 0.01  # cos θ uniform on [cos spread, 1]
    assert abs(p.vx.mean()) < 0.05 and abs(p.vy.mean()) < 0.05  # symmetric about the axis


# --------------------------------------------------------------------------- mobility


@given(
    vx=st.floats(-50.0, 50.0),
    vy=st.floats(-50.0, 50.0),
    start=st.floats(0.0, 30.0),
)
def test_linear_drift_is_start_position_plus_velocity_times_elapsed_time(vx, vy, start):
    e = Emitter(mobility="linear", velocity=(vx, vy), window="point", count=25, start=start)
    p = _emit(e)
    tau = p.birth - start
    np.testing.assert_allclose(p.x, 0.5 * W + vx * tau, atol=1e-9)
    np.testing.assert_allclose(p.y, 0.5 * H + vy * tau, atol=1e-9)


def test_circular_stays_on_the_orbit_and_turns_towards_plus_y():
    e = Emitter(mobility="circular", orbit_radius=250.0, orbit_period=8.0, window="point", count=64)
    p = _emit(e)
    r = np.hypot(p.x - 0.5 * W, p.y - 0.5 * H)
    np.testing.assert_allclose(r, 250.0)
    np.testing.assert_allclose([p.x[0], p.y[0]], [0.5 * W + 250.0, 0.5 * H])
    x, y = emitter_track(e, [2.0], width=W, height=H)  # a quarter turn
    np.testing.assert_allclose([x[0], y[0]], [0.5 * W, 0.5 * H + 250.0], atol=1e-9)


def _on_polyline(px, py, verts, tol=1e-6):
    best = np.full(px.shape, np.inf)
    for (ax, ay), (bx, by) in itertools.pairwise(verts):
        d = np.array([bx - ax, by - ay])
        t = np.clip(((px - ax) * d[0] + (py - ay) * d[1]) / max(d @ d, 1e-300), 0.0, 1.0)
        best = np.minimum(best, np.hypot(px - (ax + t * d[0]), py - (ay + t * d[1])))
    return best <= tol


def test_path_follows_the_polyline_at_path_speed_and_stops_at_its_end():
    path = ((0.1, 0.1), (0.6, 0.1), (0.6, 0.9))  # 1000 m east, then 800 m south
    e = Emitter(
        mobility="path", path=path, path_speed=100.0, window="point", count=50, duration=25.0
    )
    p = _emit(e)
    verts = np.array(path) * [W, H]
    assert np.all(_on_polyline(p.x, p.y, verts))
    travelled = np.minimum(100.0 * p.birth, 1800.0)
    along = np.where(p.y <= verts[0, 1] + 1e-9, p.x - verts[0, 0], 1000.0 + (p.y - verts[0, 1]))
    np.testing.assert_allclose(along, travelled, atol=1e-6)
    x, y = emitter_track(e, [100.0], width=W, height=H)
    np.testing.assert_allclose([x[0], y[0]], verts[-1])


def test_path_loop_goes_round():
    path = ((0.25, 0.25), (0.75, 0.25), (0.75, 0.75), (0.25, 0.75))
    e = Emitter(mobility="path", path=path, path_speed=50.0, path_loop=True, window="point")
    perimeter = 2 * (1000.0 + 500.0)
    x, y = emitter_track(e, [0.0, perimeter / 50.0, 0.5 * perimeter / 50.0], width=W, height=H)
    np.testing.assert_allclose(x, [500.0, 500.0, 1500.0])
    np.testing.assert_allclose(y, [250.0, 250.0, 750.0])


def test_random_walk_spreads_like_brownian_motion():
    step = 20.0
    e = Emitter(mobility="random_walk", walk_step=step, window="point", count=2, duration=100.0)
    rng = np.random.default_rng(3)
    ends = np.array(
        [emitter_track(e, [0.0, 100.0], width=W, height=H, rng=rng) for _ in range(3000)]
    )  # (trial, axis, time)
    np.testing.assert_array_equal(ends[:, 0, 0], 0.5 * W)  # starts at the position
    assert abs(ends[:, 0, 1].std() / (step * 10.0) - 1.0) < 0.05
    assert abs(ends[:, 1, 1].std() / (step * 10.0) - 1.0) < 0.05


# --------------------------------------------------------------------------- distributions


@pytest.mark.parametrize(
    ("dist", "mean", "std"),
    [
        (Distribution(value=3.5), 3.5, 0.0),
        (Distribution(kind="uniform", low=2.0, high=6.0), 4.0, 4.0 / math.sqrt(12.0)),
        (Distribution(kind="normal", mean=-1.0, sigma=2.0), -1.0, 2.0),
        (
            Distribution(kind="lognormal", mu=0.5, sigma=0.4),
            math.exp(0.5 + 0.08),
            math.exp(0.5 + 0.08) * math.sqrt(math.exp(0.16) - 1.0),
        ),
    ],
)
def test_sample_moments_match_parameters(dist, mean, std):
    x = dist.sample(np.random.default_rng(11), 100_000)
    assert x.shape == (100_000,) and x.dtype == np.float64
    assert abs(x.mean() - mean) < 0.02 * max(1.0, abs(mean))
    assert abs(x.std() - std) < 0.02 * max(1.0, std)


@given(
    lo=st.floats(-5.0, 5.0),
    width=st.floats(0.0, 5.0),
    seed=st.integers(0, 1000),
)
def test_clip_is_respected(lo, width, seed):
    d = Distribution(kind="normal", mean=0.0, sigma=3.0, clip=(lo, lo + width))
    x = d.sample(np.random.default_rng(seed), 500)
    assert np.all(x >= lo) and np.all(x <= lo + width)


def test_from_value_parses_numbers_and_tables_and_round_trips():
    assert Distribution.from_value(2) == Distribution(value=2.0)
    d = Distribution.from_value({"kind": "normal", "mean": 2, "sigma": 0.5})
    assert d.kind is DistributionKind.NORMAL and (d.mean, d.sigma) == (2.0, 0.5)
    c = Distribution.from_value({"kind": "uniform", "low": 0, "high": 1, "clip": [None, 0.5]})
    assert c.clip == (-math.inf, 0.5)
    for dist in (d, c, Distribution(value=4.0), Distribution(kind="lognormal", mu=1.0)):
        assert Distribution.from_value(dist.to_value()) == dist
    assert Distribution.from_value(d) is d


@pytest.mark.parametrize(
    ("value", "key"),
    [
        ({"kind": "normal", "low": 1.0}, "mass.low"),
        ({"kind": "gamma"}, "mass.kind"),
        ({"kind": "normal", "sigma": -1.0}, "mass.sigma"),
        ({"kind": "uniform", "low": 3.0, "high": 1.0}, "mass.low"),
        ({"kind": "constant", "value": "heavy"}, "mass.value"),
        ("heavy", "mass"),
        (True, "mass"),
    ],
)
def test_from_value_rejects_bad_tables_naming_the_key(value, key):
    with pytest.raises(ParameterError) as info:
        Distribution.from_value(value, key="mass")
    assert info.value.key == key


def test_spec_numbers_and_attributes_are_drawn_per_particle():
    spec = ParticleSpec(
        mass=Distribution(kind="lognormal", mu=0.0, sigma=0.3),
        size=12.0,
        hardness=Distribution(kind="normal", mean=0.5, sigma=0.5, clip=(0.0, 1.0)),
    )
    p = _emit(Emitter(count=500), spec=spec)
    assert np.all(p.mass > 0) and np.ptp(p.mass) > 0
    np.testing.assert_array_equal(p.size, 12.0)
    assert p.hardness.min() >= 0.0 and p.hardness.max() <= 1.0
    np.testing.assert_array_equal(p.lifetime, 60.0)


# --------------------------------------------------------------------------- errors


def _error(e: Emitter, index: int = 2) -> ParameterError:
    with pytest.raises(ParameterError) as info:
        check_emitter(e, width=W, height=H, index=index)
    return info.value


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"position": (3.0, 0.5), "size": 500.0}, "position"),
        ({"position": (-0.2, -0.2), "window": "point"}, "position"),
        ({"position": (0.5, 1.2), "window": "segment", "azimuth": 0.0, "size": 100.0}, "position"),
        ({"size": -5.0}, "size"),
        ({"window": "rectangle", "size_y": -1.0}, "size_y"),
        ({"speed": Distribution(kind="normal", mean=5.0, sigma=-1.0)}, "speed.sigma"),
        ({"speed": Distribution(value=-2.0)}, "speed.value"),
        ({"count": 0}, "count"),
        ({"rate": 0.05, "duration": 10.0}, "rate"),
        ({"rate": 2.0, "count": 3}, "rate"),
        ({"spread": 200.0}, "spread"),
        ({"elevation": -91.0}, "elevation"),
        ({"mobility": "teleport"}, "mobility"),
        ({"window": "hexagon"}, "window"),
        ({"mobility": "circular", "orbit_period": 0.0}, "orbit_period"),
        ({"mobility": "path", "path": ((0.5, 0.5),)}, "path"),
        ({"mobility": "path", "path": ((2.0, 2.0), (3.0, 2.0)), "size": 10.0}, "path"),
        ({"duration": -1.0}, "duration"),
        ({"height": math.nan}, "height"),
    ],
)
def test_bad_emitter_names_the_emitter_and_the_field(kw, field):
    err = _error(Emitter(name="ridge", **kw))
    assert err.key == f"emitters[2].{field}"
    assert "emitter 'ridge'" in str(err)
    assert field.split(".")[0] in str(err)


def test_window_partly_outside_is_allowed_and_entirely_outside_says_so():
    check_emitter(Emitter(position=(1.1, 0.5), size=300.0), width=W, height=H)  # reaches in
    check_emitter(
        Emitter(position=(1.1, 0.5), mobility="linear", velocity=(-50.0, 0.0), window="point"),
        width=W,
        height=H,
    )  # drifts in
    err = _error(Emitter(name="far", position=(2.0, 0.5), size=100.0))
    assert "lies outside the workspace" in str(err) and "emitter 'far'" in str(err)


def test_negative_mass_and_sigma_in_spec_are_errors():
    for spec, key in [
        (ParticleSpec(mass=Distribution(value=-1.0)), "spec.mass.value"),
        (ParticleSpec(mass=Distribution(kind="uniform", low=-1.0, high=1.0)), "spec.mass.low"),
        (ParticleSpec(size=Distribution(kind="normal", mean=5.0, sigma=-1.0)), "spec.size.sigma"),
        (
            ParticleSpec(hardness=Distribution(kind="normal", mean=0.5, sigma=0.1)),
            "spec.hardness.clip",
        ),
        (ParticleSpec(lifetime=Distribution(value=-3.0)), "spec.lifetime.value"),
    ]:
        with pytest.raises(ParameterError) as info:
            check_spec(spec)
        assert info.value.key == key
        assert key.split(".")[1] in str(info.value)
    check_spec(ParticleSpec(mass=Distribution(kind="lognormal", mu=2.0, sigma=1.0)))


def test_emit_validates_before_drawing_anything():
    rng = np.random.default_rng(5)
    state = rng.bit_generator.state
    with pytest.raises(ParameterError) as info:
        emit([Emitter(count=10), Emitter(name="bad", size=-1.0)], rng=rng, width=W, height=H)
    assert info.value.key == "emitters[1].size" and "emitter 'bad'" in str(info.value)
    assert rng.bit_generator.state == state
    with pytest.raises(ParameterError) as info:
        emit([], rng=rng, width=W, height=H)
    assert info.value.key == "emitters" and "no emitters" in str(info.value)
    with pytest.raises(ParameterError) as info:
        emit([Emitter()], rng=rng, width=0.0, height=H)
    assert info.value.key == "width"


def test_enums_accept_strings():
    e = Emitter(mobility="linear", window="rectangle", count=3)
    p = _emit(e)
    assert len(p) == 3
    assert Mobility("path") is Mobility.PATH and Window("segment") is Window.SEGMENT
