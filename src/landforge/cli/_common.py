"""Options and helpers shared by several commands."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import click
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from landforge.core.errors import RecipeError
from landforge.recipe import Recipe, load_preset, load_recipe

__all__ = ["StepProgress", "build_recipe", "parse_size", "quiet_option", "stderr"]

stderr = Console(stderr=True)
quiet_option = click.option("-q", "--quiet", is_flag=True, help="No progress bar or summary.")


def recipe_overrides(command: Any) -> Any:
    """The ``--size``, ``--cell-size`` and ``--set`` options of the commands that run a
    recipe (``generate``, ``batch``), passed on as ``size``, ``cell_size`` and
    ``overrides``."""
    for option in reversed(
        (
            click.option("--size", help="Grid size ROWS or ROWSxCOLS, overriding the recipe's."),
            click.option(
                "--cell-size", type=float, help="Cell size in metres, overriding the recipe's."
            ),
            click.option(
                "--set",
                "overrides",
                multiple=True,
                metavar="ID.PARAM=VALUE",
                help="Override one step parameter; repeatable. Values are TOML.",
            ),
        )
    ):
        command = option(command)
    return command


def parse_size(text: str) -> tuple[int, int]:
    """``"1024"`` or ``"512x1024"`` (rows x cols) to a shape tuple."""
    parts = text.lower().replace("×", "x").split("x")
    try:
        values = [int(p) for p in parts]
    except ValueError:
        values = []
    if len(values) == 1:
        values = values * 2
    if len(values) != 2 or min(values) < 1 or max(values) > 65536:
        raise RecipeError(
            f"value {text!r} is not allowed; expected ROWS or ROWSxCOLS with integers 1..65536",
            key="--size",
        )
    return values[0], values[1]


def build_recipe(
    recipe_path: str | None,
    preset: str | None,
    *,
    seed: int | None = None,
    size: str | None = None,
    cell_size: float | None = None,
    overrides: tuple[str, ...] = (),
) -> Recipe:
    """The recipe a command works on: a file or a preset, with command-line overrides."""
    if recipe_path and preset:
        raise click.UsageError("give a RECIPE file or --preset, not both")
    recipe = load_recipe(recipe_path) if recipe_path else load_preset(preset or "default")
    if seed is not None:
        if seed < 0 or seed > 2**63 - 1:
            raise RecipeError(f"value {seed} is not allowed; expected 0..{2**63 - 1}", key="--seed")
        recipe = recipe.with_seed(seed)
    if size is not None:
        recipe = recipe.with_domain(shape=parse_size(size))
    if cell_size is not None:
        if not (0 < cell_size < 1e7):
            raise RecipeError(
                f"value {cell_size} is not allowed; expected metres with 0 < x < 1e7",
                key="--cell-size",
            )
        recipe = recipe.with_domain(cell_size=cell_size)
    return recipe.with_overrides(overrides)


class StepProgress:
    """A rich progress bar over a recipe's steps that appears only after one second."""

    def __init__(self, enabled: bool, delay: float = 1.0) -> None:
        self.enabled = enabled
        self.delay = delay
        self.t0 = time.perf_counter()
        self._progress: Progress | None = None
        self._task: Any = None

    def __call__(self, step_id: str, index: int, n: int, fraction: float) -> None:
        if not self.enabled:
            return
        if self._progress is None:
            if time.perf_counter() - self.t0 < self.delay:
                return
            self._progress = Progress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                TextColumn("{task.percentage:>3.0f}%"),
                TimeElapsedColumn(),
                console=stderr,
                transient=True,
            )
            self._progress.start()
            self._task = self._progress.add_task("", total=n)
        self._progress.update(
            self._task, completed=index + min(max(fraction, 0.0), 1.0), description=step_id
        )

    @contextmanager
    def running(self) -> Iterator[StepProgress]:
        """Context in which the bar may show; it is removed on exit."""
        try:
            yield self
        finally:
            if self._progress is not None:
                self._progress.stop()
