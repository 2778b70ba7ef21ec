"""Benchmark: 8-octave fBm throughput of landforge against pyfastnoiselite and opensimplex.

Run as ``python benchmarks/noise.py [--sizes 1024,4096] [--repeat 3]``. Prints one
table: megapixels per second (best of ``--repeat`` runs, landforge JIT warmed
first) and the ratio landforge / peer, for landforge on all cores and on one.
pyfastnoiselite is run on both cores by splitting the coordinates into one chunk
per thread when its ``gen_from_coords`` releases the GIL (checked at start;
otherwise single-threaded, as noted).
opensimplex has no fractal mode, so its fBm is 8 calls of ``noise2array``; a size
is skipped (with a note) if one run would take over 60 s at the rate measured at
the smallest size.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numba
import numpy as np

from landforge.noise import fbm

OCTAVES = 8
CELL = 10.0
WAVELENGTH = 2000.0


sys.path.insert(0, str(Path(__file__).resolve().parent))
from pipeline import end_to_end  # noqa: E402  (the sibling benchmark script)


def best_time(fn: Callable[[], object], repeat: int, warm: bool = True) -> float:
    if warm:
        fn()  # untimed: first-touch page faults, thread-pool start
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def landforge_fbm(n: int, basis: str) -> Callable[[], object]:
    out = np.empty((n, n), np.float32)
    return lambda: fbm(
        (n, n), cell_size=CELL, wavelength=WAVELENGTH, octaves=OCTAVES, basis=basis, seed=1, out=out
    )


def fnl_fbm(n: int, basis: str, threads: int) -> Callable[[], object] | None:
    try:
        from pyfastnoiselite.pyfastnoiselite import FastNoiseLite, FractalType, NoiseType
    except ImportError:
        return None
    noise_type = {
        "perlin": NoiseType.NoiseType_Perlin,
        "simplex": NoiseType.NoiseType_OpenSimplex2,
    }[basis]
    gens = []
    for _ in range(threads):
        f = FastNoiseLite(1)
        f.noise_type = noise_type
        f.fractal_type = FractalType.FractalType_FBm
        f.fractal_octaves = OCTAVES
        f.fractal_lacunarity = 2.0
        f.fractal_gain = 0.5
        f.frequency = CELL / WAVELENGTH  # coordinates are given in cells
        gens.append(f)
    y, x = np.mgrid[0:n, 0:n].astype(np.float32)
    coords = np.ascontiguousarray(np.stack([x.ravel(), y.ravel()]))
    chunks = [np.ascontiguousarray(c) for c in np.array_split(coords, threads, axis=1)]
    if threads == 1:
        return lambda: gens[0].gen_from_coords(coords)
    pool = ThreadPoolExecutor(threads)

    def run() -> list[np.ndarray]:
        return list(pool.map(lambda i: gens[i].gen_from_coords(chunks[i]), range(threads)))

    return run


def fnl_threads() -> int:
    """2+ if pyfastnoiselite speeds up on threads (it releases the GIL), else 1."""
    cores = os.cpu_count() or 1
    if cores < 2:
        return 1
    one = fnl_fbm(512, "perlin", 1)
    many = fnl_fbm(512, "perlin", cores)
    if one is None or many is None:
        return 1
    t1 = best_time(one, 3)
    tn = best_time(many, 3)
    return cores if tn < 0.8 * t1 else 1


def opensimplex_fbm(n: int) -> Callable[[], object] | None:
    try:
        import opensimplex
    except ImportError:
        return None
    opensimplex.seed(1)
    opensimplex.noise2array(np.zeros(4), np.zeros(4))  # warm its JIT
    x = np.arange(n, dtype=np.float64) * CELL / WAVELENGTH

    def run() -> np.ndarray:
        acc = np.zeros((n, n))
        amp, freq = 1.0, 1.0
        for _ in range(OCTAVES):
            acc += amp * opensimplex.noise2array(x * freq, x * freq)
            amp *= 0.5
            freq *= 2.0
        return acc

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1024,4096", help="comma-separated grid edges")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    threads = fnl_threads()
    for basis in ("perlin", "simplex"):  # warm the JIT
        landforge_fbm(64, basis)()
    rows = []
    notes = []
    os_rate = None
    for n in sizes:
        mp = n * n / 1e6
        for basis in ("perlin", "simplex"):
            lf = mp / best_time(landforge_fbm(n, basis), args.repeat)
            numba.set_num_threads(1)
            lf1 = mp / best_time(landforge_fbm(n, basis), args.repeat)
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
            peer = fnl_fbm(n, basis, threads)
            if peer is not None:
                r = mp / best_time(peer, args.repeat)
                rows.append((n, basis, lf, lf1, f"pyfastnoiselite ({threads} thr)", r))
            if basis == "simplex":
                run = opensimplex_fbm(n)
                if run is None:
                    continue
                if os_rate is not None and mp / os_rate > 60.0:
                    notes.append(
                        f"opensimplex skipped at {n}^2: one run would take "
                        f"~{mp / os_rate:.0f} s (> 60 s)"
                    )
                    continue
                r = mp / best_time(run, 1, warm=False)
                os_rate = r if os_rate is None else os_rate
                rows.append((n, basis, lf, lf1, "opensimplex (1 thr)", r))
    print(
        f"fBm, {OCTAVES} octaves, landforge on {os.cpu_count()} cores (numba prange); "
        "Mpix/s, best of runs"
    )
    print(
        f"{'size':>6} {'basis':<8} {'landforge':>10} {'lf 1 thr':>9}  {'peer':<26} "
        f"{'peer Mpix/s':>11} {'ratio':>7} {'1-thr ratio':>11}"
    )
    for n, basis, lf, lf1, name, r in rows:
        print(
            f"{n:>5}² {basis:<8} {lf:>10.2f} {lf1:>9.2f}  {name:<26} {r:>11.2f} "
            f"{lf / r:>6.2f}x {lf1 / r:>10.2f}x"
        )
    for note in notes:
        print("note:", note)
    if threads == 1:
        print("note: pyfastnoiselite ran single-threaded (no speed-up from threads)")
    print()
    first, warm = end_to_end(args.repeat)
    print(
        "default preset 1025² end to end (`landforge generate`, process start to files "
        f"written): first run {first:.2f} s, warm best {warm:.2f} s (target < 3 s: "
        f"{'met' if warm < 3.0 else 'MISSED'})"
    )


if __name__ == "__main__":
    main()
