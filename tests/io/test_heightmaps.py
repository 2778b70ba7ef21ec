"""Round trips and error handling of the heightmap formats."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from PIL import Image

import landforge
from landforge.core import RasterDomain, Terrain
from landforge.core.errors import InputFileError, LayerError, ParameterError
from landforge.io import heightmaps as hm

RECIPE = 'schema_version = 1\nseed = 42\n\n[domain]\nshape = [512, 512]\nname = "Ünïcode ☃"\n'
HISTORY = ["noise.fbm(octaves=6, seed=42)", "erosion.thermal(talus=0.7)"]


def _bound(z: np.ndarray, back: np.ndarray) -> np.ndarray:
    """Allowed reconstruction error: half a quantisation step plus float32 rounding."""
    step = (float(z.max()) - float(z.min())) / 65535
    big = np.maximum(np.abs(z), np.abs(back)).astype(np.float32)
    ulp32 = np.spacing(big).astype(np.float64)
    return step / 2 * (1 + 1e-9) + ulp32


# ---- png16 ----------------------------------------------------------------------------


def test_png16_round_trip(tmp_path, surface):
    path = hm.write_png16(
        tmp_path / "h.png",
        surface,
        cell_size=30.0,
        metadata={"recipe": RECIPE, "history": HISTORY, "layer": "elevation"},
    )
    back, meta = hm.read_png16(path)
    assert back.dtype == np.float32 and back.shape == surface.shape
    assert (np.abs(back.astype(np.float64) - surface) <= _bound(surface, back)).all()
    assert back.min() == surface.min() and back.max() == surface.max()
    assert meta["min"] == float(surface.min()) and meta["max"] == float(surface.max())
    assert meta["recipe"] == RECIPE
    assert meta["history"] == HISTORY
    assert meta["cell_size"] == 30.0
    assert meta["shape"] == (512, 512)
    assert meta["layer"] == "elevation"
    assert meta["version"] == landforge.__version__
    assert meta["metres"] is True and meta["bit_depth"] == 16


def test_png16_is_true_16_bit_with_many_levels(tmp_path, surface):
    path = hm.write_png16(tmp_path / "h.png", surface)
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.mode.startswith("I")
        raw = np.asarray(im)
    assert raw.min() == 0 and raw.max() == 65535
    assert len(np.unique(raw)) > 30_000
    # the stored integers are exactly the documented round-half-even quantisation
    z = surface.astype(np.float64)
    expected = np.round((z - z.min()) / (z.max() - z.min()) * 65535).astype(np.uint16)
    assert np.array_equal(raw.astype(np.uint16), expected)


def test_png16_text_chunks(tmp_path):
    z = np.array([[0.1, 0.2], [0.3, 1234.5678]], np.float32)
    path = hm.write_png16(tmp_path / "h.png", z, cell_size=2.5, metadata={"recipe": RECIPE})
    with Image.open(path) as im:
        im.load()
        text = dict(im.text)
    assert text["landforge:min"] == repr(float(np.float32(0.1)))
    assert text["landforge:max"] == repr(float(np.float32(1234.5678)))
    assert text["landforge:cell_size"] == "2.5"
    assert json.loads(text["landforge:shape"]) == [2, 2]
    assert text["landforge:recipe"] == RECIPE


def test_png16_from_terrain(tmp_path, terrain):
    path = hm.write_png16(tmp_path / "h.png", terrain, metadata={"recipe": RECIPE})
    _, meta = hm.read_png16(path)
    assert meta["cell_size"] == 12.5
    assert meta["history"] == list(terrain.history)
    m = hm.write_png16(tmp_path / "m.png", terrain, layer="moisture")
    assert hm.read_png16(m)[1]["layer"] == "moisture"


def test_png16_constant_layer_is_zero(tmp_path):
    z = np.full((5, 7), 42.25, np.float32)
    path = hm.write_png16(tmp_path / "c.png", z)
    with Image.open(path) as im:
        assert not np.asarray(im).any()
    back, meta = hm.read_png16(path)
    assert (back == 42.25).all() and meta["min"] == meta["max"] == 42.25


def test_png16_rejects_nan(tmp_path):
    z = np.zeros((3, 3), np.float32)
    z[1, 1] = np.nan
    with pytest.raises(LayerError, match="NaN"):
        hm.write_png16(tmp_path / "h.png", z)
    assert list(tmp_path.iterdir()) == []


@settings(max_examples=60, deadline=None)
@given(
    hnp.arrays(
        np.float32,
        hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=24),
        elements=st.floats(-1e5, 1e5, width=32),
    )
)
# an exact tie: 0 lies half-way between two levels (round-half-even)
@example(np.array([[-3.0, 3.0, -2.220446e-16]], np.float32))
def test_png16_quantisation_bound(tmp_path_factory, z):
    path = tmp_path_factory.mktemp("q") / "h.png"
    hm.write_png16(path, z)
    back, _meta = hm.read_png16(path)
    assert back.shape == z.shape and back.dtype == np.float32
    assert (np.abs(back.astype(np.float64) - z.astype(np.float64)) <= _bound(z, back)).all()
    assert back.min() == z.min() and back.max() == z.max()


def test_plain_png_gives_raw_values(tmp_path):
    raw8 = np.arange(12, dtype=np.uint8).reshape(3, 4) * 20
    Image.fromarray(raw8).save(tmp_path / "g8.png")
    z, meta = hm.read_heightmap(tmp_path / "g8.png")
    assert z.dtype == np.float32 and np.array_equal(z, raw8) and meta["metres"] is False
    raw16 = (np.arange(12, dtype=np.uint16).reshape(3, 4) * 5000).astype(np.uint16)
    Image.fromarray(raw16).save(tmp_path / "g16.png")
    z, meta = hm.read_heightmap(tmp_path / "g16.png")
    assert np.array_equal(z, raw16) and meta["bit_depth"] == 16 and meta["metres"] is False


def test_colour_png_is_rejected(tmp_path):
    rgb = np.zeros((4, 4, 3), np.uint8)
    rgb[..., 0] = 255
    Image.fromarray(rgb).save(tmp_path / "c.png")
    with pytest.raises(InputFileError, match="colour"):
        hm.read_heightmap(tmp_path / "c.png")


# ---- r16 ------------------------------------------------------------------------------


def test_r16_round_trip_and_byte_order(tmp_path, surface):
    z = surface[:300, :200]
    path = hm.write_r16(tmp_path / "h.r16", z)
    assert path.stat().st_size == 300 * 200 * 2
    raw = np.frombuffer(path.read_bytes(), dtype="<u2").reshape(300, 200)
    zz = z.astype(np.float64)
    expected = np.round((zz - zz.min()) / (zz.max() - zz.min()) * 65535).astype(np.uint16)
    assert np.array_equal(raw, expected)
    back, meta = hm.read_r16(path, (300, 200), height_range=(float(z.min()), float(z.max())))
    assert (np.abs(back.astype(np.float64) - zz) <= _bound(z, back)).all()
    rawback, meta = hm.read_heightmap(path, shape=(300, 200))
    assert np.array_equal(rawback, raw) and meta["metres"] is False


def test_r16_little_endian_bytes(tmp_path):
    path = hm.write_r16(tmp_path / "h.r16", np.array([[0.0, 1.0, 256.0 / 65535.0]]))
    assert path.read_bytes() == b"\x00\x00\xff\xff\x00\x01"


def test_r16_shape_checks(tmp_path):
    path = hm.write_r16(tmp_path / "h.raw", np.zeros((4, 4)))
    assert hm.read_r16(path)[0].shape == (4, 4)  # square inferred
    with pytest.raises(InputFileError, match="3 x 5"):
        hm.read_r16(path, (3, 5))
    rect = hm.write_r16(tmp_path / "r.r16", np.zeros((2, 3)))
    with pytest.raises(InputFileError, match="shape"):
        hm.read_heightmap(rect)


# ---- tiff -----------------------------------------------------------------------------


def test_tiff_bit_exact(tmp_path, surface):
    z = surface.copy()
    z[0, 0] = np.float32(np.pi)
    z[1, 1] = np.float32(-1e-30)
    path = hm.write_tiff(
        tmp_path / "h.tif", z, cell_size=7.5, metadata={"recipe": RECIPE, "history": HISTORY}
    )
    back, meta = hm.read_tiff(path)
    assert back.dtype == np.float32
    assert np.array_equal(back.view(np.uint32), z.view(np.uint32))
    assert meta["recipe"] == RECIPE and meta["history"] == HISTORY
    assert meta["cell_size"] == 7.5 and meta["metres"] is True
    assert meta["shape"] == z.shape
    same, _ = hm.read_heightmap(path)
    assert np.array_equal(same, z)


def test_tiff_nan_kept(tmp_path):
    z = np.ones((3, 3), np.float32)
    z[0, 0] = np.nan
    back, meta = hm.read_tiff(hm.write_tiff(tmp_path / "h.tiff", z))
    assert np.isnan(back[0, 0]) and meta["min"] == meta["max"] == 1.0


def test_foreign_tiff(tmp_path):
    import tifffile

    ints = np.arange(20, dtype=np.int16).reshape(4, 5) - 5
    tifffile.imwrite(tmp_path / "dem.tif", ints)
    back, meta = hm.read_heightmap(tmp_path / "dem.tif")
    assert back.dtype == np.float32 and np.array_equal(back, ints)
    assert meta["dtype"] == "int16" and meta["metres"] is False


# ---- npz ------------------------------------------------------------------------------


def test_npz_round_trip(tmp_path, terrain):
    path = hm.write_npz(tmp_path / "terrain.npz", terrain, recipe_text=RECIPE)
    back, meta = hm.read_npz(path)
    assert list(back.layers) == list(terrain.layers)
    for name in terrain:
        assert back[name].dtype == np.float32
        assert np.array_equal(back[name].view(np.uint32), terrain[name].view(np.uint32))
    assert back.domain == terrain.domain
    assert dict(back.attrs) == dict(terrain.attrs)
    assert back.history == terrain.history
    assert meta["recipe"] == RECIPE and meta["version"] == landforge.__version__


def test_npz_needs_no_pickle(tmp_path, terrain):
    path = hm.write_npz(tmp_path / "t.npz", terrain, recipe_text=RECIPE)
    with np.load(path, allow_pickle=False) as data:
        assert set(data.files) == {*terrain.layers, "__recipe__", "__meta__"}
        assert str(data["__recipe__"][()]) == RECIPE
        assert data["__recipe__"].shape == ()
        assert json.loads(str(data["__meta__"][()]))["cell_size"] == 12.5
    z, _meta = hm.read_heightmap(path, layer="moisture")
    assert np.array_equal(z, terrain["moisture"])
    with pytest.raises(InputFileError, match="no layer 'rock'"):
        hm.read_heightmap(path, layer="rock")


def test_pickled_npz_is_refused(tmp_path):
    np.savez(tmp_path / "p.npz", elevation=np.array([{"a": 1}], dtype=object))
    with pytest.raises(InputFileError) as err:
        hm.read_npz(tmp_path / "p.npz")
    assert "\n" not in str(err.value)


# ---- preview --------------------------------------------------------------------------


def test_preview(tmp_path, surface):
    path = hm.write_preview(tmp_path / "preview.png", surface, cell_size=30.0, sea_level=0.0)
    with Image.open(path) as im:
        assert im.mode == "RGB" and im.size == (512, 512)
        rgb = np.asarray(im)
    assert rgb.dtype == np.uint8 and rgb.shape == (512, 512, 3)
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 1000
    wet = surface < 0
    # water is blue, land is not
    assert (rgb[wet][:, 2] > rgb[wet][:, 0]).mean() > 0.99
    assert (rgb[~wet][:, 2] >= rgb[~wet][:, 0]).mean() < 0.2


def test_hillshade_lights_northwest_slopes():
    # a ramp rising to the east (along columns) faces west, towards a light from 315 degrees
    ramp = np.tile(np.arange(10.0), (10, 1))
    facing_west = hm.hillshade(ramp)[5, 5]
    facing_east = hm.hillshade(ramp[:, ::-1])[5, 5]
    flat = hm.hillshade(np.zeros((3, 3)))[1, 1]
    assert facing_west > flat > facing_east
    # rows run south: heights rising with row index face north, lit from 315 degrees
    facing_north = hm.hillshade(ramp.T)[5, 5]
    assert facing_north > flat


def test_hillshade_uses_real_units():
    ramp = np.tile(np.arange(10.0), (10, 1))
    steep = hm.hillshade(ramp, cell_size=1.0)[5, 5]
    gentle = hm.hillshade(ramp, cell_size=100.0)[5, 5]
    exaggerated = hm.hillshade(ramp, cell_size=100.0, z_factor=100.0)[5, 5]
    assert abs(gentle - hm.hillshade(np.zeros((3, 3)))[1, 1]) < 0.01
    assert exaggerated == pytest.approx(steep)


# ---- read_heightmap / read_info -------------------------------------------------------


def test_unknown_extension(tmp_path):
    (tmp_path / "h.jpg").write_bytes(b"xx")
    with pytest.raises(InputFileError) as err:
        hm.read_heightmap(tmp_path / "h.jpg")
    msg = str(err.value)
    assert ".png" in msg and ".r16" in msg and "\n" not in msg


@pytest.mark.parametrize("name", ["h.png", "h.tif", "h.npz", "h.npy"])
def test_corrupt_files(tmp_path, name):
    (tmp_path / name).write_bytes(b"this is not an image at all" * 10)
    with pytest.raises(InputFileError) as err:
        hm.read_heightmap(tmp_path / name)
    assert "\n" not in str(err.value)
    assert str(tmp_path / name) in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputFileError, match="no such file"):
        hm.read_heightmap(tmp_path / "nope.png")


def test_npy(tmp_path):
    np.save(tmp_path / "h.npy", np.arange(6.0).reshape(2, 3))
    z, _meta = hm.read_heightmap(tmp_path / "h.npy")
    assert z.dtype == np.float32 and z.tolist() == [[0, 1, 2], [3, 4, 5]]
    np.save(tmp_path / "v.npy", np.arange(6.0))
    with pytest.raises(InputFileError, match="2-D"):
        hm.read_heightmap(tmp_path / "v.npy")


def test_read_info_png(tmp_path, terrain):
    path = hm.write_png16(tmp_path / "h.png", terrain, metadata={"recipe": RECIPE})
    info = hm.read_info(path)
    z = terrain["elevation"]
    assert info["shape"] == (40, 56) and info["dtype"] == "uint16"
    assert info["min"] == float(z.min()) and info["max"] == float(z.max())
    assert info["cell_size"] == 12.5 and info["layers"] == ["elevation"]
    assert info["history"] == list(terrain.history) and info["recipe"] == RECIPE
    assert info["metres"] is True and info["format"] == "png"


def test_read_info_npz_and_tiff(tmp_path, terrain):
    info = hm.read_info(hm.write_npz(tmp_path / "t.npz", terrain, recipe_text=RECIPE))
    assert info["layers"] == ["elevation", "moisture", "sediment"]
    assert info["cell_size"] == 12.5 and info["recipe"] == RECIPE
    assert info["min"] == float(terrain["elevation"].min())
    info = hm.read_info(hm.write_tiff(tmp_path / "t.tif", terrain))
    assert info["dtype"] == "float32" and info["cell_size"] == 12.5
    info = hm.read_info(hm.write_r16(tmp_path / "t.r16", terrain), shape=(40, 56))
    assert info["metres"] is False and info["max"] == 65535.0 and info["cell_size"] is None


# ---- export ---------------------------------------------------------------------------


# the others need rivers, colour layers or a polygon map (tests/cli/test_polygon_errors.py)
NEEDS_MORE = {
    "geojson",
    "colormap",
    "rivermask",
    "cells",
    "svg",
    "watersheds",
    "rivertree",
    "riverplot",
}
HEIGHTMAP_FORMATS = [f for f in hm.FORMATS if f not in NEEDS_MORE]


def test_export_all(tmp_path, terrain):
    paths = hm.export(terrain, tmp_path / "out", HEIGHTMAP_FORMATS, recipe_text=RECIPE)
    names = [p.name for p in paths]
    assert names == [
        "heightmap.png",
        "heightmap.r16",
        "heightmap.tif",
        "terrain.npz",
        "preview.png",
    ]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(names)
    assert hm.read_png16(paths[0])[1]["recipe"] == RECIPE
    assert hm.read_npz(paths[3])[1]["recipe"] == RECIPE


def test_export_basename_and_duplicates(tmp_path, terrain):
    paths = hm.export(terrain, tmp_path, ["tiff", "png16", "tiff"], basename="island")
    assert [p.name for p in paths] == ["island.tif", "island.png"]


def test_export_unknown_format(tmp_path, terrain):
    with pytest.raises(ParameterError) as err:
        hm.export(terrain, tmp_path, ["png16", "png"])
    assert err.value.key == "format"
    for name in hm.FORMATS:
        assert name in str(err.value)
    assert list(tmp_path.iterdir()) == []


def test_export_unwritable(tmp_path, terrain):
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputFileError) as err:
        hm.export(terrain, tmp_path / "file" / "out", ["png16"])
    assert "\n" not in str(err.value)


def test_writers_under_a_file(tmp_path, terrain):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for write in (hm.write_png16, hm.write_r16, hm.write_tiff, hm.write_preview, hm.write_npz):
        with pytest.raises(InputFileError, match="file"):
            write(blocker / "x.out", terrain)
    assert [p.name for p in tmp_path.iterdir()] == ["file"]


def test_terrain_not_mutated(tmp_path, terrain):
    before = {k: v.copy() for k, v in terrain.layers.items()}
    hm.export(terrain, tmp_path, HEIGHTMAP_FORMATS)
    for k, v in before.items():
        assert np.array_equal(terrain[k], v)


def test_bare_terrain_types():
    t = Terrain(RasterDomain((2, 2)), {"elevation": np.zeros((2, 2), np.float32)})
    with pytest.raises(TypeError):
        hm.write_npz("x.npz", t["elevation"])  # type: ignore[arg-type]


def test_foreign_npz(tmp_path):
    np.savez(tmp_path / "f.npz", elevation=np.ones((3, 4)), other=np.zeros((3, 4), np.int32))
    t, meta = hm.read_npz(tmp_path / "f.npz")
    assert t.shape == (3, 4) and t.domain.cell_size == 1.0 and meta["described"] is False
    assert t["other"].dtype == np.float32 and meta["recipe"] is None
    info = hm.read_info(tmp_path / "f.npz")
    assert info["cell_size"] is None and info["layers"] == ["elevation", "other"]
