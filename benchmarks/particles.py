"""Benchmark: the particle system (emit + fly + deposit) against a plain numpy baseline.

Run as ``python benchmarks/particles.py [--quick] [--repeat 5] [--hist-sims 10000]
[--hist-budget 600] [--out DIR] [--only landscape,big,histogram]`` (``--help`` lists the
sizes and counts; ``--quick`` is a smoke run of well under a minute). landforge runs
after an untimed warm-up (numba JIT); each figure is the best of ``--repeat`` runs,
landforge and the baseline interleaved (a run over 30 s is not repeated). Each part
prints its own lines, including a volume check; a summary table comes last: part, size,
particles, landforge seconds, baseline seconds, ratio = landforge speed / baseline speed
(> 1: landforge faster), target met or not. The CPU count and load average are printed
at the start and with the summary (other processes on the cores slow landforge's
parallel flight phase).

The workload (the particle-system paper, seed 001: particles fall from an emitter above
a flat map and pile up; the paper does not give its particle count, so ours is stated):
one static disk emitter at the centre of a flat map (z = 0), 300 m above the ground,
pointing straight down with a 20° spread, launch speed 5 m/s, window radius
``--window`` m; every particle has kernel radius (size, the paper's lambda) 6 cells =
60 m, volume ``--volume`` m³, lifetime 60 s; cell 10 m, dt 0.1 s, paraboloid kernel,
absorbing bounds, no drag, no wind. Emission birth times are not used by
:func:`~landforge.particles.simulate.simulate_particles` (every particle flies from its
start point from t = 0), and the baseline does the same.

landscape
    400 x 300 cells, ``--particles`` particles (100,000): ``emit`` and
    ``simulate_particles`` timed separately and together. Target: < 50 ms in all.
big
    1024², ``--big-particles`` particles (1,000,000), window ``--big-window`` m.
    Target: < 1.5 s in all. The baseline runs ``--baseline-fraction`` of the particles
    and is scaled up (said so in the output).
histogram
    ``--hist-sims`` landscapes of the ``landscape`` workload with ``--hist-particles``
    particles each, seed ``i`` for landscape ``i`` (``np.random.default_rng(i)``); each
    map's :func:`~landforge.analysis.histogram.height_histogram` (unit normalisation, as
    the paper's fig. 4, ``--bins`` bins) is averaged with
    :func:`~landforge.analysis.histogram.average_histograms` and written as CSV and PNG
    (:func:`~landforge.analysis.histogram.write_histogram_csv`,
    :func:`~landforge.analysis.histogram.plot_histogram_png`) under ``--out`` (default: a
    temporary directory, deleted). As ``landforge batch --jobs``, ``--hist-jobs``
    processes (default: one per CPU) run chunks of 25 seeds each with numba on one
    thread, and the histograms are averaged in seed order (``--hist-jobs 1``: a plain
    loop, numba's threads inside each landscape). The loop stops once ``--hist-budget``
    seconds have passed (0: no limit); the time for all ``--hist-sims`` is then
    projected from the landscapes run and the output says so. Target: < 600 s for 10,000
    landscapes. The baseline runs ``--baseline-hist-sims`` landscapes, scaled to
    ``--hist-sims``.

Baseline (written here, pure numpy, no numba): all particles advance together, one
exact ballistic step per ``dt`` (gravity, no drag: the exact parabola, as landforge's
integrator with drag 0); a particle collides at the first step whose end lies below
the bilinear ground (sampled vectorised at the step end, edges clamped); the landing
point is the linear interpolation within that step of where the height above ground
changes sign; a particle leaving the workspace (at a step end or landing outside it) is
lost, one still flying after its lifetime expired. Every landed particle then deposits
the paraboloid kernel ``lambda^2 - d^2`` over the in-grid nodes within ``lambda``,
normalised to the particle's volume, with ``np.add.at`` over its footprint (vectorised
over chunks of particles; a kernel covering no node would go to the nearest node).
Semantics differ from landforge: the baseline flies every particle against the initial
surface and deposits all at once, whereas landforge flies batches of 4096 against the
surface left by the batches before and deposits one by one (so later particles land on
the growing pile); landforge intersects each step's chord exactly with the bilinear
patches and refines on the curve, the baseline only tests step ends. On this workload
(a pile about 1 m high under 300 m drops) both do the same work per particle.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from landforge.analysis.histogram import (
    average_histograms,
    height_histogram,
    plot_histogram_png,
    require_matplotlib,
    write_histogram_csv,
)
from landforge.core.errors import LandforgeError
from landforge.particles.emitters import Emitter, Particles, ParticleSpec, emit
from landforge.particles.simulate import ParticleResult, simulate_particles

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import one_line, print_table  # the sibling helper module

PARTS = ("landscape", "big", "histogram")
CELL = 10.0  # m
DT = 0.1  # s
GRAVITY = 9.81
LIFETIME = 60.0  # s
HEIGHT = 300.0  # m above the ground
SPREAD = 20.0  # degrees
SPEED = 5.0  # m/s
KERNEL_CELLS = 6  # particle size lambda, in cells
LANDSCAPE_SHAPE = (300, 400)  # rows, cols
LANDSCAPE_TARGET_S = 0.050
BIG_TARGET_S = 1.5
HIST_TARGET_S = 600.0
HIST_TARGET_SIMS = 10_000
SLOW_S = 30.0  # a run slower than this is not repeated

# name: (default, --quick)
DEFAULTS: dict[str, tuple[object, object]] = {
    "repeat": (5, 1),
    "particles": (100_000, 20_000),
    "window": (500.0, 500.0),
    "big_size": (1024, 256),
    "big_particles": (1_000_000, 50_000),
    "big_window": (2000.0, 500.0),
    "hist_sims": (10_000, 50),
    "hist_particles": (100_000, 20_000),
    "hist_budget": (600.0, 600.0),
    "baseline_fraction": (0.1, 1.0),
    "baseline_hist_sims": (20, 3),
    "volume": (10.0, 10.0),
    "bins": (64, 64),
}


@dataclass
class Row:
    """One line of the summary table."""

    part: str
    size: str
    particles: str
    landforge: str
    baseline: str
    ratio: str
    target: str = ""


def fmt_s(t: float) -> str:
    """Seconds with 3 significant digits (ms below one second)."""
    if not math.isfinite(t):
        return str(t)
    return f"{t * 1e3:.3g} ms" if t < 1.0 else f"{t:,.3g} s" if t < 1000 else f"{t:,.0f} s"


def load() -> str:
    return f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"


def met(ok: bool) -> str:
    return "met" if ok else "NOT met"


# ----------------------------------------------------------------------------------
# the workload
# ----------------------------------------------------------------------------------


def workspace(shape: tuple[int, int]) -> tuple[float, float]:
    rows, cols = shape
    return (cols - 1) * CELL, (rows - 1) * CELL


def emitter(n: int, window: float) -> tuple[Emitter, ParticleSpec]:
    e = Emitter(
        name="source",
        position=(0.5, 0.5),
        height=HEIGHT,
        elevation=-90.0,
        spread=SPREAD,
        speed=SPEED,
        window="disk",
        size=window,
        count=n,
    )
    spec = ParticleSpec(size=KERNEL_CELLS * CELL, lifetime=LIFETIME)
    return e, spec


def lf_emit(shape: tuple[int, int], n: int, window: float, seed: int) -> Particles:
    e, spec = emitter(n, window)
    w, h = workspace(shape)
    return emit([e], spec, rng=np.random.default_rng(seed), width=w, height=h)


def lf_simulate(ground: np.ndarray, p: Particles, volume: float) -> ParticleResult:
    return simulate_particles(
        ground, cell_size=CELL, x=p.x, y=p.y, z=p.z, vx=p.vx, vy=p.vy, vz=p.vz,
        mass=p.mass, radius=p.size, volume=volume, lifetime=p.lifetime, gravity=GRAVITY,
        dt=DT, bounds="absorb", mode="deposit", kernel="paraboloid",
    )  # fmt: skip


def run_landforge(
    ground: np.ndarray, n: int, window: float, volume: float, seed: int
) -> tuple[float, float, ParticleResult]:
    """(emit seconds, simulate seconds, result)."""
    t0 = time.perf_counter()
    p = lf_emit(ground.shape, n, window, seed)
    t1 = time.perf_counter()
    r = lf_simulate(ground, p, volume)
    return t1 - t0, time.perf_counter() - t1, r


# ----------------------------------------------------------------------------------
# the numpy baseline
# ----------------------------------------------------------------------------------


def bilinear(h: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The bilinear surface of samples ``h`` (cell CELL) at metres ``x, y``, clamped."""
    rows, cols = h.shape
    fx = np.clip(x / CELL, 0.0, cols - 1.0)
    fy = np.clip(y / CELL, 0.0, rows - 1.0)
    c0 = np.minimum(fx.astype(np.intp), cols - 2)
    r0 = np.minimum(fy.astype(np.intp), rows - 2)
    tx = fx - c0
    ty = fy - r0
    top = h[r0, c0] * (1 - tx) + h[r0, c0 + 1] * tx
    bot = h[r0 + 1, c0] * (1 - tx) + h[r0 + 1, c0 + 1] * tx
    return top * (1 - ty) + bot * ty


def baseline_fly(
    h: np.ndarray, x, y, z, vx, vy, vz, lifetime
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, int]:
    """Landing points (landed particles only, in input order), their indices, lost, expired."""
    w, hh = (h.shape[1] - 1) * CELL, (h.shape[0] - 1) * CELL
    idx = np.arange(x.size)
    x, y, z, vx, vy, vz = (np.array(a, dtype=np.float64) for a in (x, y, z, vx, vy, vz))
    life = np.array(lifetime, dtype=np.float64)
    above = z - bilinear(h, x, y)
    out_x, out_y, out_i = [], [], []
    lost = expired = 0
    t = 0.0
    while idx.size:
        t += DT
        x1 = x + vx * DT
        y1 = y + vy * DT
        z1 = z + vz * DT - 0.5 * GRAVITY * DT * DT
        vz = vz - GRAVITY * DT
        above1 = z1 - bilinear(h, x1, y1)
        hit = above1 <= 0.0
        if hit.any():
            f = above[hit] / (above[hit] - above1[hit])  # sign change within the step
            lx = x[hit] + f * (x1[hit] - x[hit])
            ly = y[hit] + f * (y1[hit] - y[hit])
            inside = (lx >= 0) & (lx <= w) & (ly >= 0) & (ly <= hh)
            out_x.append(lx[inside])
            out_y.append(ly[inside])
            out_i.append(idx[hit][inside])
            lost += int((~inside).sum())
        outside = ~hit & ((x1 < 0) | (x1 > w) | (y1 < 0) | (y1 > hh))
        lost += int(outside.sum())
        dead = ~hit & ~outside & (t >= life)
        expired += int(dead.sum())
        keep = ~(hit | outside | dead)
        x, y, z, vx, vy, vz = x1[keep], y1[keep], z1[keep], vx[keep], vy[keep], vz[keep]
        above, idx, life = above1[keep], idx[keep], life[keep]
    order = np.argsort(np.concatenate(out_i)) if out_i else np.zeros(0, np.intp)
    cat = (lambda a: np.concatenate(a)[order]) if out_i else (lambda a: np.zeros(0))
    return cat(out_x), cat(out_y), cat(out_i).astype(np.intp), lost, expired


def baseline_deposit(
    h: np.ndarray, lx: np.ndarray, ly: np.ndarray, radius: np.ndarray, volume: np.ndarray
) -> np.ndarray:
    """Paraboloid kernels normalised to each particle's volume, added with np.add.at."""
    rows, cols = h.shape
    acc = np.zeros(h.size)
    if lx.size == 0:
        return acc.reshape(h.shape)
    k = math.ceil(float(radius.max()) / CELL)
    off = np.arange(-k, k + 2)
    oy, ox = (a.ravel() for a in np.meshgrid(off, off, indexing="ij"))
    chunk = max(1, 4_000_000 // oy.size)
    for s in range(0, lx.size, chunk):
        fx, fy = lx[s : s + chunk] / CELL, ly[s : s + chunk] / CELL
        lam2 = (radius[s : s + chunk] / CELL)[:, None] ** 2
        c = np.floor(fx).astype(np.intp)[:, None] + ox[None, :]
        r = np.floor(fy).astype(np.intp)[:, None] + oy[None, :]
        d2 = (c - fx[:, None]) ** 2 + (r - fy[:, None]) ** 2
        wgt = np.where((d2 < lam2) & (c >= 0) & (c < cols) & (r >= 0) & (r < rows), lam2 - d2, 0.0)
        wsum = wgt.sum(axis=1)
        empty = wsum <= 0.0  # a kernel covering no node: all to the nearest node
        if empty.any():
            near = np.argmin(d2[empty], axis=1)
            wgt[empty, near] = 1.0
            wsum[empty] = 1.0
        wgt *= (volume[s : s + chunk] / (CELL * CELL) / wsum)[:, None]
        flat = np.clip(r, 0, rows - 1) * cols + np.clip(c, 0, cols - 1)
        np.add.at(acc, flat.ravel(), wgt.ravel())
    return acc.reshape(h.shape)


@dataclass
class BaselineResult:
    elevation: np.ndarray
    deposition: np.ndarray
    landed: int
    lost: int
    expired: int


def run_baseline(
    ground: np.ndarray, p: Particles, volume: float
) -> tuple[float, float, BaselineResult]:
    """(fly seconds, deposit seconds, result); emission is landforge's (timed apart)."""
    h = ground.astype(np.float64)
    t0 = time.perf_counter()
    lx, ly, i, lost, expired = baseline_fly(h, p.x, p.y, p.z, p.vx, p.vy, p.vz, p.lifetime)
    t1 = time.perf_counter()
    vol = np.full(i.size, float(volume))
    dep = baseline_deposit(h, lx, ly, p.size[i], vol)
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, BaselineResult(h + dep, dep, int(i.size), lost, expired)


# ----------------------------------------------------------------------------------
# parts
# ----------------------------------------------------------------------------------


def volume_lines(r: ParticleResult, b: BaselineResult | None, volume: float, scale=1.0) -> None:
    req = r.landed * volume
    dep = float(r.deposition.sum(dtype=np.float64)) * CELL * CELL
    print(
        f"volume: landforge landed {r.landed:,} (lost {r.lost:,}, expired {r.expired:,}); "
        f"requested {req:.9g} m³, reported {r.volume:.9g} (rel. err "
        f"{abs(r.volume - req) / max(req, 1e-30):.1e}), sum(deposition) * cell² {dep:.9g} "
        f"(float32 grid, rel. err {abs(dep - req) / max(req, 1e-30):.1e})"
    )
    if b is not None:
        breq = b.landed * volume
        bdep = float(b.deposition.sum())
        print(
            f"volume: baseline landed {b.landed:,} (lost {b.lost:,}, expired {b.expired:,})"
            f"{' of the fraction run' if scale != 1.0 else ''}; requested {breq:.9g} m³, "
            f"deposited {bdep * CELL * CELL:.9g} (rel. err "
            f"{abs(bdep * CELL * CELL - breq) / max(breq, 1e-30):.1e})"
        )


def bench_workload(
    part: str,
    shape: tuple[int, int],
    n: int,
    window: float,
    volume: float,
    repeat: int,
    fraction: float,
    target_s: float,
    full: bool,
) -> list[Row]:
    rows, cols = shape
    ground = np.zeros(shape, np.float32)
    size = f"{cols}x{rows}"
    nb = max(1, round(n * fraction))
    scale = n / nb
    # warm-up (numba JIT, first-touch) on the same workload
    run_landforge(ground, min(n, 5000), window, volume, 0)
    em, sim, tot, cpu, bfly, bdep = [], [], [], [], [], []
    r = b = None
    for _ in range(repeat):
        c0 = time.process_time()
        te, ts, r = run_landforge(ground, n, window, volume, 1)
        cpu.append(time.process_time() - c0)
        em.append(te)
        sim.append(ts)
        tot.append(te + ts)
        slow = te + ts > SLOW_S
        if b is None or (bfly[-1] + bdep[-1] <= SLOW_S and not slow):
            p = lf_emit(shape, nb, window, 1)
            tf, td, b = run_baseline(ground, p, volume)
            bfly.append(tf)
            bdep.append(td)
        if slow:
            break
    assert r is not None and b is not None
    t_lf = min(tot)
    t_b = min(f + d for f, d in zip(bfly, bdep, strict=False)) * scale
    print(
        f"flat {size} map, cell {CELL:g} m, {n:,} particles, disk window {window:g} m, "
        f"best of {len(tot)} (baseline {len(bfly)}) after a warm-up; {load()}"
    )
    sc = f" (run on {nb:,} particles = {fraction:g} of them, x {scale:g})" if scale != 1 else ""
    print_table(
        ("implementation", "emit", "fly + deposit", "total", "cpu s", "particles/s"),
        [
            (
                f"landforge ({numba.get_num_threads()} threads)",
                fmt_s(min(em)),
                fmt_s(min(sim)),
                fmt_s(t_lf),
                f"{min(cpu):.2f}",
                f"{n / t_lf:,.0f}",
            ),
            (
                "baseline (numpy)" + sc,
                "(landforge's)",
                f"{fmt_s(min(bfly) * scale)} + {fmt_s(min(bdep) * scale)}",
                fmt_s(t_b),
                "-",
                f"{n / t_b:,.0f}",
            ),
        ],
    )
    frac = f" (its {nb:,} particles only)" if scale != 1 else ""
    print(
        f"pile: landforge max {float(r.elevation.max()):.3f} m; "
        f"baseline max {b.elevation.max():.3f} m{frac}"
    )
    volume_lines(r, b, volume, scale)
    note = "" if full else " (not the target workload)"
    return [
        Row(
            part,
            size,
            f"{n:,}",
            fmt_s(t_lf),
            fmt_s(t_b) + (" (scaled)" if scale != 1 else ""),
            f"{t_b / t_lf:.1f}x",
            f"< {fmt_s(target_s)}: {met(t_lf < target_s)}{note}",
        )
    ]


def _one_thread() -> None:
    import numba

    numba.set_num_threads(1)


def _hist_chunk(a: int, b: int, n: int, window: float, volume: float, bins: int) -> list:
    """Histograms of landscapes ``a..b-1`` (a worker process's share)."""
    ground = np.zeros(LANDSCAPE_SHAPE, np.float32)
    out = []
    for seed in range(a, b):
        _, _, r = run_landforge(ground, n, window, volume, seed)
        out.append(height_histogram(r.elevation, bins=bins, normalise="unit"))
    return out


def bench_histogram(
    sims: int,
    n: int,
    window: float,
    volume: float,
    bins: int,
    budget: float,
    baseline_sims: int,
    out: str | None,
    full: bool,
    jobs: int = 1,
) -> list[Row]:
    shape = LANDSCAPE_SHAPE
    ground = np.zeros(shape, np.float32)
    rows, cols = shape
    size = f"{cols}x{rows}"
    run_landforge(ground, min(n, 5000), window, volume, 0)  # warm-up
    print(
        f"{sims:,} landscapes requested, {n:,} particles each, seeds 0..{sims - 1}, "
        f"{bins} bins, unit normalisation; budget {budget:g} s; {jobs} process(es); {load()}",
        flush=True,
    )
    hists = []
    t0 = time.perf_counter()
    c0 = time.process_time()
    last = t0
    if jobs <= 1:
        for seed in range(sims):
            _, _, r = run_landforge(ground, n, window, volume, seed)
            hists.append(height_histogram(r.elevation, bins=bins, normalise="unit"))
            now = time.perf_counter()
            if now - last > 60:
                print(f"  {seed + 1:,} landscapes, {now - t0:.0f} s", flush=True)
                last = now
            if budget > 0 and now - t0 > budget and seed + 1 < sims:
                break
    else:
        # as `landforge batch --jobs`: one process per core, numba on one thread in each
        # (landscapes are independent; chunks come back in seed order)
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        chunk = 25
        starts = list(range(0, sims, chunk))
        args = (n, window, volume, bins)
        # spawn: safe beside numba's threads, as landforge batch
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_one_thread) as pool:
            pending = {}
            next_i = 0
            done: dict[int, list] = {}
            while next_i < len(starts) and len(pending) < 2 * jobs:
                a = starts[next_i]
                pending[a] = pool.submit(_hist_chunk, a, min(sims, a + chunk), *args)
                next_i += 1
            stopped = False
            while pending:
                a = min(pending)
                done[a] = pending.pop(a).result()
                now = time.perf_counter()
                if now - last > 60:
                    print(f"  {sum(map(len, done.values())):,} landscapes, {now - t0:.0f} s",
                          flush=True)  # fmt: skip
                    last = now
                if budget > 0 and now - t0 > budget:
                    stopped = True
                if not stopped and next_i < len(starts):
                    b = starts[next_i]
                    pending[b] = pool.submit(_hist_chunk, b, min(sims, b + chunk), *args)
                    next_i += 1
        for a in sorted(done):
            hists.extend(done[a])
    avg = average_histograms(hists)
    elapsed = time.perf_counter() - t0
    cpu = time.process_time() - c0
    ran = len(hists)
    per = elapsed / ran
    projected = per * sims
    proj_target = per * HIST_TARGET_SIMS
    print(
        f"landforge: {ran:,} landscapes in {elapsed:.1f} s ({per * 1e3:.1f} ms each, "
        + (f"cpu {cpu / elapsed:.2f} cores busy)" if jobs <= 1 else f"{jobs} processes)")
        + (
            f"; stopped at the budget, all {sims:,} projected at {projected:.0f} s"
            if ran < sims
            else ""
        )
    )
    # baseline: a few landscapes, scaled
    bt = []
    for seed in range(baseline_sims):
        p = lf_emit(shape, n, window, seed)
        tb0 = time.perf_counter()
        _, _, b = run_baseline(ground, p, volume)
        height_histogram(b.elevation, bins=bins, normalise="unit")
        bt.append(time.perf_counter() - tb0)
    bper = float(np.mean(bt)) if bt else math.nan
    print(
        f"baseline: {len(bt)} landscapes in {sum(bt):.1f} s ({bper * 1e3:.1f} ms each; "
        f"emission not counted), {bper * sims:.0f} s scaled to {sims:,}"
    )
    tmp = out is None
    d = Path(tempfile.mkdtemp(prefix="lf-particles-")) if tmp else Path(out)
    d.mkdir(parents=True, exist_ok=True)
    note = [("landscapes", str(ran)), ("particles per landscape", str(n))]
    write_histogram_csv(d / "particles_histogram.csv", avg, comments=note)
    written = ["particles_histogram.csv"]
    try:
        require_matplotlib()
        plot_histogram_png(
            d / "particles_histogram.png", avg, title=f"{ran:,} landscapes, {n:,} particles"
        )
        written.append("particles_histogram.png")
    except LandforgeError as exc:
        print(f"PNG skipped: {one_line(exc)}")
    peak = int(np.argmax(avg.values))
    print(
        f"averaged histogram: {avg.describe()}; peak bin [{avg.edges[peak]:.3f}, "
        f"{avg.edges[peak + 1]:.3f}) density {avg.values[peak]:.3f}; wrote "
        f"{', '.join(written)} to {d}" + (" (deleted)" if tmp else "")
    )
    if tmp:
        shutil.rmtree(d, ignore_errors=True)
    ok = proj_target < HIST_TARGET_S
    proj_note = "" if sims == HIST_TARGET_SIMS and ran == sims else " (projected)"
    extra = "" if full else " (not the target workload)"
    return [
        Row(
            "histogram",
            size,
            f"{sims:,} x {n:,}",
            f"{fmt_s(projected)}" + (" (projected)" if ran < sims else ""),
            f"{fmt_s(bper * sims)} (scaled)",
            f"{bper / per:.1f}x",
            f"{HIST_TARGET_SIMS:,} in < {HIST_TARGET_S:g} s: {met(ok)}, "
            f"{fmt_s(proj_target)}{proj_note}{extra}",
        )
    ]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(PARTS), help="comma-separated parts to run")
    ap.add_argument("--quick", action="store_true", help="small counts, 1 repeat: a smoke run")
    for name, (default, quick) in DEFAULTS.items():
        ap.add_argument(
            "--" + name.replace("_", "-"),
            type=type(default),
            default=None,
            help=f"default {default}, --quick {quick}",
        )
    ap.add_argument("--out", default=None, help="keep the averaged histogram here (CSV, PNG)")
    ap.add_argument(
        "--hist-jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="histogram worker processes, one numba thread each (default: the CPUs; 1: a "
        "plain loop with numba's threads inside each landscape)",
    )
    args = ap.parse_args(argv)
    for name, (default, quick) in DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, quick if args.quick else default)
    parts = [p.strip() for p in args.only.split(",") if p.strip()]
    unknown = set(parts) - set(PARTS)
    if unknown:
        ap.error(f"unknown part(s) {', '.join(sorted(unknown))}; choose from {', '.join(PARTS)}")
    if not 0 < args.baseline_fraction <= 1:
        ap.error("--baseline-fraction must be in (0, 1]")

    print(
        f"landforge particles benchmark: {os.cpu_count()} CPUs, numba "
        f"{numba.config.NUMBA_NUM_THREADS} threads, load average {os.getloadavg()[0]:.2f}"
        + (" (--quick)" if args.quick else "")
    )
    print(
        f"workload: disk emitter {HEIGHT:g} m above a flat map, straight down, spread "
        f"{SPREAD:g}°, {SPEED:g} m/s; lambda {KERNEL_CELLS} cells, cell {CELL:g} m, dt {DT:g} s, "
        f"lifetime {LIFETIME:g} s, volume {args.volume:g} m³ per particle"
    )
    t_all = time.perf_counter()
    summary: list[Row] = []
    big = (args.big_size, args.big_size)
    jobs: dict[str, tuple[str, Callable[[], list[Row]]]] = {
        "landscape": (
            "one landscape, emit + simulate_particles",
            lambda: bench_workload(
                "landscape",
                LANDSCAPE_SHAPE,
                args.particles,
                args.window,
                args.volume,
                args.repeat,
                1.0,
                LANDSCAPE_TARGET_S,
                args.particles == 100_000,
            ),
        ),
        "big": (
            "one large landscape",
            lambda: bench_workload(
                "big",
                big,
                args.big_particles,
                args.big_window,
                args.volume,
                args.repeat,
                args.baseline_fraction,
                BIG_TARGET_S,
                args.big_particles == 1_000_000 and args.big_size == 1024,
            ),
        ),
        "histogram": (
            "averaged height histogram over many landscapes",
            lambda: bench_histogram(
                args.hist_sims,
                args.hist_particles,
                args.window,
                args.volume,
                args.bins,
                args.hist_budget,
                args.baseline_hist_sims,
                args.out,
                args.hist_sims == HIST_TARGET_SIMS and args.hist_particles == 100_000,
                args.hist_jobs,
            ),
        ),
    }
    for part in PARTS:
        if part not in parts:
            continue
        title, job = jobs[part]
        print(f"\n== {part}: {title}", flush=True)
        try:
            summary += job()
        except Exception as exc:  # one part failing still leaves the others' summary
            traceback.print_exc()
            summary.append(Row(part, "-", "-", f"failed ({one_line(exc)})", "-", "-"))
    print(
        f"\n== summary ({load()}, {time.perf_counter() - t_all:.0f} s in all; "
        "ratio = landforge speed / baseline speed)"
    )
    print_table(
        ("part", "size", "particles", "landforge", "baseline", "ratio", "target"),
        [
            (r.part, r.size, r.particles, r.landforge, r.baseline, r.ratio, r.target)
            for r in summary
        ],
        "llrrrrl",
    )


if __name__ == "__main__":
    sys.exit(main())
