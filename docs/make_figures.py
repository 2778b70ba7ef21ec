"""Regenerate the pictures in the README and docs: python docs/make_figures.py

Writes docs/images/default.png (the default preset's preview at full size),
docs/images/preset_<name>.png for every preset (at 513x513, so the gallery stays small)
and docs/images/noise_gallery.png (every noise stage with its defaults, 256x256 cells of 20 m).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

import landforge
from landforge.core import Context, RasterDomain, Terrain, all_stages
from landforge.io import preview_sea_level, render_preview, write_preview
from landforge.recipe import list_presets

HERE = Path(__file__).resolve().parent / "images"


def main() -> None:
    HERE.mkdir(parents=True, exist_ok=True)
    recipe = landforge.load_preset("default")
    t = landforge.run(recipe)
    write_preview(HERE / "default.png", t, sea_level=preview_sea_level(t))
    print("wrote", HERE / "default.png")
    for name in list_presets():
        r = landforge.load_preset(name)
        rows, cols = r.domain.shape
        scale = 513 / max(rows, cols)
        # the same world extent at a coarser cell size, so the picture shows the whole preset
        r = r.with_domain(
            shape=(max(1, round(rows * scale)), max(1, round(cols * scale))),
            cell_size=r.domain.cell_size / scale,
        )
        t = landforge.run(r)
        path = HERE / f"preset_{name}.png"
        write_preview(path, t, sea_level=preview_sea_level(t))
        print("wrote", path)
    noise_gallery(HERE / "noise_gallery.png")
    river_network(HERE / "hydrology_jacksboro.png")


def noise_gallery(path: Path, tile: int = 256, columns: int = 4) -> None:
    """Every noise stage with its default parameters, labelled, in one picture."""
    ids = [sid for sid in all_stages() if sid.startswith("noise.")]
    rows = -(-len(ids) // columns)
    sheet = Image.new("RGB", (columns * tile, rows * (tile + 18)), "white")
    draw = ImageDraw.Draw(sheet)
    domain = RasterDomain((tile, tile), 20.0)
    for i, sid in enumerate(ids):
        t = all_stages()[sid]().apply(Terrain(domain), Context.for_step(1, sid))
        rgb = render_preview(np.asarray(t["elevation"]), cell_size=domain.cell_size)
        x, y = (i % columns) * tile, (i // columns) * (tile + 18)
        sheet.paste(Image.fromarray(rgb), (x, y + 18))
        draw.text((x + 4, y + 3), sid, fill="black")
    sheet.save(path)
    print("wrote", path)


if __name__ == "__main__":
    main()


def river_network(path: Path) -> None:
    """Rivers of the Jacksboro DEM (SRTM, shipped by matplotlib) coloured by Strahler order."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import cbook

    from landforge.hydrology.fill import fill_depressions
    from landforge.hydrology.network import extract_rivers, strahler_order
    from landforge.hydrology.routing import d8_receivers, flow_accumulation, topological_order
    from landforge.io import hillshade

    z = cbook.get_sample_data("jacksboro_fault_dem.npz")["elevation"].astype(np.float32)
    cell = 83.5  # metres: the mean of the DEM's 74.5 m x 92.5 m cells
    filled = fill_depressions(z, epsilon=0.001)
    rcv = d8_receivers(filled, cell_size=cell)
    stack = topological_order(rcv)
    area = flow_accumulation(rcv, stack=stack, cell_area=cell * cell, shape=z.shape)
    rivers = extract_rivers(area, threshold=2e6)
    order = strahler_order(rcv, stack=stack, channel_mask=rivers)
    fig, ax = plt.subplots(figsize=(7, 6), dpi=110)
    ax.imshow(hillshade(z, cell_size=cell), cmap="gray", vmin=0, vmax=1)
    shown = np.ma.masked_where(order == 0, order)
    top = int(order.max())
    cmap = plt.get_cmap("plasma_r", top)
    im = ax.imshow(shown, cmap=cmap, vmin=0.5, vmax=top + 0.5, interpolation="nearest")
    fig.colorbar(im, ax=ax, label="Strahler order", shrink=0.8, ticks=range(1, top + 1))
    ax.set_title("Jacksboro DEM: rivers draining > 2 km², by Strahler order")
    ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    print("wrote", path)
