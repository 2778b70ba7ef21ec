"""Benchmark: landforge's hydrodynamics solvers against plain numpy baselines, in one run.

Run as ``python benchmarks/hydrodynamics.py [--size 1024] [--repeat 3] [--quick]
[--only euler,shallow,burgers,kdv,presets]`` (``--help`` lists the step counts;
``--quick`` is a 256² smoke run of well under a minute, presets at 257²). Every
baseline is written here in straightforward vectorised numpy (no numba, no scipy),
from the same initial state and with the same time steps as landforge; landforge runs
after an untimed warm-up (numba JIT), and each figure is the best of ``--repeat``
runs, landforge and baseline interleaved (a run over 30 s is not repeated). Each part
prints its own lines with a cheap correctness or sanity figure; a summary table comes
last: part, size, metric, landforge, baseline, ratio = landforge speed / baseline speed
(> 1: landforge faster), target.

euler
    Steps per second of :func:`landforge.hydrodynamics.euler.simulate_euler`, walls and
    periodic, ``--euler-steps`` steps (``max_steps``) from a divergence-free velocity
    (:func:`~landforge.hydrodynamics.euler.velocity_from_stream` of a tileable 3-octave
    fBm, scaled to a peak speed of 1 m/s, 10 m cells, CFL 0.5, so dt about 5 s) carrying
    a fBm density in [0, 1]. The figure includes the initial projection (both) and
    landforge's start-up trial step. Baseline: advect, then project (first order in time;
    landforge's trapezoidal half-step pressure and extrapolated trace velocity are left
    out), with the same midpoint trace-back, Catmull-Rom bicubic clamped to the four
    nearest samples, exact central-difference projection by ``numpy.fft`` (periodic: a 2-D
    real FFT; walls: the same on the grid mirrored to 2n x 2n, the even extension that
    diagonalises the mirrored operator like landforge's DCT) and the same MUSCL van Leer
    flux-form density step by Heun with the positivity limiter. Sanity: relative
    divergence, density total drift and the relative L2 distance of the two densities.
shallow
    Iterations per second of
    :func:`~landforge.hydrodynamics.shallow_water.simulate_shallow_water` (defaults: open
    edges, dt 3 s, rain 1 mm) on fBm rescaled to 0..200 m, 30 m cells, ``--sw-iterations``
    iterations, against the same 8-pipe model in numpy (flux update with implicit
    friction and scaling, depth, velocity, sediment carried with the fluxes, Sobel tilt
    capacity, erosion capped at the lowest neighbour, deposition, evaporation, the same
    substep rule). Sanity: water budget error of each, and max |difference| of the beds
    and the depths.
burgers
    Seconds per 1000 steps of :func:`~landforge.hydrodynamics.burgers.solve_burgers`
    (periodic rows, Godunov flux; order 2: MUSCL minmod + SSP-RK2, and order 1) on
    ``size`` rows x ``size`` columns of fBm scaled to max|u| = 1 m/s, dx 10 m, cfl 0.9.
    ``time`` is chosen so that the solver takes exactly ``--burgers-steps`` steps: the
    warm-up run records, with ``callback``, the time reached after that many steps
    (its dt = cfl C dx / max|u| changes as max|u| decays). The numpy baseline (the same
    scheme vectorised over the rows, the same dt rule) runs ``--baseline-steps`` steps,
    scaled to 1000; its result is compared with landforge's at the same step.
kdv
    Seconds per 1000 steps of :func:`~landforge.hydrodynamics.kdv.solve_kdv` (ETDRK4,
    2/3 dealiasing) on ``size`` rows x ``size`` points of a train of three solitons with
    wavy crests, dx 0.2, alpha 6, dt from the solver's own default rule (courant 0.5)
    passed explicitly to both. Both run ``--kdv-steps`` steps, scaled to 1000. Baseline:
    ``numpy.fft.rfft`` over axis 1, the Kassam-Trefethen coefficients by the contour mean
    in numpy. Sanity: max |difference| and momentum drift.
presets
    Every preset whose name starts with ``hydro-`` (``landforge.recipe.list_presets``),
    run step by step at its own domain (``--preset-size`` for another), each step applied
    with :func:`landforge.recipe.run.apply_step` and ``Context.for_step(seed, step id)``
    as the runner does, after an untimed warm-up run at 129² (best of
    ``--preset-repeat`` runs, default 1). Prints every step's seconds and flags a
    ``hydro.*`` step over 10 s. Target: every hydro layer of a hydro-* preset at 1025²
    under 10 s (judged only at the preset's own domain).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
from numpy.typing import NDArray

from landforge.hydrodynamics.burgers import TVD_COURANT, solve_burgers
from landforge.hydrodynamics.euler import simulate_euler, velocity_from_stream
from landforge.hydrodynamics.kdv import COURANT, soliton_train, solve_kdv
from landforge.hydrodynamics.shallow_water import simulate_shallow_water
from landforge.noise import fbm

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _report import fmt, one_line, print_table  # the sibling helper module

F64 = NDArray[np.float64]
PARTS = ("euler", "shallow", "burgers", "kdv", "presets")
PRESET_TARGET_S = 10.0  # every hydro.* step of a hydro-* preset at its own domain
PRESET_TARGET_SIZE = 1025
SLOW_S = 30.0  # a run slower than this is not repeated

# name: (default, --quick)
DEFAULTS: dict[str, tuple[object, object]] = {
    "size": (1024, 256),
    "repeat": (3, 1),
    "euler_steps": (20, 10),
    "sw_iterations": (50, 20),
    "burgers_steps": (1000, 200),
    "baseline_steps": (100, 50),
    "kdv_steps": (100, 50),
    "preset_size": (0, 257),
    "preset_repeat": (1, 1),
}


@dataclass
class Row:
    """One line of the summary table."""

    part: str
    size: str
    metric: str
    landforge: str
    baseline: str
    ratio: str
    target: str = ""


def best_of(repeat: int, fns: dict[str, Callable[[], object]]) -> tuple[dict[str, float], dict]:
    """Best wall time (s) of ``repeat`` runs of every fn, interleaved (a burst of load
    elsewhere hits all alike), and each fn's last result. A run over SLOW_S seconds is
    not repeated."""
    times: dict[str, float] = {}
    results: dict[str, object] = {}
    for i in range(repeat):
        for key, fn in fns.items():
            if i > 0 and times[key] > SLOW_S:
                continue
            t0 = time.perf_counter()
            results[key] = fn()
            dt = time.perf_counter() - t0
            times[key] = min(times.get(key, math.inf), dt)
    return times, results


def ratio(lf_seconds: float, base_seconds: float) -> str:
    """landforge speed / baseline speed, from the seconds of the same work."""
    return f"{base_seconds / lf_seconds:.1f}x"


# ----------------------------------------------------------------------------------
# euler
# ----------------------------------------------------------------------------------

GHOST = 4  # ghost cells of the padded velocity (departure <= 2 cells + cubic stencil)
MAX_SHIFT = 2.0


class NumpyProjector:
    """Exact projection onto the fields with zero central-difference divergence.

    Everything in velocity x cells, as in landforge. Periodic: ``rfft2`` of the
    divergence, times ``-1 / (sin²(kx) + sin²(ky))``, ``irfft2``. Walls: the divergence
    mirrored to a 2n x 2n periodic grid (``np.pad(..., "symmetric")``, the half-sample
    even extension), solved there the same way; its solution is even, so its central
    gradient has no normal component on the walls, and the top-left block is the
    walls solution (numpy has no DCT; this is the same eigenbasis at 4x the size).
    """

    def __init__(self, shape: tuple[int, int], periodic: bool) -> None:
        self.shape = shape
        self.periodic = periodic
        ny, nx = shape if periodic else (2 * shape[0], 2 * shape[1])
        self.full = (ny, nx)
        ky = np.fft.fftfreq(ny, 1.0 / ny)
        kx = np.fft.rfftfreq(nx, 1.0 / nx)
        sy = np.sin(2 * np.pi * ky / ny)
        sx = np.sin(2 * np.pi * kx / nx)
        sy[(ky == 0) | (2 * np.abs(ky) == ny)] = 0.0  # modes the central difference can't see
        sx[(kx == 0) | (2 * np.abs(kx) == nx)] = 0.0
        s2 = sy[:, None] ** 2 + sx[None, :] ** 2
        with np.errstate(divide="ignore"):
            self.neg_inv = np.where(s2 > 0, -1.0 / s2, 0.0)

    def divergence(self, u: F64, v: F64) -> F64:
        if self.periodic:
            return 0.5 * (np.roll(u, -1, 1) - np.roll(u, 1, 1)) + 0.5 * (
                np.roll(v, -1, 0) - np.roll(v, 1, 0)
            )
        up = np.pad(u, ((0, 0), (1, 1)), mode="symmetric")
        up[:, 0] *= -1.0  # the normal component flips sign across a wall
        up[:, -1] *= -1.0
        vp = np.pad(v, ((1, 1), (0, 0)), mode="symmetric")
        vp[0] *= -1.0
        vp[-1] *= -1.0
        return 0.5 * (up[:, 2:] - up[:, :-2]) + 0.5 * (vp[2:] - vp[:-2])

    def project(self, u: F64, v: F64) -> tuple[F64, F64]:
        d = self.divergence(u, v)
        if not self.periodic:
            rows, cols = self.shape
            d = np.pad(d, ((0, rows), (0, cols)), mode="symmetric")
        phi = np.fft.irfft2(np.fft.rfft2(d) * self.neg_inv, s=self.full)
        if self.periodic:
            gx = 0.5 * (np.roll(phi, -1, 1) - np.roll(phi, 1, 1))
            gy = 0.5 * (np.roll(phi, -1, 0) - np.roll(phi, 1, 0))
        else:  # phi is even about the walls: its ghosts mirror it, with no sign change
            rows, cols = self.shape
            p = np.pad(phi[:rows, :cols], 1, mode="symmetric")
            gx = 0.5 * (p[1:-1, 2:] - p[1:-1, :-2])
            gy = 0.5 * (p[2:, 1:-1] - p[:-2, 1:-1])
        return u - gx, v - gy


def _pad_velocity(a: F64, periodic: bool, flip_axis: int) -> F64:
    """``a`` with GHOST ghosts: wrapped, or mirrored with the normal component flipped."""
    if periodic:
        return np.pad(a, GHOST, mode="wrap")
    p = np.pad(a, GHOST, mode="symmetric")
    if flip_axis == 1:
        p[:, :GHOST] *= -1.0
        p[:, -GHOST:] *= -1.0
    else:
        p[:GHOST] *= -1.0
        p[-GHOST:] *= -1.0
    return p


def _catmull_rom(t: F64) -> tuple[F64, F64, F64, F64]:
    t2 = t * t
    t3 = t2 * t
    return (
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    )


def _van_leer(dm: F64, dp: F64) -> F64:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(dm * dp > 0.0, 2.0 * dm * dp / (dm + dp), 0.0)


def _density_euler(q: F64, u: F64, v: F64, k: float, periodic: bool) -> F64:
    """One forward-Euler flux-form step: upwind MUSCL (van Leer) face values, face
    velocity the mean of the two cells, walls carry nothing, outgoing amounts of a cell
    scaled down so that it never gives more than it holds."""
    qp = np.pad(q, 1, mode="wrap" if periodic else "edge")
    sx = _van_leer(q - qp[1:-1, :-2], qp[1:-1, 2:] - q)
    sy = _van_leer(q - qp[:-2, 1:-1], qp[2:, 1:-1] - q)
    w = 0.5 * (u + np.roll(u, -1, 1))
    fx = k * w * np.where(w >= 0.0, q + 0.5 * sx, np.roll(q - 0.5 * sx, -1, 1))
    w = 0.5 * (v + np.roll(v, -1, 0))
    fy = k * w * np.where(w >= 0.0, q + 0.5 * sy, np.roll(q - 0.5 * sy, -1, 0))
    if not periodic:
        fx[:, -1] = 0.0
        fy[-1, :] = 0.0
    out = (
        np.maximum(fx, 0.0)
        + np.maximum(-np.roll(fx, 1, 1), 0.0)
        + np.maximum(fy, 0.0)
        + np.maximum(-np.roll(fy, 1, 0), 0.0)
    )
    limit = np.maximum(q, 0.0) * (1.0 - 1e-12)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(out > limit, limit / out, 1.0)
    fx *= np.where(fx > 0.0, scale, np.roll(scale, -1, 1))
    fy *= np.where(fy > 0.0, scale, np.roll(scale, -1, 0))
    return q - fx + np.roll(fx, 1, 1) - fy + np.roll(fy, 1, 0)


def euler_numpy(
    rho: F64, u: F64, v: F64, *, cell_size: float, steps: int, cfl: float, periodic: bool
) -> tuple[F64, F64, F64, list[float]]:
    """The numpy baseline: initial projection, then per step advect (semi-Lagrangian,
    bicubic) - project - advect the density (Heun). Returns rho, u, v and the dts."""
    rows, cols = rho.shape
    proj = NumpyProjector(rho.shape, periodic)
    u, v = proj.project(u, v)
    q = rho.copy()
    wp = cols + 2 * GHOST
    pr, pc = np.mgrid[GHOST : rows + GHOST, GHOST : cols + GHOST].astype(np.float64)
    dts = []
    for _ in range(steps):
        peak = max(float(np.abs(u).max()), float(np.abs(v).max()))
        dt = cfl * cell_size / peak
        k = dt / cell_size
        up = _pad_velocity(u, periodic, 1)
        vp = _pad_velocity(v, periodic, 0)
        fu, fv = up.ravel(), vp.ravel()
        # midpoint rule: bilinear velocity half-way back, then the full step back
        x = pc - np.clip(0.5 * k * u, -MAX_SHIFT, MAX_SHIFT)
        y = pr - np.clip(0.5 * k * v, -MAX_SHIFT, MAX_SHIFT)
        x0, y0 = np.floor(x), np.floor(y)
        tx, ty = x - x0, y - y0
        i = y0.astype(np.intp) * wp + x0.astype(np.intp)
        um = (1 - ty) * ((1 - tx) * fu[i] + tx * fu[i + 1]) + ty * (
            (1 - tx) * fu[i + wp] + tx * fu[i + wp + 1]
        )
        vm = (1 - ty) * ((1 - tx) * fv[i] + tx * fv[i + 1]) + ty * (
            (1 - tx) * fv[i + wp] + tx * fv[i + wp + 1]
        )
        x = pc - np.clip(k * um, -MAX_SHIFT, MAX_SHIFT)
        y = pr - np.clip(k * vm, -MAX_SHIFT, MAX_SHIFT)
        x0, y0 = np.floor(x), np.floor(y)
        wx = _catmull_rom(x - x0)
        wy = _catmull_rom(y - y0)
        i = y0.astype(np.intp) * wp + x0.astype(np.intp)
        new = []
        for flat in (fu, fv):
            acc = np.zeros_like(u)
            near = []
            for j in range(4):
                row = np.zeros_like(u)
                for m in range(4):
                    sample = flat[i + (j - 1) * wp + (m - 1)]
                    row += wx[m] * sample
                    if j in (1, 2) and m in (1, 2):
                        near.append(sample)
                acc += wy[j] * row
            lo = np.minimum(np.minimum(near[0], near[1]), np.minimum(near[2], near[3]))
            hi = np.maximum(np.maximum(near[0], near[1]), np.maximum(near[2], near[3]))
            new.append(np.clip(acc, lo, hi))
        u1, v1 = proj.project(new[0], new[1])
        q1 = _density_euler(q, u, v, k, periodic)
        q2 = _density_euler(q1, u1, v1, k, periodic)
        q = 0.5 * (q + q2)
        u, v = u1, v1
        dts.append(dt)
    return q, u, v, dts


def euler_setup(n: int) -> tuple[dict[str, tuple[F64, F64]], F64, float]:
    """Velocity per boundary (peak speed 1 m/s), density, cell size."""
    cs = 10.0
    psi = fbm((n, n), cell_size=cs, wavelength=n * cs / 5, octaves=3, seed=1, period=n * cs)
    vel = {}
    for b in ("walls", "periodic"):
        u, v = velocity_from_stream(psi, cell_size=cs, boundary=b)
        u64, v64 = u.astype(np.float64), v.astype(np.float64)
        s = 1.0 / math.sqrt(float((u64**2 + v64**2).max()))
        vel[b] = (u64 * s, v64 * s)
    rho = 0.5 * (fbm((n, n), cell_size=cs, wavelength=1500.0, seed=2).astype(np.float64) + 1.0)
    return vel, rho, cs


def bench_euler(n: int, steps: int, repeat: int) -> list[Row]:
    vel, rho, cs = euler_setup(n)
    w_vel, w_rho, _ = euler_setup(32)  # warm-up (JIT)
    simulate_euler(w_rho, *w_vel["walls"], cell_size=cs, time=1e9, max_steps=2, boundary="walls")
    simulate_euler(w_rho, *w_vel["periodic"], cell_size=cs, time=1e9, max_steps=2)
    rows = []
    for b in ("walls", "periodic"):
        u, v = vel[b]
        periodic = b == "periodic"
        times, res = best_of(
            repeat,
            {
                "lf": lambda u=u, v=v, b=b: simulate_euler(
                    rho, u, v, cell_size=cs, time=1e9, cfl=0.5, boundary=b, max_steps=steps
                ),
                "np": lambda u=u, v=v, p=periodic: euler_numpy(
                    rho, u, v, cell_size=cs, steps=steps, cfl=0.5, periodic=p
                ),
            },
        )
        lf = res["lf"]
        q, un, vn, dts = res["np"]
        assert lf.steps == steps, lf.steps
        proj = NumpyProjector(rho.shape, periodic)
        peak = max(float(np.abs(un).max()), float(np.abs(vn).max()))
        np_div = float(np.abs(proj.divergence(un, vn)).max()) / peak
        lu, lv = lf.u.astype(np.float64), lf.v.astype(np.float64)
        lf_div_f32 = float(np.abs(proj.divergence(lu, lv)).max()) / float(np.abs([lu, lv]).max())
        total = rho.sum()
        lf_drift = abs(float(lf.density.sum(dtype=np.float64)) - total) / total
        np_drift = abs(float(q.sum()) - total) / total
        dist = float(np.linalg.norm(lf.density - q) / np.linalg.norm(q - q.mean()))
        energy = float((lu**2 + lv**2).sum() / (un**2 + vn**2).sum())
        sps_lf, sps_np = steps / times["lf"], steps / times["np"]
        print(
            f"{b:>8}: landforge {times['lf']:.2f} s ({sps_lf:.2f} steps/s), numpy "
            f"{times['np']:.2f} s ({sps_np:.2f} steps/s), {ratio(times['lf'], times['np'])}; "
            f"dt {lf.max_dt:.3g} s (numpy {max(dts):.3g} s)"
        )
        print(
            f"          rel. divergence: landforge {lf.max_divergence:.1e} (reported; "
            f"{lf_div_f32:.1e} of its float32 output), numpy {np_div:.1e}; density total "
            f"drift: landforge {lf_drift:.1e}, numpy {np_drift:.1e}; density min "
            f"{float(lf.density.min()):.3g} / {float(q.min()):.3g}"
        )
        print(
            f"          landforge vs numpy: density L2 distance {dist:.1e} x the density's "
            f"spread, kinetic energy ratio {energy:.5f} (the baseline's pressure is first "
            f"order in time)"
        )
        rows.append(
            Row(
                f"euler {b}",
                f"{n}²",
                f"steps/s ({steps} steps)",
                fmt(sps_lf),
                fmt(sps_np),
                ratio(times["lf"], times["np"]),
            )
        )
    return rows


# ----------------------------------------------------------------------------------
# shallow water
# ----------------------------------------------------------------------------------

DR = (0, 1, 1, 1, 0, -1, -1, -1)  # E, SE, S, SW, W, NW, N, NE (row, col offsets)
DC = (1, 1, 0, -1, -1, -1, 0, 1)
_H = 0.5**0.5
UX = (1.0, _H, 0.0, -_H, -1.0, -_H, 0.0, _H)
UY = (0.0, _H, 1.0, _H, 0.0, -_H, -1.0, -_H)


def _nb(padded: F64, k: int, shape: tuple[int, int]) -> F64:
    """View of a 1-cell padded array: [r, c] -> the neighbour of (r, c) in direction k."""
    rows, cols = shape
    return padded[1 + DR[k] : 1 + DR[k] + rows, 1 + DC[k] : 1 + DC[k] + cols]


@dataclass
class SWParams:
    cell_size: float
    iterations: int
    dt: float = 3.0
    rain: float = 1.0  # mm per iteration
    evaporation: float = 0.005
    capacity: float = 10.0
    dissolving: float = 0.05
    deposition: float = 0.3
    gravity: float = 9.81
    friction: float = 0.04
    min_tilt: float = 0.01
    max_erosion_depth: float = 0.5
    pipe_depth_limit: float = 2.0
    boundary: str = "open"


def shallow_numpy(b0: F64, p: SWParams) -> dict[str, object]:
    """The 8-neighbour virtual-pipe model of landforge's docstring, in numpy."""
    shape = b0.shape
    rows, cols = shape
    cs, g = p.cell_size, p.gravity
    cell_area = cs * cs
    open_ = p.boundary == "open"
    width = [(math.sqrt(2) / 6 if k % 2 else 2 / 3) * cs for k in range(8)]
    inv_len = [1.0 / (math.sqrt(2) * cs if k % 2 else cs) for k in range(8)]
    inv_width = 1.0 / ((2 / 3 + math.sqrt(2) / 6) * cs)
    inv_depth = 1.0 / p.max_erosion_depth
    # per direction: the cells whose neighbour is off the grid, and there the bed of the
    # dry ghost cell (the slope from the opposite neighbour continued, never higher)
    r_idx, c_idx = np.indices(shape)
    pad_nan = np.pad(b0, 1, constant_values=np.nan)
    outside, ghost = [], []
    for k in range(8):
        off = (
            (r_idx + DR[k] < 0)
            | (r_idx + DR[k] >= rows)
            | (c_idx + DC[k] < 0)
            | (c_idx + DC[k] >= cols)
        )
        idx = np.flatnonzero(off)
        opposite = _nb(pad_nan, (k + 4) % 8, shape).ravel()[idx]
        here = b0.ravel()[idx]
        ext = 2.0 * here - opposite
        ghost.append(np.where(np.isfinite(ext) & (ext < here), ext, here))
        outside.append(idx)
    b, d, s = b0.copy(), np.zeros(shape), np.zeros(shape)
    f = np.zeros((8, rows, cols))
    speed = np.zeros(shape)
    rain_m = p.rain * 1e-3
    water_out = sed_out = evaporated = 0.0
    substeps = 0
    for _ in range(p.iterations):
        d += rain_m
        depth = min(float(d.max()), p.pipe_depth_limit)
        step = 0.5 * cs / math.sqrt(g * depth) if depth > 0 else math.inf
        n = 1 if step >= p.dt else math.ceil(p.dt / step)
        h = p.dt / n
        dissolve = 1.0 - (1.0 - p.dissolving) ** (1.0 / n)
        deposit = 1.0 - (1.0 - p.deposition) ** (1.0 / n)
        evap = 1.0 - (1.0 - p.evaporation) ** (1.0 / n)
        for _ in range(n):
            # 1. fluxes, each cell's own 8 pipes, then scaled to the water it holds
            eta = b + d
            pb, pe = np.pad(b, 1), np.pad(eta, 1)
            fric = h * p.friction * speed
            total = np.zeros(shape)
            with np.errstate(divide="ignore", invalid="ignore"):
                for k in range(8):
                    bj = _nb(pb, k, shape).copy()
                    ej = _nb(pe, k, shape).copy()
                    bj.flat[outside[k]] = ghost[k]
                    ej.flat[outside[k]] = ghost[k]  # the ghost cell is dry
                    hk = np.maximum(eta, ej) - np.maximum(b, bj)
                    hp = np.minimum(hk, p.pipe_depth_limit)
                    fk = f[k] + (h * g * inv_len[k] * width[k]) * hp * (eta - ej)
                    fk = np.maximum(fk, 0.0) * hp / (hp + fric)
                    fk = np.where(hk > 0.0, fk, 0.0)
                    if not open_:
                        fk.flat[outside[k]] = 0.0
                    f[k] = fk
                    total += fk
                vol = d * cell_area
                tot = total * h
                scale = np.where(tot > vol, np.where(vol > 0.0, vol / tot, 0.0), 1.0)
                f *= scale
                conc = np.where(vol > 0.0, s / vol, 0.0)
            # 2.-4. gather the inflows: depth, velocity, sediment moved with the water
            pf = np.pad(f, ((0, 0), (1, 1), (1, 1)))
            pconc = np.pad(conc, 1)
            net, fx, fy, sed = (np.zeros(shape) for _ in range(4))
            for k in range(8):
                fo = f[k]
                fi = _nb(pf[(k + 4) % 8], k, shape)  # the neighbour's pipe towards us
                nk = fo - fi
                net -= nk
                fx += nk * UX[k]
                fy += nk * UY[k]
                sed += _nb(pconc, k, shape) * (fi * h) - conc * (fo * h)
                edge = fo.ravel()[outside[k]] * h  # what leaves the grid (0 if closed)
                water_out += float(edge.sum())
                sed_out += float((conc.ravel()[outside[k]] * edge).sum()) * cell_area
            # 5. capacity from the Sobel tilt of the old free surface; erosion never
            # below the lowest neighbour's bed; deposition of the excess
            e = np.pad(eta, 1, mode="edge")
            gx = (e[:-2, 2:] + 2 * e[1:-1, 2:] + e[2:, 2:]) - (
                e[:-2, :-2] + 2 * e[1:-1, :-2] + e[2:, :-2]
            )
            gy = (e[2:, :-2] + 2 * e[2:, 1:-1] + e[2:, 2:]) - (
                e[:-2, :-2] + 2 * e[:-2, 1:-1] + e[:-2, 2:]
            )
            g2 = (gx * gx + gy * gy) / (8.0 * cs) ** 2
            tilt = np.sqrt(g2 / (1.0 + g2))
            pb = np.pad(b, 1, mode="edge")
            low = np.minimum.reduce([_nb(pb, k, shape) for k in range(8)])
            dn = d + net * h / cell_area
            davg = 0.5 * (d + dn)
            with np.errstate(divide="ignore", invalid="ignore"):
                vel = 0.5 * np.sqrt(fx * fx + fy * fy) * inv_width / davg
            speed = np.where(davg > 1e-12, vel, 0.0)
            cap = p.capacity * np.maximum(tilt, p.min_tilt) * speed
            cap *= np.clip(dn * inv_depth, 0.0, 1.0)
            cap = np.minimum(cap, dn)
            st = s + sed
            gap = cap - st
            room = np.maximum(b - low, 0.0)
            amount = np.where(gap > 0.0, np.minimum(dissolve * gap, room), deposit * gap)
            b = b - amount
            s = st + amount
            # 6. evaporation
            ev = np.where(dn > 0.0, dn * evap, 0.0)
            d = dn - ev
            evaporated += float(ev.sum()) * cell_area
        substeps += n
    return {
        "elevation": b,
        "water_depth": np.maximum(d, 0.0),
        "sediment": np.maximum(s, 0.0),
        "rain_volume": rain_m * b0.size * cell_area * p.iterations,
        "evaporated_volume": evaporated,
        "outflow_volume": water_out,
        "sediment_outflow_volume": sed_out,
        "substeps": substeps,
    }


def _sw_terrain(n: int) -> F64:
    z = fbm((n, n), cell_size=30.0, wavelength=6000.0, octaves=8, seed=1).astype(np.float64)
    return (z - z.min()) / (z.max() - z.min()) * 200.0


def bench_shallow(n: int, iterations: int, repeat: int) -> list[Row]:
    z = _sw_terrain(n)
    p = SWParams(cell_size=30.0, iterations=iterations)
    kw = {"cell_size": p.cell_size, "iterations": iterations, "dt": p.dt, "rain": p.rain}
    simulate_shallow_water(_sw_terrain(64), **{**kw, "iterations": 2})  # warm-up (JIT)
    simulate_shallow_water(_sw_terrain(256), **{**kw, "iterations": 2})  # parallel kernels
    times, res = best_of(
        repeat,
        {"lf": lambda: simulate_shallow_water(z, **kw), "np": lambda: shallow_numpy(z, p)},
    )
    lf, nb = res["lf"], res["np"]
    area = p.cell_size**2

    def budget(stored: float, rain: float, evap: float, out: float) -> float:
        return abs(rain - (stored + evap + out)) / rain

    lf_err = budget(
        float(lf.water_depth.sum(dtype=np.float64)) * area,
        lf.rain_volume,
        lf.evaporated_volume,
        lf.outflow_volume,
    )
    np_err = budget(
        float(nb["water_depth"].sum()) * area,
        nb["rain_volume"],
        nb["evaporated_volume"],
        nb["outflow_volume"],
    )
    dz = float(np.abs(lf.elevation - nb["elevation"]).max())
    dd = float(np.abs(lf.water_depth - nb["water_depth"]).max())
    eroded = float(lf.erosion_amount.max())
    ips_lf, ips_np = iterations / times["lf"], iterations / times["np"]
    print(
        f"landforge {times['lf']:.2f} s ({ips_lf:.1f} it/s, {lf.substeps} substeps), numpy "
        f"{times['np']:.2f} s ({ips_np:.2f} it/s, {nb['substeps']} substeps), "
        f"{ratio(times['lf'], times['np'])}"
    )
    print(
        f"water budget error: landforge {lf_err:.1e}, numpy {np_err:.1e} (of the rain; "
        f"outflow {lf.outflow_volume:.4g} / {nb['outflow_volume']:.4g} m³); landforge vs numpy: "
        f"max |d bed| {dz:.2e} m (deepest erosion {eroded:.3g} m), max |d depth| {dd:.2e} m "
        f"(deepest water {float(lf.water_depth.max()):.3g} m)"
    )
    return [
        Row(
            "shallow water",
            f"{n}²",
            f"iterations/s ({iterations} it)",
            fmt(ips_lf),
            fmt(ips_np),
            ratio(times["lf"], times["np"]),
        )
    ]


# ----------------------------------------------------------------------------------
# burgers
# ----------------------------------------------------------------------------------


def _burgers_dflux(u: F64, order: int, periodic: bool) -> F64:
    """``F_{i+1/2} - F_{i-1/2}`` of every cell: exact Godunov flux of ``u²/2`` on face
    states from the cell values (order 1) or minmod MUSCL (order 2), 2 ghosts a side."""
    n = u.shape[1]
    w = np.pad(u, ((0, 0), (2, 2)), mode="wrap" if periodic else "edge")
    if order == 2:
        a = w[:, 1:-1] - w[:, :-2]
        b = w[:, 2:] - w[:, 1:-1]
        slope = 0.5 * (np.sign(a) + np.sign(b)) * np.minimum(np.abs(a), np.abs(b))
        ul = w[:, 1 : n + 2] + 0.5 * slope[:, : n + 1]  # slope[j] is buffer cell j + 1
        ur = w[:, 2 : n + 3] - 0.5 * slope[:, 1 : n + 2]
    else:
        ul = w[:, 1 : n + 2]
        ur = w[:, 2 : n + 3]
    lo = np.maximum(ul, 0.0)
    hi = np.minimum(ur, 0.0)
    flux = 0.5 * np.maximum(lo * lo, hi * hi)
    return flux[:, 1:] - flux[:, :-1]


class _StopCalibrationError(Exception):
    """Raised by the calibration callback to stop the run once it has its step."""


def burgers_numpy(u0: F64, *, dx: float, steps: int, cfl: float, order: int) -> F64:
    """``steps`` steps of dt = cfl C dx / max|u|, SSP-RK2 (as landforge's kernel does for
    both orders), periodic rows."""
    u = u0.copy()
    limit = TVD_COURANT[order]
    for _ in range(steps):
        c = cfl * limit / float(np.abs(u).max())  # dt / dx
        u1 = u - c * _burgers_dflux(u, order, True)
        u = 0.5 * (u + u1 - c * _burgers_dflux(u1, order, True))
    return u


def bench_burgers(n: int, steps: int, base_steps: int, repeat: int) -> list[Row]:
    dx, cfl = 10.0, 0.9
    u0 = fbm((n, n), cell_size=dx, wavelength=2000.0, octaves=8, seed=3).astype(np.float64)
    u0 /= np.abs(u0).max()
    base_steps = min(base_steps, steps)
    rows = []
    for order in (2, 1):
        limit = TVD_COURANT[order]
        reached: dict[int, float] = {}

        def record(step: int, t: float, _u: object, reached: dict[int, float] = reached) -> None:
            if step in (steps, base_steps):
                reached[step] = t
            if step == steps:
                raise _StopCalibrationError  # stop the calibration run here

        # warm-up (JIT) and calibration: the time reached after `steps` steps; any end
        # time far beyond it (dt >= cfl C dx, as max|u| = 1 at start and never grows)
        far = 100.0 * steps * cfl * limit * dx
        solve_burgers(u0[:8], dx=dx, time=10.0, cfl=cfl, order=order)
        t0 = time.perf_counter()
        try:
            solve_burgers(u0, dx=dx, time=far, cfl=cfl, order=order, callback=record)
            raise RuntimeError(f"solve_burgers reached t = {far:g} in under {steps} steps")
        except _StopCalibrationError:
            pass
        t_cal = time.perf_counter() - t0
        t_end, t_base = reached[steps], reached[base_steps]
        times, res = best_of(
            repeat,
            {
                "lf": lambda t_end=t_end, order=order: solve_burgers(
                    u0, dx=dx, time=t_end, cfl=cfl, order=order
                ),
                "np": lambda order=order: burgers_numpy(
                    u0, dx=dx, steps=base_steps, cfl=cfl, order=order
                ),
            },
        )
        lf = res["lf"]
        assert lf.steps == steps, (lf.steps, steps)
        ref = solve_burgers(u0, dx=dx, time=t_base, cfl=cfl, order=order)
        assert ref.steps == base_steps, (ref.steps, base_steps)
        diff = float(np.abs(ref.u - res["np"]).max())
        lf_1000 = times["lf"] * 1000 / steps
        np_1000 = times["np"] * 1000 / base_steps
        mass = abs(float(lf.u.sum(dtype=np.float64)) - u0.sum()) / np.abs(u0).sum()
        print(
            f"order {order}: landforge {steps} steps in {times['lf']:.2f} s (calibration run "
            f"{t_cal:.2f} s with the callback), numpy {base_steps} steps in {times['np']:.2f} s;"
            f" per 1000 steps {lf_1000:.2f} s vs {np_1000:.2f} s, {ratio(lf_1000, np_1000)}"
        )
        print(
            f"         after {base_steps} steps landforge vs numpy max |diff| {diff:.2e} "
            f"(max|u| {float(np.abs(ref.u).max()):.3f}; landforge returns float32); mass "
            f"drift after {steps} steps {mass:.1e}, courant max {lf.courant_max:.3f}"
        )
        rows.append(
            Row(
                f"burgers order {order}",
                f"{n}x{n}",
                "s / 1000 steps" + ("" if steps == 1000 else f" ({steps} scaled)"),
                f"{lf_1000:.2f}",
                f"{np_1000:.2f}" + ("" if base_steps == 1000 else f" ({base_steps} scaled)"),
                ratio(lf_1000, np_1000),
                f"max|diff| {diff:.1e}",
            )
        )
    return rows


# ----------------------------------------------------------------------------------
# kdv
# ----------------------------------------------------------------------------------


def kdv_numpy(u0: F64, *, dx: float, dt: float, steps: int, alpha: float) -> F64:
    """ETDRK4 (Cox-Matthews, Kassam-Trefethen coefficients), numpy.fft along axis 1."""
    n = u0.shape[1]
    nk = n // 2 + 1
    keep = np.arange(nk) <= math.ceil(n / 3) - 1  # 2/3 rule
    k = 2.0 * np.pi * np.arange(nk) / (n * dx)
    lin = 1j * k**3
    m = 32  # points on the full circle of radius 1 around each dt L (L is imaginary)
    lr = dt * lin[:, None] + np.exp(2j * np.pi * (np.arange(1, m + 1) - 0.5) / m)[None, :]
    e, e2 = np.exp(dt * lin), np.exp(dt * lin / 2)
    q = dt * np.mean((np.exp(lr / 2) - 1) / lr, axis=1)
    f1 = dt * np.mean((-4 - lr + np.exp(lr) * (4 - 3 * lr + lr**2)) / lr**3, axis=1)
    f2 = dt * np.mean((2 + lr + np.exp(lr) * (lr - 2)) / lr**3, axis=1)
    f3 = dt * np.mean((-4 - 3 * lr - lr**2 + np.exp(lr) * (4 - lr)) / lr**3, axis=1)
    g = np.where(keep, -0.5j * alpha * k, 0.0)

    def nonlinear(w: NDArray[np.complex128]) -> NDArray[np.complex128]:
        return g * np.fft.rfft(np.fft.irfft(w, n=n, axis=1) ** 2, axis=1)

    v = np.fft.rfft(u0, axis=1)
    v[:, ~keep] = 0.0
    for _ in range(steps):
        nv = nonlinear(v)
        a = e2 * v + q * nv
        na = nonlinear(a)
        b = e2 * v + q * na
        nb = nonlinear(b)
        c = e2 * a + q * (2 * nb - nv)
        nc = nonlinear(c)
        v = e * v + f1 * nv + 2 * f2 * (na + nb) + f3 * nc
    return np.fft.irfft(v, n=n, axis=1)


def bench_kdv(n: int, steps: int, repeat: int) -> list[Row]:
    dx, alpha = 0.2, 6.0

    def initial(size: int) -> F64:
        wavy = fbm((size, size), cell_size=1.0, wavelength=size / 3, octaves=3, seed=4)
        return soliton_train(
            (size, size),
            cell_size=1.0,
            azimuth_deg=90.0,
            amplitudes=[1.0, 0.6, 0.3],
            spacing_m=size / 6,
            length_scale=1.0 / dx,
            transverse=wavy * size / 20,
        ).astype(np.float64)

    u0 = initial(n)
    # the solver's own default step rule, computed here and passed to both
    nk_max = math.ceil(n / 3) - 1
    proj = np.fft.rfft(u0, axis=1)
    proj[:, nk_max + 1 :] = 0.0
    amax = float(np.abs(np.fft.irfft(proj, n=n, axis=1)).max())
    dt = COURANT / (alpha * amax * 2 * np.pi * nk_max / (n * dx))
    solve_kdv(initial(64), dx=dx, time=2 * dt, dt=dt)  # warm-up (JIT)
    times, res = best_of(
        repeat,
        {
            "lf": lambda: solve_kdv(u0, dx=dx, time=steps * dt, dt=dt, alpha=alpha),
            "np": lambda: kdv_numpy(u0, dx=dx, dt=dt, steps=steps, alpha=alpha),
        },
    )
    lf, ref = res["lf"], res["np"]
    assert lf.steps == steps, (lf.steps, steps)
    diff = float(np.abs(lf.u - ref).max())
    p0 = (np.fft.irfft(proj, n=n, axis=1) ** 2).sum(axis=1)
    np_mom = float((np.abs((ref**2).sum(axis=1) - p0) / p0).max())
    lf_1000, np_1000 = times["lf"] * 1000 / steps, times["np"] * 1000 / steps
    print(
        f"dt {dt:.4g} (courant {COURANT}); {steps} steps: landforge {times['lf']:.2f} s, numpy "
        f"{times['np']:.2f} s; per 1000 steps {lf_1000:.1f} s vs {np_1000:.1f} s, "
        f"{ratio(lf_1000, np_1000)}"
    )
    print(
        f"landforge vs numpy max |diff| {diff:.2e} (max u {float(lf.u.max()):.3f}; landforge "
        f"returns float32); momentum drift landforge {lf.momentum_drift:.1e}, numpy "
        f"{np_mom:.1e}; mass drift landforge {lf.mass_drift:.1e}"
    )
    label = "s / 1000 steps" + ("" if steps == 1000 else f" ({steps} scaled)")
    return [
        Row(
            "kdv",
            f"{n}x{n}",
            label,
            f"{lf_1000:.1f}",
            f"{np_1000:.1f}",
            ratio(lf_1000, np_1000),
            f"max|diff| {diff:.1e}",
        )
    ]


# ----------------------------------------------------------------------------------
# presets
# ----------------------------------------------------------------------------------


def _run_steps(recipe) -> list[tuple[str, str, float]]:
    """(step id, stage id, seconds) of every step, applied one by one as run() does."""
    from landforge.core.stage import Context
    from landforge.core.terrain import Terrain
    from landforge.recipe import validate
    from landforge.recipe.run import apply_step

    resolved = validate(recipe)
    terrain = Terrain(recipe.domain.to_domain(), attrs={"seed": recipe.seed})
    out = []
    for rs in resolved:
        ctx = Context.for_step(recipe.seed, rs.step.id)
        t0 = time.perf_counter()
        terrain = apply_step(rs, terrain, ctx)
        out.append((rs.step.id, rs.stage.id, time.perf_counter() - t0))
    return out


def bench_presets(size: int, repeat: int) -> tuple[list[Row], bool | None]:
    """Rows and whether the target is met (None: nothing judged)."""
    from landforge.recipe import list_presets, load_preset

    names = [name for name in list_presets() if name.startswith("hydro-")]
    if not names:
        print("no preset named hydro-* found (landforge.recipe.list_presets()): nothing to run")
        return [
            Row("presets", "-", "hydro-* presets", "none found", "-", "-", "not measured")
        ], None
    rows: list[Row] = []
    verdict: bool | None = None
    for name in names:
        try:
            recipe = load_preset(name)
            own = recipe.domain.shape
            if size:
                recipe = recipe.with_domain(shape=(size, size))
            shape = recipe.domain.shape
            judged = tuple(shape) == tuple(own) and min(shape) >= PRESET_TARGET_SIZE
            _run_steps(recipe.with_domain(shape=(129, 129)))  # warm-up (JIT)
            steps = _run_steps(recipe)
            for _ in range(repeat - 1):  # best of the runs, step by step
                again = _run_steps(recipe)
                steps = [(i, s, min(t, u)) for (i, s, t), (*_, u) in zip(steps, again, strict=True)]
        except Exception as exc:  # one preset failing still leaves the others
            traceback.print_exc(limit=3)
            rows.append(Row(f"preset {name}", "-", "run", f"failed ({one_line(exc)})", "-", "-"))
            verdict = False
            continue
        total = sum(s for *_, s in steps)
        print(
            f"{name}: {shape[0]}x{shape[1]} cells of {recipe.domain.cell_size:g} m, "
            f"{total:.2f} s in all" + ("" if judged else " (not the preset's own domain)")
        )
        for step_id, stage_id, seconds in steps:
            hydro = stage_id.startswith("hydro.")
            flag = " OVER 10 s" if hydro and seconds > PRESET_TARGET_S else ""
            print(f"  {step_id:<24} {stage_id:<22} {seconds:8.2f} s{flag}")
            if hydro:
                ok = seconds < PRESET_TARGET_S
                target = f"< {PRESET_TARGET_S:g} s: {'met' if ok else 'NOT met'}"
                if judged:
                    verdict = ok if verdict is None else verdict and ok
                else:
                    target = "(not judged: reduced domain)"
                rows.append(
                    Row(
                        f"preset {name}",
                        f"{shape[0]}²" if shape[0] == shape[1] else f"{shape[0]}x{shape[1]}",
                        f"{step_id} ({stage_id}) s",
                        f"{seconds:.2f}",
                        "-",
                        "-",
                        target,
                    )
                )
    return rows, verdict


# ----------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(PARTS), help="comma-separated parts to run")
    ap.add_argument("--quick", action="store_true", help="256², few steps, 1 repeat: a smoke run")
    for name, (default, quick) in DEFAULTS.items():
        ap.add_argument(
            "--" + name.replace("_", "-"),
            type=int,
            default=None,
            help=f"default {default}, --quick {quick}"
            + (" (0: each preset's own domain)" if name == "preset_size" else ""),
        )
    args = ap.parse_args(argv)
    for name, (default, quick) in DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, quick if args.quick else default)
    parts = [p.strip() for p in args.only.split(",") if p.strip()]
    unknown = set(parts) - set(PARTS)
    if unknown:
        ap.error(f"unknown part(s) {', '.join(sorted(unknown))}; choose from {', '.join(PARTS)}")
    n = args.size

    print(
        f"landforge hydrodynamics benchmark: {os.cpu_count()} CPUs, numba "
        f"{numba.config.NUMBA_NUM_THREADS} threads, load average "
        + " ".join(f"{x:.2f}" for x in os.getloadavg())
        + f", numpy {np.__version__}"
        + (" (--quick)" if args.quick else "")
    )
    t_all = time.perf_counter()
    summary: list[Row] = []
    verdict: bool | None = None
    jobs: dict[str, tuple[str, Callable[[], list[Row]]]] = {
        "euler": (
            f"simulate_euler vs numpy, {n}², {args.euler_steps} steps",
            lambda: bench_euler(n, args.euler_steps, args.repeat),
        ),
        "shallow": (
            f"simulate_shallow_water vs numpy, {n}², {args.sw_iterations} iterations",
            lambda: bench_shallow(n, args.sw_iterations, args.repeat),
        ),
        "burgers": (
            f"solve_burgers vs numpy, {n} rows x {n} columns",
            lambda: bench_burgers(n, args.burgers_steps, args.baseline_steps, args.repeat),
        ),
        "kdv": (
            f"solve_kdv vs numpy ETDRK4, {n} rows x {n} points",
            lambda: bench_kdv(n, args.kdv_steps, args.repeat),
        ),
    }
    for part in PARTS:
        if part not in parts:
            continue
        load = os.getloadavg()[0]
        print(f"\n== {part} (load average {load:.2f})", end="", flush=True)
        try:
            if part == "presets":
                print(": hydro-* presets step by step", flush=True)
                rows, verdict = bench_presets(args.preset_size, args.preset_repeat)
                summary += rows
            else:
                title, job = jobs[part]
                print(f": {title}", flush=True)
                summary += job()
        except Exception as exc:  # one part failing still leaves the others' summary
            traceback.print_exc()
            summary.append(Row(part, "-", "-", f"failed ({one_line(exc)})", "-", "-"))
    print(
        f"\n== summary ({os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}, "
        f"{time.perf_counter() - t_all:.0f} s in all; ratio = landforge speed / baseline "
        f"speed, > 1: landforge faster)"
    )
    print_table(
        ("part", "size", "metric", "landforge", "baseline", "ratio", "target"),
        [(r.part, r.size, r.metric, r.landforge, r.baseline, r.ratio, r.target) for r in summary],
        "lrlrrrl",
    )
    if "presets" in parts:
        state = {None: "not measured", True: "met", False: "NOT met"}[verdict]
        print(
            f"target: every hydro layer of a hydro-* preset at {PRESET_TARGET_SIZE}² < "
            f"{PRESET_TARGET_S:g} s: {state}"
        )


if __name__ == "__main__":
    main()
