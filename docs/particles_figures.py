"""Regenerate the pictures of docs/particles.md: python docs/particles_figures.py

Writes, under docs/images/:

- ``particles_<preset>.png``: the preview of every particle preset, the same ground at
  513² (20 m cells; emitters, windows and volumes are in world units);
- ``particles_histograms.png``: the height histogram of one ``particle-island`` map
  beside the average over 50 seeds (heights mapped to [0, 1] per map, the paper's eq. 2
  and fig. 4), and the ``snowfall`` preset's ``snow_depth``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import landforge
from landforge.analysis.histogram import average_histograms, height_histogram
from landforge.io import preview_sea_level, write_preview

IMAGES = Path(__file__).resolve().parent / "images"
PRESETS = ("particle-island", "particle-archipelago", "particle-mountains", "particle-rocky",
           "snowfall")  # fmt: skip


def _build(name: str, seed: int | None = None, size: int = 513) -> landforge.Terrain:
    recipe = landforge.load_preset(name).with_domain(shape=(size, size), cell_size=20.0)
    if seed is not None:
        recipe = recipe.with_seed(seed)
    return landforge.run(recipe)


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    IMAGES.mkdir(parents=True, exist_ok=True)
    snow = None
    for name in PRESETS:
        t = _build(name)
        path = IMAGES / f"particles_{name.removeprefix('particle-')}.png"
        write_preview(path, t, sea_level=preview_sea_level(t))
        print("wrote", path)
        if name == "snowfall":
            snow = t["snow_depth"]
    one = height_histogram(_build("particle-island", 1, 257)["elevation"], normalise="unit")
    many = average_histograms(
        height_histogram(_build("particle-island", s, 257)["elevation"], normalise="unit")
        for s in range(1, 51)
    )
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2))
    for ax, h, title in (
        (axes[0], one, "one map (seed 1)"),
        (axes[1], many, "average of 50 seeds"),
    ):
        ax.bar(h.edges[:-1], h.values, width=np.diff(h.edges), align="edge")
        ax.set_xlabel("height, mapped to [0, 1] per map")
        ax.set_ylabel("density")
        ax.set_title(f"particle-island at 257²: {title}")
    im = axes[2].imshow(snow, cmap="Blues", vmax=float(np.percentile(snow, 99.5)))
    axes[2].set_title("snowfall: snow_depth (m)")
    axes[2].set_axis_off()
    fig.colorbar(im, ax=axes[2], shrink=0.8)
    fig.tight_layout()
    fig.savefig(IMAGES / "particles_histograms.png", dpi=80)
    print("wrote", IMAGES / "particles_histograms.png")


if __name__ == "__main__":
    main()
