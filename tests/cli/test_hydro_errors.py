"""The hydrodynamics issue's bad inputs through the CLI: one line, exit 2, nothing written;
and an over-long shallow-water time step is substepped and recorded."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from landforge.cli.main import cli

HEAD = "schema_version = 1\nseed = 1\n[domain]\nshape = [32, 32]\ncell_size = 30.0\n"
BASE = "[[steps]]\nid = 'base'\nuse = 'noise.fbm'\namplitude = 100.0\n"


def _recipe(tmp_path: Path, steps: str) -> str:
    p = tmp_path / f"r{len(list(tmp_path.glob('r*.toml')))}.toml"
    p.write_text(HEAD + BASE + steps)
    return str(p)


@pytest.mark.parametrize(
    ("steps", "pattern"),
    [
        ("id = 'b'\nuse = 'hydro.burgers'\nazimuth = 360.0\n", "'azimuth'"),
        ("id = 'k'\nuse = 'hydro.kdv'\nazimuth = -10.0\n", "'azimuth'"),
        ("id = 'k'\nuse = 'hydro.kdv'\nalpha = 0.0\n", "'alpha'"),
        ("id = 'w'\nuse = 'hydro.shallow_water'\nrain = -1.0\n", "'rain'"),
        ("id = 'w'\nuse = 'hydro.shallow_water'\ncapacity = -0.1\n", "'capacity'"),
        ("id = 'e'\nuse = 'hydro.euler'\ncfl = 1.5\n", "'cfl'"),
        ("id = 'e'\nuse = 'hydro.euler'\ndensity_layer = 'no_such_layer'\n", "no_such_layer"),
    ],
)
def test_hydro_bad_input(tmp_path: Path, steps: str, pattern: str) -> None:
    out = tmp_path / "out"
    r = CliRunner().invoke(
        cli, ["generate", _recipe(tmp_path, "[[steps]]\n" + steps), "-q", "-o", str(out)]
    )
    assert r.exit_code == 2, r.output
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("landforge: error: ")
    assert pattern in lines[0], lines[0]
    assert "Traceback" not in r.output
    assert not out.exists() or not any(out.iterdir())


def test_long_shallow_water_step_is_substepped_and_recorded(tmp_path: Path) -> None:
    steps = "[[steps]]\nid = 'w'\nuse = 'hydro.shallow_water'\niterations = 5\ndt = 50.0\n"
    out = tmp_path / "out"
    r = CliRunner().invoke(cli, ["generate", _recipe(tmp_path, steps), "-q", "-o", str(out)])
    assert r.exit_code == 0, r.output
    with np.load(out / "terrain.npz") as npz:
        history = " ".join(json.loads(str(npz["__meta__"]))["history"])
    assert "substep" in history, history
