"""``landforge info``: dimensions, range and provenance of an exported file."""

from __future__ import annotations

import json
from typing import Any

import click
from rich.console import Console
from rich.table import Table


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "item"):
        return value.item()
    return value


@click.command("info")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
@click.option("--recipe", "show_recipe", is_flag=True, help="Print the stored recipe.")
def command(file: str, as_json: bool, show_recipe: bool) -> None:
    """Show FILE's dimensions, value range, cell size and provenance."""
    from landforge.io import read_info

    info = _plain(read_info(file))
    if as_json:
        click.echo(json.dumps(info, indent=2, default=str))
        return
    if show_recipe:
        click.echo(info.get("recipe") or "", nl=False)
        return
    console = Console()
    table = Table(box=None, show_header=False)
    table.add_column(style="bold")
    table.add_column()
    for key, value in info.items():
        if key in ("recipe", "history"):
            continue
        table.add_row(key, str(value))
    console.print(table)
    history = info.get("history") or []
    if history:
        console.print("[bold]provenance[/bold]")
        for line in history:
            console.print(f"  {line}", highlight=False)
    if info.get("recipe"):
        console.print("recipe stored: yes (`landforge info --recipe FILE` prints it)")
