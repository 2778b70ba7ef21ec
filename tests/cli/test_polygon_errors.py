"""The polygon-map issue's bad inputs through the CLI: one line naming the step and the
parameter, exit 2, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from landforge.cli.main import cli

HEAD = "schema_version = 1\nseed = 1\n[domain]\nshape = [32, 32]\ncell_size = 100.0\n"
PIPE = (
    "[[steps]]\nid = 'mesh'\nuse = 'polygon.mesh'\n{mesh}"
    "[[steps]]\nid = 'elevation'\nuse = 'polygon.elevation'\n{elevation}"
    "[[steps]]\nid = 'moisture'\nuse = 'polygon.moisture'\n"
    "[[steps]]\nid = 'biomes'\nuse = 'polygon.biomes'\n{biomes}"
    "[[steps]]\nid = 'rivers'\nuse = 'polygon.rivers'\n"
    "[[steps]]\nid = 'raster'\nuse = 'polygon.rasterize'\n"
)


def _run(tmp_path: Path, **parts: str):
    text = HEAD + PIPE.format(**{"mesh": "cells = 300\n", "elevation": "", "biomes": "", **parts})
    p = tmp_path / "r.toml"
    p.write_text(text)
    out = tmp_path / "out"
    return CliRunner().invoke(cli, ["generate", str(p), "-q", "-o", str(out)]), out


@pytest.mark.parametrize(
    ("parts", "pattern"),
    [
        ({"elevation": "anchors = [{ x = 0.5, y = 0.5 }, { x = 1.3, y = 0.2 }]\n"}, "anchors[1].x"),
        ({"elevation": "water_level = 1.5\n"}, "'water_level'"),
        ({"elevation": "water_level = -0.1\n"}, "'water_level'"),
        ({"mesh": "cells = 2\n"}, "'cells'"),
        ({"biomes": "sigma = 0.0\n"}, "'sigma'"),
        ({"biomes": "sigma = -2.0\n"}, "'sigma'"),
        ({"elevation": "anchor_mask = 'no_such_mask.png'\n"}, "no_such_mask.png"),
    ],
)
def test_polygon_bad_input(tmp_path: Path, parts: dict, pattern: str) -> None:
    r, out = _run(tmp_path, **parts)
    assert r.exit_code == 2, r.output
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("landforge: error: ")
    assert pattern in lines[0], lines[0]
    assert "Traceback" not in r.output
    assert not out.exists() or not any(out.iterdir())


def test_an_unreadable_mask_image_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "paint.png"
    bad.write_bytes(b"\x89PNG but not really")
    r, out = _run(tmp_path, elevation=f"anchor_mask = '{bad}'\n")
    assert r.exit_code == 2 and "paint.png" in r.stderr and "anchor_mask" in r.stderr
    assert not out.exists() or not any(out.iterdir())


def test_the_polygon_exports_are_written(tmp_path: Path) -> None:
    p = tmp_path / "r.toml"
    p.write_text(HEAD + PIPE.format(mesh="cells = 300\n", elevation="", biomes=""))
    out = tmp_path / "out"
    fmt = "png16,colormap,rivermask,cells,svg,geojson"
    r = CliRunner().invoke(cli, ["generate", str(p), "-q", "--format", fmt, "-o", str(out)])
    assert r.exit_code == 0, r.output
    names = {f.name for f in out.iterdir()}
    want = {"heightmap.png", "colormap.png", "river_mask.png", "cells.geojson", "map.svg",
            "rivers.geojson", "recipe.toml"}  # fmt: skip
    assert want <= names
    import json

    from PIL import Image

    assert Image.open(out / "colormap.png").mode == "RGB"
    assert Image.open(out / "colormap.png").size == (32, 32)
    cells = json.loads((out / "cells.geojson").read_text())
    assert cells["type"] == "FeatureCollection" and len(cells["features"]) > 250
    assert {"elevation", "biome", "biome_name"} <= set(cells["features"][0]["properties"])


def test_default_outputs_add_the_colour_map_and_river_mask(tmp_path: Path) -> None:
    p = tmp_path / "r.toml"
    p.write_text(HEAD + PIPE.format(mesh="cells = 300\n", elevation="", biomes=""))
    outs = []
    for k in range(2):
        out = tmp_path / f"out{k}"
        r = CliRunner().invoke(cli, ["generate", str(p), "-q", "-o", str(out)])
        assert r.exit_code == 0, r.output
        outs.append(out)
    names = {f.name for f in outs[0].iterdir()}
    assert {"heightmap.png", "colormap.png", "river_mask.png", "preview.png"} <= names
    for name in ("heightmap.png", "colormap.png", "river_mask.png"):  # bit-identical images
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
