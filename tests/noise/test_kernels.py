"""Properties of the noise kernels."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landforge.core.errors import ParameterError, ShapeError
from landforge.core.terrain import RasterDomain
from landforge.noise import (
    billow,
    diamond_square,
    fault_formation,
    fbm,
    hybrid,
    midpoint_displacement,
    perlin,
    ridged,
    simplex,
    value,
    warp,
    worley,
)

COORD = {
    "perlin": lambda **k: perlin(**k, wavelength=40.0),
    "simplex": lambda **k: simplex(**k, wavelength=40.0),
    "value": lambda **k: value(**k, wavelength=40.0),
    "worley": lambda **k: worley(**k, wavelength=40.0),
    "worley_f2_minus_f1": lambda **k: worley(**k, wavelength=40.0, return_type="f2_minus_f1"),
    "fbm": lambda **k: fbm(**k, wavelength=80.0, octaves=5),
    "fbm_simplex": lambda **k: fbm(**k, wavelength=80.0, octaves=4, basis="simplex"),
    "fbm_worley": lambda **k: fbm(**k, wavelength=80.0, octaves=3, basis="worley"),
    "fbm_value": lambda **k: fbm(**k, wavelength=80.0, octaves=4, basis="value"),
    "billow": lambda **k: billow(**k, wavelength=80.0, octaves=4),
    "ridged": lambda **k: ridged(**k, wavelength=80.0, octaves=4),
    "hybrid": lambda **k: hybrid(**k, wavelength=80.0, octaves=4),
    "warp": lambda **k: warp(
        **k, wavelength=80.0, octaves=4, warp_strength=30.0, warp_wavelength=120.0, warp_octaves=2
    ),
}
PERIODIC = [
    "perlin",
    "value",
    "worley",
    "fbm",
    "fbm_value",
    "fbm_worley",
    "billow",
    "ridged",
    "hybrid",
    "warp",
]
SIGNED = [
    "perlin",
    "simplex",
    "value",
    "fbm",
    "fbm_simplex",
    "fbm_worley",
    "fbm_value",
    "billow",
    "ridged",
    "hybrid",
    "warp",
]


@pytest.mark.parametrize("name", list(COORD))
def test_deterministic_and_seeded(name: str) -> None:
    f = COORD[name]
    a = f(shape=(40, 30), cell_size=5.0, seed=3)
    b = f(shape=(40, 30), cell_size=5.0, seed=3)
    c = f(shape=(40, 30), cell_size=5.0, seed=4)
    assert a.dtype == np.float32 and a.shape == (40, 30)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.isfinite(a).all()


@pytest.mark.parametrize("name", list(COORD))
def test_window_equals_window_generated_alone(name: str) -> None:
    f = COORD[name]
    dom = RasterDomain((128, 96), cell_size=7.5, origin=(-300.0, 1234.5))
    full = f(shape=dom.shape, cell_size=dom.cell_size, origin=dom.origin, seed=11)
    win = dom.window(17, 41, 50, 33)
    part = f(shape=win.shape, cell_size=win.cell_size, origin=win.origin, seed=11)
    assert np.array_equal(full[17:67, 41:74], part)


@pytest.mark.parametrize("name", SIGNED)
def test_range_signed(name: str) -> None:
    z = COORD[name](shape=(96, 96), cell_size=3.0, seed=5)
    assert z.min() >= -1.0 and z.max() <= 1.0
    assert z.std() > 0.05


@pytest.mark.parametrize("name", PERIODIC)
def test_periodic_tiles(name: str) -> None:
    f = COORD[name]
    period = 320.0  # 64 cells of 5 m
    one = f(shape=(64, 64), cell_size=5.0, seed=2, period=period)
    big = f(shape=(128, 192), cell_size=5.0, origin=(-320.0, 0.0), seed=2, period=period)
    assert np.array_equal(np.tile(one, (2, 3)), big)
    # And the field is not trivially constant.
    assert one.std() > 0.01


def test_periodic_simplex_and_fractional_lacunarity_raise() -> None:
    with pytest.raises(ParameterError, match="period"):
        fbm((8, 8), basis="simplex", period=100.0)
    with pytest.raises(ParameterError, match="lacunarity"):
        fbm((8, 8), lacunarity=2.5, period=100.0)
    with pytest.raises(ParameterError, match="basis"):
        fbm((8, 8), basis="nope")
    with pytest.raises(ShapeError):
        fbm((0, 8))
    with pytest.raises(ShapeError):
        fbm((4, 4), out=np.empty((4, 4), np.float64))  # type: ignore[arg-type]


def test_perlin_zero_at_lattice_points() -> None:
    z = perlin((65, 65), cell_size=2.0, origin=(-64.0, 32.0), wavelength=16.0, seed=9)
    assert np.all(z[::8, ::8] == 0.0)
    assert np.abs(z).max() > 0.2


def test_fbm_one_octave_is_the_basis() -> None:
    kw = {"cell_size": 3.0, "wavelength": 50.0, "seed": 8}
    assert np.array_equal(fbm((20, 20), octaves=1, **kw), perlin((20, 20), **kw))
    assert np.array_equal(fbm((20, 20), octaves=1, basis="value", **kw), value((20, 20), **kw))


def test_out_buffer_is_filled_and_returned() -> None:
    buf = np.full((10, 12), np.nan, np.float32)
    r = fbm((10, 12), out=buf, seed=1)
    assert r is buf and np.isfinite(buf).all()
    assert np.array_equal(buf, fbm((10, 12), seed=1))


def test_worley_distances() -> None:
    kw = {"shape": (96, 80), "cell_size": 1.0, "wavelength": 12.0, "seed": 4}
    f1 = worley(**kw)
    f2 = worley(**kw, return_type="f2")
    d = worley(**kw, return_type="f2_minus_f1")
    assert (f1 >= 0).all() and (f1 <= f2).all()
    assert np.allclose(d, f2 - f1, atol=1e-6)
    assert f1.max() < 1.5
    grid = worley(**kw, jitter=0.0)  # points at cell centres: F1 <= sqrt(2)/2
    assert grid.max() <= np.sqrt(0.5) + 1e-6


def _high_power(z: np.ndarray) -> float:
    p = np.abs(np.fft.fft2(z - z.mean())) ** 2
    fy = np.fft.fftfreq(z.shape[0])[:, None]
    fx = np.fft.fftfreq(z.shape[1])[None, :]
    return float(p[np.hypot(fx, fy) > 0.05].sum() / p.sum())


def test_more_octaves_more_high_frequency_power() -> None:
    kw = {"cell_size": 1.0, "wavelength": 64.0, "seed": 1}
    hp = [_high_power(fbm((256, 256), octaves=n, **kw)) for n in (1, 3, 6)]
    assert hp[0] < hp[1] < hp[2]


def test_diamond_square_and_midpoint_crop() -> None:
    for f in (diamond_square, midpoint_displacement):
        full = f((129, 129), seed=3, normalize=False)
        part = f((100, 37), seed=3, normalize=False)
        assert np.array_equal(full[:100, :37], part)
        z = f((100, 37), seed=3)
        assert z.min() == -1.0 and z.max() == 1.0
        assert np.array_equal(z, f((100, 37), seed=3))
        assert not np.array_equal(z, f((100, 37), seed=4))
        rough = f((129, 129), seed=3, roughness=0.9)
        smooth = f((129, 129), seed=3, roughness=0.4)
        assert np.abs(np.diff(rough)).mean() > np.abs(np.diff(smooth)).mean()


def test_diamond_square_periodic_tiles() -> None:
    for f in (diamond_square, midpoint_displacement):
        z = f((64, 64), seed=1, periodic=True, normalize=False)
        # The wrap-around step is no larger than ordinary steps inside the tile.
        edge = np.abs(z[0] - z[-1]).mean()
        inner = np.abs(np.diff(z, axis=0)).mean()
        assert edge < 3 * inner


def test_faults_count_and_displacement_affect_variance() -> None:
    kw = {"shape": (64, 64), "cell_size": 10.0, "seed": 5}
    z0 = fault_formation(**kw, faults=0)
    assert np.all(z0 == 0)
    few = fault_formation(**kw, faults=5).var()
    many = fault_formation(**kw, faults=200).var()
    big = fault_formation(**kw, faults=200, displacement=3.0).var()
    assert few < many
    assert big == pytest.approx(9.0 * many, rel=1e-4)
    z = fault_formation(**kw, faults=1, displacement=2.0)
    assert set(np.unique(z)) <= {-2.0, 2.0}
    ramp = fault_formation(**kw, faults=1, displacement=2.0, width=200.0)
    assert np.abs(ramp).max() <= 2.0 and len(np.unique(ramp)) > 2
    with pytest.raises(ParameterError):
        fault_formation(**kw, decay=0.0)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 2),
    ox=st.floats(-1e6, 1e6, allow_nan=False),
    oy=st.floats(-1e6, 1e6, allow_nan=False),
    rows=st.integers(2, 40),
    cols=st.integers(2, 40),
    r0=st.integers(0, 10),
    c0=st.integers(0, 10),
    cell=st.sampled_from([0.5, 1.0, 2.5, 10.0, 30.0]),
)
def test_window_property(seed, ox, oy, rows, cols, r0, c0, cell) -> None:
    dom = RasterDomain((rows + r0, cols + c0), cell_size=cell, origin=(ox, oy))
    full = fbm(dom.shape, cell_size=cell, origin=dom.origin, wavelength=100.0, octaves=4, seed=seed)
    win = dom.window(r0, c0, rows, cols)
    part = fbm(win.shape, cell_size=cell, origin=win.origin, wavelength=100.0, octaves=4, seed=seed)
    assert np.array_equal(full[r0:, c0:], part)
    assert np.abs(full).max() <= 1.0


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 2),
    basis=st.sampled_from(["perlin", "simplex", "value", "worley"]),
    ox=st.floats(-1e7, 1e7, allow_nan=False),
)
def test_range_property(seed, basis, ox) -> None:
    for f in (fbm, billow, ridged, hybrid):
        z = f(
            (16, 16),
            cell_size=5.0,
            origin=(ox, -ox),
            wavelength=40.0,
            octaves=3,
            basis=basis,
            seed=seed,
        )
        assert z.dtype == np.float32
        assert np.isfinite(z).all() and z.min() >= -1.0 and z.max() <= 1.0
