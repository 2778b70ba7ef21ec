"""``landforge analyze`` through the real command group."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from landforge.cli.main import cli
from landforge.noise import fbm


@pytest.fixture(scope="module")
def heights():
    return (fbm((64, 64), cell_size=10.0, wavelength=400.0, octaves=5, seed=2) * 100).astype(
        np.float32
    )


def _run(*args):
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_npy_needs_cell_size(tmp_path, heights):
    p = tmp_path / "h.npy"
    np.save(p, heights)
    r = _run("analyze", str(p))
    assert r.exit_code == 2
    assert "--cell-size" in r.output and len(r.output.strip().splitlines()) == 1


def test_table_json_and_plot(tmp_path, heights):
    p = tmp_path / "h.npy"
    np.save(p, heights)
    r = _run("analyze", str(p), "--cell-size", "10")
    assert r.exit_code == 0, r.output
    assert "Hack exponent" in r.output and "realism checks pass" in r.output
    png = tmp_path / "fig.png"
    r = _run(
        "analyze", str(p), "--cell-size", "10", "--json", "--plot", str(png), "--threshold", "20c"
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["values"]["channel_threshold"] == pytest.approx(2000.0)
    assert "verdict" in d and "hack_exponent" in d["ranges"]
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_folder_with_stored_cell_size(tmp_path, heights):
    from landforge.io import write_png16

    write_png16(tmp_path / "heightmap.png", heights, cell_size=10.0)
    r = _run("analyze", str(tmp_path), "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["values"]["cell_size"] == 10.0


@pytest.mark.parametrize("content", [b"not an image", None])
def test_unreadable_or_missing_file(tmp_path, content):
    p = tmp_path / "h.png"
    if content is not None:
        p.write_bytes(content)
    r = _run("analyze", str(p), "--cell-size", "10")
    assert r.exit_code == 2
    assert r.output.startswith("landforge: error:") and len(r.output.strip().splitlines()) == 1


def test_bad_threshold(tmp_path, heights):
    p = tmp_path / "h.npy"
    np.save(p, heights)
    r = _run("analyze", str(p), "--cell-size", "10", "--threshold", "lots")
    assert r.exit_code == 2 and "--threshold" in r.output


def test_sea_level_leaves_the_sea_out(tmp_path, heights):
    """Cells below --sea-level are no-data: the valid fraction is the land's, and the
    statistics equal those of the same map with the sea set to NaN by hand."""
    p = tmp_path / "h.npy"
    np.save(p, heights)
    r = _run("analyze", str(p), "--cell-size", "10", "--sea-level", "0", "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)["values"]
    land = float((heights >= 0).mean())
    assert 0.0 < land < 1.0
    assert out["valid_fraction"] == pytest.approx(land)
    q = tmp_path / "nan.npy"
    np.save(q, np.where(heights < 0, np.nan, heights).astype(np.float32))
    ref = json.loads(_run("analyze", str(q), "--cell-size", "10", "--json").output)["values"]
    for key in ("hack_exponent", "concavity_chi", "depression_fraction"):
        assert out[key] == ref[key]
    r = _run("analyze", str(p), "--cell-size", "10", "--sea-level", "1e6")
    assert r.exit_code == 2 and "--sea-level" in r.output
