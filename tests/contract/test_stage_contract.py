"""Contract tests run over every registered stage.

Each stage must construct from its defaults, round-trip its parameters through
TOML and JSON Schema, run on a 64x64 domain, write exactly its declared layers as
float32, never mutate its input, be deterministic for a fixed seed, and (for
coordinate-based generators) give the same values on a window of a larger domain
as on that window generated alone.
"""

from __future__ import annotations

import jsonschema
import numpy as np
import pytest

from landforge.core import Context, RasterDomain, Terrain, all_stages
from landforge.recipe import Recipe, Step, dump_recipe, loads_recipe

STAGES = all_stages()
SHAPE = (64, 64)
CELL = 25.0


def _needs(stage_id: str, tmp_path) -> dict:
    """Parameters a stage cannot run without (an input file)."""
    if stage_id == "input.heightmap":
        path = tmp_path / "dem.npy"
        yy, xx = np.mgrid[0:40, 0:50]
        np.save(path, (np.sin(xx / 7.0) * np.cos(yy / 5.0) * 100 + 200).astype(np.float32))
        return {"path": str(path)}
    return {}


SYNTHETIC = {"elevation", "detail", "mask", "moisture", "hardness", "sediment", "bedrock"}


def _synthetic(name: str, domain: RasterDomain) -> np.ndarray:
    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[0 : domain.rows, 0 : domain.cols]
    base = np.sin(xx / 9.0) + np.cos(yy / 13.0) + 0.1 * rng.standard_normal(domain.shape)
    if name in ("mask", "moisture", "hardness") or name.endswith("_mask"):
        arr = (base - base.min()) / (base.max() - base.min())
    else:
        arr = 300.0 + 200.0 * base
    return arr.astype(np.float32)


def _provider(name: str, exclude: str):
    """A registered stage that writes ``name`` from elevation alone (e.g. hydrology.flow)."""
    for sid, cls in STAGES.items():
        if sid == exclude:
            continue
        stage = cls()
        if name in stage.writes() and set(stage.reads()) <= {"elevation"}:
            return stage
    raise LookupError(f"no stage writes layer '{name}' from elevation")


def _maker(product: str):
    """The first registered stage (by id) that makes ``product``."""
    for sid in sorted(STAGES):
        if product in STAGES[sid].provides:
            return STAGES[sid]()
    raise LookupError(f"no stage makes '{product}'")


def _with_products(terrain: Terrain, needed: tuple[str, ...], made: set[str]) -> Terrain:
    """``terrain`` after running, in order, the makers of every product in ``needed``."""
    for product in needed:
        if product in made:
            continue
        maker = _maker(product)
        terrain = _with_products(terrain, maker.needed(), made)
        terrain = maker.apply(terrain, Context.for_step(5, "maker"))
        made.update(maker.provided())
    return terrain


def _inputs(stage, domain: RasterDomain) -> Terrain:
    """A terrain holding every layer the stage reads: synthetic surfaces and masks, and
    derived layers (flow directions, ...) made by the stage that writes them; and the
    products (a polygon map, ...) of the stages it needs, made by running them."""
    terrain = Terrain(domain, {"elevation": _synthetic("elevation", domain)})
    base = _with_products(Terrain(domain), stage.needed(), set())
    layers = {}
    for use in stage.layer_uses():
        if not use.reads:
            continue
        if use.name in SYNTHETIC:
            layers[use.name] = _synthetic(use.name, domain)
        else:
            made = _provider(use.name, stage.id).apply(terrain, Context.for_step(3, "provider"))
            layers[use.name] = made[use.name]
    return Terrain(domain, layers, base.attrs)


@pytest.fixture(params=sorted(STAGES), ids=sorted(STAGES))
def stage_case(request, tmp_path):
    cls = STAGES[request.param]
    return cls, cls.from_params(_needs(request.param, tmp_path))


def test_constructs_from_defaults(stage_case):
    cls, _ = stage_case
    stage = cls()
    assert cls.from_params({}) == stage
    assert cls.doc_line(), f"{cls.id} needs a docstring"
    for p in cls.params():
        assert p.param.doc, f"{cls.id}.{p.name} needs a doc line"


def test_params_round_trip_toml_and_json_schema(stage_case):
    cls, stage = stage_case
    params = stage.to_params()
    recipe = Recipe(seed=1, steps=(Step("s", cls.id, params),))
    back = loads_recipe(dump_recipe(recipe))
    assert back == recipe
    assert cls.from_params(back.steps[0].params) == stage
    jsonschema.validate(params, cls.json_schema())
    # every parameter appears in the schema with its description
    props = cls.json_schema()["properties"]
    assert set(props) == {p.name for p in cls.params()}


def test_runs_and_writes_exactly_declared_layers(stage_case):
    cls, stage = stage_case
    domain = RasterDomain(SHAPE, CELL)
    terrain = _inputs(stage, domain)
    before = {k: v.copy() for k, v in terrain.layers.items()}
    out = stage.apply(terrain, Context.for_step(7, "s"))
    declared = set(stage.writes())
    assert declared or stage.provided(), f"{cls.id} declares no written layer and no product"
    if stage.provided():  # a product lives in the attributes: something there is new
        assert dict(out.attrs) != dict(terrain.attrs), f"{cls.id} made none of its products"
    for name in declared:
        assert name in out, f"{cls.id} did not write '{name}'"
        arr = out[name]
        assert arr.dtype == np.float32 and arr.shape == SHAPE
        assert np.isfinite(arr).all(), f"{cls.id} wrote non-finite values to '{name}'"
    for name, arr in out.layers.items():
        if name not in declared:
            assert name in terrain.layers and arr is terrain.layers[name], (
                f"{cls.id} changed undeclared layer '{name}'"
            )
    for name, arr in terrain.layers.items():  # the input is untouched
        np.testing.assert_array_equal(arr, before[name])


def test_is_deterministic(stage_case):
    cls, stage = stage_case
    domain = RasterDomain(SHAPE, CELL)
    terrain = _inputs(stage, domain)
    a = stage.apply(terrain, Context.for_step(11, "s"))
    b = stage.apply(terrain, Context.for_step(11, "s"))
    for name in stage.writes():
        assert np.array_equal(a[name], b[name]), f"{cls.id} is not deterministic"
    for key, value in a.attrs.items():  # products (a polygon map, ...) compare by repr
        assert repr(value) == repr(b.attrs[key]), f"{cls.id} is not deterministic in {key}"


def test_window_equals_window_generated_alone(stage_case):
    cls, stage = stage_case
    if not cls.coordinate_based:
        pytest.skip("not a coordinate-based generator")
    big = RasterDomain((96, 128), CELL, (-1000.0, 500.0))
    win = big.window(17, 33, 40, 50)
    a = stage.apply(_inputs(stage, big), Context.for_step(5, "s"))
    b = stage.apply(_inputs(stage, win), Context.for_step(5, "s"))
    for name in stage.writes():
        np.testing.assert_array_equal(a[name][17:57, 33:83], b[name])
