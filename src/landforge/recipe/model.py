"""The recipe data model: a seed, a domain and an ordered list of steps.

A :class:`Recipe` is plain data, exactly what its TOML says; it is checked by
:func:`landforge.recipe.validate.validate` and executed by :func:`landforge.recipe.run.run`.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from landforge.core.errors import RecipeError
from landforge.core.terrain import RasterDomain

__all__ = ["SCHEMA_VERSION", "DomainSpec", "Recipe", "Step", "parse_override"]

SCHEMA_VERSION = 1
RESERVED_STEP_KEYS = ("id", "use", "reads", "writes")


@dataclass(frozen=True)
class DomainSpec:
    """The ``[domain]`` table: grid shape, cell size in metres and world origin.

    Examples
    --------
    >>> DomainSpec((256, 512), 10.0).to_domain().extent
    (5120.0, 2560.0)
    """

    shape: tuple[int, int] = (1025, 1025)
    cell_size: float = 10.0
    origin: tuple[float, float] = (0.0, 0.0)

    def to_domain(self) -> RasterDomain:
        """The :class:`RasterDomain` this spec describes."""
        return RasterDomain(self.shape, self.cell_size, self.origin)


@dataclass(frozen=True)
class Step:
    """One ``[[steps]]`` entry.

    Parameters
    ----------
    id : str
        Unique within the recipe; seeds the step's RNG and names it in errors and ``--set``.
    use : str
        A registered stage id such as ``"noise.fbm"``.
    params : mapping
        Parameter values as written (missing ones take the stage's defaults).
    reads, writes : str or mapping, optional
        Layer renames: ``{stage_layer = "recipe_layer"}``, or a plain name when the
        stage reads (writes) exactly one layer.
    """

    id: str
    use: str
    params: Mapping[str, Any] = field(default_factory=dict)
    reads: str | Mapping[str, str] | None = None
    writes: str | Mapping[str, str] | None = None

    def to_table(self) -> dict[str, Any]:
        """The TOML table of this step."""
        table: dict[str, Any] = {"id": self.id, "use": self.use}
        for name in ("reads", "writes"):
            value = getattr(self, name)
            if value is not None:
                table[name] = value if isinstance(value, str) else dict(value)
        table.update(self.params)
        return table

    def with_param(self, key: str, value: Any) -> Step:
        """A copy with one parameter set."""
        params = dict(self.params)
        params[key] = value
        return replace(self, params=params)


@dataclass(frozen=True)
class Recipe:
    """A complete, reproducible description of a terrain.

    Examples
    --------
    >>> r = Recipe(seed=7, steps=(Step("base", "noise.fbm", {"octaves": 6}),))
    >>> r.with_domain(shape=(64, 64)).domain.shape
    (64, 64)
    >>> r.with_overrides(["base.octaves=4"]).step("base").params["octaves"]
    4
    """

    seed: int = 0
    domain: DomainSpec = field(default_factory=DomainSpec)
    steps: tuple[Step, ...] = ()
    name: str = ""
    description: str = ""
    schema_version: int = SCHEMA_VERSION

    def step(self, step_id: str) -> Step:
        """The step with id ``step_id``; RecipeError listing the ids if there is none."""
        for s in self.steps:
            if s.id == step_id:
                return s
        ids = ", ".join(s.id for s in self.steps) or "none"
        raise RecipeError(f"no step with id '{step_id}' (steps: {ids})", key=step_id)

    def with_seed(self, seed: int) -> Recipe:
        """A copy with another root seed."""
        return replace(self, seed=seed)

    def with_domain(
        self,
        *,
        shape: tuple[int, int] | None = None,
        cell_size: float | None = None,
        origin: tuple[float, float] | None = None,
    ) -> Recipe:
        """A copy with some domain fields replaced."""
        d = self.domain
        return replace(
            self,
            domain=DomainSpec(
                tuple(shape) if shape is not None else d.shape,  # type: ignore[arg-type]
                cell_size if cell_size is not None else d.cell_size,
                tuple(origin) if origin is not None else d.origin,  # type: ignore[arg-type]
            ),
        )

    def with_step(self, step: Step) -> Recipe:
        """A copy with the step of the same id replaced."""
        self.step(step.id)
        return replace(self, steps=tuple(step if s.id == step.id else s for s in self.steps))

    def with_overrides(self, overrides: Iterable[str]) -> Recipe:
        """Apply ``step_id.param=value`` overrides (values parsed as TOML, else as text).

        Validation happens later, with the rest of the recipe, so an override is held
        to the same bounds as the file.
        """
        recipe = self
        for text in overrides:
            step_id, key, value = parse_override(text)
            recipe = recipe.with_step(recipe.step(step_id).with_param(key, value))
        return recipe


def parse_override(text: str) -> tuple[str, str, Any]:
    """Split ``"step_id.param=value"``; the value is parsed as a TOML value if it can be.

    Examples
    --------
    >>> parse_override("base.octaves=6")
    ('base', 'octaves', 6)
    >>> parse_override("base.basis=simplex")
    ('base', 'basis', 'simplex')
    """
    lhs, sep, rhs = text.partition("=")
    step_id, dot, key = lhs.strip().partition(".")
    if not sep or not dot or not step_id or not key:
        raise RecipeError(f"bad override {text!r}; expected step_id.param=value", key="--set")
    rhs = rhs.strip()
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs
    return step_id, key.strip(), value
