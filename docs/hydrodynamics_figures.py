"""Regenerate the pictures of docs/hydrodynamics.md: python docs/hydrodynamics_figures.py

Writes, under docs/images/:

- ``hydro_<preset>.png``: the preview of every ``hydro-*`` preset at 513² (10 m cells,
  5.1 km, the presets' own cell size), seed as shipped;
- ``hydro_layers.png``: each layer's contribution alone on the ``hydro-hills`` base;
- ``hydro_checks.png``: the solvers against known solutions (a Burgers Riemann problem
  and its rarefaction, a KdV soliton after one traversal, two solitons passing through
  each other, the Taylor-Green vortex's kinetic energy).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

import landforge
from landforge.core import Context
from landforge.hydrodynamics.burgers import solve_burgers
from landforge.hydrodynamics.euler import simulate_euler
from landforge.hydrodynamics.kdv import soliton, solve_kdv
from landforge.hydrodynamics.stages import BurgersLayer, EulerLayer, KdVLayer, ShallowWater
from landforge.io import preview_sea_level, write_preview
from landforge.recipe import list_presets

IMAGES = Path(__file__).resolve().parent / "images"
SIZE = 513


def presets() -> None:
    for name in (p for p in list_presets() if p.startswith("hydro-")):
        recipe = landforge.load_preset(name).with_domain(shape=(SIZE, SIZE))
        terrain = landforge.run(recipe)
        path = IMAGES / f"hydro_{name[6:]}.png"
        write_preview(path, terrain, sea_level=preview_sea_level(terrain))
        print("wrote", path)


def layers() -> None:
    import matplotlib.pyplot as plt

    base = landforge.load_preset("hydro-hills").with_domain(shape=(SIZE, SIZE))
    base = dataclasses.replace(base, steps=base.steps[:2])
    t = landforge.run(base)
    ctx = Context.for_step(1, "fig")
    panels = [
        ("hydro.euler: density (m)", EulerLayer(height=180.0).apply(t, ctx)["euler_layer"]),
        ("hydro.burgers: fronts toward 60° (m)", BurgersLayer(azimuth=60.0, breaking_times=3.0)
         .apply(t, ctx)["burgers_layer"]),
        ("hydro.kdv: soliton train toward 120° (m)", KdVLayer(azimuth=120.0, spacing=1200.0,
         amplitudes=(30.0, 22.0, 16.0, 12.0)).apply(t, ctx)["kdv_layer"]),
        ("hydro.shallow_water: water depth (m)", ShallowWater(iterations=300, dt=1.0)
         .apply(t, ctx)["water_depth"]),
    ]  # fmt: skip
    fig, axes = plt.subplots(1, 4, figsize=(18, 4.6))
    for ax, (title, arr) in zip(axes, panels, strict=True):
        im = ax.imshow(arr, cmap="viridis" if "water" not in title else "Blues",
                       vmax=float(np.percentile(arr, 99.5)))  # fmt: skip
        ax.set_title(title)
        ax.set_axis_off()
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    fig.savefig(IMAGES / "hydro_layers.png", dpi=80)
    print("wrote", IMAGES / "hydro_layers.png")


def checks() -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(18, 4))
    # Burgers: a shock (1 | 0) and a rarefaction (0 | 1) from x = 0.5, t = 0.3
    n, t = 200, 0.3
    x = (np.arange(n) + 0.5) / n
    ax = axes[0]
    for left, right, name in ((1.0, 0.0, "shock"), (0.0, 1.0, "rarefaction")):
        u0 = np.where(x < 0.5, left, right)[None, :]
        u = solve_burgers(u0, dx=1 / n, time=t, boundary="outflow").u[0]
        if left > right:
            exact = np.where(x < 0.5 + 0.5 * (left + right) * t, left, right)
        else:
            exact = np.clip((x - 0.5) / t, left, right)
        ax.plot(x, exact, "k-", lw=1)
        ax.plot(x, u, ".", ms=3, label=f"{name} (Godunov, MUSCL)")
    ax.set_title(f"Burgers at t = {t}: exact (line)")
    ax.legend(fontsize=8)
    # KdV: one soliton after a full traversal of the periodic box
    n, length, c = 256, 40.0, 1.0
    x = np.arange(n) * length / n
    u0 = soliton(x, c=c, x0=10.0)
    u = solve_kdv(u0[None, :], dx=length / n, time=length / c).u[0]
    ax = axes[1]
    ax.plot(x, u0, "k-", lw=1, label="exact (= start)")
    ax.plot(x, u, ".", ms=3, label="ETDRK4 after one traversal")
    ax.set_title("KdV soliton, c = 1, alpha = 6")
    ax.legend(fontsize=8)
    # KdV: two solitons pass through each other
    n, length = 512, 100.0
    x = np.arange(n) * length / n
    u0 = soliton(x, c=1.0, x0=20.0) + soliton(x, c=0.25, x0=45.0)
    ax = axes[2]
    for k, tt in enumerate((0.0, 25.0, 50.0, 80.0)):
        u = solve_kdv(u0[None, :], dx=length / n, time=tt).u[0] if tt else u0
        ax.plot(x, u + 0.6 * k, lw=1, label=f"t = {tt:g}")
    ax.set_title("two solitons (c = 1, 0.25) pass through")
    ax.legend(fontsize=8)
    # Euler: the Taylor-Green vortex's kinetic energy over one turnover
    n = 128
    s = (np.arange(n) + 0.5) * 2 * np.pi / n
    yy, xx = np.meshgrid(s, s, indexing="ij")
    u = np.sin(xx) * np.cos(yy)
    v = -np.cos(xx) * np.sin(yy)
    cell = 2 * np.pi / n
    e0 = float((u**2 + v**2).sum())
    times, energy = [0.0], [1.0]
    rho = np.ones((n, n), np.float32)
    for k in range(1, 11):
        r = simulate_euler(rho, u.astype(np.float32), v.astype(np.float32), cell_size=cell,
                           time=0.2 * np.pi * k, boundary="periodic")  # fmt: skip
        times.append(0.2 * np.pi * k)
        energy.append(float((r.u.astype(np.float64) ** 2 + r.v.astype(np.float64) ** 2).sum()) / e0)
    ax = axes[3]
    ax.plot(times, energy, "o-")
    ax.set_ylim(0.99, 1.01)
    ax.set_title(f"Taylor-Green vortex {n}²: kinetic energy / start")
    ax.set_xlabel("t (one turnover = 2 pi)")
    fig.tight_layout()
    fig.savefig(IMAGES / "hydro_checks.png", dpi=80)
    print("wrote", IMAGES / "hydro_checks.png")


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    IMAGES.mkdir(parents=True, exist_ok=True)
    presets()
    layers()
    checks()


if __name__ == "__main__":
    main()
