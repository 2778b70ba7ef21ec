"""The polygon.* stages as a recipe: order checks, determinism, invariants, presets, errors."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from landforge.core import Context, RasterDomain, Terrain
from landforge.core.errors import ParameterError, RecipeError
from landforge.polygon.map import PolygonMap
from landforge.polygon.rasterize import interpolate_points
from landforge.polygon.stages import (
    AnchorTable,
    PolygonBiomes,
    PolygonElevation,
    PolygonMesh,
    PolygonMoisture,
    PolygonRasterize,
    PolygonRivers,
    map_extent,
)
from landforge.recipe import Recipe, Step, load_preset, loads_recipe, resolve_recipe, run

SHAPE = (96, 128)
CELL = 100.0


def _recipe(cells: int = 1500, seed: int = 3, **elevation) -> Recipe:
    text = f"""
schema_version = 1
seed = {seed}
[domain]
shape = [{SHAPE[0]}, {SHAPE[1]}]
cell_size = {CELL}
[[steps]]
id = "mesh"
use = "polygon.mesh"
cells = {cells}
[[steps]]
id = "elevation"
use = "polygon.elevation"
random_anchors = 2
[[steps]]
id = "moisture"
use = "polygon.moisture"
[[steps]]
id = "biomes"
use = "polygon.biomes"
[[steps]]
id = "rivers"
use = "polygon.rivers"
threshold = 2.0e5
[[steps]]
id = "raster"
use = "polygon.rasterize"
"""
    r = loads_recipe(text)
    if elevation:
        steps = list(r.steps)
        steps[1] = Step("elevation", "polygon.elevation", {**steps[1].params, **elevation})
        r = Recipe(seed=r.seed, domain=r.domain, steps=tuple(steps))
    return r


@pytest.fixture(scope="module")
def result() -> Terrain:
    return run(resolve_recipe(_recipe()))


def test_the_pipeline_writes_every_layer_on_the_grid(result):
    want = {
        "elevation", "moisture", "temperature", "precipitation", "biome", "colour_red",
        "colour_green", "colour_blue", "river_mask", "ocean_mask", "lake_mask",
    }  # fmt: skip
    assert want <= set(result.layers)
    for name in want:
        a = result[name]
        assert a.dtype == np.float32 and a.shape == SHAPE and np.isfinite(a).all(), name
    for name in ("moisture", "river_mask", "ocean_mask", "colour_red"):
        assert result[name].min() >= 0.0 and result[name].max() <= 1.0, name


def test_same_recipe_and_seed_give_bit_identical_meshes_maps_and_layers(result):
    again = run(resolve_recipe(_recipe()))
    a, b = result.attrs["polygon"], again.attrs["polygon"]
    for name in ("points_r", "triangles_s", "halfedges_s", "vertex_t", "source_r"):
        assert np.array_equal(getattr(a.mesh, name), getattr(b.mesh, name)), name
    assert set(a.fields) == set(b.fields)
    for name in a.fields:
        assert np.array_equal(a[name], b[name]), name
    assert np.array_equal(a.rivers.downslope_t, b.rivers.downslope_t)
    for name in result.layers:
        assert np.array_equal(result[name], again[name]), name
    other = run(resolve_recipe(_recipe(seed=4)))
    assert not np.array_equal(other["elevation"], result["elevation"])


def test_every_land_vertex_drains_to_the_sea_or_a_lake_outlet(result):
    pm: PolygonMap = result.attrs["polygon"]
    rv = pm.rivers
    down = rv.downslope_t
    solid = pm.mesh.is_solid_t
    for t in np.flatnonzero(solid & (down >= 0)):
        seen = set()
        while down[t] >= 0:
            assert t not in seen, "a cycle"
            seen.add(t)
            assert rv.filled_t[down[t]] <= rv.filled_t[t]
            t = down[t]
        assert len(seen) < pm.mesh.num_triangles


def test_the_raster_equals_the_barycentric_interpolation_of_the_cells(result):
    pm: PolygonMap = result.attrs["polygon"]
    d = result.domain
    rows = np.array([0, 10, 47, 95])
    cols = np.array([0, 31, 64, 127])
    x = d.x()[cols]
    y = d.y()[rows]
    want = interpolate_points(pm.mesh, pm["elevation_r"], x, y)
    np.testing.assert_allclose(result["elevation"][rows, cols], want, rtol=1e-6, atol=1e-3)
    # and at every site (in world metres) the interpolation is the cell's own height
    sites = pm.mesh.points_r[: pm.mesh.num_solid_regions] + np.asarray(pm.mesh.origin)
    at = interpolate_points(pm.mesh, pm["elevation_r"], sites[:, 0], sites[:, 1])
    np.testing.assert_allclose(
        at, pm["elevation_r"][: pm.mesh.num_solid_regions], rtol=1e-5, atol=1e-2
    )


def test_heights_use_the_full_range_and_border_cells_are_sea(result):
    pm: PolygonMap = result.attrs["polygon"]
    ns = pm.mesh.num_solid_regions
    z = pm["elevation_r"][:ns]
    assert float(z.max()) == pytest.approx(1500.0, rel=1e-6)  # the default peak height
    assert float(z.min()) == pytest.approx(-200.0, rel=1e-6)  # the default sea depth
    assert pm["ocean_r"][:ns][pm.mesh.is_border_r[:ns]].all()
    assert (z[pm["ocean_r"][:ns]] < 0).all()


def test_anchors_at_given_positions_put_land_there():
    anchors = ({"x": 0.25, "y": 0.5}, {"x": 0.75, "y": 0.4, "weight": 0.8})
    t = run(resolve_recipe(_recipe(anchors=list(anchors), noise_amplitude=0.3)))
    pm = t.attrs["polygon"]
    (w, h), _ = map_extent(t.domain)
    land = ~(pm["ocean_r"] | pm["lake_r"])
    for a in anchors:
        p = np.array([a["x"] * w, a["y"] * h])
        r = int(np.argmin(((pm.mesh.points_r[: pm.mesh.num_solid_regions] - p) ** 2).sum(1)))
        assert land[r]


def test_a_rerun_after_an_elevation_edit_reuses_the_cached_mesh():
    from landforge.recipe import StepCache

    cache = StepCache()
    run(resolve_recipe(_recipe()), cache=cache)
    hits = cache.hits
    run(resolve_recipe(_recipe(water_level=0.5)), cache=cache)
    assert cache.hits == hits + 1  # the mesh step only


@pytest.mark.parametrize("name", ["continent", "archipelago", "island", "custom-anchors"])
def test_presets_validate_and_run_small(name):
    r = load_preset(name)
    small = Recipe(
        seed=r.seed,
        domain=type(r.domain)(shape=(64, 64), cell_size=r.domain.cell_size * 16),
        steps=tuple(
            Step(s.id, s.use, {**s.params, "cells": 2000}) if s.use == "polygon.mesh" else s
            for s in r.steps
        ),
    )
    t = run(resolve_recipe(small))
    land = 1.0 - float(t["ocean_mask"].mean())
    assert 0.05 < land < 0.95, f"{name}: land fraction {land:.2f}"
    assert t["river_mask"].max() > 0.0, f"{name} draws no river"


# ----------------------------------------------------------------------------- errors


def test_a_step_before_its_inputs_fails_at_validation():
    r = Recipe(seed=1, steps=(Step("e", "polygon.elevation", {}),))
    with pytest.raises(RecipeError, match=r"polygon_mesh.*polygon\.mesh step"):
        resolve_recipe(r)
    r = Recipe(
        seed=1,
        steps=(
            Step("m", "polygon.mesh", {}),
            Step("e", "polygon.elevation", {}),
            Step("r", "polygon.rasterize", {}),
        ),
    )
    with pytest.raises(RecipeError, match="polygon_moisture"):
        resolve_recipe(r)


def test_an_anchor_outside_the_map_is_an_error_naming_it():
    with pytest.raises(ParameterError) as e:
        PolygonElevation(anchors=(AnchorTable(), AnchorTable(x=1.2))).check_domain(
            RasterDomain(SHAPE, CELL)
        )
    assert e.value.key == "anchors[1].x" and "1.2" in str(e.value)
    with pytest.raises(RecipeError, match="anchors"):
        resolve_recipe(_recipe(anchors=[{"x": 0.5, "y": -0.1}]))


def test_a_water_level_outside_0_1_is_an_error():
    with pytest.raises(ParameterError) as e:
        PolygonElevation.from_params({"water_level": 1.5})
    assert e.value.key == "water_level"


def test_fewer_than_3_points_is_an_error():
    with pytest.raises(ParameterError) as e:
        PolygonMesh.from_params({"cells": 2})
    assert e.value.key == "cells"


def test_sigma_zero_or_below_is_an_error():
    for bad in (0.0, -1.0):
        with pytest.raises(ParameterError) as e:
            PolygonBiomes.from_params({"sigma": bad})
        assert e.value.key == "sigma"


def test_an_unreadable_anchor_mask_is_an_error_naming_the_file(tmp_path):
    bad = tmp_path / "mask.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(ParameterError, match=r"mask\.png") as e:
        PolygonElevation(anchor_mask=str(bad)).check_domain(RasterDomain(SHAPE, CELL))
    assert e.value.key == "anchor_mask"
    with pytest.raises(ParameterError, match=r"missing\.png"):
        PolygonElevation(anchor_mask=str(tmp_path / "missing.png")).check_domain(
            RasterDomain(SHAPE, CELL)
        )


def test_a_painted_mask_puts_land_under_the_paint(tmp_path):
    img = np.zeros((64, 64), np.uint8)
    img[8:40, 8:30] = 255  # near the top of the picture: the north-west of the map
    path = tmp_path / "paint.png"
    Image.fromarray(img).save(path)
    # radius 1 km: the land falls off within a few cells of the paint, past the noise
    t = run(
        resolve_recipe(
            _recipe(anchor_mask=str(path), noise_amplitude=0.2, water_level=0.5, radius=1000.0)
        )
    )
    land = t["ocean_mask"] < 0.5
    yy = (np.arange(SHAPE[0]) + 0.5) / SHAPE[0]  # rows run north
    xx = (np.arange(SHAPE[1]) + 0.5) / SHAPE[1]
    row_px = (1.0 - yy)[:, None] * 64  # the picture's row of each grid row
    paint = (row_px >= 8) & (row_px < 40) & (xx[None, :] * 64 >= 8) & (xx[None, :] * 64 < 30)
    assert (land == paint).mean() > 0.9
    assert land[paint].mean() > 0.8 and land[~paint].mean() < 0.08


def test_stages_need_a_polygon_map_when_called_directly():
    t = Terrain.empty((16, 16), 10.0)
    for stage in (PolygonElevation(), PolygonMoisture(), PolygonRivers(), PolygonRasterize()):
        with pytest.raises(RecipeError, match=r"polygon\.mesh"):
            stage.apply(t, Context.for_step(1, "s"))


def test_rivers_before_moisture_make_their_banks_wetter():
    base = _recipe()
    steps = {s.id: s for s in base.steps}
    order = ("mesh", "elevation", "rivers", "moisture", "biomes", "raster")
    dry = Step("moisture", "polygon.moisture", {"river_proximity": False, "wind": False})
    wet = Step("moisture", "polygon.moisture", {"wind": False})
    out = {}
    for name, moist in (("dry", dry), ("wet", wet)):
        r = Recipe(
            seed=base.seed,
            domain=base.domain,
            steps=tuple(moist if i == "moisture" else steps[i] for i in order),
        )
        out[name] = run(resolve_recipe(r)).attrs["polygon"]
    from landforge.polygon.rivers import river_regions

    pm = out["wet"]
    banks = river_regions(pm.mesh, pm.rivers)[: pm.mesh.num_solid_regions]
    assert banks.any()
    m_wet = out["wet"]["moisture_r"][: pm.mesh.num_solid_regions]
    m_dry = out["dry"]["moisture_r"][: pm.mesh.num_solid_regions]
    assert (m_wet >= m_dry - 1e-6).all() and m_wet[banks].mean() > m_dry[banks].mean() + 0.05


def test_filled_depressions_are_drawn_as_lakes_that_drain_through_their_outlet():
    result = run(resolve_recipe(_recipe(cells=4000)))  # enough cells for whole lakes
    pm: PolygonMap = result.attrs["polygon"]
    rv = pm.rivers
    flooded = pm["flood_lake_r"][: pm.mesh.num_solid_regions]
    land = ~(pm["ocean_r"] | pm["lake_r"])[: pm.mesh.num_solid_regions]
    assert (flooded <= land).all()
    # every vertex of a flooded cell is under a lake, and every lake has one dry outlet
    tri = pm.mesh.triangles_s
    for r in np.flatnonzero(flooded):
        assert (rv.lake_id_t[np.flatnonzero(tri == r) // 3] >= 0).all()
    assert (rv.lake_outlet >= 0).all() and (rv.lake_id_t[rv.lake_outlet] < 0).all()
    # on the grid: lake pixels where the nearest cell is a flooded cell, coded as lake
    from landforge.biomes.whittaker import BiomeCode
    from landforge.polygon.rasterize import nearest_regions

    cell = pm.mesh.source_r[nearest_regions(pm.mesh, result.domain)]
    under = pm["flood_lake_r"][cell]
    assert under.any(), "the fixture has no lake cell"
    assert (result["lake_mask"][under] == 1.0).all()
    assert (result["biome"][under] == BiomeCode.LAKE).all()


def test_the_fused_colour_map_equals_the_numpy_composition():
    """The one-pass colour kernel against the same steps in numpy (rasterize.colour_map for
    the hillshade, where/clip for the rest) on a random map."""
    from landforge.polygon import _colour_kernels as ck
    from landforge.polygon.rasterize import colour_map

    rng = np.random.default_rng(5)
    rows, cols, regions = 40, 56, 30
    lut = rng.random((rows, cols, 3)).astype(np.float32)
    cell_of = rng.integers(0, regions, (rows, cols)).astype(np.int32)
    code_r = rng.integers(0, 15, regions).astype(np.uint8)
    rgb_r = rng.random((regions, 3)).astype(np.float32)
    lake_rgb = np.array([0.2, 0.4, 0.8], np.float32)
    water = rng.random((rows, cols)) < 0.2
    elev = (rng.random((rows, cols)) * 300 - 50).astype(np.float32)
    river = np.clip(rng.random((rows, cols)) * 3 - 2, 0, 1).astype(np.float32)
    river_rgb = np.array([0.24, 0.42, 0.72], np.float32)
    out = [np.empty((rows, cols), np.float32) for _ in range(3)]
    codes = np.empty((rows, cols), np.uint8)
    ck.compose(
        lut[..., 0].copy(), lut[..., 1].copy(), lut[..., 2].copy(), cell_of, code_r, rgb_r,
        lake_rgb, water, elev, 25.0, 0.6, ck.light_vector(), river, True, river_rgb, *out, codes,
    )  # fmt: skip
    want_codes = code_r[cell_of].copy()
    want_codes[water & (want_codes != 0)] = 1
    assert np.array_equal(codes, want_codes)
    rgb = lut.copy()
    cell = np.where((want_codes == 1)[..., None], lake_rgb, rgb_r[cell_of])
    rgb = np.where(np.isin(want_codes, [0, 1, 2])[..., None], cell, rgb)
    relief = np.where(water, 0.0, np.maximum(elev, 0.0))
    rgb = colour_map(rgb, relief, cell_size=25.0, strength=0.6)
    rgb = np.clip(rgb + (river_rgb - rgb) * river[..., None], 0, 1)
    np.testing.assert_allclose(np.stack(out, -1), rgb, atol=2e-6)
