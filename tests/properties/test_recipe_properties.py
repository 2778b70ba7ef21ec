"""Hypothesis tests: recipes round-trip through TOML, and bad values are rejected by name."""

from __future__ import annotations

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from landforge.core import ParameterError, all_stages
from landforge.recipe import DomainSpec, Recipe, Step, dump_recipe, loads_recipe, validate
from tests.properties.strategies import out_of_range, valid_value

STAGES = all_stages()
# stages that make one layer from nothing (the polygon.* stages need a mesh, make none)
GENERATORS = sorted(
    sid
    for sid, cls in STAGES.items()
    if not cls().reads()
    and not cls().needed()
    and len(cls().writes()) == 1
    and sid != "input.heightmap"
)


@st.composite
def stage_params(draw, stage_id: str) -> dict:
    cls = STAGES[stage_id]
    params = {}
    for info in cls.params():
        strat = valid_value(info)
        if strat is not None and draw(st.booleans()):
            params[info.name] = draw(strat)
    try:  # keep combinations the stage's own cross-parameter check accepts
        cls.from_params(params)
    except ParameterError:
        assume(False)
    return params


@st.composite
def recipes(draw) -> Recipe:
    n = draw(st.integers(1, 4))
    steps = []
    for i in range(n):
        sid = draw(st.sampled_from(GENERATORS))
        writes = draw(st.sampled_from([None, "detail", "mask"]))
        steps.append(Step(f"s{i}", sid, draw(stage_params(sid)), writes=writes))
    rows, cols = draw(st.integers(1, 4096)), draw(st.integers(1, 4096))
    cell = draw(st.floats(0.01, 1e4, allow_nan=False))
    origin = (draw(st.floats(-1e6, 1e6)), draw(st.floats(-1e6, 1e6)))
    name = draw(st.text(max_size=20))
    return Recipe(
        seed=draw(st.integers(0, 2**63 - 1)),
        domain=DomainSpec((rows, cols), cell, origin),
        steps=tuple(steps),
        name=name,
        description=draw(st.text(max_size=40)),
    )


@settings(max_examples=150, suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(recipes())
def test_load_dump_round_trip(recipe):
    text = dump_recipe(recipe)
    assert loads_recipe(text) == recipe
    validate(recipe)  # drawn recipes are valid


@st.composite
def bad_value_cases(draw):
    cases = [
        (sid, info)
        for sid, cls in STAGES.items()
        for info in cls.params()
        if out_of_range(info) is not None
    ]
    sid, info = draw(st.sampled_from(cases))
    return sid, info.name, draw(out_of_range(info))


@settings(max_examples=300, deadline=None)
@given(bad_value_cases())
def test_bad_values_are_rejected_naming_the_key(case):
    sid, key, value = case
    recipe = Recipe(steps=(Step("first", "noise.fbm"), Step("bad_step", sid, {key: value})))
    try:
        validate(recipe)
    except ParameterError as exc:
        msg = str(exc)
        assert "step 'bad_step'" in msg and f"key '{key}'" in msg and repr(value)[:20] in msg
        assert "\n" not in msg
    else:
        raise AssertionError(f"{sid}.{key} = {value!r} was accepted")
