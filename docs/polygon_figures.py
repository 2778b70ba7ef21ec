"""Regenerate the pictures of docs/polygon.md: python docs/polygon_figures.py

Writes, under docs/images/:

- ``polygon_<preset>.png``: every polygon-map preset at its own 1024² domain, the colour
  map (smoothed Whittaker biomes, rivers, hillshade) beside its hillshaded heightmap;
- ``polygon_lloyd.png``: 400 uniform random sites and their Voronoi cells, then after 3
  Lloyd iterations (the paper's figure 1), with the spread of cell areas;
- ``polygon_biomes.png``: the rigid Whittaker table beside the table blurred with
  sigma = 8 (the paper's figure 3), on temperature and precipitation axes;
- ``polygon_wind.png``: moisture of the ``island`` preset without and with the wind
  model (windward rain and a rain shadow behind the mountains).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import landforge
from landforge.core import Terrain

IMAGES = Path(__file__).resolve().parent / "images"
PRESETS = ("continent", "archipelago", "island", "custom-anchors")


def _rgb(t: Terrain) -> np.ndarray:
    rgb = np.stack([t["colour_red"], t["colour_green"], t["colour_blue"]], axis=-1)
    return (np.clip(rgb, 0, 1) * 255 + 0.5).astype(np.uint8)[::-1]  # north up


def _relief(t: Terrain) -> np.ndarray:
    from landforge.io import hillshade

    z = np.maximum(t["elevation"], 0.0)
    shade = hillshade(z, cell_size=t.domain.cell_size, z_factor=2.0)
    grey = 0.35 + 0.65 * np.clip(shade, 0, 1) * (z > 0) + 0.25 * (z <= 0)
    return np.repeat((np.clip(grey, 0, 1) * 255).astype(np.uint8)[::-1, :, None], 3, axis=2)


def presets() -> None:
    from PIL import Image

    for name in PRESETS:
        t = landforge.run(landforge.load_preset(name))
        pair = np.concatenate([_rgb(t), np.full((t.shape[0], 16, 3), 255, np.uint8), _relief(t)], 1)
        img = Image.fromarray(pair).resize((pair.shape[1] // 2, pair.shape[0] // 2), Image.LANCZOS)
        path = IMAGES / f"polygon_{name}.png"
        img.save(path, optimize=True)
        print("wrote", path)


def lloyd(plt) -> None:
    from matplotlib.collections import PolyCollection

    from landforge.polygon.mesh import build_mesh
    from landforge.polygon.mesh import lloyd as relax
    from landforge.polygon.points import uniform_points

    extent = (100.0, 100.0)
    pts = uniform_points(400, extent, np.random.default_rng(3))
    fig, axes = plt.subplots(1, 2, figsize=(10, 5.2))
    for ax, p, title in (
        (axes[0], pts, "random sites"),
        (axes[1], relax(pts, extent, 3), "3 Lloyd iterations"),
    ):
        mesh = build_mesh(p, extent)
        polys = [mesh.polygon_r(r) for r in range(mesh.num_solid_regions)]
        area = mesh.area_r[: mesh.num_solid_regions]
        ax.add_collection(PolyCollection(polys, facecolors="#e8efe0", edgecolors="#40603a", lw=0.6))
        ax.plot(p[:, 0], p[:, 1], ".", ms=2, color="#803020")
        ax.set_xlim(0, 100)
        ax.set_ylim(0, 100)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{title}: cell area CV {area.std() / area.mean():.2f}")
    fig.tight_layout()
    path = IMAGES / "polygon_lloyd.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print("wrote", path)


def biome_tables(plt) -> None:
    from landforge.biomes.whittaker import (
        PRECIPITATION_RANGE,
        TEMPERATURE_RANGE,
        rigid_lookup,
        smoothed_lookup,
    )

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    ext = (*PRECIPITATION_RANGE, *TEMPERATURE_RANGE)
    cases = (
        (axes[0], rigid_lookup(), "rigid classification"),
        (axes[1], smoothed_lookup(8.0), "Gaussian-smoothed, sigma = 8"),
    )
    for ax, lk, title in cases:
        ax.imshow(lk.colours, origin="lower", extent=ext, aspect="auto")
        ax.set_xlabel("precipitation, mm/yr")
        ax.set_ylabel("temperature, °C")
        ax.set_title(title)
    fig.tight_layout()
    path = IMAGES / "polygon_biomes.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print("wrote", path)


def wind(plt) -> None:
    recipe = landforge.load_preset("island")
    fig, axes = plt.subplots(1, 2, figsize=(10, 5))
    for ax, on in ((axes[0], False), (axes[1], True)):
        steps = tuple(
            s if s.use != "polygon.moisture" else type(s)(s.id, s.use, {**s.params, "wind": on})
            for s in recipe.steps
        )
        t = landforge.run(type(recipe)(seed=recipe.seed, domain=recipe.domain, steps=steps))
        m = np.where(t["ocean_mask"] > 0.5, np.nan, t["moisture"])
        im = ax.imshow(m[::-1], cmap="YlGnBu", vmin=0, vmax=1)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title("moisture, " + ("wind blowing toward the north-west" if on else "no wind"))
    fig.colorbar(im, ax=axes, shrink=0.8)
    path = IMAGES / "polygon_wind.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    print("wrote", path)


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    IMAGES.mkdir(parents=True, exist_ok=True)
    presets()
    lloyd(plt)
    biome_tables(plt)
    wind(plt)


if __name__ == "__main__":
    main()
