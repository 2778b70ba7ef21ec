"""The input.heightmap stage."""

from __future__ import annotations

import numpy as np
import pytest

from landforge.core import Context, RasterDomain, Terrain, get_stage
from landforge.core.errors import InputFileError, ParameterError
from landforge.io import heightmaps as hm
from landforge.io.stages import HeightmapInput, Resample, resample_grid


def _ctx() -> Context:
    return Context.for_step(7, "dem")


def test_registered():
    cls = get_stage("input.heightmap")
    assert cls is HeightmapInput
    assert cls.id == "input.heightmap"
    assert HeightmapInput().writes() == ("elevation",)
    assert HeightmapInput().reads() == ()
    assert [p.name for p in cls.params()] == [
        "path",
        "layer",
        "vertical_scale",
        "offset",
        "resample",
    ]


def test_from_params_and_back(tmp_path):
    stage = HeightmapInput.from_params({"path": "dem.png", "resample": "bicubic"})
    assert stage.resample is Resample.BICUBIC
    assert stage.to_params()["resample"] == "bicubic"
    with pytest.raises(ParameterError):
        HeightmapInput.from_params({"resample": "lanczos"})
    with pytest.raises(ParameterError):
        HeightmapInput.from_params({"vertical_scale": 0.0})


def test_loads_png16_and_resamples(tmp_path):
    src = np.random.default_rng(1).random((33, 47)).astype(np.float32) * 900.0 + 100.0
    path = hm.write_png16(tmp_path / "dem.png", src, cell_size=30.0)
    decoded, _ = hm.read_png16(path)
    terrain = Terrain(RasterDomain((65, 20), 10.0))
    out = HeightmapInput(path=str(path)).apply(terrain, _ctx())
    z = out["elevation"]
    assert z.dtype == np.float32 and z.shape == (65, 20)
    assert "elevation" not in terrain  # input untouched
    # corners map to corners, edges to edges
    for r, c in ((0, 0), (0, -1), (-1, 0), (-1, -1)):
        assert z[r, c] == decoded[r, c]
    assert z.min() >= src.min() and z.max() <= src.max()
    # the left column is a resampling of the source's left column
    col = resample_grid(decoded[:, :1], (65, 1))[:, 0]
    np.testing.assert_allclose(z[:, 0], col, rtol=1e-6)


def test_same_shape_is_exact_and_scaled(tmp_path):
    src = np.linspace(-50, 50, 12, dtype=np.float32).reshape(3, 4)
    path = hm.write_tiff(tmp_path / "dem.tif", src)
    terrain = Terrain(RasterDomain((3, 4)))
    out = HeightmapInput(path=str(path)).apply(terrain, _ctx())
    assert np.array_equal(out["elevation"], src)
    out = HeightmapInput(path=str(path), vertical_scale=2.0, offset=10.0).apply(terrain, _ctx())
    np.testing.assert_allclose(out["elevation"], src * 2 + 10)


@pytest.mark.parametrize("method", list(Resample))
def test_methods_preserve_corners_and_range(method):
    src = np.random.default_rng(2).random((9, 11)) * 100
    out = resample_grid(src, (30, 17), method)
    assert out.shape == (30, 17) and out.dtype == np.float32
    for r, c in ((0, 0), (0, -1), (-1, 0), (-1, -1)):
        assert out[r, c] == pytest.approx(src[r, c], abs=1e-4)
    assert out.min() >= np.float32(src.min()) and out.max() <= np.float32(src.max())


def test_downsample_nearest_picks_source_values():
    src = np.arange(100.0).reshape(10, 10)
    out = resample_grid(src, (4, 4), "nearest")
    assert set(out.ravel().tolist()) <= set(src.ravel().tolist())


def test_npz_layer(tmp_path):
    t = Terrain(
        RasterDomain((5, 5)),
        {"elevation": np.zeros((5, 5), np.float32), "bedrock": np.full((5, 5), 3, np.float32)},
    )
    path = hm.write_npz(tmp_path / "t.npz", t)
    out = HeightmapInput(path=str(path), layer="bedrock").apply(Terrain.empty((5, 5)), _ctx())
    assert (out["elevation"] == 3).all()


def test_relative_path(tmp_path, monkeypatch):
    hm.write_tiff(tmp_path / "dem.tif", np.ones((4, 4), np.float32))
    monkeypatch.chdir(tmp_path)
    out = HeightmapInput(path="dem.tif").apply(Terrain.empty((2, 2)), _ctx())
    assert (out["elevation"] == 1).all()


def test_empty_path():
    with pytest.raises(ParameterError) as err:
        HeightmapInput().apply(Terrain.empty((4, 4)), _ctx())
    assert err.value.key == "path" and err.value.step == "dem"
    assert "\n" not in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputFileError, match="does not exist"):
        HeightmapInput(path=str(tmp_path / "no.png")).apply(Terrain.empty((4, 4)), _ctx())


def test_unknown_extension(tmp_path):
    (tmp_path / "dem.bmp").write_bytes(b"BM")
    with pytest.raises(InputFileError) as err:
        HeightmapInput(path=str(tmp_path / "dem.bmp")).apply(Terrain.empty((4, 4)), _ctx())
    assert ".png" in str(err.value) and ".tif" in str(err.value)


def test_nan_cells_refused(tmp_path):
    z = np.ones((4, 4), np.float32)
    z[2, 2] = np.nan
    hm.write_tiff(tmp_path / "dem.tif", z)
    with pytest.raises(InputFileError, match="NaN"):
        HeightmapInput(path=str(tmp_path / "dem.tif")).apply(Terrain.empty((4, 4)), _ctx())


def test_replaces_existing_elevation_without_mutation(tmp_path):
    hm.write_tiff(tmp_path / "dem.tif", np.full((3, 3), 5, np.float32))
    old = np.zeros((3, 3), np.float32)
    t = Terrain(RasterDomain((3, 3)), {"elevation": old})
    out = HeightmapInput(path=str(tmp_path / "dem.tif")).apply(t, _ctx())
    assert (out["elevation"] == 5).all() and (t["elevation"] == 0).all() and (old == 0).all()
