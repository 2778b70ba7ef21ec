"""The hydrology-first method end to end: recipes, stages, evaluation, files, realism."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from landforge.analysis.report import analyze
from landforge.cli.main import cli
from landforge.core import Context, RasterDomain, Terrain
from landforge.core.errors import ParameterError
from landforge.recipe import Recipe, Step, load_preset, run
from landforge.recipe.model import DomainSpec
from landforge.rivernet.grade import lipschitz_violations
from landforge.rivernet.network import strahler_numbers
from landforge.rivernet.stages import RiverNetEvaluate
from landforge.rivernet.tree import evaluate_grid, evaluate_points, load_tree, save_tree
from landforge.rivernet.types import RosgenType

SHAPE = (160, 160)
CELL = 100.0


def _recipe(seed: int = 3, **grow: object) -> Recipe:
    params = {"edge_length": 800.0, "mouth_count": 6, **grow}
    return Recipe(
        seed=seed,
        domain=DomainSpec(shape=SHAPE, cell_size=CELL),
        steps=(
            Step("grow", "rivernet.grow", params),
            Step("classify", "rivernet.classify", {}),
            Step("build", "rivernet.build", {"samples_per_cell": 30.0}),
            Step("evaluate", "rivernet.evaluate", {}),
        ),
    )


@pytest.fixture(scope="module")
def terrain() -> Terrain:
    return run(_recipe())


def test_layers_and_products(terrain: Terrain) -> None:
    assert {"elevation", "river_mask", "river_type", "watershed"} <= set(terrain.layers)
    model = terrain.attrs["rivernet"]
    assert model.tree is not None and model.paths is not None
    ws = terrain["watershed"]
    assert ws.min() == -1 and ws.max() == model.network.mouths.size - 1
    rt = terrain["river_type"]
    assert set(np.unique(rt[rt >= 0]).astype(int)) <= {int(t) for t in RosgenType}
    assert 0.0 < float((terrain["river_mask"] > 0).mean()) < 0.2
    assert np.all(np.isfinite(terrain["elevation"]))


def test_rivers_descend_in_the_evaluated_terrain(terrain: Terrain) -> None:
    """Every river path, sampled at the evaluation's cell size, runs downhill."""
    model = terrain.attrs["rivernet"]
    p = model.paths
    worst = 0.0
    for k in range(p.n_polylines):
        xy = p.polyline(k)
        seg = np.diff(xy, axis=0)
        length = np.hypot(*seg.T)
        s = np.concatenate([[0.0], np.cumsum(length)])
        t = np.arange(0.0, s[-1], CELL)
        t = np.append(t, s[-1])
        x = np.interp(t, s, xy[:, 0])
        y = np.interp(t, s, xy[:, 1])
        inside = model.contour.contains(np.stack([x, y], axis=1))
        h = evaluate_points(model.tree, x[inside], y[inside])["elevation"]
        rise = np.diff(h)
        worst = max(worst, float(rise.max(initial=0.0)))
    assert worst <= 1e-6, f"a river climbs {worst} m between samples"


def test_network_rules_hold_after_grading(terrain: Terrain) -> None:
    model = terrain.attrs["rivernet"]
    net = model.network
    e = 800.0
    # every node but the mouths lies farther than eta = 0.75 e from the contour
    inner = net.parent >= 0
    assert np.all(model.contour.distance(net.xy[inner]) > 0.75 * e)
    # every river descends to its mouth
    assert np.all(net.z[inner] > net.z[net.parent[inner]])
    # Lipschitz bound between neighbouring nodes (within 3 e), kappa = 0.2
    pairs, _ = lipschitz_violations(net, 0.2, 3.0 * e)
    assert pairs.shape[0] == 0
    # Horton-Strahler numbers at every junction
    order = strahler_numbers(net.parent)
    np.testing.assert_array_equal(order, net.order)
    indptr, kids = net.children()
    for i in range(net.n):
        ks = order[kids[indptr[i] : indptr[i + 1]]]
        if ks.size == 0:
            assert order[i] == 1
        else:
            top = ks.max()
            assert order[i] == (top + 1 if np.count_nonzero(ks == top) >= 2 else top)


def test_a_window_equals_the_same_window_of_the_whole(terrain: Terrain) -> None:
    model = terrain.attrs["rivernet"]
    big = terrain["elevation"]
    r0, c0, h, w = 37, 52, 41, 63
    origin = (c0 * CELL, r0 * CELL)
    win = Terrain(RasterDomain((h, w), CELL, origin=origin)).with_attrs(rivernet=model)
    out = RiverNetEvaluate().apply(win, Context.for_step(3, "evaluate"))
    np.testing.assert_array_equal(out["elevation"], big[r0 : r0 + h, c0 : c0 + w])
    np.testing.assert_array_equal(out["watershed"], terrain["watershed"][r0 : r0 + h, c0 : c0 + w])
    # and at a finer resolution, every other cell is a cell of the coarse grid
    fine = evaluate_grid(model.tree, origin=origin, cell_size=CELL / 2, shape=(2 * h, 2 * w))
    np.testing.assert_array_equal(fine["elevation"][::2, ::2], big[r0 : r0 + h, c0 : c0 + w])


def test_a_recipe_with_a_given_contour_is_window_consistent() -> None:
    """With the contour given (not fitted to the grid), the whole recipe run on a window
    of the domain gives the same cells as the run on the whole domain."""
    ring = [(0.0, 0.0), (15000.0, 1000.0), (14000.0, 15000.0), (1000.0, 14000.0), (0.0, 0.0)]
    whole = _recipe(contour=ring)
    r0, c0, h, w = 20, 31, 50, 70
    window = Recipe(
        seed=whole.seed,
        domain=DomainSpec(shape=(h, w), cell_size=CELL, origin=(c0 * CELL, r0 * CELL)),
        steps=whole.steps,
    )
    a, b = run(whole), run(window)
    for name in ("elevation", "river_mask", "river_type", "watershed"):
        np.testing.assert_array_equal(b[name], a[name][r0 : r0 + h, c0 : c0 + w], err_msg=name)


def test_tree_file_round_trip(terrain: Terrain, tmp_path) -> None:
    model = terrain.attrs["rivernet"]
    path = save_tree(model.tree, tmp_path / "t.lftree")
    back = load_tree(path)
    a = evaluate_grid(model.tree, origin=(0.0, 0.0), cell_size=CELL, shape=SHAPE, layers=True)
    b = evaluate_grid(back, origin=(0.0, 0.0), cell_size=CELL, shape=SHAPE, layers=True)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_same_seed_same_terrain_other_seed_other(terrain: Terrain) -> None:
    again = run(_recipe())
    np.testing.assert_array_equal(again["elevation"], terrain["elevation"])
    np.testing.assert_array_equal(
        again.attrs["rivernet"].network.xy, terrain.attrs["rivernet"].network.xy
    )
    other = run(_recipe(seed=4))
    assert not np.array_equal(other["elevation"], terrain["elevation"])


def test_a_sketched_river_is_part_of_the_network() -> None:
    ring = [(0.0, 0.0), (16000.0, 0.0), (16000.0, 16000.0), (0.0, 16000.0), (0.0, 0.0)]
    sketch = [(8000.0, 0.0), (7600.0, 4000.0), (8600.0, 8000.0), (8000.0, 12000.0)]
    t = run(_recipe(contour=ring, sketches=[sketch], max_priority=4))
    net = t.attrs["rivernet"].network
    assert net.mouths.size == 1 and net.sketched.sum() >= 4
    assert np.allclose(net.xy[net.sketched][-1], sketch[-1])
    assert net.n > 3 * net.sketched.sum()  # tributaries grew around it


@pytest.mark.parametrize(
    ("grow", "key"),
    [
        ({"contour": [(0.0, 0.0), (9000.0, 9000.0), (9000.0, 0.0), (0.0, 9000.0), (0.0, 0.0)]},
         "contour"),
        ({"contour": [(0.0, 0.0), (9000.0, 0.0), (9000.0, 9000.0), (0.0, 9000.0)]}, "contour"),
        ({"contour": [(0.0, 0.0), (9000.0, 0.0), (9000.0, 9000.0), (0.0, 9000.0), (0.0, 0.0)],
          "mouths": [(4500.0, 2000.0)]}, "mouths"),
        ({"contour": [(0.0, 0.0), (9000.0, 0.0), (9000.0, 9000.0), (0.0, 9000.0), (0.0, 0.0)],
          "sketches": [[(4500.0, 0.0), (4500.0, 5000.0), (12000.0, 5000.0)]]}, "sketches"),
        ({"pc": 0.5, "ps": 0.5, "pa": 0.5}, "pc"),
    ],
)  # fmt: skip
def test_bad_network_input_fails_before_running(grow: dict, key: str) -> None:
    from landforge.recipe import validate

    with pytest.raises(ParameterError) as exc:
        validate(_recipe(**grow))
    assert "\n" not in str(exc.value)
    assert key in (exc.value.key or "") or key in str(exc.value)


def test_terrain_slope_outside_its_range_is_refused() -> None:
    r = _recipe()
    steps = list(r.steps)
    steps[1] = Step("classify", "rivernet.classify", {"terrain_slope": {"value": 0.4}})
    with pytest.raises(ParameterError, match=r"terrain_slope 0.4 is outside \[0, 0.25\]"):
        run(Recipe(seed=3, domain=r.domain, steps=tuple(steps)))


@pytest.mark.parametrize(
    ("preset", "override", "expect"),
    [
        ("river-island", "grow.pc=0.5", "pc + ps + pa must be 1"),
        ("river-island", "classify.terrain_slope={value=0.4}",
         "step 'classify' key 'terrain_slope': terrain_slope 0.4 is outside [0, 0.25]"),
        ("river-valley", "grow.mouths=[[15000.0,2000.0]]", "mouths must lie on it"),
        ("river-valley",
         "grow.sketches=[[[15360.0,-600.0],[15000.0,9000.0],[40000.0,12000.0]]]",
         "sketched river 0 leaves the domain"),
        ("river-valley", "grow.contour=[[0.0,0.0],[1000.0,0.0],[1000.0,1000.0]]",
         "contour is open"),
        ("river-valley",
         "grow.contour=[[0.0,0.0],[9000.0,9000.0],[9000.0,0.0],[0.0,9000.0],[0.0,0.0]]",
         "contour intersects itself"),
    ],
)  # fmt: skip
def test_cli_bad_input_one_line_exit_2_no_files(preset, override, expect, tmp_path) -> None:
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["generate", "-p", preset, "--set", override, "-o", str(out)])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and expect in lines[0] and "Traceback" not in res.output
    assert not out.exists() or not any(out.iterdir())


def test_cli_bad_contour_is_one_line_and_exit_2(tmp_path) -> None:
    recipe = tmp_path / "r.toml"
    recipe.write_text(
        "schema_version = 1\nseed = 1\n[domain]\nshape = [64, 64]\ncell_size = 100.0\n"
        '[[steps]]\nid = "grow"\nuse = "rivernet.grow"\n'
        "contour = [[0.0, 0.0], [5000.0, 5000.0], [5000.0, 0.0], [0.0, 5000.0], [0.0, 0.0]]\n",
        encoding="utf-8",
    )
    res = CliRunner().invoke(cli, ["generate", str(recipe), "-o", str(tmp_path / "out")])
    assert res.exit_code == 2
    assert "intersects itself" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "out" / "heightmap.png").exists()


def test_geojson_rivers_and_watersheds(terrain: Terrain, tmp_path) -> None:
    from landforge.io import export

    written = export(terrain, tmp_path, ["geojson", "watersheds", "riverplot"])
    assert (tmp_path / "river_network.png").stat().st_size > 10_000
    rivers = json.loads((tmp_path / "rivers.geojson").read_text())
    feats = rivers["features"]
    model = terrain.attrs["rivernet"]
    assert len(feats) == model.paths.n_polylines and len(written) == 3
    props = feats[0]["properties"]
    assert {"order", "flow", "rosgen", "width"} <= set(props)
    assert all(f["properties"]["z_start"] > f["properties"]["z_end"] for f in feats)
    sheds = json.loads((tmp_path / "watersheds.geojson").read_text())["features"]
    assert len(sheds) == model.network.mouths.size
    area = sum(f["properties"]["area_km2"] for f in sheds)
    assert area == pytest.approx(model.contour.area / 1e6, rel=1e-3)


PRESETS = ("river-island", "river-valley", "river-highlands")


@pytest.mark.parametrize("name", PRESETS)
def test_presets_are_fluvial(name: str) -> None:
    """The issue's bounds on the evaluated presets (1024², 30 m), the sea left out."""
    recipe = load_preset(name)
    assert recipe.domain.shape == (1024, 1024) and recipe.domain.cell_size == 30.0
    for seed in (recipe.seed, recipe.seed + 1):
        z = run(recipe.with_seed(seed))["elevation"]
        r = analyze(z, cell_size=30.0, sea_level=0.0, keep_curves=False)
        assert r.depression_fraction <= 0.02, (name, seed, r.depression_fraction)
        assert 0.48 <= r.hack_exponent <= 0.65, (name, seed, r.hack_exponent)
        assert 0.30 <= r.concavity_chi <= 0.75, (name, seed, r.concavity_chi)
