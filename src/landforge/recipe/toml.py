"""TOML load and dump of recipes.

The structure (keys, their types) is checked here; stage parameters are checked
against each stage's declaration by :mod:`landforge.recipe.validate`.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

import tomli_w

from landforge.core.errors import InputFileError, RecipeError
from landforge.core.rng import MAX_SEED
from landforge.recipe.model import RESERVED_STEP_KEYS, SCHEMA_VERSION, DomainSpec, Recipe, Step

__all__ = ["dump_recipe", "load_recipe", "loads_recipe", "save_recipe"]

_TOP_KEYS = ("schema_version", "name", "description", "seed", "domain", "steps")
_DOMAIN_KEYS = ("shape", "cell_size", "origin")
MAX_SIDE = 65536


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _unknown(key: str, allowed: tuple[str, ...], where: str) -> RecipeError:
    return RecipeError(f"unknown key in {where} (allowed: {', '.join(allowed)})", key=key)


def _domain(table: Any) -> DomainSpec:
    if not isinstance(table, dict):
        raise RecipeError("[domain] must be a table", key="domain")
    for k in table:
        if k not in _DOMAIN_KEYS:
            raise _unknown(k, _DOMAIN_KEYS, "[domain]")
    d = DomainSpec()
    shape = table.get("shape", list(d.shape))
    if (
        not isinstance(shape, list)
        or len(shape) != 2
        or not all(_is_int(v) and 1 <= v <= MAX_SIDE for v in shape)
    ):
        raise RecipeError(
            f"value {shape!r} is not allowed; expected [rows, cols] of integers 1..{MAX_SIDE}",
            key="domain.shape",
        )
    cell = table.get("cell_size", d.cell_size)
    if not _is_num(cell) or not (0 < cell < 1e7) or cell != cell:
        raise RecipeError(
            f"value {cell!r} is not allowed; expected a number of metres with 0 < x < 1e7",
            key="domain.cell_size",
        )
    origin = table.get("origin", list(d.origin))
    if not isinstance(origin, list) or len(origin) != 2 or not all(_is_num(v) for v in origin):
        raise RecipeError(
            f"value {origin!r} is not allowed; expected [x, y] in metres", key="domain.origin"
        )
    return DomainSpec((shape[0], shape[1]), cell, (origin[0], origin[1]))


def _rename(value: Any, step_id: str, key: str) -> str | dict[str, str] | None:
    if value is None:
        return None
    if isinstance(value, str):
        return value
    if isinstance(value, dict) and all(
        isinstance(k, str) and isinstance(v, str) for k, v in value.items()
    ):
        return dict(value)
    raise RecipeError(
        f"value {value!r} is not allowed; expected a layer name or a table "
        '{stage_layer = "layer"}',
        step=step_id,
        key=key,
    )


def _step(table: Any, index: int) -> Step:
    if not isinstance(table, dict):
        raise RecipeError(f"steps[{index}] must be a table", key="steps")
    step_id = table.get("id")
    if not isinstance(step_id, str) or not step_id:
        raise RecipeError(
            f"steps[{index}] needs an 'id' (a non-empty string), got {step_id!r}", key="id"
        )
    use = table.get("use")
    if not isinstance(use, str) or not use:
        raise RecipeError(
            f"value {use!r} is not allowed; expected a stage id such as 'noise.fbm'",
            step=step_id,
            key="use",
        )
    params = {k: v for k, v in table.items() if k not in RESERVED_STEP_KEYS}
    return Step(
        step_id,
        use,
        params,
        _rename(table.get("reads"), step_id, "reads"),
        _rename(table.get("writes"), step_id, "writes"),
    )


def recipe_from_dict(data: dict[str, Any]) -> Recipe:
    """Build a :class:`Recipe` from parsed TOML, checking its structure."""
    for k in data:
        if k not in _TOP_KEYS:
            raise _unknown(k, _TOP_KEYS, "the recipe")
    version = data.get("schema_version", SCHEMA_VERSION)
    if version != SCHEMA_VERSION:
        raise RecipeError(
            f"value {version!r} is not allowed; this landforge reads schema_version "
            f"{SCHEMA_VERSION}",
            key="schema_version",
        )
    seed = data.get("seed", 0)
    if not _is_int(seed) or not 0 <= seed <= MAX_SEED:
        raise RecipeError(
            f"value {seed!r} is not allowed; expected an integer 0..{MAX_SEED}", key="seed"
        )
    for k in ("name", "description"):
        if not isinstance(data.get(k, ""), str):
            raise RecipeError(f"value {data[k]!r} is not allowed; expected a string", key=k)
    steps = data.get("steps", [])
    if not isinstance(steps, list):
        raise RecipeError("'steps' must be an array of tables ([[steps]])", key="steps")
    return Recipe(
        seed=seed,
        domain=_domain(data.get("domain", {})),
        steps=tuple(_step(t, i) for i, t in enumerate(steps)),
        name=data.get("name", ""),
        description=data.get("description", ""),
        schema_version=version,
    )


def loads_recipe(text: str) -> Recipe:
    """Parse recipe TOML text.

    Raises
    ------
    RecipeError
        For malformed TOML (with its line and column) or a malformed structure.

    Examples
    --------
    >>> r = loads_recipe('seed = 3\\n[[steps]]\\nid = "a"\\nuse = "noise.fbm"\\noctaves = 5\\n')
    >>> r.steps[0].params
    {'octaves': 5}
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RecipeError(f"malformed TOML: {exc}") from None
    return recipe_from_dict(data)


def load_recipe(path: str | os.PathLike[str]) -> Recipe:
    """Read a recipe file; errors name the file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputFileError(f"recipe file '{p}' does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"cannot read recipe file '{p}': {exc}") from None
    try:
        return loads_recipe(text)
    except RecipeError as exc:
        raise type(exc)(f"{p}: {exc.detail}", step=exc.step, key=exc.key) from None


def recipe_to_dict(recipe: Recipe) -> dict[str, Any]:
    """The plain-data form of a recipe, as written to TOML."""
    data: dict[str, Any] = {"schema_version": recipe.schema_version}
    if recipe.name:
        data["name"] = recipe.name
    if recipe.description:
        data["description"] = recipe.description
    data["seed"] = recipe.seed
    d = recipe.domain
    data["domain"] = {"shape": list(d.shape), "cell_size": d.cell_size, "origin": list(d.origin)}
    data["steps"] = [s.to_table() for s in recipe.steps]
    return data


def _value(v: Any) -> str:
    """One TOML value on one line (tomli_w formats scalars; lists and tables stay inline)."""
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    return tomli_w.dumps({"v": v})[4:].rstrip("\n")


def _key(k: str) -> str:
    return tomli_w.dumps({k: 0})[:-5]


def dump_recipe(recipe: Recipe) -> str:
    """Recipe TOML text, laid out as a person would write it.

    ``loads_recipe(dump_recipe(r)) == r`` for every valid recipe.

    Examples
    --------
    >>> from landforge.recipe.model import Recipe, Step
    >>> print(dump_recipe(Recipe(seed=1, steps=(Step("a", "noise.fbm", {"octaves": 4}),))))
    ... # doctest: +NORMALIZE_WHITESPACE
    schema_version = 1
    seed = 1
    <BLANKLINE>
    [domain]
    shape = [1025, 1025]
    cell_size = 10.0
    origin = [0.0, 0.0]
    <BLANKLINE>
    [[steps]]
    id = "a"
    use = "noise.fbm"
    octaves = 4
    """
    data = recipe_to_dict(recipe)
    lines = [f"{_key(k)} = {_value(v)}" for k, v in data.items() if k not in ("domain", "steps")]
    lines += ["", "[domain]"] + [f"{_key(k)} = {_value(v)}" for k, v in data["domain"].items()]
    for table in data["steps"]:
        lines += ["", "[[steps]]"] + [f"{_key(k)} = {_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def save_recipe(recipe: Recipe, path: str | os.PathLike[str]) -> Path:
    """Write recipe TOML atomically (temporary name, then rename)."""
    p = Path(path)
    tmp = p.with_name(f".{p.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(dump_recipe(recipe), encoding="utf-8")
        os.replace(tmp, p)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise InputFileError(f"cannot write recipe file '{p}': {exc.strerror or exc}") from None
    return p
