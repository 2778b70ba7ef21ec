"""Benchmark: stream-power landscape evolution, landforge against fastscapelib.

Run as ``python benchmarks/erosion_fluvial.py [--sizes 512,1024] [--steps 20]``.
Both tools evolve the same fBm surface (``benchmarks/_dems.py``, cell 10 m) with the
same work per time step: uniform uplift, D8 routing with depressions resolved
(landforge: fill only when a pit exists, fastscapelib: ``MSTSinkResolver`` every
step), drainage area, implicit stream power (n = 1), linear diffusion (landforge:
split backward Euler; fastscapelib: ``DiffusionADIEroder``). Both first run
``--warm`` untimed steps (JIT, and the surface leaves its noisy start); the timed
steps continue from there. Prints steps/s (best of ``--repeat`` runs: the machine
may be shared) and the ratio landforge / fastscapelib, both with diffusion on;
``lf D=0`` is landforge without the diffusion step, for reference.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _dems import fbm_dem
from landforge.erosion.fluvial import erode_fluvial

U, K, M, N_EXP, D, DT = 1e-3, 1e-4, 0.45, 1.0, 1e-2, 1e3


def run_landforge(z0: np.ndarray, cs: float, steps: int, warm: int, diff: float) -> tuple:
    kw = dict(cell_size=cs, uplift=U, erodibility=K, m=M, n=N_EXP, diffusivity=diff, dt=DT)
    z = erode_fluvial(z0, steps=warm, **kw).elevation
    t = time.perf_counter()
    r = erode_fluvial(z, steps=steps, **kw)
    return steps / (time.perf_counter() - t), r.fills


def run_fastscapelib(z0: np.ndarray, cs: float, steps: int, warm: int) -> float:
    import fastscapelib as fs

    rows, cols = z0.shape
    grid = fs.RasterGrid([rows, cols], [cs, cs], fs.NodeStatus.FIXED_VALUE)
    graph = fs.FlowGraph(grid, [fs.SingleFlowRouter(), fs.MSTSinkResolver()])
    spl = fs.SPLEroder(graph, K, M, N_EXP, 1e-5)
    dif = fs.DiffusionADIEroder(grid, D)
    up = np.full(z0.shape, U)
    up[[0, -1], :] = 0.0
    up[:, [0, -1]] = 0.0

    def step(z: np.ndarray) -> np.ndarray:
        uz = z + DT * up
        graph.update_routes(uz)
        area = graph.accumulate(1.0)
        uz = uz - spl.erode(uz, area, DT)
        return uz - dif.erode(uz, DT)

    z = z0.astype(np.float64)
    for _ in range(warm):
        z = step(z)
    t = time.perf_counter()
    for _ in range(steps):
        z = step(z)
    return steps / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="512,1024")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--warm", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = ap.parse_args()
    print(f"U={U} m/yr K={K} m={M} n={N_EXP} D={D} m2/yr dt={DT} yr; steps/s (higher is better)")
    head = ("size", "landforge", "fills", "lf D=0", "fastscapelib", "ratio")
    print("{:>6} {:>10} {:>6} {:>8} {:>13} {:>6}".format(*head))
    for n in (int(s) for s in args.sizes.split(",")):
        z0, cs = fbm_dem(n)
        rep = range(args.repeat)
        lf, fills = max(run_landforge(z0, cs, args.steps, args.warm, D) for _ in rep)
        lf0 = max(run_landforge(z0, cs, args.steps, args.warm, 0.0)[0] for _ in rep)
        try:
            fsl = max(run_fastscapelib(z0, cs, args.steps, args.warm) for _ in rep)
            ratio = f"{lf / fsl:6.2f}"
            fs_txt = f"{fsl:13.2f}"
        except ImportError as exc:
            fs_txt, ratio = f"{'n/a':>13}", f"{'-':>6}  ({exc})"
        print(f"{n:>5}² {lf:10.2f} {fills:>3}/{args.steps:<2} {lf0:8.2f} {fs_txt} {ratio}")
    print("target: landforge >= 3x fastscapelib steps/s at 1024²")


if __name__ == "__main__":
    main()
