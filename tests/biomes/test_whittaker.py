"""Tests of the Whittaker classification and the Gaussian-smoothed lookup table."""

from __future__ import annotations

import math
import re

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landforge.biomes import (
    BIOMES,
    LAND_CODES,
    PRECIPITATION_RANGE,
    TEMPERATURE_RANGE,
    WATER_CODES,
    BiomeCode,
    biome_by_name,
    classify,
    colour_of,
    mark_water,
    palette,
    rigid_lookup,
    smoothed_lookup,
)
from landforge.biomes.whittaker import _build
from landforge.core.errors import ParameterError, ShapeError

B = BiomeCode
T0, T1 = TEMPERATURE_RANGE
P0, P1 = PRECIPITATION_RANGE


# ---- the table -------------------------------------------------------------------------


def test_biome_table_is_consistent():
    assert 12 <= len(BIOMES) <= 16
    assert [b.code for b in BIOMES] == list(range(len(BIOMES)))
    assert [b.code for b in BIOMES] == [int(c) for c in BiomeCode]
    names = [b.name for b in BIOMES]
    assert len(set(names)) == len(names)
    for b in BIOMES:
        assert re.fullmatch(r"[a-z][a-z0-9_]*", b.name)
        assert BiomeCode(b.code).name.lower() == b.name
        assert b.display_name
        assert all(0.0 <= c <= 1.0 for c in b.colour)
        assert re.fullmatch(r"#[0-9a-f]{6}", b.hex)
        assert biome_by_name(b.name) is b
    assert {"ocean", "lake", "beach"} == {BIOMES[c].name for c in WATER_CODES}
    assert sorted(WATER_CODES + LAND_CODES) == list(range(len(BIOMES)))
    assert palette().shape == (len(BIOMES), 3) and palette().dtype == np.float32
    assert not palette().flags.writeable
    # colours are distinct enough to tell the biomes apart
    pal = palette().astype(np.float64)
    d = np.abs(pal[:, None, :] - pal[None, :, :]).max(axis=-1)
    assert d[~np.eye(len(BIOMES), dtype=bool)].min() > 0.02
    with pytest.raises(ParameterError) as e:
        biome_by_name("jungle")
    assert e.value.key == "name"


# ---- classification --------------------------------------------------------------------

KNOWN = [
    (27.0, 3500.0, B.TROPICAL_RAINFOREST),  # hot and wet (Amazon)
    (26.0, 1200.0, B.TROPICAL_SEASONAL_FOREST),  # hot, seasonal rain (savanna)
    (25.0, 100.0, B.SUBTROPICAL_DESERT),  # hot and dry (Sahara)
    (-8.0, 200.0, B.TUNDRA),  # cold and dry (Arctic)
    (-1.0, 600.0, B.BOREAL_FOREST),  # cold, moderate rain (taiga)
    (0.0, 100.0, B.COLD_DESERT),  # cold, very dry (Gobi)
    (12.0, 1200.0, B.TEMPERATE_DECIDUOUS_FOREST),  # temperate, wet enough (Europe)
    (10.0, 3000.0, B.TEMPERATE_RAINFOREST),  # temperate, very wet (Pacific NW)
    (15.0, 550.0, B.TEMPERATE_GRASSLAND),  # temperate, semi-arid (prairie)
    (16.0, 850.0, B.WOODLAND_SHRUBLAND),  # mediterranean
    (-13.0, 1000.0, B.SNOW),
    (-13.0, 200.0, B.BARE_ROCK),
]


@pytest.mark.parametrize(("t", "p", "code"), KNOWN, ids=[k[2].name for k in KNOWN])
def test_classify_known_points(t, p, code):
    assert classify(t, p) == code
    assert classify(np.float32(t), np.float32(p)) == code


def test_classify_shapes_and_dtype():
    t = np.full((3, 4), 27.0, np.float32)
    out = classify(t, np.float32(3500.0))
    assert out.shape == (3, 4) and out.dtype == np.uint8
    assert (out == B.TROPICAL_RAINFOREST).all()
    assert classify(np.zeros((0, 5)), np.zeros((0, 5))).shape == (0, 5)
    with pytest.raises(ShapeError):
        classify(np.zeros(3), np.zeros(4))


def test_classify_clamps_to_the_axes():
    # beyond the axes the classification of the axis end holds
    assert classify(45.0, 9000.0) == classify(T1, P1)
    assert classify(-40.0, -10.0) == classify(T0, P0)
    assert classify(35.0, 50.0) == classify(T1, 50.0) == B.SUBTROPICAL_DESERT
    assert classify(-30.0, 2000.0) == B.SNOW


def test_wetter_means_denser_vegetation():
    """Along the precipitation axis the classes follow the diagram's order in each band."""
    p = np.linspace(P0, P1, 2000)
    bands = {
        -7.0: [B.TUNDRA],
        0.0: [B.COLD_DESERT, B.BOREAL_FOREST],
        10.0: [
            B.COLD_DESERT,
            B.TEMPERATE_GRASSLAND,
            B.WOODLAND_SHRUBLAND,
            B.TEMPERATE_DECIDUOUS_FOREST,
            B.TEMPERATE_RAINFOREST,
        ],
        25.0: [B.SUBTROPICAL_DESERT, B.TROPICAL_SEASONAL_FOREST, B.TROPICAL_RAINFOREST],
    }
    for t, order in bands.items():
        codes = classify(np.full_like(p, t), p)
        seq = [int(c) for i, c in enumerate(codes) if i == 0 or c != codes[i - 1]]
        assert seq == [int(c) for c in order], (t, seq)


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(-60, 60), min_size=1, max_size=50),
    st.floats(-100, 6000),
)
def test_classify_returns_land_codes_only(ts, p):
    codes = classify(np.array(ts), p)
    assert set(codes.tolist()) <= set(LAND_CODES)


def test_mark_water_and_colour_of():
    codes = np.array([5, 5, 5, 5], np.uint8)
    out = mark_water(
        codes,
        beach=[True, True, False, False],
        ocean=[True, False, True, False],
        lake=np.array([0.0, 0.0, 1.0, 0.0], np.float32),
    )
    assert out.tolist() == [B.OCEAN, B.BEACH, B.LAKE, B.TUNDRA]
    assert codes.tolist() == [5, 5, 5, 5]  # a copy
    with pytest.raises(ShapeError):
        mark_water(codes, ocean=[True])
    np.testing.assert_array_equal(colour_of([[B.SNOW]]), palette()[[[B.SNOW]]])
    with pytest.raises(ParameterError):
        colour_of([len(BIOMES)])


# ---- the smoothed lookup table ---------------------------------------------------------


def _kernel_peak(sigma: float) -> float:
    """Centre weight of scipy's normalised discrete Gaussian (radius int(4 sigma + 0.5))."""
    r = int(4.0 * sigma + 0.5)
    k = np.arange(-r, r + 1, dtype=np.float64)
    return 1.0 / np.exp(-0.5 * (k / sigma) ** 2).sum()


def _neighbour_jumps(table: np.ndarray) -> np.ndarray:
    """Largest difference between neighbouring entries per channel, over both axes."""
    d0 = np.abs(np.diff(table.astype(np.float64), axis=0)).max(axis=(0, 1))
    d1 = np.abs(np.diff(table.astype(np.float64), axis=1)).max(axis=(0, 1))
    return np.maximum(d0, d1)


@pytest.mark.parametrize("sigma", [2.0, 8.0, 20.0])
def test_smoothed_table_has_no_jumps(sigma):
    """A unit step blurred by a Gaussian rises at most 1 / (sigma sqrt(2 pi)) per entry.

    More exactly, a neighbour difference of a blurred channel c is sum_j (g(j+1) - g(j))
    c(i - j), and since the discrete kernel g is unimodal its positive differences sum to
    its peak, so |difference| <= peak * (max c - min c); peak = 1 / (sigma sqrt(2 pi)) up
    to a relative 1e-3 for sigma >= 2. The blur along the other axis averages and keeps the
    bound, and the edge mode ("nearest") only repeats values.
    """
    lk = smoothed_lookup(sigma, 256)
    land = palette()[list(LAND_CODES)].astype(np.float64)
    spread = land.max(axis=0) - land.min(axis=0)  # per channel
    unit = 1.0 / (sigma * math.sqrt(2.0 * math.pi))
    assert _kernel_peak(sigma) == pytest.approx(unit, rel=1e-3)
    eps = 1e-6  # float32 storage
    bound = spread * unit * (1 + 1e-3) + eps
    jumps = _neighbour_jumps(lk.colours)
    assert (jumps <= bound).all(), (jumps, bound)
    assert (_neighbour_jumps(lk.class_weights) <= unit * (1 + 1e-3) + eps).all()
    # ...while the rigid table jumps by whole colour differences
    rigid = _neighbour_jumps(rigid_lookup(256).colours)
    assert rigid.max() > 2 * bound.max()
    assert (rigid > bound).all()
    assert (_neighbour_jumps(rigid_lookup(256).class_weights) == 1.0).all()


def test_table_values_at_nodes_are_returned():
    lk = smoothed_lookup(8.0, 64)
    tt, pp = np.meshgrid(lk.temperature_nodes, lk.precipitation_nodes, indexing="ij")
    np.testing.assert_allclose(lk.colour(tt, pp), lk.colours, rtol=0, atol=1e-6)
    w = lk.weights(tt, pp)
    np.testing.assert_allclose(w[..., list(LAND_CODES)], lk.class_weights, rtol=0, atol=1e-6)
    assert (w[..., list(WATER_CODES)] == 0).all()
    # the corners are hit exactly (no rounding in the index arithmetic there)
    assert np.array_equal(lk.colour(T0, P0), lk.colours[0, 0])
    assert np.array_equal(lk.colour(T1, P1), lk.colours[-1, -1])
    # the rigid table holds the classification at its nodes
    rig = rigid_lookup(64)
    codes = classify(tt, pp)
    # (nodes are read as float32, a few 1e-5 entries off: the rigid table jumps there)
    np.testing.assert_allclose(rig.colour(tt, pp), palette()[codes], atol=2e-5)
    assert np.array_equal(rig.biome(tt, pp), codes)


def test_bilinear_between_nodes():
    """Midway between two nodes the read is the mean of their entries."""
    lk = smoothed_lookup(8.0, 32)
    tn, pn = lk.temperature_nodes, lk.precipitation_nodes
    mid_t = 0.5 * (tn[:-1] + tn[1:])
    got = lk.colour(mid_t, np.full_like(mid_t, pn[5]))
    want = 0.5 * (lk.colours[:-1, 5].astype(np.float64) + lk.colours[1:, 5])
    np.testing.assert_allclose(got, want, atol=2e-6)


@settings(max_examples=25, deadline=None)
@given(
    st.floats(T0 - 5, T1 + 5),
    st.floats(P0 - 100, P1 + 100),
    st.floats(-0.5, 0.5),
    st.floats(-50.0, 50.0),
)
def test_lookup_is_continuous(t, p, dt, dp):
    """|colour(t + dt, p + dp) - colour(t, p)| <= D_t |du| + D_p |dv| with du, dv the moves
    in table entries and D the largest neighbour differences of the table."""
    lk = smoothed_lookup(8.0, 256)
    c = lk.colours.astype(np.float64)
    d_t = np.abs(np.diff(c, axis=0)).max(axis=(0, 1))
    d_p = np.abs(np.diff(c, axis=1)).max(axis=(0, 1))
    t, p, t2, p2 = (float(np.float32(x)) for x in (t, p, t + dt, p + dp))  # as read
    du = abs(t2 - t) * (lk.size - 1) / (T1 - T0)
    dv = abs(p2 - p) * (lk.size - 1) / (P1 - P0)
    a = lk.colour(t, p).astype(np.float64)
    b = lk.colour(t2, p2).astype(np.float64)
    assert (np.abs(b - a) <= d_t * du + d_p * dv + 1e-6).all()
    assert ((a >= 0) & (a <= 1)).all()


def _reference_argmax(lk, t, p):
    """Float64 numpy bilinear read of every class weight, its argmax and top-2 gap."""
    w = lk.class_weights.astype(np.float64)
    t = t.astype(np.float32).astype(np.float64)  # inputs are read as float32
    p = p.astype(np.float32).astype(np.float64)
    n = lk.size - 1
    u = np.clip((t - T0) * n / (T1 - T0), 0, n)
    v = np.clip((p - P0) * n / (P1 - P0), 0, n)
    a = np.minimum(u.astype(int), n - 1)
    b = np.minimum(v.astype(int), n - 1)
    fa, fb = (u - a)[:, None], (v - b)[:, None]
    val = ((1 - fa) * (1 - fb) * w[a, b] + (1 - fa) * fb * w[a, b + 1]) + (
        fa * (1 - fb) * w[a + 1, b] + fa * fb * w[a + 1, b + 1]
    )
    top = np.sort(val, axis=1)
    return np.array(LAND_CODES)[val.argmax(axis=1)], top[:, -1] - top[:, -2], val


def test_biome_is_the_argmax_of_blurred_weights():
    rng = np.random.default_rng(3)
    t = rng.uniform(T0 - 2, T1 + 2, 20000)
    p = rng.uniform(P0 - 50, P1 + 50, 20000)
    for sigma in (2.0, 8.0):
        lk = smoothed_lookup(sigma, 128)
        want, gap, val = _reference_argmax(lk, t, p)
        got = lk.biome(t, p)
        clear = gap > 1e-9
        assert clear.mean() > 0.99
        assert np.array_equal(got[clear], want[clear])
        w = lk.weights(t, p)
        np.testing.assert_allclose(w[:, list(LAND_CODES)], val, atol=1e-6)
        np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-5)


@pytest.mark.parametrize(("t", "p", "code"), KNOWN, ids=[k[2].name for k in KNOWN])
def test_smoothed_biome_agrees_inside_regions(t, p, code):
    assert smoothed_lookup(8.0).biome(t, p) == code


def test_smoothing_moves_only_boundaries():
    lk = smoothed_lookup(8.0, 256)
    tt, pp = np.meshgrid(lk.temperature_nodes, lk.precipitation_nodes, indexing="ij")
    same = lk.biome(tt, pp) == classify(tt, pp)
    assert 0.8 < same.mean() < 1.0


def test_lookup_outputs_agree():
    rng = np.random.default_rng(1)
    t = rng.uniform(-20, 35, (7, 9)).astype(np.float32)
    p = rng.uniform(0, 4600, (7, 9)).astype(np.float32)
    lk = smoothed_lookup()
    rgb = lk.colour(t, p)
    assert rgb.shape == (7, 9, 3) and rgb.dtype == np.float32
    r, g, b = lk.colour_channels(t, p)
    assert np.array_equal(np.stack([r, g, b], axis=-1), rgb)
    assert r.flags.c_contiguous and r.shape == (7, 9)
    # float64 inputs are read as float32
    assert np.array_equal(lk.colour(t.astype(np.float64), p), rgb)
    assert lk.colour(20.0, 1000.0).shape == (3,)
    assert lk.biome(20.0, 1000.0).shape == ()


def test_lookup_is_cached_deterministic_and_read_only():
    lk = smoothed_lookup(8.0, 256)
    assert smoothed_lookup(8, 256) is lk
    assert not lk.colours.flags.writeable and not lk.class_weights.flags.writeable
    fresh = _build.__wrapped__(8.0, 256)
    assert fresh is not lk
    assert np.array_equal(fresh.colours, lk.colours)
    assert np.array_equal(fresh.class_weights, lk.class_weights)
    assert smoothed_lookup(4.0, 256) is not lk
    assert not np.array_equal(smoothed_lookup(4.0, 256).colours, lk.colours)


def test_results_do_not_depend_on_thread_count():
    rng = np.random.default_rng(5)
    t = rng.uniform(-20, 35, 50000)
    p = rng.uniform(0, 4600, 50000)
    lk = smoothed_lookup()
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = (lk.colour(t, p), lk.biome(t, p), classify(t, p))
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = (lk.colour(t, p), lk.biome(t, p), classify(t, p))
    finally:
        numba.set_num_threads(before)
    for a, b in zip(one, many, strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("sigma", [0, 0.0, -1.0, math.nan, math.inf, "8", None, True])
def test_bad_sigma_is_a_parameter_error(sigma):
    with pytest.raises(ParameterError) as e:
        smoothed_lookup(sigma)
    assert e.value.key == "sigma"
    assert "sigma" in str(e.value)


@pytest.mark.parametrize("size", [1, 0, 5000, 2.5, True])
def test_bad_size_is_a_parameter_error(size):
    with pytest.raises(ParameterError) as e:
        smoothed_lookup(8.0, size)
    assert e.value.key == "size"
    with pytest.raises(ParameterError):
        rigid_lookup(size)
