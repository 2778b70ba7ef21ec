"""The particle issue's bad inputs through the CLI: one line naming the emitter and the
field, exit 2, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from landforge.cli.main import cli

HEAD = "schema_version = 1\nseed = 1\n[domain]\nshape = [32, 32]\ncell_size = 10.0\n"
BASE = "[[steps]]\nid = 'base'\nuse = 'noise.fbm'\namplitude = 10.0\n"
STEP = "[[steps]]\nid = 'p'\nuse = 'particles.deposit'\n"


@pytest.mark.parametrize(
    ("extra", "emitter", "pattern"),
    [
        ("", "name = 'far'\nposition = [4.0, 4.0]\nsize = 10.0\n", "'far'"),
        ("", "name = 'neg'\nsize = -5.0\n", "emitters[0].size"),
        ("", "name = 'none'\ncount = 0\n", "'none'"),
        ("mass_spread = -0.5\n", "name = 'ok'\n", "'mass_spread'"),
        ("mask = 'no_such_mask'\n", "name = 'ok'\n", "no_such_mask"),
    ],
)
def test_particle_bad_input(tmp_path: Path, extra: str, emitter: str, pattern: str) -> None:
    p = tmp_path / "r.toml"
    p.write_text(HEAD + BASE + STEP + extra + "[[steps.emitters]]\n" + emitter)
    out = tmp_path / "out"
    r = CliRunner().invoke(cli, ["generate", str(p), "-q", "-o", str(out)])
    assert r.exit_code == 2, r.output
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("landforge: error: ")
    assert pattern in lines[0], lines[0]
    assert "Traceback" not in r.output
    assert not out.exists() or not any(out.iterdir())
