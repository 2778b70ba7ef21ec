"""Benchmark: the hydrology-first method (seed 002) on a 3,000 km² island, with the paper's
Table 2 columns.

Run as ``python benchmarks/rivernet.py [--repeat 3] [--quick] [--seed 1]``. Every figure
is the best of ``--repeat`` runs after an untimed warm-up (numba JIT). ``--quick`` is a
smoke run (a 750 km² island, one repeat, no 4096²).

The island is a noise contour (``rivernet.grow``'s default, as in the ``river-island``
preset) on a square sized so that its land is about 3,000 km², like the paper's
Fig. 17 islands (3,055 and 3,368 km²). The growth uses the paper's edge length
e = 2,000 m (η = σ = 1,500 m) and its rule probabilities (Pc, Ps, Pa) = (0.2, 0.7, 0.1).

graph (1)
    ``rivernet.grow``: contour, mouths and the network grammar.
cells (2)
    The Voronoi cells clipped to the contour, watersheds, flows, crests and ridges.
tree (3)
    The ``rivernet.classify`` and ``rivernet.build`` steps less one cells pass: grading
    (Flint's law; the cells again with the new elevations), Rosgen types, junctions and
    river paths, and the primitives and construction tree.
eval 1024² / 4096²
    ``evaluate_grid`` of the tree over the island's square with the river layers
    (paper's column 4 is the 1024² mesh); and the whole ``rivernet.evaluate`` stage at
    1024², which also draws the anti-aliased river mask and the watershed layer.

Paper (C++, Intel Core i7 at 3 GHz, 2013): graph 0.1-5.3 s, cells 0.1-1.1 s, tree
1.8-4.9 s, 1024² mesh 0.7-1.2 s; the tree takes about 1.5 kB per km². There is no peer
library to run beside it: the figures are the paper's. Targets on this machine's 2
cores: graph + cells + tree under 3 s, 1024² under 0.5 s, 4096² under 6 s.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _report import best, fmt, met, print_table
from landforge.core import Context, RasterDomain, Terrain
from landforge.rivernet.cells import segment
from landforge.rivernet.model import ATTR
from landforge.rivernet.stages import (
    RiverNetBuild,
    RiverNetClassify,
    RiverNetEvaluate,
    RiverNetGrow,
)
from landforge.rivernet.tree import evaluate_grid, primitive_counts, save_tree

TARGET_BUILD_S = 3.0
TARGET_S = {1024: 0.5, 4096: 6.0}
PAPER_KB_PER_KM2 = 1.5


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    repeat = 1 if args.quick else args.repeat
    want_km2 = 750.0 if args.quick else 3000.0

    grow = RiverNetGrow(edge_length=2000.0, mouth_count=12, max_priority=5, island_size=0.4)
    # size the square so the noise island's land is about want_km2 (one trial contour)
    side = 100_000.0
    for _ in range(2):
        t = grow.apply(
            Terrain(RasterDomain((1024, 1024), side / 1024)), Context.for_step(args.seed, "g")
        )
        side *= math.sqrt(want_km2 * 1e6 / t.attrs[ATTR].contour.area)
    terrain = Terrain(RasterDomain((1024, 1024), side / 1024))

    t_graph, t1 = best(lambda: grow.apply(terrain, Context.for_step(args.seed, "grow")), repeat)
    model = t1.attrs[ATTR]
    net, contour = model.network, model.contour
    lam = 0.1  # rivernet.classify's default terrain slope

    t_cells, _ = best(lambda: segment(net, contour.vertices, terrain_slope=lam), repeat)

    def tree_step() -> Any:
        # the recipe's own steps: classify grades the elevations and computes the cells
        # again with them (the first pass is the cells column), then types and paths
        t2 = RiverNetClassify().apply(t1, Context.for_step(args.seed, "classify"))
        return RiverNetBuild().apply(t2, Context.for_step(args.seed, "build"))

    t_steps, t3 = best(tree_step, repeat)
    t_tree = t_steps - t_cells
    build_total = t_graph + t_cells + t_tree
    done = t3.attrs[ATTR]
    graded, tree = done.network, done.tree

    evals = []
    for n in (1024,) if args.quick else (1024, 4096):
        c = side / n
        t_eval, _ = best(
            lambda c=c, n=n: evaluate_grid(
                tree, origin=(0.5 * c, 0.5 * c), cell_size=c, shape=(n, n), layers=True
            ),
            repeat if n == 1024 else 1,
        )
        evals.append((n, c, t_eval))
    t_stage, _ = best(lambda: RiverNetEvaluate().apply(t3, Context.for_step(1, "e")), repeat)

    with tempfile.TemporaryDirectory() as tmp:
        path = save_tree(tree, Path(tmp) / "island.lftree")
        size_kb = path.stat().st_size / 1024
    land_km2 = contour.area / 1e6
    counts = primitive_counts(tree)
    e = graded.edges
    length_km = float(np.hypot(*(graded.xy[e[:, 0]] - graded.xy[e[:, 1]]).T).sum()) / 1000

    print(
        f"hydrology-first island, seed {args.seed}: {land_km2:,.0f} km² of land in a "
        f"{side / 1000:.1f} km square, e = 2000 m; {graded.n:,} nodes, {graded.mouths.size} "
        f"mouths, max Strahler order {int(graded.order.max())}, network {length_km:,.0f} km; "
        f"{counts['terrain']:,} terrain and {counts['river']:,} river primitives "
        f"(paper, Fig. 17 A: 3,055 km², 1,978 km, 69,065 + 4,905)"
    )
    print()
    rows = [
        ("graph (1)", fmt(t_graph), "0.1-5.3", ""),
        ("cells (2)", fmt(t_cells), "0.1-1.1", ""),
        ("tree (3)", fmt(t_tree), "1.8-4.9", "grading, types, paths, primitives"),
        ("graph + cells + tree", fmt(build_total), "2.0-11.3",
         f"target < {TARGET_BUILD_S:g} s: {met(build_total < TARGET_BUILD_S)}"),
    ]  # fmt: skip
    for n, c, t in evals:
        rows.append(
            (f"eval {n}² ({c:.1f} m cells)", fmt(t), "0.7-1.2" if n == 1024 else "-",
             f"target < {TARGET_S[n]:g} s: {met(t < TARGET_S[n])}")
        )  # fmt: skip
    rows.append(("rivernet.evaluate 1024²", fmt(t_stage), "-", "with river_mask and watershed"))
    rows.append(
        ("tree size", f"{size_kb / land_km2:.2f} kB/km²", f"≈ {PAPER_KB_PER_KM2} kB/km²",
         f"{size_kb:,.0f} kB in all (sea band included)")
    )  # fmt: skip
    print_table(("step", "landforge (s)", "paper (s)", "note"), rows, "lrrl")


if __name__ == "__main__":
    main()
