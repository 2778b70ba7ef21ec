"""Benchmark: the polygon-map pipeline (seed 003) at 10k, 100k and 1M cells, in one run.

Run as ``python benchmarks/polygon.py [--repeat 3] [--quick] [--only
delaunay,pipeline,rerun,raster] [--qhull-1m]``. ``--quick`` is a smoke run (10k and
100k only, one repeat). Every figure is the best of ``--repeat`` runs after an untimed
warm-up (numba JIT).

delaunay
    One triangulation of N uniform random points: landforge's numba sweep-hull against
    scipy's Qhull (``scipy.spatial.Delaunay``, converted to the same half-edge arrays)
    and, if it is installed, Shewchuk's Triangle (the ``triangle`` package: its licence
    forbids commercial use without permission, so it is only an optional backend).
pipeline
    The whole pipeline as the recipe's stages run it on a map of 100 km: uniform sites
    (the paper's), 2 Lloyd iterations, the mesh, elevation (3 random anchors + fBm),
    moisture (proximity, noise and the wind model), Whittaker biomes, priority-flood
    rivers. Peer measured in the same run: the same stages with ``backend = "qhull"``
    (scipy's Delaunay for the 3 triangulations; at 1M only with ``--qhull-1m``, about
    40 s). Quoted for reference (not runnable here): the paper's published Python
    implementation, measured on this kind of machine at 1.2 s for 10k cells, 6.8 s for
    50k and 15 s for 100k before export.
rerun
    Editing one parameter of ``polygon.elevation`` (the water level) or
    ``polygon.moisture`` (the wind direction) in a 100k-cell recipe and running it
    again with the step cache: the mesh step is reused; elevation or moisture and
    everything after it run again (rasterising left out). mapgen4, the TypeScript
    reference, regenerates its 122k-cell map in about 0.3 s per edit on this machine.
raster
    ``polygon.rasterize`` of the 100k-cell map onto 4096² cells: height, moisture,
    temperature, precipitation and biome per pixel, the colour map (smoothed Whittaker
    colours, hillshade, rivers) and the anti-aliased river mask.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _report import best, fmt, met, one_line, print_table
from landforge.core import Context, RasterDomain, Terrain
from landforge.polygon._delaunay import delaunay
from landforge.polygon._triangulate import triangulate_qhull
from landforge.polygon.stages import (
    PolygonBiomes,
    PolygonElevation,
    PolygonMesh,
    PolygonMoisture,
    PolygonRasterize,
    PolygonRivers,
)
from landforge.recipe import Recipe, Step, StepCache, resolve_recipe, run

MAP_M = 100_000.0  # map side, metres
TARGETS = {100_000: 0.5, 1_000_000: 8.0}
RERUN_TARGET_S = 0.15
RASTER_TARGET_S = 2.0
PUBLISHED_S = {10_000: 1.2, 50_000: 6.8, 100_000: 15.0}


def stages() -> list:
    return [
        PolygonElevation(random_anchors=3),
        PolygonMoisture(),
        PolygonBiomes(),
        PolygonRivers(threshold=5e7),
    ]


def pipeline(cells: int, backend: str) -> tuple[float, Terrain]:
    """One run of the pipeline (no rasterising); returns its time and the terrain."""
    ctx = Context.for_step(1, "bench")
    t = Terrain(RasterDomain((1024, 1024), MAP_M / 1024))
    t0 = time.perf_counter()
    t = PolygonMesh(cells=cells, lloyd=2, backend=backend).apply(t, ctx)
    for st in stages():
        t = st.apply(t, ctx)
    return time.perf_counter() - t0, t


def part_delaunay(sizes: list[int], repeat: int, rows: list) -> None:
    print("\n== delaunay: one triangulation of N uniform random points")
    try:
        import triangle
    except ImportError:
        triangle = None
    head = ("points", "landforge (numba)", "scipy Qhull", "ratio", "triangle", "ratio")
    out = []
    for n in sizes:
        pts = np.random.default_rng(n).random((n, 2)) * MAP_M
        t_lf, (tri, _, _) = best(lambda p=pts: delaunay(p), repeat)
        reps = 1 if n >= 1_000_000 else repeat
        t_qh, (tri_q, _) = best(lambda p=pts: triangulate_qhull(p), reps)
        same = tri.size == tri_q.size
        t_tr = None
        if triangle is not None:
            t_tr, _ = best(lambda p=pts: triangle.triangulate({"vertices": p}, "Q"), reps)
        out.append(
            (
                f"{n:,}",
                f"{fmt(t_lf * 1e3)} ms",
                f"{fmt(t_qh * 1e3)} ms",
                f"{t_qh / t_lf:.1f}x",
                "-" if t_tr is None else f"{fmt(t_tr * 1e3)} ms",
                "-" if t_tr is None else f"{t_tr / t_lf:.1f}x",
            )
        )
        if not same:
            print(f"  warning: {n:,} points gave {tri.size // 3} vs {tri_q.size // 3} triangles")
        rows.append(("delaunay", f"{n:,}", f"{fmt(t_lf * 1e3)} ms", f"{fmt(t_qh * 1e3)} ms",
                     f"{t_qh / t_lf:.1f}x", "-"))  # fmt: skip
    print_table(head, out)
    if triangle is None:
        print("  (triangle not installed: pip install triangle, non-commercial licence)")


def part_pipeline(sizes: list[int], repeat: int, qhull_1m: bool, rows: list) -> None:
    print("\n== pipeline: sites -> 2 Lloyd -> mesh -> elevation -> moisture -> biomes -> rivers")
    head = ("cells", "landforge", "qhull backend", "ratio", "published (quoted)", "ratio",
            "target")  # fmt: skip
    out = []
    for n in sizes:
        reps = 1 if n >= 1_000_000 else repeat
        pipeline(min(n, 20_000), "auto")  # warm-up (numba)
        t_lf, terrain = min((pipeline(n, "auto") for _ in range(reps)), key=lambda r: r[0])
        if n < 1_000_000 or qhull_1m:
            t_qh = min(pipeline(n, "qhull")[0] for _ in range(1 if n >= 100_000 else reps))
            qh, qr = f"{fmt(t_qh)} s", f"{t_qh / t_lf:.1f}x"
        else:
            qh, qr = "(--qhull-1m)", "-"
        pub = PUBLISHED_S.get(n)
        target = TARGETS.get(n)
        tgt = "-" if target is None else f"< {target:g} s: {met(t_lf < target)}"
        out.append(
            (
                f"{n:,}",
                f"{fmt(t_lf)} s",
                qh,
                qr,
                "-" if pub is None else f"{pub:g} s",
                "-" if pub is None else f"{pub / t_lf:.0f}x",
                tgt,
            )
        )
        pm = terrain.attrs["polygon"]
        ns = pm.mesh.num_solid_regions
        land = ~(pm["ocean_r"] | pm["lake_r"])[:ns]
        rv = pm.rivers
        print(
            f"  {n:,}: {ns:,} cells, {pm.mesh.num_triangles:,} triangles, land "
            f"{land.mean():.0%}, {int((rv.width_t > 0).sum()):,} river edges, "
            f"{rv.num_lakes} lakes; {terrain.history[-1]}"
        )
        rows.append(("pipeline", f"{n:,}", f"{fmt(t_lf)} s", qh, qr, tgt))
    print_table(head, out)
    print("  published: the paper's Python implementation, as measured on this kind of machine")


def _recipe(cells: int, **changes: object) -> Recipe:
    steps = [
        Step("mesh", "polygon.mesh", {"cells": cells}),
        Step("elevation", "polygon.elevation", {"random_anchors": 3}),
        Step("moisture", "polygon.moisture", {}),
        Step("biomes", "polygon.biomes", {}),
        Step("rivers", "polygon.rivers", {"threshold": 5e7}),
    ]
    out = []
    for s in steps:
        extra = changes.get(s.id)
        out.append(replace(s, params={**s.params, **extra}) if isinstance(extra, dict) else s)
    from landforge.recipe import DomainSpec

    return Recipe(seed=1, domain=DomainSpec(shape=(1024, 1024), cell_size=MAP_M / 1024),
                  steps=tuple(out))  # fmt: skip


def part_rerun(repeat: int, rows: list) -> None:
    print("\n== rerun: edit one parameter of a 100k-cell recipe, run again with the step cache")
    n = 100_000
    out = []
    for label, edits in (
        # a new value every run, so nothing after the edited step is in the cache
        (
            "water_level (elevation)",
            [{"elevation": {"water_level": 0.5 + 0.01 * k}} for k in range(repeat + 1)],
        ),
        (
            "wind_direction (moisture)",
            [{"moisture": {"wind_direction": 10.0 * (k + 1)}} for k in range(repeat + 1)],
        ),
    ):
        cache = StepCache()
        run(resolve_recipe(_recipe(n)), cache=cache)
        times = []
        for k in range(repeat + 1):
            r = resolve_recipe(_recipe(n, **edits[k]))
            t0 = time.perf_counter()
            run(r, cache=cache)
            times.append(time.perf_counter() - t0)
        t = min(times[1:]) if len(times) > 1 else times[0]
        ok = t < RERUN_TARGET_S
        out.append((label, f"{fmt(t * 1e3)} ms", "0.3 s", f"{0.3 / t:.1f}x",
                    f"< {RERUN_TARGET_S:g} s: {met(ok)}"))  # fmt: skip
        rows.append(("rerun", f"{n:,}", f"{fmt(t * 1e3)} ms", "0.3 s (mapgen4, quoted)",
                     f"{0.3 / t:.1f}x", f"< {RERUN_TARGET_S:g} s: {met(ok)}"))  # fmt: skip
    print_table(("edit", "landforge", "mapgen4 (quoted)", "ratio", "target"), out)


def part_raster(repeat: int, size: int, rows: list) -> None:
    print(f"\n== raster: polygon.rasterize of 100k cells onto {size}x{size}")
    ctx = Context.for_step(1, "bench")
    _, t = pipeline(100_000, "auto")
    t = Terrain(RasterDomain((size, size), MAP_M / size), attrs=t.attrs)
    st = PolygonRasterize()
    t_lf, out = best(lambda: st.apply(t, ctx), repeat)
    ok = t_lf < RASTER_TARGET_S
    layers = ", ".join(sorted(out.layers))
    print(f"  {fmt(t_lf)} s for {len(out.layers)} layers ({layers})")
    rows.append(("raster", f"{size}²", f"{fmt(t_lf)} s", "-", "-",
                 f"< {RASTER_TARGET_S:g} s: {met(ok)}"))  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="delaunay,pipeline,rerun,raster")
    ap.add_argument("--quick", action="store_true", help="10k and 100k only, 1 repeat")
    ap.add_argument("--repeat", type=int, default=None, help="default 3, --quick 1")
    ap.add_argument("--qhull-1m", action="store_true", help="also the qhull peer at 1M")
    ap.add_argument("--raster-size", type=int, default=4096)
    args = ap.parse_args(argv)
    repeat = args.repeat or (1 if args.quick else 3)
    sizes = [10_000, 100_000] if args.quick else [10_000, 100_000, 1_000_000]
    parts = {p.strip() for p in args.only.split(",") if p.strip()}
    t_all = time.perf_counter()
    load = os.getloadavg()[0]
    print(f"landforge polygon benchmark; load average {load:.2f} on {os.cpu_count()} CPUs")
    rows: list[tuple[str, ...]] = []
    try:
        if "delaunay" in parts:
            part_delaunay(sizes, repeat, rows)
        if "pipeline" in parts:
            part_pipeline(sizes, repeat, args.qhull_1m, rows)
        if "rerun" in parts:
            part_rerun(repeat, rows)
        if "raster" in parts:
            part_raster(repeat, 1024 if args.quick else args.raster_size, rows)
    except Exception as exc:  # a benchmark reports, it does not trace back
        print(f"error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(1) from None
    took = time.perf_counter() - t_all
    print(f"\n== summary (load average {os.getloadavg()[0]:.2f}; {took:.0f} s in all; "
          "ratio = peer time / landforge time)")  # fmt: skip
    print_table(("part", "size", "landforge", "peer", "ratio", "target"), rows)


if __name__ == "__main__":
    main()
