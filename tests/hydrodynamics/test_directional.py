"""Resampling onto a frame whose rows run along an azimuth, and back."""

from __future__ import annotations

import math

import numpy as np
import pytest

from landforge.core.errors import ParameterError, ShapeError
from landforge.hydrodynamics._directional import from_frame, rotated_frame, to_frame

OBLIQUE = [30.0, 45.0, 123.4, 200.0, 300.0]


def _field(shape, seed=0):
    return np.random.default_rng(seed).normal(size=shape)


@pytest.mark.parametrize("shape", [(7, 11), (12, 5), (1, 6)])
def test_azimuth_90_is_an_exact_identity(shape):
    f = _field(shape).astype(np.float32)
    fr = rotated_frame(shape, azimuth_deg=90, cell_size=2.0)
    assert fr.frame_shape == shape
    g = to_frame(f, fr)
    assert np.array_equal(g, f)
    assert np.array_equal(from_frame(g, fr), f)


@pytest.mark.parametrize(
    ("azimuth", "expected"),
    [
        (0.0, lambda f: f[::-1, :].T),  # rows run north: up the columns
        (180.0, lambda f: f[:, ::-1].T),  # rows run south: down the columns
        (270.0, lambda f: f[::-1, ::-1]),  # rows run west
    ],
)
def test_cardinal_azimuths_are_exact_flips_and_transposes(azimuth, expected):
    f = _field((6, 9))
    fr = rotated_frame(f.shape, azimuth_deg=azimuth, cell_size=1.0)
    g = to_frame(f, fr)
    assert np.array_equal(g, expected(f))
    assert np.array_equal(from_frame(g, fr), f)


def test_frame_columns_increase_toward_the_azimuth():
    # a field increasing to the east / north shows up increasing along the frame rows
    r, c = np.mgrid[0:8, 0:10].astype(float)
    east, north = c, -r
    for az, f in ((90.0, east), (0.0, north), (270.0, -east), (180.0, -north)):
        g = to_frame(f, rotated_frame(f.shape, azimuth_deg=az, cell_size=1.0))
        assert np.all(np.diff(g, axis=1) > 0), az


@pytest.mark.parametrize("azimuth", [0.0, 90.0, 180.0, 270.0])
def test_the_exact_path_agrees_with_the_interpolating_one(azimuth):
    # just off a cardinal azimuth the bilinear path runs; it must match the exact one
    f = _field((9, 13), seed=3)
    exact = to_frame(f, rotated_frame(f.shape, azimuth_deg=azimuth, cell_size=1.0, pad=2))
    near = (azimuth + 1e-7) % 360.0
    fr = rotated_frame(f.shape, azimuth_deg=near, cell_size=1.0, pad=2)
    approx = to_frame(f, fr)
    assert approx.shape == exact.shape
    assert np.allclose(approx, exact, atol=1e-5)
    assert np.allclose(from_frame(exact, fr), f, atol=1e-5)


@pytest.mark.parametrize("azimuth", [0.0, 90.0, 37.0])
def test_pad_cells_are_edge_extended_and_dropped_on_the_way_back(azimuth):
    f = _field((6, 8), seed=1)
    fr0 = rotated_frame(f.shape, azimuth_deg=azimuth, cell_size=1.0)
    fr = rotated_frame(f.shape, azimuth_deg=azimuth, cell_size=1.0, pad=3)
    assert fr.frame_shape == (fr0.frame_shape[0], fr0.frame_shape[1] + 6)
    g = to_frame(f, fr)
    assert np.allclose(g[:, 3:-3], to_frame(f, fr0), rtol=0, atol=1e-12)
    if azimuth in (0.0, 90.0):
        assert np.array_equal(g[:, 3:-3], to_frame(f, fr0))
        assert np.array_equal(g[:, :3], np.repeat(g[:, 3:4], 3, axis=1))
        assert np.array_equal(g[:, -3:], np.repeat(g[:, -4:-3], 3, axis=1))
    assert np.allclose(from_frame(g, fr), from_frame(g[:, 3:-3], fr0))


@pytest.mark.parametrize("azimuth", OBLIQUE)
def test_frame_covers_the_domain(azimuth):
    fr = rotated_frame((40, 25), azimuth_deg=azimuth, cell_size=1.0)
    r, c = fr.source_coords()
    assert r.min() <= 0 and r.max() >= 39 and c.min() <= 0 and c.max() >= 24
    # every cell centre of the domain falls within the frame's extent
    n_in = fr.inside().sum()
    assert 0.9 * 40 * 25 <= n_in <= 1.1 * 40 * 25
    a = math.radians(azimuth)
    assert np.allclose(fr.along, (-math.cos(a), math.sin(a)))
    assert np.allclose(np.diff(fr.x), 1.0) and abs(fr.x.mean()) < 1e-12


@pytest.mark.parametrize("azimuth", [30.0, 45.0, 123.4, 300.0])
def test_round_trip_preserves_a_smooth_field(azimuth):
    r, c = np.mgrid[0:64, 0:80].astype(float)
    f = np.sin(2 * np.pi * r / 32.0) * np.cos(2 * np.pi * c / 40.0) + 0.3 * np.sin(
        2 * np.pi * (r + c) / 50.0
    )
    fr = rotated_frame(f.shape, azimuth_deg=azimuth, cell_size=5.0)
    back = from_frame(to_frame(f, fr), fr)
    err = np.abs(back - f)[2:-2, 2:-2]
    assert err.max() < 0.02
    assert err.mean() < 0.005


@pytest.mark.parametrize("azimuth", OBLIQUE)
def test_linear_fields_are_reproduced_exactly(azimuth):
    r, c = np.mgrid[0:30, 0:40].astype(float)
    f = 0.7 * r - 1.3 * c + 2.0
    fr = rotated_frame(f.shape, azimuth_deg=azimuth, cell_size=1.0)
    g = to_frame(f, fr)
    rr, cc = fr.source_coords()
    inside = fr.inside()
    assert np.allclose(g[inside], (0.7 * rr - 1.3 * cc + 2.0)[inside], atol=1e-9)
    assert np.allclose(from_frame(g, fr)[2:-2, 2:-2], f[2:-2, 2:-2], atol=1e-9)


@pytest.mark.parametrize("azimuth", OBLIQUE)
def test_a_field_constant_along_the_direction_gives_constant_frame_rows(azimuth):
    a = math.radians(azimuth)
    r, c = np.mgrid[0:50, 0:50].astype(float)
    across = r * math.sin(a) + c * math.cos(a)  # coordinate across the direction
    along = -r * math.cos(a) + c * math.sin(a)
    fr = rotated_frame(r.shape, azimuth_deg=azimuth, cell_size=1.0)
    inside = fr.inside()
    g = to_frame(np.sin(across / 6.0), fr)
    for i in range(g.shape[0]):
        vals = g[i][inside[i]]
        if vals.size > 1:
            assert np.ptp(vals) < 0.01
    # and a profile along the direction appears in every frame row the same way
    g = to_frame(np.sin(along / 6.0), fr)
    expected = np.sin((fr.x + (along.max() + along.min()) / 2.0) / 6.0)
    assert np.allclose(g[inside], np.broadcast_to(expected, g.shape)[inside], atol=0.01)


def test_errors():
    f = np.zeros((4, 5))
    for bad in (360.0, -0.5, float("nan"), "east"):
        with pytest.raises(ParameterError) as e:
            rotated_frame(f.shape, azimuth_deg=bad, cell_size=1.0)
        assert e.value.key == "azimuth_deg"
    with pytest.raises(ParameterError) as e:
        rotated_frame(f.shape, azimuth_deg=10, cell_size=0.0)
    assert e.value.key == "cell_size"
    with pytest.raises(ParameterError) as e:
        rotated_frame(f.shape, azimuth_deg=10, cell_size=1.0, pad=-1)
    assert e.value.key == "pad"
    with pytest.raises(ShapeError):
        rotated_frame((0, 5), azimuth_deg=10, cell_size=1.0)
    fr = rotated_frame(f.shape, azimuth_deg=10, cell_size=1.0)
    with pytest.raises(ShapeError):
        to_frame(np.zeros((5, 4)), fr)
    with pytest.raises(ShapeError):
        from_frame(np.zeros((4, 5, 1)), fr)
