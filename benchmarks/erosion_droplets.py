"""Benchmark: droplet hydraulic erosion, landforge on 2 threads and 1 thread vs a plain baseline.

Run as ``python benchmarks/erosion_droplets.py [--size 1024] [--droplets 200000]
[--repeat 3]``. On an fBm surface (100 m relief, 1 m cells) it times
:func:`landforge.erosion.droplets.erode_droplets` with numba on 2 threads and on 1
thread, and a straightforward single-threaded numba implementation of the same
Beyer (2015) physics written below (droplets in drawing order, brush weights computed
at every erosion step). All get the same start points; times are the best of
``--repeat`` (the three interleaved) after a warm-up (JIT) run. It prints seconds,
CPU seconds, droplets/second and ratios; how much faster a trivially parallel numba
loop runs on 2 threads right then (other processes on the cores lower it, and with
it the 2-thread figures); that landforge is bit-identical on 1 and 2 threads (and
across runs); its volume balance; and that the baseline removes a similar amount
of material.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numba
import numpy as np
from numba import njit

from landforge.erosion.droplets import erode_droplets
from landforge.noise import fbm

TARGET = 2.0


@njit(cache=True)
def baseline(
    z,
    xs,
    ys,
    inertia,
    capacity,
    min_drop,
    erosion_rate,
    deposition_rate,
    evaporation,
    gravity,
    max_lifetime,
    radius,
    initial_water,
    initial_speed,
    inv_cell,
):
    """Plain Beyer droplets, one after another, on ``z`` (float64, modified in place)."""
    rows, cols = z.shape
    ero = np.zeros_like(z)
    dep = np.zeros_like(z)
    carried = 0.0
    reach = max(0, math.ceil(radius) - 1)
    for i in range(xs.shape[0]):
        px = xs[i]
        py = ys[i]
        dirx = 0.0
        diry = 0.0
        speed = initial_speed
        water = initial_water
        sediment = 0.0
        left = False
        for _ in range(max_lifetime):
            nx = int(px)
            ny = int(py)
            u = px - nx
            v = py - ny
            h00 = z[ny, nx]
            h01 = z[ny, nx + 1]
            h10 = z[ny + 1, nx]
            h11 = z[ny + 1, nx + 1]
            gx = (h01 - h00) * (1 - v) + (h11 - h10) * v
            gy = (h10 - h00) * (1 - u) + (h11 - h01) * u
            h = h00 * (1 - u) * (1 - v) + h01 * u * (1 - v) + h10 * (1 - u) * v + h11 * u * v
            dirx = dirx * inertia - gx * inv_cell * (1 - inertia)
            diry = diry * inertia - gy * inv_cell * (1 - inertia)
            norm = math.sqrt(dirx * dirx + diry * diry)
            if norm == 0.0:
                break
            dirx /= norm
            diry /= norm
            px += dirx
            py += diry
            if px < 0 or py < 0 or px >= cols - 1 or py >= rows - 1:
                carried += sediment
                sediment = 0.0
                left = True
                break
            mx = int(px)
            my = int(py)
            a = px - mx
            b = py - my
            hn = (
                z[my, mx] * (1 - a) * (1 - b)
                + z[my, mx + 1] * a * (1 - b)
                + z[my + 1, mx] * (1 - a) * b
                + z[my + 1, mx + 1] * a * b
            )
            dh = hn - h
            cap = max(-dh, min_drop) * speed * water * capacity
            if sediment > cap or dh > 0:
                amount = min(dh, sediment) if dh > 0 else (sediment - cap) * deposition_rate
                sediment -= amount
                w00 = amount * (1 - u) * (1 - v)
                w01 = amount * u * (1 - v)
                w10 = amount * (1 - u) * v
                w11 = amount - w00 - w01 - w10
                z[ny, nx] += w00
                dep[ny, nx] += w00
                z[ny, nx + 1] += w01
                dep[ny, nx + 1] += w01
                z[ny + 1, nx] += w10
                dep[ny + 1, nx] += w10
                z[ny + 1, nx + 1] += w11
                dep[ny + 1, nx + 1] += w11
            else:
                amount = min((cap - sediment) * erosion_rate, -dh)
                if amount > 0:
                    # brush weights max(0, r - d) over the cells in reach, normalised
                    wsum = 0.0
                    for r in range(ny - reach, ny + reach + 1):
                        for c in range(nx - reach, nx + reach + 1):
                            if 0 <= r < rows and 0 <= c < cols:
                                d = math.sqrt((r - ny) ** 2 + (c - nx) ** 2)
                                if radius <= 1.0:
                                    wsum += 1.0
                                elif radius - d > 0:
                                    wsum += radius - d
                    for r in range(ny - reach, ny + reach + 1):
                        for c in range(nx - reach, nx + reach + 1):
                            if 0 <= r < rows and 0 <= c < cols:
                                d = math.sqrt((r - ny) ** 2 + (c - nx) ** 2)
                                w = 1.0 if radius <= 1.0 else max(0.0, radius - d)
                                if w > 0:
                                    # never below the height the droplet flows to
                                    e = min(amount * w / wsum, max(0.0, z[r, c] - hn))
                                    z[r, c] -= e
                                    ero[r, c] += e
                                    sediment += e
            speed = math.sqrt(max(0.0, speed * speed - dh * gravity))
            water *= 1 - evaporation
        if not left and sediment > 0:
            mx = int(px)
            my = int(py)
            a = px - mx
            b = py - my
            w00 = sediment * (1 - a) * (1 - b)
            w01 = sediment * a * (1 - b)
            w10 = sediment * (1 - a) * b
            w11 = sediment - w00 - w01 - w10
            z[my, mx] += w00
            dep[my, mx] += w00
            z[my, mx + 1] += w01
            dep[my, mx + 1] += w01
            z[my + 1, mx] += w10
            dep[my + 1, mx] += w10
            z[my + 1, mx + 1] += w11
            dep[my + 1, mx + 1] += w11
    return ero, dep, carried


PARAMS = dict(
    inertia=0.05,
    capacity=4.0,
    min_slope=0.01,
    erosion_rate=0.3,
    deposition_rate=0.3,
    evaporation=0.01,
    gravity=4.0,
    max_lifetime=30,
    brush_radius=3.0,
    initial_water=1.0,
    initial_speed=1.0,
)


def run_baseline(z: np.ndarray, n: int, seed: int, cell: float):
    rows, cols = z.shape
    pts = np.random.default_rng(seed).random((n, 2))
    ys = pts[:, 0] * (rows - 1)
    xs = pts[:, 1] * (cols - 1)
    p = PARAMS
    zz = z.astype(np.float64)
    t = time.perf_counter()
    ero, dep, carried = baseline(
        zz,
        xs,
        ys,
        p["inertia"],
        p["capacity"],
        p["min_slope"] * cell,
        p["erosion_rate"],
        p["deposition_rate"],
        p["evaporation"],
        p["gravity"],
        p["max_lifetime"],
        p["brush_radius"] / cell,
        p["initial_water"],
        p["initial_speed"],
        1.0 / cell,
    )
    return time.perf_counter() - t, (zz, ero, dep, carried)


def run_landforge(z: np.ndarray, n: int, seed: int, cell: float, threads: int):
    numba.set_num_threads(threads)
    t = time.perf_counter()
    res = erode_droplets(z, cell_size=cell, droplets=n, seed=seed, **PARAMS)
    return time.perf_counter() - t, res


@njit(cache=True, parallel=True)
def _spin(n):
    out = np.zeros(64)
    for k in numba.prange(64):
        acc = 0.0
        for i in range(n):
            acc += math.sin(i * 1e-3 + k)
        out[k] = acc
    return out


def machine_scaling(threads: int) -> float:
    """Speed-up of a trivially parallel loop on ``threads`` vs 1 thread (what the machine
    gives right now: other processes on the cores lower it)."""
    _spin(10)
    t = {}
    for th in (1, threads):
        numba.set_num_threads(th)
        t0 = time.perf_counter()
        _spin(200_000)
        t[th] = time.perf_counter() - t0
    return t[1] / t[threads]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--droplets", type=int, default=200000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args()
    n, size, cell = args.droplets, args.size, 1.0
    z = (fbm((size, size), cell_size=cell, wavelength=size / 4, seed=3) * 100).astype(np.float32)
    threads = min(2, numba.config.NUMBA_NUM_THREADS)

    small = z[:64, :64].copy()  # warm-up (JIT) on a small grid
    run_baseline(small, 100, 0, cell)
    for th in (1, threads):
        run_landforge(small, 100, 0, cell, th)
    before = machine_scaling(threads)

    # interleaved, best of --repeat each (so a burst of load elsewhere hits all alike)
    runs: dict[str, list[float]] = {"2": [], "1": [], "b": []}
    cpu: dict[str, list[float]] = {"2": [], "1": [], "b": []}
    out = {}
    for _ in range(args.repeat):
        for key, fn in (
            ("2", lambda: run_landforge(z, n, args.seed, cell, threads)),
            ("1", lambda: run_landforge(z, n, args.seed, cell, 1)),
            ("b", lambda: run_baseline(z, n, args.seed, cell)),
        ):
            c0 = time.process_time()
            dt, out[key] = fn()
            cpu[key].append(time.process_time() - c0)
            runs[key].append(dt)
    numba.set_num_threads(threads)
    after = machine_scaling(threads)
    t2, t1, tb = (min(runs[k]) for k in "21b")
    r2, r1, rb = (out[k] for k in "21b")

    print(
        f"droplet erosion, fBm {size}x{size} (100 m relief, 1 m cells), {n} droplets, "
        f"best of {args.repeat}; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"
    )
    print(f"{'implementation':<36}{'seconds':>9}{'cpu s':>8}{'droplets/s':>13}{'vs baseline':>13}")
    rows = [
        (f"landforge, {threads} threads", t2, min(cpu["2"])),
        ("landforge, 1 thread", t1, min(cpu["1"])),
        ("baseline (plain numba, 1 thread)", tb, min(cpu["b"])),
    ]
    for name, t, c in rows:
        print(f"{name:<36}{t:>9.3f}{c:>8.2f}{n / t:>13,.0f}{tb / t:>12.2f}x")
    print(
        f"machine: a trivially parallel numba loop runs {before:.2f}x / {after:.2f}x faster "
        f"on {threads} threads than on 1 (before / after)"
    )
    print(f"parallel speed-up (landforge {threads} vs 1 thread): {t1 / t2:.2f}x")

    same = (
        all(np.array_equal(a, b) for a, b in zip(r1[:3], r2[:3], strict=True))
        and r1.carried_off == r2.carried_off
    )
    again = run_landforge(z, n, args.seed, cell, threads)[1]
    rerun = all(np.array_equal(a, b) for a, b in zip(r2[:3], again[:3], strict=True))
    print(f"determinism: 1 vs {threads} threads bit-identical: {same}; rerun identical: {rerun}")
    e, d, c = r2.eroded.sum(dtype=np.float64), r2.deposited.sum(dtype=np.float64), r2.carried_off
    print(
        f"volume: eroded {e:.6g}, deposited + carried off {d + c:.6g} "
        f"(rel. diff {abs(e - d - c) / max(e, 1e-30):.1e})"
    )
    be = rb[1].sum()
    print(f"baseline eroded {be:.6g} (landforge / baseline = {e / be:.3f}; droplet order differs)")
    ratio = tb / t2
    print(
        f"target >= {TARGET}x baseline on {threads} threads: "
        f"{'met' if ratio >= TARGET else 'NOT met'} ({ratio:.2f}x)"
    )


if __name__ == "__main__":
    main()
