"""Benchmark: depression filling + D8 directions + D8 accumulation, landforge against peers.

Run as ``python benchmarks/hydrology.py [--sizes 1024,4096] [--repeat 3]``. The same
two DEMs (see ``benchmarks/_dems.py``: an fBm surface and the Jacksboro sample DEM
resampled to n x n) go to landforge and to every peer installed: py-richdem,
whitebox-workflows, fastscapelib and pysheds, all in this one run. The time is the
compute only, best of ``--repeat`` runs (landforge after an untimed warm-up run at
each size; every tool, so also pysheds' numba JIT, is warmed on a 64² grid at start): inputs
(rasters, grids, graphs) are built before the clock starts and results are dropped
after it stops. A peer whose one run is predicted (from the smaller size) to take
over ``--skip-after`` seconds is skipped with a note; one predicted over 30 s runs
once. A peer that fails to import or errors is listed with the reason.

Prints one table (seconds, Mcells/s, ratio = peer time / landforge time on the same
DEM and size), a per-step breakdown, the correctness checks (landforge's filled
surface against richdem's, accumulation totals) and whether the target holds: at
4096² landforge at least 1.5x faster than the fastest peer doing the same work.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _dems import DEMS  # the sibling helper module

TARGET = 1.5
TARGET_SIZE = 4096
SLOW_S = 30.0  # a peer predicted slower than this per run is run once, not best of N

Steps = dict[str, float]
Run = Callable[[], Steps]  # one timed run; returns seconds per step (compute only)
Maker = Callable[[NDArray[np.float32], float], Run]


@dataclass
class Tool:
    name: str
    make: Maker
    routes_flats: bool  # every cell gets a receiver (flats of the fill routed)
    note: str


@dataclass
class Result:
    dem: str
    n: int
    tool: str
    seconds: float | None = None
    steps: Steps = field(default_factory=dict)
    note: str = ""


# ----------------------------------------------------------------------------- helpers


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Send the process's stdout and stderr (file descriptors 1, 2) to /dev/null."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


class Clock:
    """Accumulates named step times: ``with clock("fill"): ...``."""

    def __init__(self) -> None:
        self.steps: Steps = {}

    @contextlib.contextmanager
    def __call__(self, step: str) -> Iterator[None]:
        t = time.perf_counter()
        try:
            yield
        finally:
            self.steps[step] = self.steps.get(step, 0.0) + time.perf_counter() - t


def best(run: Run, repeat: int, warm: bool) -> tuple[float, Steps]:
    """Best total of ``repeat`` runs, and the best time of each step over them."""
    if warm:
        run()
    totals, steps = [], {}
    for _ in range(repeat):
        s = run()
        totals.append(sum(s.values()))
        for k, v in s.items():
            steps[k] = min(steps.get(k, math.inf), v)
    return min(totals), steps


# ----------------------------------------------------------------------------- tools


def make_landforge(z: NDArray[np.float32], cell: float) -> Run:
    from landforge.hydrology.fill import fill_depressions
    from landforge.hydrology.routing import d8_receivers, flow_accumulation

    def run() -> Steps:
        clock = Clock()
        with clock("fill"):
            filled = fill_depressions(z, cell_size=cell)
        with clock("d8"):
            rcv = d8_receivers(filled, cell_size=cell)
        with clock("accum"):  # orders the cells itself, from donor counts
            flow_accumulation(rcv, cell_area=cell * cell, shape=z.shape)
        return clock.steps

    return run


def _richdem(resolve: bool) -> Maker:
    def make(z: NDArray[np.float32], cell: float) -> Run:
        import richdem as rd

        fill = getattr(rd, "fill_depressions", None) or rd.FillDepressions
        flats = getattr(rd, "resolve_flats", None) or rd.ResolveFlats
        accum = getattr(rd, "flow_accumulation", None) or rd.FlowAccumulation
        dem = rd.rdarray(z.copy(), no_data=-9999)
        dem.geotransform = [0.0, cell, 0.0, 0.0, 0.0, -cell]

        def run() -> Steps:
            clock = Clock()
            with quiet():
                with clock("fill"):
                    filled = fill(dem, in_place=False)
                if resolve:
                    with clock("flats"):
                        filled = flats(filled, in_place=False)
                with clock("d8+accum"):
                    accum(filled, method="D8")
            return clock.steps

        return run

    return make


_WBE = None  # one whitebox-workflows environment for the run


def _whitebox(fix_flats: bool) -> Maker:
    def make(z: NDArray[np.float32], cell: float) -> Run:
        import whitebox_workflows as wb

        global _WBE
        if _WBE is None:
            _WBE = wb.WbEnvironment()
            _WBE.verbose = False
        wbe = _WBE
        wbe.clear_raster_memory()  # drop the previous DEM's rasters
        hyd = wbe.hydrology
        with TemporaryDirectory() as tmp:  # file I/O here, outside the clock
            path = Path(tmp) / "dem.flt"
            z.astype("<f4").tofile(path)
            path.with_suffix(".hdr").write_text(
                f"ncols {z.shape[1]}\nnrows {z.shape[0]}\nxllcorner 0\nyllcorner 0\n"
                f"cellsize {cell!r}\nNODATA_value -9999\nbyteorder LSBFIRST\n"
            )
            dem = wbe.read_raster(str(path), "m")  # staged in the in-memory store
            assert np.array_equal(dem.to_numpy(), z), "whitebox read back a different DEM"

        def run() -> Steps:
            clock = Clock()
            with clock("fill"):
                filled = hyd.fill_depressions(dem=dem, fix_flats=fix_flats)
            with clock("d8"):
                pntr = hyd.d8_pointer(dem=filled)
            with clock("accum"):
                acc = hyd.d8_flow_accum(input=pntr, out_type="cells", input_is_pointer=True)
            for r in (filled, pntr, acc):
                wbe.remove_raster_from_memory(r)
            return clock.steps

        return run

    return make


def _fastscape(resolver: str) -> Maker:
    def make(z: NDArray[np.float32], cell: float) -> Run:
        import fastscapelib as fs

        n_rows, n_cols = z.shape
        grid = fs.RasterGrid([n_rows, n_cols], [cell, cell], fs.NodeStatus.FIXED_VALUE)
        if resolver == "pflood":  # fills the surface before routing
            ops = [fs.PFloodSinkResolver(), fs.SingleFlowRouter()]
        else:  # re-routes the sinks of the routed graph
            ops = [fs.SingleFlowRouter(), fs.MSTSinkResolver()]
        graph = fs.FlowGraph(grid, ops)
        zd = z.astype(np.float64)
        acc = np.empty(z.shape, np.float64)

        keep = (grid, ops)  # the graph does not own them: keep them alive with the run

        def run() -> Steps:
            assert keep
            clock = Clock()
            with clock("route"):
                graph.update_routes(zd)
            with clock("accum"):
                graph.accumulate(acc, 1.0)
            return clock.steps

        return run

    return make


def make_pysheds(z: NDArray[np.float32], cell: float) -> Run:
    if not hasattr(np, "in1d"):  # pysheds 0.5 still calls np.in1d (gone in numpy 2.4)
        np.in1d = np.isin  # type: ignore[attr-defined]
    from affine import Affine
    from pysheds.grid import Grid
    from pysheds.sview import Raster, ViewFinder

    n_rows = z.shape[0]
    vf = ViewFinder(
        affine=Affine(cell, 0.0, 0.0, 0.0, -cell, n_rows * cell),
        shape=z.shape,
        nodata=np.float32(-9999),
    )
    dem = Raster(z.copy(), viewfinder=vf)
    grid = Grid.from_raster(dem)

    def run() -> Steps:
        clock = Clock()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with clock("pits"):
                r = grid.fill_pits(dem)
            with clock("fill"):
                r = grid.fill_depressions(r)
            with clock("flats"):
                r = grid.resolve_flats(r)
            with clock("d8"):
                fdir = grid.flowdir(r)
            with clock("accum"):
                grid.accumulation(fdir)
        return clock.steps

    return run


TOOLS = [
    Tool(
        "landforge",
        make_landforge,
        True,
        "fill_depressions (priority flood, no epsilon) + d8_receivers + flow_accumulation "
        "(which orders the cells itself from donor counts)",
    ),
    Tool(
        "richdem",
        _richdem(resolve=False),
        False,
        "fill_depressions (Zhou 2016 priority flood, no epsilon) + flow_accumulation "
        "method='D8' (directions computed inside; cells on the flat lakes of the fill get "
        "no receiver, so less work than the rest)",
    ),
    Tool(
        "richdem +flats",
        _richdem(resolve=True),
        True,
        "fill_depressions + resolve_flats (Barnes 2014) + flow_accumulation method='D8'",
    ),
    Tool(
        "whitebox",
        _whitebox(fix_flats=True),
        True,
        "hydrology.fill_depressions (priority flood; fix_flats=True, its default: "
        "Garbrecht-Martz gradient on the filled flats) + d8_pointer + d8_flow_accum "
        "(input_is_pointer), on an in-memory raster read before the clock",
    ),
    Tool(
        "whitebox no-fix",
        _whitebox(fix_flats=False),
        False,
        "as whitebox with fix_flats=False: plain fill, but d8_pointer then leaves the "
        "flats of the fill without a direction, so less work than the rest",
    ),
    Tool(
        "fastscapelib pflood",
        _fastscape("pflood"),
        True,
        "FlowGraph [PFloodSinkResolver, SingleFlowRouter]: update_routes (priority-flood "
        "fill with a tiny slope on flats, then D8 steepest descent) + accumulate",
    ),
    Tool(
        "fastscapelib mst",
        _fastscape("mst"),
        True,
        "FlowGraph [SingleFlowRouter, MSTSinkResolver (Kruskal, carve)]: update_routes + "
        "accumulate. Not an exact fill: sinks are resolved on a minimum spanning tree "
        "of basins and routes carved through the passes",
    ),
    Tool(
        "pysheds",
        make_pysheds,
        True,
        "fill_pits + fill_depressions (skimage morphological reconstruction) + "
        "resolve_flats + flowdir (D8) + accumulation, on a Grid/Raster built before "
        "the clock",
    ),
]


# ----------------------------------------------------------------------------- checks


def check(z: NDArray[np.float32], cell: float) -> list[str]:
    """Landforge's fill against richdem's, and landforge's accumulation totals."""
    lines = []
    try:
        from landforge.hydrology.fill import fill_depressions
    except ImportError as exc:
        return [f"landforge fill unavailable: {exc}"]
    lf = fill_depressions(z, cell_size=cell)
    try:
        import richdem as rd

        fill = getattr(rd, "fill_depressions", None) or rd.FillDepressions
        with quiet():
            ref = np.asarray(fill(rd.rdarray(z.copy(), no_data=-9999), in_place=False))
        diff = np.abs(lf.astype(np.float64) - ref.astype(np.float64))
        ok = np.allclose(lf, ref, rtol=0.0, atol=1e-4)
        lines.append(
            f"fill vs richdem: max |diff| {diff.max():.3g} m, {int((diff > 1e-4).sum())} "
            f"cells over 1e-4 m, {'identical' if np.array_equal(lf, ref) else 'not identical'}; "
            f"{int((ref > z).sum())} cells raised (max depth {float((ref - z).max()):.1f} m): "
            f"{'MATCH' if ok else 'DIFFER'} (allclose atol 1e-4 m)"
        )
        del ref, diff
    except Exception as exc:  # report, don't crash
        lines.append(f"fill vs richdem: richdem failed: {exc!r}")
    try:
        from landforge.hydrology.routing import d8_receivers, flow_accumulation
    except ImportError as exc:
        return [*lines, f"landforge routing unavailable: {exc}"]
    rcv = d8_receivers(lf, cell_size=cell)
    del lf
    area = cell * cell
    acc = np.asarray(flow_accumulation(rcv, cell_area=area, shape=z.shape)).ravel()
    idx = np.arange(rcv.size)
    outlet = rcv == idx
    rows, cols = z.shape
    r, c = np.divmod(idx, cols)
    edge = (r == 0) | (r == rows - 1) | (c == 0) | (c == cols - 1)
    total = float(acc[outlet].sum())
    expect = z.size * area
    err = abs(total - expect) / expect
    lines.append(
        f"landforge accumulation: sum at outlets {total:.6g} m² vs n cells x cell area "
        f"{expect:.6g} m² (rel. err {err:.1e}: {'OK' if err < 1e-9 else 'WRONG'}); "
        f"{int((outlet & ~edge).sum())} interior outlets; edge outlets drain "
        f"{float(acc[outlet & edge].sum()) / expect:.4%} of the area; "
        f"min acc {float(acc.min()) / area:.3g} cell areas"
    )
    return lines


# ----------------------------------------------------------------------------- main


def predict(
    history: dict[tuple[str, str], tuple[int, float]], key: tuple[str, str], n: int
) -> float | None:
    """Seconds of one run at n from the last measured size (n log n scaling)."""
    if key not in history:
        return None
    n0, t0 = history[key]
    return t0 * (n * n) / (n0 * n0) * math.log(n * n) / math.log(n0 * n0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1024,4096", help="comma-separated grid edges")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dems", default=",".join(DEMS), help=f"comma-separated, of {list(DEMS)}")
    ap.add_argument("--tools", default="", help="comma-separated tool names (default all)")
    ap.add_argument("--skip-after", type=float, default=120.0, help="skip a run predicted longer")
    args = ap.parse_args()
    sizes = sorted(int(s) for s in args.sizes.split(","))
    dems = args.dems.split(",")
    tools = [t for t in TOOLS if not args.tools or t.name in args.tools.split(",")]
    if not any(t.name == "landforge" for t in tools):
        tools.insert(0, TOOLS[0])

    broken: dict[str, str] = {}
    z0, c0 = DEMS["fbm"](64)
    for tool in tools:  # import + JIT warm-up; failures reported in the table
        try:
            tool.make(z0, c0)()
        except Exception as exc:
            broken[tool.name] = f"{type(exc).__name__}: {exc}".splitlines()[0][:90]

    results: list[Result] = []
    checks: list[tuple[str, int, list[str]]] = []
    history: dict[tuple[str, str], tuple[int, float]] = {}
    for dem in dems:
        for n in sizes:
            z, cell = DEMS[dem](n)
            for tool in tools:
                res = Result(dem, n, tool.name)
                results.append(res)
                if tool.name in broken:
                    res.note = broken[tool.name]
                    continue
                guess = predict(history, (dem, tool.name), n)
                if guess is not None and guess > args.skip_after:
                    res.note = (
                        f"skipped: one run predicted ~{guess:.0f} s (> {args.skip_after:.0f} s)"
                    )
                    continue
                slow = guess is not None and guess > SLOW_S
                try:
                    run = tool.make(z, cell)
                    res.seconds, res.steps = best(
                        run, 1 if slow else args.repeat, warm=tool.name == "landforge"
                    )
                    del run
                except Exception as exc:
                    res.note = f"error: {type(exc).__name__}: {exc}".splitlines()[0][:90]
                    traceback.print_exc()
                    continue
                if slow:
                    res.note = "1 run (slow)"
                history[(dem, tool.name)] = (n, res.seconds)
                print(
                    f"  [{dem} {n}² {tool.name}: {res.seconds:.3f} s]", file=sys.stderr, flush=True
                )
            try:
                checks.append((dem, n, check(z, cell)))
            except Exception as exc:
                checks.append((dem, n, [f"check failed: {type(exc).__name__}: {exc}"]))
            del z

    try:
        import numba

        lf_threads = numba.get_num_threads()
    except ImportError:
        lf_threads = 1
    print(
        f"Fill + D8 directions + D8 accumulation, seconds (best of {args.repeat}); "
        f"{os.cpu_count()} cores, landforge on {lf_threads} numba threads"
    )
    print(f"{'DEM':<10} {'size':>6} {'tool':<20} {'seconds':>9} {'Mcells/s':>9} {'ratio':>7}  note")
    by_key = {(r.dem, r.n, r.tool): r for r in results}
    for r in results:
        lf = by_key.get((r.dem, r.n, "landforge"))
        if r.seconds is None:
            print(f"{r.dem:<10} {r.n:>5}² {r.tool:<20} {'-':>9} {'-':>9} {'-':>7}  {r.note}")
            continue
        rate = r.n * r.n / r.seconds / 1e6
        ratio = f"{r.seconds / lf.seconds:6.2f}x" if lf and lf.seconds else "-"
        if r.tool == "landforge":
            ratio = "1.00x"
        print(
            f"{r.dem:<10} {r.n:>5}² {r.tool:<20} {r.seconds:>9.3f} {rate:>9.2f} {ratio:>7}  "
            f"{r.note}"
        )
    print("ratio = peer seconds / landforge seconds (> 1: landforge faster)")

    print()
    print("Per-step breakdown, seconds (best of each step over the runs; share of their sum)")
    for r in results:
        if r.steps:
            tot = sum(r.steps.values())
            parts = "  ".join(f"{k} {v:.3f} ({v / tot:.0%})" for k, v in r.steps.items())
            print(f"{r.dem:<10} {r.n:>5}² {r.tool:<20} {parts}")

    print()
    print("Correctness")
    for dem, n, lines in checks:
        for line in lines:
            print(f"{dem:<10} {n:>5}²  {line}")

    print()
    flats = {t.name: t.routes_flats for t in tools}
    for dem in dems:
        lf = by_key.get((dem, TARGET_SIZE, "landforge"))
        peers = [
            r
            for r in results
            if r.dem == dem and r.n == TARGET_SIZE and r.tool != "landforge" and r.seconds
        ]
        if lf is None or not lf.seconds or not peers:
            print(f"target ({dem} {TARGET_SIZE}²): not measured")
            continue
        for label, pool in (
            ("same work (flats routed)", [r for r in peers if flats[r.tool]]),
            ("any peer row", peers),
        ):
            if not pool:
                continue
            fast = min(pool, key=lambda r: r.seconds)
            ratio = fast.seconds / lf.seconds
            verdict = "HOLDS" if ratio >= TARGET else "MISSED"
            print(
                f"target ({dem} {TARGET_SIZE}², {label}): fastest peer {fast.tool} "
                f"{fast.seconds:.3f} s vs landforge {lf.seconds:.3f} s = {ratio:.2f}x "
                f"(need >= {TARGET}x): {verdict}"
            )

    print()
    print("Timed steps per tool:")
    for t in tools:
        print(f"  {t.name}: {t.note}")


if __name__ == "__main__":
    main()
