"""Validation of a whole recipe before any compute.

Checks stage ids, every parameter (type and bounds), layer renames, and that every
layer a step reads was written by an earlier step. Errors name the step id, the
key, the value and what is allowed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from landforge.core.errors import ParameterError, RecipeError
from landforge.core.layers import check_layer_name
from landforge.core.registry import all_stages, get_stage
from landforge.core.stage import Stage
from landforge.recipe.model import Recipe, Step

__all__ = ["ResolvedStep", "resolve_recipe", "validate"]

_STEP_ID = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")


@dataclass(frozen=True)
class ResolvedStep:
    """A validated step: its stage instance and layer renames resolved to mappings."""

    step: Step
    stage: Stage
    reads: dict[str, str]
    writes: dict[str, str]

    def actual_reads(self) -> list[str]:
        """Recipe-level names of the required layers this step reads."""
        return [self.reads.get(n, n) for n in self.stage.reads()]

    def actual_writes(self) -> list[str]:
        """Recipe-level names of the layers this step writes."""
        return [self.writes.get(n, n) for n in self.stage.writes()]


def _resolve_renames(
    step: Step, stage: Stage, which: str, names: tuple[str, ...]
) -> dict[str, str]:
    given = getattr(step, which)
    if given is None:
        return {}
    if isinstance(given, str):
        if len(names) != 1:
            raise RecipeError(
                f"a plain layer name needs a stage that {which[:-1]}s exactly one layer; "
                f"{stage.id} {which[:-1]}s {', '.join(names) or 'none'}: use a table "
                f'{{{(names or ("layer",))[0]} = "{given}"}}',
                step=step.id,
                key=which,
            )
        mapping = {names[0]: given}
    else:
        mapping = dict(given)
    for src, dst in mapping.items():
        if src not in names:
            raise RecipeError(
                f"{stage.id} does not {which[:-1]} layer '{src}' "
                f"(it {which[:-1]}s: {', '.join(names) or 'none'})",
                step=step.id,
                key=which,
            )
        try:
            check_layer_name(dst)
        except ValueError as exc:
            raise RecipeError(str(exc), step=step.id, key=which) from None
    return mapping


def _makers(product: str) -> str:
    """The stages that make ``product``, as words (``"a polygon.mesh step"``)."""
    ids = sorted(sid for sid, cls in all_stages().items() if product in cls.provides)
    if not ids:
        return "a step"
    return "a " + " or ".join(f"{sid} step" for sid in ids)


def validate(recipe: Recipe, *, initial_layers: tuple[str, ...] = ()) -> list[ResolvedStep]:
    """Check a recipe completely and return its resolved steps.

    Parameters
    ----------
    recipe : Recipe
        The recipe to check.
    initial_layers : tuple of str
        Layers present before the first step (none for a plain recipe).

    Raises
    ------
    RecipeError
        At the first problem, naming the step, the key, the value and what is allowed.

    Examples
    --------
    >>> from landforge.recipe.model import Recipe, Step
    >>> r = Recipe(steps=(Step("smooth", "ops.smooth"),))
    >>> try:
    ...     validate(r)
    ... except RecipeError as e:
    ...     print(e)  # doctest: +ELLIPSIS
    step 'smooth' key 'elevation': reads layer 'elevation' but no earlier step writes it...
    """
    if not recipe.steps:
        raise RecipeError("the recipe has no steps; add at least one [[steps]] table", key="steps")
    domain = recipe.domain.to_domain()
    seen: set[str] = set()
    available = set(initial_layers)
    products: set[str] = set()
    out = []
    for step in recipe.steps:
        if not _STEP_ID.match(step.id):
            raise RecipeError(
                f"step id {step.id!r} is not allowed; expected letters, digits, '_' or '-'",
                key="id",
            )
        if step.id in seen:
            raise RecipeError(f"step id '{step.id}' is used twice; ids must be unique", key="id")
        seen.add(step.id)
        try:
            cls = get_stage(step.use)
        except RecipeError as exc:
            raise type(exc)(exc.detail, step=step.id, key="use") from None
        stage = cls.from_params(step.params, step=step.id)
        try:
            stage.check_domain(domain)
        except ParameterError as exc:
            raise ParameterError(exc.detail, step=step.id, key=exc.key) from None
        uses = stage.layer_uses()
        read_names = tuple(u.name for u in uses if u.reads)
        write_names = tuple(u.name for u in uses if u.writes)
        resolved = ResolvedStep(
            step,
            stage,
            _resolve_renames(step, stage, "reads", read_names),
            _resolve_renames(step, stage, "writes", write_names),
        )
        for name in resolved.actual_reads():
            if name not in available:
                have = ", ".join(sorted(available)) or "none yet"
                raise RecipeError(
                    f"reads layer '{name}' but no earlier step writes it (layers: {have})",
                    step=step.id,
                    key=name,
                )
        for name in stage.needed():
            if name not in products:
                raise RecipeError(
                    f"needs '{name}', which {_makers(name)} makes, but no earlier step "
                    f"makes it; add one before this step",
                    step=step.id,
                    key="use",
                )
        products.update(stage.provided())
        available.update(resolved.actual_writes())
        out.append(resolved)
    return out


def resolve_recipe(recipe: Recipe) -> Recipe:
    """The same recipe with every parameter written out (defaults filled in).

    A resolved recipe reproduces its terrain even if a later landforge changes a
    default; ``landforge generate`` saves one beside every output.
    """
    from dataclasses import replace

    steps = tuple(replace(rs.step, params=rs.stage.to_params()) for rs in validate(recipe))
    return replace(recipe, steps=steps)
