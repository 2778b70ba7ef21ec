from __future__ import annotations

import numpy as np
import pytest

from landforge.core import ParameterError, RecipeError, UnknownStageError
from landforge.recipe import (
    Recipe,
    StepCache,
    dump_recipe,
    list_presets,
    load_preset,
    loads_recipe,
    recipe_schema,
    resolve_recipe,
    run,
    validate,
)

SMALL = (40, 56)

TWO_LAYER = """
seed = 9
[domain]
shape = [40, 56]
cell_size = 20.0

[[steps]]
id = "base"
use = "noise.fbm"
octaves = 4

[[steps]]
id = "wet"
use = "noise.fbm"
octaves = 3
writes = "moisture"

[[steps]]
id = "soft"
use = "ops.smooth"
reads = { elevation = "moisture" }
writes = { elevation = "moisture" }
"""


def test_every_preset_validates_and_runs_small():
    presets = list_presets()
    for name in ("default", "hills", "rocky", "plateaus", "basins", "islands"):
        assert presets.get(name)
        recipe = load_preset(name).with_domain(shape=SMALL)
        t = run(recipe)
        z = t["elevation"]
        assert z.dtype == np.float32 and z.shape == SMALL and np.isfinite(z).all()


def test_default_preset_matches_the_issue():
    r = load_preset("default")
    assert r.domain.shape == (1025, 1025) and r.domain.cell_size == 10.0
    uses = [s.use for s in r.steps]
    assert "noise.fbm" in uses and "noise.ridged" in uses
    t = run(r.with_domain(shape=(129, 129)))
    z = t["elevation"]
    assert z.min() >= 0.0 - 1e-3 and z.max() <= 1500.0 + 1e-3
    assert z.max() - z.min() > 1000.0


def test_renames_route_layers():
    t = run(loads_recipe(TWO_LAYER))
    assert set(t.layers) == {"elevation", "moisture"}
    raw = run(loads_recipe(TWO_LAYER.split('[[steps]]\nid = "soft"')[0]))
    assert np.array_equal(t["elevation"], raw["elevation"])  # untouched by the smoothing
    assert t["moisture"].std() < raw["moisture"].std()  # smoothed


def test_same_recipe_same_seed_is_bit_identical_and_seed_matters():
    r = loads_recipe(TWO_LAYER)
    a, b = run(r), run(r)
    assert np.array_equal(a["elevation"], b["elevation"])
    c = run(r.with_seed(10))
    assert not np.array_equal(a["elevation"], c["elevation"])


def test_inserting_a_step_does_not_reshuffle_others():
    r = loads_recipe(TWO_LAYER)
    base = run(r)["moisture"]
    text = TWO_LAYER.replace(
        '[[steps]]\nid = "wet"',
        '[[steps]]\nid = "extra"\nuse = "noise.perlin"\nwrites = "detail"\n\n[[steps]]\nid = "wet"',
    )
    assert np.array_equal(run(loads_recipe(text))["moisture"], base)


def test_cache_reruns_only_edited_step_and_after():
    r = loads_recipe(TWO_LAYER)
    cache = StepCache()
    first = run(r, cache=cache)
    assert (cache.hits, cache.misses) == (0, 3)
    edited = r.with_overrides(["wet.octaves=5"])
    second = run(edited, cache=cache)
    assert (cache.hits, cache.misses) == (1, 5)  # base reused, wet and soft rerun
    assert np.array_equal(first["elevation"], second["elevation"])
    assert not np.array_equal(first["moisture"], second["moisture"])
    assert np.array_equal(run(edited)["moisture"], second["moisture"])  # cache changes nothing


def test_layer_read_before_written_is_reported_with_step():
    r = loads_recipe(
        TWO_LAYER.replace(
            'reads = { elevation = "moisture" }', 'reads = { elevation = "sediment" }'
        )
    )
    with pytest.raises(
        RecipeError, match=r"step 'soft' key 'sediment': reads layer 'sediment' but no earlier"
    ):
        validate(r)


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        (
            "[[steps]]\nid='a'\nuse='noise.fmb'\n",
            r"step 'a' key 'use': unknown stage 'noise.fmb'; did you mean noise.fbm",
        ),
        (
            "[[steps]]\nid='a'\nuse='noise.fbm'\noctavez=3\n",
            r"step 'a' key 'octavez': unknown parameter .* did you mean octaves",
        ),
        (
            "[[steps]]\nid='a'\nuse='noise.fbm'\noctaves=99\n",
            r"step 'a' key 'octaves': value 99 is not allowed; expected int with 1 <= x <= 16",
        ),
        (
            "[[steps]]\nid='a'\nuse='noise.fbm'\noctaves='many'\n",
            r"step 'a' key 'octaves': value 'many'",
        ),
        (
            "[[steps]]\nid='a'\nuse='noise.fbm'\nbasis='plaid'\n",
            r"step 'a' key 'basis': value 'plaid' is not allowed; expected one of perlin",
        ),
        ("seed = -3\n[[steps]]\nid='a'\nuse='noise.fbm'\n", r"key 'seed': value -3"),
        ("sed = 3\n", r"key 'sed': unknown key"),
        ("[domain]\nshape=[0, 4]\n[[steps]]\nid='a'\nuse='noise.fbm'\n", r"key 'domain.shape'"),
        ("[domain]\ncell_size=-1\n[[steps]]\nid='a'\nuse='noise.fbm'\n", r"key 'domain.cell_size'"),
        ("[[steps]]\nid='a'\nuse='noise.fbm'\n[[steps]]\nid='a'\nuse='noise.fbm'\n", r"used twice"),
        ("seed = 1\n[[steps\n", r"malformed TOML"),
        ("seed = 1\n", r"no steps"),
        ("schema_version = 7\n[[steps]]\nid='a'\nuse='noise.fbm'\n", r"schema_version"),
        (
            "[[steps]]\nid='a'\nuse='noise.fbm'\nwrites={ridges='x'}\n",
            r"step 'a' key 'writes': noise.fbm does not write layer 'ridges'",
        ),
    ],
)
def test_bad_recipes_are_rejected_in_one_line(text, pattern):
    with pytest.raises(RecipeError, match=pattern) as info:
        validate(loads_recipe(text))
    assert "\n" not in str(info.value)


def test_overrides_go_through_validation():
    r = load_preset("default")
    step = r.steps[0].id
    with pytest.raises(ParameterError, match=f"step '{step}'"):
        validate(r.with_overrides([f"{step}.octaves=0"]))
    with pytest.raises(RecipeError, match="no step with id 'nope'"):
        r.with_overrides(["nope.octaves=3"])
    with pytest.raises(RecipeError, match=r"expected step_id\.param=value"):
        r.with_overrides(["octaves"])


def test_unknown_preset_lists_presets():
    with pytest.raises(RecipeError, match="unknown preset 'defualt'; did you mean default"):
        load_preset("defualt")


def test_unknown_stage_error_type():
    with pytest.raises(UnknownStageError):
        validate(loads_recipe("[[steps]]\nid='a'\nuse='nope.nope'\n"))


def test_resolved_recipe_fills_defaults_and_reproduces():
    r = load_preset("default").with_domain(shape=(33, 47))
    full = resolve_recipe(r)
    for step, orig in zip(full.steps, r.steps, strict=True):
        assert set(orig.params) <= set(step.params)
    assert loads_recipe(dump_recipe(full)) == full
    assert np.array_equal(run(full)["elevation"], run(r)["elevation"])


def test_timings_are_recorded_in_provenance():
    t = run(load_preset("default").with_domain(shape=(32, 32)), timings=True)
    timings = t.attrs["timings"]
    assert len(timings) == len(load_preset("default").steps)
    assert all(x["seconds"] >= 0 and x["peak_bytes"] >= 0 for x in timings)
    assert any(line.startswith("timing ") for line in t.history)


def test_recipe_schema_covers_every_stage():
    import jsonschema

    from landforge.core import stage_ids

    schema = recipe_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    for sid in stage_ids():
        assert sid.replace(".", "__") in schema["$defs"]
    data = __import__("tomllib").loads(dump_recipe(resolve_recipe(load_preset("default"))))
    jsonschema.validate(data, schema)
    data["steps"][0]["octaves"] = 1000
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, schema)


def test_recipe_object_is_plain_data():
    r = Recipe()
    assert r.steps == () and r.seed == 0
