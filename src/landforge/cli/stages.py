"""``landforge stages``: list stages, or show one stage's parameters and layer contract."""

from __future__ import annotations

import json
from typing import Any

import click
from rich.console import Console
from rich.table import Table

from landforge.core.registry import all_stages, get_stage
from landforge.core.stage import Stage


def _describe(cls: type[Stage]) -> dict[str, Any]:
    default = cls()
    return {
        "id": cls.id,
        "doc": cls.doc_line(),
        "coordinate_based": cls.coordinate_based,
        "params": [
            {
                "name": p.name,
                "type": p.type_name,
                "default": default.to_params()[p.name],
                "allowed": p.allowed_text(),
                "unit": p.param.unit,
                "doc": p.param.doc,
            }
            for p in cls.params()
        ],
        "layers": [
            {"name": u.name, "intent": str(u.intent), "optional": u.optional, "doc": u.doc}
            for u in default.layer_uses()
        ],
    }


@click.command("stages")
@click.argument("stage_id", required=False)
@click.option("--json", "as_json", is_flag=True, help="Machine-readable output.")
def command(stage_id: str | None, as_json: bool) -> None:
    """List every stage, or show STAGE_ID's parameters, bounds, units and layers."""
    console = Console()
    if stage_id is None:
        stages = all_stages()
        if as_json:
            click.echo(json.dumps({k: v.doc_line() for k, v in stages.items()}, indent=2))
            return
        table = Table(box=None)
        table.add_column("stage", style="bold")
        table.add_column("description")
        for key, cls in stages.items():
            table.add_row(key, cls.doc_line())
        console.print(table)
        return
    info = _describe(get_stage(stage_id))
    if as_json:
        click.echo(json.dumps(info, indent=2))
        return
    console.print(f"[bold]{info['id']}[/bold]: {info['doc']}")
    params = Table(title="parameters", title_justify="left")
    for col in ("name", "type", "default", "allowed", "unit", "doc"):
        params.add_column(col)
    for p in info["params"]:
        params.add_row(
            p["name"], p["type"], repr(p["default"]), p["allowed"], p["unit"] or "", p["doc"]
        )
    console.print(params)
    layers = Table(title="layers", title_justify="left")
    for col in ("layer", "intent", "doc"):
        layers.add_column(col)
    for u in info["layers"]:
        layers.add_row(u["name"], u["intent"] + (" (optional)" if u["optional"] else ""), u["doc"])
    console.print(layers)
