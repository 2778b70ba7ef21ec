"""Height histograms: exact counts, unit normalisation, averaging and the CSV."""

from __future__ import annotations

import csv
import pickle

import numpy as np
import pytest

from landforge.analysis.histogram import (
    average_histograms,
    height_histogram,
    plot_histogram_png,
    write_histogram_csv,
)
from landforge.core.errors import ParameterError, ShapeError


def _read_csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        lines = fh.read().splitlines()
    meta = dict(line[2:].split(": ", 1) for line in lines if line.startswith("# ") and ": " in line)
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    return meta, rows


def test_known_array_counts_exact():
    z = np.array([[0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 6.0, 7.0], [8.0, 9.0, 9.5, 10.0]], np.float32)
    h = height_histogram(z, bins=5, density=False)
    assert h.edges.tolist() == [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    assert h.counts.tolist() == [2, 2, 2, 2, 4]  # the last bin includes the maximum
    assert h.values.tolist() == h.counts.tolist()
    assert h.n_cells == 12 and h.n_outside == 0 and h.n_maps == 1
    d = height_histogram(z, bins=5)
    assert d.density and np.sum(d.values * np.diff(d.edges)) == pytest.approx(1.0)


def test_fixed_range_reports_outside_and_ignores_nodata():
    z = np.array([-5.0, 0.0, 0.5, 1.0, 7.0, np.nan, np.inf])
    h = height_histogram(z, bins=2, range=(0.0, 1.0), density=False)
    assert h.counts.tolist() == [1, 2]
    assert h.n_outside == 2 and h.n_nodata == 2 and h.n_cells == 5
    assert "2 cells outside the range" in h.describe()


def test_unit_normalisation_maps_to_unit_interval():
    z = np.array([[100.0, 125.0], [150.0, 200.0]])
    h = height_histogram(z, bins=4, normalise="unit", density=False)
    assert h.edges.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert h.counts.tolist() == [1, 1, 1, 1]  # 0, .25, .5, 1
    assert h.normalise == "unit" and h.units == "normalised height"
    assert "(z - min) / (max - min)" in h.describe()
    assert (h.data_min, h.data_max) == (100.0, 200.0)
    # the same shape whatever the relief: a scaled, shifted copy gives the same histogram
    g = height_histogram(z * 3.0 - 1000.0, bins=4, normalise="unit", density=False)
    assert np.array_equal(g.counts, h.counts)


def test_bad_inputs():
    with pytest.raises(ParameterError, match="flat"):
        height_histogram(np.full((3, 3), 5.0), normalise="unit")
    with pytest.raises(ParameterError, match="normalise"):
        height_histogram(np.arange(4.0), normalise="percent")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="bins"):
        height_histogram(np.arange(4.0), bins=0)
    with pytest.raises(ParameterError, match="range"):
        height_histogram(np.arange(4.0), range=(2.0, 1.0))
    with pytest.raises(ShapeError):
        height_histogram(np.full(3, np.nan))


def test_average_of_identical_equals_each():
    rng = np.random.default_rng(0)
    h = height_histogram(rng.normal(size=(20, 20)), bins=8, range=(-3, 3))
    for n in (1, 2, 3, 7):
        m = average_histograms([h] * n)
        assert m.n_maps == n and m.n_cells == n * h.n_cells
        assert np.array_equal(m.edges, h.edges)
        assert np.array_equal(m.counts, h.counts)  # integer counts: exact
        np.testing.assert_allclose(m.values, h.values, rtol=1e-15, atol=0)


def test_average_weights_maps_equally_and_needs_common_edges():
    a = height_histogram(np.array([0.0, 0.2, 0.9, 1.0]), bins=2, normalise="unit")
    b = height_histogram(np.array([0.0, 0.1, 0.2, 1.0]), bins=2, normalise="unit")
    c = height_histogram(np.array([0.0, 0.6, 0.7, 1.0]), bins=2, normalise="unit")
    ab = average_histograms([a, b])
    nested = average_histograms([ab, c])  # ab counts as two maps
    flat = average_histograms([a, b, c])
    np.testing.assert_allclose(nested.values, flat.values, rtol=1e-15)
    assert flat.n_maps == 3
    with pytest.raises(ParameterError, match="edges"):
        average_histograms([a, height_histogram(np.arange(4.0), bins=3, normalise="unit")])
    with pytest.raises(ParameterError, match="normalise"):
        average_histograms([a, height_histogram(np.arange(2.0), bins=2, range=(0, 1))])
    with pytest.raises(ParameterError):
        average_histograms([])


def test_csv_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    h = height_histogram(rng.gamma(2.0, 50.0, size=(16, 16)), bins=10, normalise="unit")
    p = tmp_path / "h.csv"
    write_histogram_csv(p, h, comments=[("seeds", "1..3")])
    meta, rows = _read_csv(p)
    assert list(rows[0]) == ["bin_low", "bin_high", "value", "count"]
    assert len(rows) == 10
    assert [float(r["bin_low"]) for r in rows] == h.edges[:-1].tolist()
    assert [float(r["bin_high"]) for r in rows] == h.edges[1:].tolist()
    assert [float(r["value"]) for r in rows] == h.values.tolist()  # repr: exact
    assert [float(r["count"]) for r in rows] == h.counts.tolist()
    assert meta["normalise"] == "unit" and "(z - min) / (max - min)" in meta["heights"]
    assert meta["seeds"] == "1..3" and meta["bins"] == "10"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["h.csv"]  # no temporary left


def test_frozen_and_picklable():
    h = height_histogram(np.arange(10.0), bins=3)
    with pytest.raises(ValueError):
        h.values[0] = 1.0
    g = pickle.loads(pickle.dumps(h))
    assert np.array_equal(g.values, h.values) and not g.values.flags.writeable


def test_png(tmp_path):
    pytest.importorskip("matplotlib")
    p = tmp_path / "h.png"
    plot_histogram_png(p, height_histogram(np.arange(100.0), bins=5, normalise="unit"))
    assert p.read_bytes()[:4] == b"\x89PNG"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["h.png"]
