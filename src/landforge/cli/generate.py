"""``landforge generate``: run a recipe or preset and write heightmaps and the recipe used."""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

import click
from rich.table import Table

from landforge.cli._common import (
    StepProgress,
    build_recipe,
    quiet_option,
    recipe_overrides,
    stderr,
)
from landforge.core.errors import InputFileError, ParameterError
from landforge.recipe import dump_recipe, resolve_recipe, run

DEFAULT_FORMATS = "png16,r16,npz,preview"


def _parse_formats(text: str) -> list[str]:
    from landforge.io import FORMATS

    names = [f.strip() for f in text.split(",") if f.strip()]
    for name in names:
        if name not in FORMATS:
            raise ParameterError(
                f"unknown format '{name}' (formats: {', '.join(FORMATS)})", key="--format"
            )
    if not names:
        raise ParameterError(f"no format given (formats: {', '.join(FORMATS)})", key="--format")
    return list(dict.fromkeys(names))


def _prepare_output(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise InputFileError(f"output folder '{folder}' exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".landforge-probe-"):
            pass
    except OSError as exc:
        raise InputFileError(
            f"output folder '{folder}' is not writable: {exc.strerror or exc}"
        ) from None


def _timings_table(timings: list[dict[str, object]]) -> Table:
    table = Table(title="step timings", title_justify="left")
    for col, justify in (
        ("step", "left"),
        ("stage", "left"),
        ("seconds", "right"),
        ("peak MiB", "right"),
        ("", "left"),
    ):
        table.add_column(col, justify=justify)  # type: ignore[arg-type]
    total = 0.0
    for t in timings:
        total += float(t["seconds"])  # type: ignore[arg-type]
        table.add_row(
            str(t["step"]),
            str(t["stage"]),
            f"{t['seconds']:.3f}",
            f"{int(t['peak_bytes']) / 2**20:.1f}",  # type: ignore[call-overload]
            "cached" if t["cached"] else "",
        )
    table.add_row("total", "", f"{total:.3f}", "", "")
    return table


@click.command("generate")
@click.argument("recipe", required=False, type=click.Path(dir_okay=False))
@click.option(
    "--preset", "-p", help="A shipped preset (see `landforge presets`); default 'default'."
)
@click.option("--seed", type=int, help="Root seed, overriding the recipe's.")
@recipe_overrides
@click.option(
    "--format",
    "formats",
    default=None,
    help=f"Comma-separated outputs: png16, r16, tiff, npz, preview, geojson, colormap, "
    "rivermask, cells, svg, watersheds, rivertree, riverplot. "
    f"Default: {DEFAULT_FORMATS}, plus colormap and rivermask when the recipe writes colour "
    "and river_mask layers, and geojson, watersheds and rivertree after rivernet steps.",
)
@click.option(
    "--layer",
    default="elevation",
    show_default=True,
    help="The layer written to the heightmap files.",
)
@click.option("--timings", is_flag=True, help="Print each step's wall time and peak memory.")
@click.option(
    "-o",
    "--output",
    required=True,
    type=click.Path(file_okay=False),
    help="Folder for the outputs (created if needed).",
)
@quiet_option
def command(
    recipe: str | None,
    preset: str | None,
    seed: int | None,
    size: str | None,
    cell_size: float | None,
    overrides: tuple[str, ...],
    formats: str | None,
    layer: str,
    timings: bool,
    output: str,
    quiet: bool,
) -> None:
    """Run RECIPE (a TOML file) or a preset and write heightmaps to OUTPUT.

    Besides the heightmaps it writes recipe.toml, the exact recipe used with every
    parameter filled in: `landforge generate OUTPUT/recipe.toml` reproduces the result.
    """
    t_start = time.perf_counter()
    the_recipe = build_recipe(
        recipe, preset, seed=seed, size=size, cell_size=cell_size, overrides=overrides
    )
    fmt = _parse_formats(formats or DEFAULT_FORMATS)
    resolved = resolve_recipe(the_recipe)  # validates everything before any compute
    folder = Path(output)
    _prepare_output(folder)

    bar = StepProgress(enabled=not quiet)
    with bar.running():
        terrain = run(resolved, progress=bar, timings=timings)
    if layer not in terrain:
        raise ParameterError(
            f"the recipe writes no layer '{layer}' (layers: {', '.join(sorted(terrain))})",
            key="--layer",
        )

    from landforge.io import export

    if formats is None:  # the default set, plus the maps this recipe has layers for
        if all(c in terrain for c in ("colour_red", "colour_green", "colour_blue")):
            fmt.append("colormap")
        if "river_mask" in terrain:
            fmt.append("rivermask")
        model = terrain.attrs.get("rivernet")
        if model is not None and getattr(model, "paths", None) is not None:
            fmt += ["geojson", "watersheds"]
        if model is not None and getattr(model, "tree", None) is not None:
            fmt.append("rivertree")
    recipe_text = dump_recipe(resolved)
    staging = Path(tempfile.mkdtemp(prefix=".landforge-tmp-", dir=folder))
    try:
        written = export(terrain, staging, fmt, recipe_text=recipe_text, layer=layer)
        recipe_file = staging / "recipe.toml"
        recipe_file.write_text(recipe_text, encoding="utf-8")
        final = []
        for path in [*written, recipe_file]:
            target = folder / path.name
            os.replace(path, target)
            final.append(target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)

    if timings:
        stderr.print(_timings_table(list(terrain.attrs.get("timings", []))))
    if not quiet:
        z = terrain[layer]
        stderr.print(
            f"wrote {len(final)} files to {folder} ({terrain.shape[0]}x{terrain.shape[1]}, "
            f"{layer} {float(z.min()):.1f}..{float(z.max()):.1f} m) "
            f"in {time.perf_counter() - t_start:.2f} s"
        )
        for path in final:
            stderr.print(f"  {path}")
