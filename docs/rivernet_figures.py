"""Regenerate the pictures and tables of docs/rivernet.md: python docs/rivernet_figures.py

Writes, under docs/images/:

- ``rivernet_presets.png``: the three ``river-*`` presets at their own 1024² domain (30 m
  cells), shaded relief with the sea flat blue below 0 m and the ``river_mask`` in blue;
- ``rivernet_order.png``: the paper's figure 8: one noise contour grown with
  (Pc, Ps, Pa) = (0.2, 0.7, 0.1) and (0.2, 0.1, 0.7), the network coloured by
  Horton-Strahler order over its watersheds, and the share of edges per order (the
  topological Strahler order and the grammar's priority index);
- ``rivernet_zeta.png``: the paper's figure 5: zeta = 0, 20 and 500 m on one contour,
  watersheds and rivers coloured by basin;
- ``rivernet_rosgen.png``: the ``river-island`` paths coloured by Rosgen type, and a zoom
  on a junction with meanders over the shaded relief evaluated at 5 m;
- ``rivernet_slopes.png``: like the paper's figure 17, ``river-highlands``' terrain slope
  map λ and river slope map beside the relief;
- ``rivernet_lod.png``: ``river-island`` evaluated from its tree at 256² (120 m cells) and
  a 2 km tile of it at 4 m cells, with a cross-section;
- ``rivernet_tree.png``: the terrain blend alone versus the whole tree (rivers carved) on
  a small window, and a cross-section across a river;

and prints the markdown tables pasted into the page: the edge shares per order, the
realism statistics of every preset for seeds 1, 2 and 3 (``analyze(..., sea_level=0)``),
the same with the sea counted, the primitive counts, and the window-agreement checks.
"""

from __future__ import annotations

import dataclasses
import io
import time
from pathlib import Path

import numpy as np

from landforge.analysis.report import analyze
from landforge.core import Context, RasterDomain, Terrain
from landforge.recipe import load_preset, run
from landforge.rivernet.cells import watershed_polygons
from landforge.rivernet.stages import RiverNetClassify, RiverNetGrow, SlopeMap
from landforge.rivernet.tree import (
    Blend,
    evaluate,
    evaluate_grid,
    evaluate_points,
    tree_size_bytes,
)
from landforge.rivernet.types import RosgenType
from landforge.rivernet.vector import plot_network

IMAGES = Path(__file__).resolve().parent / "images"
PRESETS = ("river-island", "river-valley", "river-highlands")
SEA = np.array([0.42, 0.62, 0.80])
DOMAIN = RasterDomain((1024, 1024), 30.0)
# one colour per Rosgen type, by code (A+ ... G)
TYPE_COLOURS = (
    "#7f0000", "#d7301f", "#fc8d59", "#1f78b4", "#33a02c", "#b2df8a", "#6a3d9a", "#ff7f00",
    "#e7298a",
)  # fmt: skip


# ---- helpers ---------------------------------------------------------------------------


def _land_cmap():  # type: ignore[no-untyped-def]
    from matplotlib.colors import LinearSegmentedColormap

    return LinearSegmentedColormap.from_list(
        "land",
        [(0.0, "#5f8f4e"), (0.25, "#9bb46a"), (0.5, "#d6c98f"), (0.75, "#b08a62"),
         (1.0, "#f2eee8")],
    )  # fmt: skip


def shaded(
    z: np.ndarray, cell_size: float, *, zmax: float | None = None, exaggeration: float = 2.0
) -> np.ndarray:
    """RGB shaded relief of heights ``z`` (row 0 = south), north up: the land coloured by
    height and lit from the north-west, the sea (z < 0) flat blue. The illumination is the
    plain cosine of the light and the surface normal, not rescaled to each picture's range,
    so panels of one figure share one lighting."""
    from matplotlib.colors import LightSource, Normalize

    top = np.flipud(np.asarray(z, dtype=np.float64))
    land = np.maximum(top, 0.0)
    vmax = float(land.max()) if zmax is None else zmax
    gy, gx = np.gradient(exaggeration * land, cell_size, cell_size)
    gy = -gy  # row 0 is the north edge
    norm = np.sqrt(gx * gx + gy * gy + 1.0)
    az, alt = np.radians(90.0 - 315.0), np.radians(40.0)
    light = (np.cos(az) * np.cos(alt), np.sin(az) * np.cos(alt), np.sin(alt))
    intensity = np.clip((-gx * light[0] - gy * light[1] + light[2]) / norm, 0.0, 1.0)
    colour = _land_cmap()(Normalize(0.0, max(vmax, 1.0))(land))[..., :3]
    rgb = LightSource().blend_soft_light(colour, intensity[..., None])
    rgb[top < 0.0] = SEA
    return rgb


def overlay(rgb: np.ndarray, mask: np.ndarray, colour=(0.05, 0.25, 0.85)) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``rgb`` with ``mask`` (row 0 = south, 0..1) painted in ``colour``."""
    a = np.clip(np.flipud(mask), 0.0, 1.0)[..., None]
    return rgb * (1.0 - a) + np.asarray(colour) * a


def maxpool(a: np.ndarray, k: int) -> np.ndarray:
    r, c = a.shape[0] // k, a.shape[1] // k
    return a[: r * k, : c * k].reshape(r, k, c, k).max(axis=(1, 3))


def meanpool(a: np.ndarray, k: int) -> np.ndarray:
    r, c = a.shape[0] // k, a.shape[1] // k
    return a[: r * k, : c * k].reshape(r, k, c, k).mean(axis=(1, 3))


def save(fig, name: str, dpi: int = 90) -> None:  # type: ignore[no-untyped-def]
    """Save the figure under ~400 kB: at ``dpi``, else 10 dpi lower, else at ``dpi`` through
    a 256-colour palette (large shaded reliefs compress badly)."""
    import matplotlib.pyplot as plt
    from PIL import Image

    path = IMAGES / name
    first = None
    for d in (dpi, dpi - 10):
        buf = io.BytesIO()
        fig.savefig(buf, dpi=d, format="png")
        img = Image.open(io.BytesIO(buf.getvalue())).convert("RGB")
        first = first or img
        img.save(path, optimize=True)
        if path.stat().st_size <= 380_000:
            break
    else:
        first.quantize(256, method=Image.Quantize.FASTOCTREE).save(path, optimize=True)
    plt.close(fig)
    print(f"wrote {path} ({path.stat().st_size // 1024} kB)")


def km_extent(origin: tuple[float, float], cell: float, shape: tuple[int, int]) -> list[float]:
    """imshow extent (km) of a grid whose cell (0, 0) is centred at ``origin``."""
    x0 = origin[0] - 0.5 * cell
    y0 = origin[1] - 0.5 * cell
    return [x0 / 1e3, (x0 + shape[1] * cell) / 1e3, y0 / 1e3, (y0 + shape[0] * cell) / 1e3]


def grow_classify(seed: int, **grow) -> tuple[Terrain, object]:  # type: ignore[no-untyped-def]
    """A network grown (and classified) on the default 1024², 30 m domain."""
    t = Terrain(DOMAIN)
    t = RiverNetGrow(**grow).apply(t, Context.for_step(seed, "grow"))
    t = RiverNetClassify().apply(t, Context.for_step(seed, "classify"))
    return t, t.attrs["rivernet"]


def draw_paths(ax, paths, *, colour=None, scale: float = 1e-3, lw=None) -> None:  # type: ignore[no-untyped-def]
    """The refined river polylines, width by Horton-Strahler order, coloured by type."""
    from matplotlib.collections import LineCollection

    ip = paths.indptr
    lines = [paths.xy[ip[k] : ip[k + 1]] * scale for k in range(ip.size - 1)]
    cols = [colour or TYPE_COLOURS[int(k)] for k in paths.kind]
    widths = lw if lw is not None else 0.4 + 0.5 * (paths.order - 1)
    ax.add_collection(LineCollection(lines, colors=cols, linewidths=widths))


# ---- 1. the presets ----------------------------------------------------------------------


def presets(plt) -> dict[str, Terrain]:  # type: ignore[no-untyped-def]
    out = {}
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.4))
    for ax, name in zip(axes, PRESETS, strict=True):
        t = run(load_preset(name))
        out[name] = t
        z = t["elevation"]
        rgb = shaded(meanpool(z, 2), 60.0)
        rgb = overlay(rgb, np.clip(2.0 * maxpool(t["river_mask"], 2), 0, 1))
        ax.imshow(rgb, extent=km_extent((15.0, 15.0), 60.0, rgb.shape[:2]))
        ax.set_title(f"{name}: {float(z.max()):.0f} m highest")
        ax.set_xlabel("x (km)")
    axes[0].set_ylabel("y (km)")
    fig.tight_layout()
    save(fig, "rivernet_presets.png")
    return out


# ---- 2. Horton-Strahler order: the paper's figure 8 --------------------------------------

ORDER_SEED = 5
ORDER_GROW = dict(edge_length=1000.0, mouth_count=8, max_priority=4, island_size=0.42)


def order_figure(plt) -> list[str]:  # type: ignore[no-untyped-def]
    sets = ((0.2, 0.7, 0.1), (0.2, 0.1, 0.7))
    fig, axes = plt.subplots(2, 2, figsize=(12, 10.5), gridspec_kw={"height_ratios": [3, 1.1]})
    rows = []
    for j, (pc, ps, pa) in enumerate(sets):
        _t, m = grow_classify(ORDER_SEED, pc=pc, ps=ps, pa=pa, **ORDER_GROW)
        net = m.network
        ax = axes[0, j]
        plot_network(net, paths=m.paths, seg=m.segmentation, contour=m.contour.vertices, ax=ax,
                     title=f"Pc = {pc}, Ps = {ps}, Pa = {pa}: {net.n} nodes")  # fmt: skip
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("")
        ax.set_ylabel("")
        child = np.flatnonzero(net.parent >= 0)
        top = int(max(net.order.max(), net.priority.max()))
        s = np.arange(1, top + 1)
        strahler = np.bincount(net.order[child], minlength=top + 1)[1:] / child.size * 100
        prio = np.bincount(net.priority[child], minlength=top + 1)[1:] / child.size * 100
        bx = axes[1, j]
        bx.bar(s - 0.2, strahler, 0.4, label="Strahler order (network.order)", color="#2c7fb8")
        bx.bar(s + 0.2, prio, 0.4, label="grammar priority (network.priority)", color="#fdae61")
        for k in range(top):
            bx.text(s[k] - 0.2, strahler[k] + 1, f"{strahler[k]:.0f}", ha="center", fontsize=8)
            bx.text(s[k] + 0.2, prio[k] + 1, f"{prio[k]:.0f}", ha="center", fontsize=8)
        bx.set_xticks(s)
        bx.set_xlabel("s")
        bx.set_ylabel("edges (%)")
        bx.set_ylim(0, 100)
        bx.legend(fontsize=8, loc="upper right")
        fs = " / ".join(f"{v:.1f}" for v in strahler)
        fp = " / ".join(f"{v:.1f}" for v in prio)
        rows.append(f"| {pc}, {ps}, {pa} | {net.n} | {child.size} | {fs} | {fp} |")
    fig.tight_layout()
    save(fig, "rivernet_order.png")
    return [
        "| Pc, Ps, Pa | nodes | edges | Strahler order 1 / 2 / ... (% of edges) "
        "| priority 1 / 2 / ... (% of edges) |",
        "|---|---|---|---|---|",
        *rows,
    ]


# ---- 3. zeta: the paper's figure 5 -------------------------------------------------------


def zeta_figure(plt) -> list[str]:  # type: ignore[no-untyped-def]
    from matplotlib.collections import LineCollection

    cmap = plt.get_cmap("tab10")
    zetas = (0.0, 20.0, 500.0)
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.4))
    rows = []
    for ax, zeta in zip(axes, zetas, strict=True):
        _t, m = grow_classify(ORDER_SEED, zeta=zeta, **ORDER_GROW)
        net, seg = m.network, m.segmentation
        polys = watershed_polygons(seg, net)
        for b, poly in enumerate(polys):
            c = np.asarray(cmap(b % 10)[:3])
            for part in getattr(poly, "geoms", [poly]):
                x, y = part.exterior.xy
                ax.fill(np.asarray(x) / 1e3, np.asarray(y) / 1e3, color=0.55 + 0.45 * c, lw=0.3,
                        ec="0.4")  # fmt: skip
        e = net.edges
        lc = LineCollection(
            [net.xy[[c, p]] / 1e3 for c, p in e],
            colors=[0.6 * np.asarray(cmap(int(net.basin[c]) % 10)[:3]) for c, _ in e],
            linewidths=[0.4 + 0.5 * (net.order[c] - 1) for c, _ in e],
        )
        ax.add_collection(lc)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_xticks([])
        ax.set_yticks([])
        sizes = np.bincount(net.basin, minlength=net.mouths.size)
        area = seg.upstream_area[net.mouths] / 1e6
        ax.set_title(f"ζ = {zeta:g} m: largest basin {area.max():.0f} km² of {area.sum():.0f}")
        srt = np.sort(area)[::-1]
        rows.append(
            f"| {zeta:g} | {net.n} | {sizes.max()} | "
            + ", ".join(f"{a:.0f}" for a in srt)
            + f" | {srt[0] / srt.sum() * 100:.0f} % |"
        )
    fig.tight_layout()
    save(fig, "rivernet_zeta.png")
    return [
        "| ζ (m) | nodes | nodes of the largest basin | basin areas (km², largest first) "
        "| largest basin's share |",
        "|---|---|---|---|---|",
        *rows,
    ]


# ---- 4. Rosgen types and refined paths ---------------------------------------------------


def _junction_window(m, half: float) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """Centre of a window around a confluence of two sizeable rivers with meanders (C, E)."""
    net, paths = m.network, m.paths
    indptr, _kids = net.children()
    n_kids = np.diff(indptr)
    seg = paths.segments()
    mid = 0.5 * (seg.a_xy + seg.b_xy)
    length = np.hypot(*(seg.b_xy - seg.a_xy).T)
    meander = np.isin(seg.kind, [RosgenType.C, RosgenType.E])
    inside = m.contour.signed_distance(net.xy) > 2.5 * half
    best, where = -1.0, net.xy[0]
    for i in np.flatnonzero((n_kids >= 2) & inside & (net.order >= 2)):
        near = (np.abs(mid[:, 0] - net.xy[i, 0]) < half) & (np.abs(mid[:, 1] - net.xy[i, 1]) < half)
        score = float(length[near & meander].sum())
        if score > best:
            best, where = score, net.xy[i]
    return float(where[0]), float(where[1])


def rosgen_figure(plt, island: Terrain) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    from matplotlib.lines import Line2D

    m = island.attrs["rivernet"]
    paths = m.paths
    fig, axes = plt.subplots(1, 2, figsize=(14, 7.2))
    ax = axes[0]
    ring = np.vstack([m.contour.vertices, m.contour.vertices[:1]]) / 1e3
    ax.fill(ring[:, 0], ring[:, 1], color="#f4f1e8", ec="0.3", lw=0.8)
    draw_paths(ax, paths)
    ax.set_aspect("equal")
    ax.autoscale_view()
    counts = np.bincount(paths.kind.astype(np.int64), minlength=9)
    handles = [
        Line2D([], [], color=TYPE_COLOURS[k], lw=3, label=f"{RosgenType(k).label} ({counts[k]})")
        for k in range(9)
        if counts[k]
    ]
    ax.legend(handles=handles, title="Rosgen type (paths)", fontsize=8, loc="lower left")
    ax.set_title("river-island: refined paths by Rosgen type")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    half = 2000.0
    cx, cy = _junction_window(m, half)
    ax.add_patch(plt.Rectangle(((cx - half) / 1e3, (cy - half) / 1e3), 2 * half / 1e3,
                               2 * half / 1e3, fill=False, ec="k", lw=1.2))  # fmt: skip

    cell = 5.0
    n = int(2 * half / cell)
    origin = (cx - half + 0.5 * cell, cy - half + 0.5 * cell)
    z = evaluate_grid(m.tree, origin=origin, cell_size=cell, shape=(n, n))["elevation"]
    bx = axes[1]
    ext = km_extent(origin, cell, (n, n))
    bx.imshow(shaded(z, cell, exaggeration=1.5), extent=ext)
    draw_paths(bx, paths, lw=1.2)
    bx.set_xlim(ext[0], ext[1])
    bx.set_ylim(ext[2], ext[3])
    bx.set_title(f"4 km zoom, relief at {cell:g} m cells, paths on top", pad=10)
    bx.set_xlabel("x (km)")
    fig.tight_layout()
    save(fig, "rivernet_rosgen.png")
    return cx, cy


# ---- 5. slope maps: the paper's figure 17 ------------------------------------------------


def _resolved(recipe):  # type: ignore[no-untyped-def]
    from landforge.recipe.validate import validate

    return validate(recipe)


def _run_steps(recipe, terrain: Terrain, stages) -> Terrain:  # type: ignore[no-untyped-def]
    for step_id, stage in stages:
        terrain = stage.apply(terrain, Context.for_step(recipe.seed, step_id))
    return terrain


def _slope_panels(fig, axes, t: Terrain, lam, lam_range, river_range, label: str) -> None:  # type: ignore[no-untyped-def]
    m = t.attrs["rivernet"]
    d0 = t.domain
    k = 4
    xs = d0.origin[0] + d0.cell_size * (np.arange(d0.cols // k) * k + 0.5 * (k - 1))
    ys = d0.origin[1] + d0.cell_size * (np.arange(d0.rows // k) * k + 0.5 * (k - 1))
    pts = np.stack(np.meshgrid(xs, ys), axis=-1)
    inside = m.contour.contains(pts.reshape(-1, 2)).reshape(pts.shape[:2])
    lam_map = np.where(inside, lam.sample(pts), np.nan)
    river_map = np.where(inside, m.river_slope.sample(pts), np.nan)
    ext = km_extent((xs[0], ys[0]), k * d0.cell_size, lam_map.shape)
    im = axes[0].imshow(lam_map, origin="lower", extent=ext, cmap="magma_r", vmin=lam_range[0],
                        vmax=lam_range[1])  # fmt: skip
    fig.colorbar(im, ax=axes[0], shrink=0.8, label="λ")
    axes[0].set_title(f"{label}: terrain slope λ (crests)")
    im = axes[1].imshow(river_map, origin="lower", extent=ext, cmap="viridis_r",
                        vmin=river_range[0], vmax=river_range[1])  # fmt: skip
    fig.colorbar(im, ax=axes[1], shrink=0.8, label="m/m")
    axes[1].set_title(f"{label}: river slope (growth)")
    for ax in axes[:2]:
        draw_paths(ax, m.paths, colour="white", lw=0.5)
    z = t["elevation"]
    axes[2].imshow(shaded(meanpool(z, 2), 60.0), extent=km_extent((15.0, 15.0), 60.0, (512, 512)))
    axes[2].set_title(f"relief, {float(z.max()):.0f} m highest")
    for ax in axes:
        ax.set_xlabel("x (km)")
    axes[0].set_ylabel("y (km)")


def slopes_figure(plt, highlands: Terrain) -> list[str]:  # type: ignore[no-untyped-def]
    recipe = load_preset("river-highlands")
    steps = _resolved(recipe)
    stages = [(rs.step.id, rs.stage) for rs in steps]
    grow = dict(stages)["grow"]
    classify = dict(stages)["classify"]
    m = highlands.attrs["rivernet"]
    # the classify step draws the λ noise's seed first from its context, as the run did
    lam = classify.terrain_slope.field(
        highlands, Context.for_step(recipe.seed, "classify").kernel_seed(), "terrain_slope",
        (0.0, 0.25),
    )  # fmt: skip
    seg, net = m.segmentation, m.network
    top = net.z[seg.crest_nodes].max(axis=1)
    radius = np.hypot(*(seg.crest_xy - net.xy[seg.crest_nodes[:, 0]]).T)
    rise = np.minimum(radius, m.contour.distance(seg.crest_xy))  # coast-limited d
    ok = rise > 1.0
    back = (seg.crest_z - top)[ok] / rise[ok]
    err = float(np.abs(back - lam.sample(seg.crest_xy)[ok]).max())

    # the same island with sketched maps: mountains along a band from south-west to
    # north-east (λ 0.25, steep rivers), plains on either side (λ 0.02, gentle rivers)
    d0 = highlands.domain
    x = d0.origin[0] + d0.cell_size * np.arange(d0.cols)
    y = d0.origin[1] + d0.cell_size * np.arange(d0.rows)
    xx, yy = np.meshgrid(x, y)
    span = d0.cols * d0.cell_size
    band = np.exp(-((((xx - yy) / np.sqrt(2.0)) / (0.16 * span)) ** 2))
    sketched = Terrain(d0).with_layers(
        sketch_lambda=(0.02 + 0.23 * band).astype(np.float32),
        sketch_river=(0.01 + 0.09 * band).astype(np.float32),
    )
    stages2 = [
        (i, dataclasses.replace(st, river_slope=SlopeMap(layer="sketch_river"))) if i == "grow"
        else (i, dataclasses.replace(st, terrain_slope=SlopeMap(layer="sketch_lambda")))
        if i == "classify" else (i, st)
        for i, st in stages
    ]  # fmt: skip
    t2 = _run_steps(recipe, sketched, stages2)
    lam2 = SlopeMap(layer="sketch_lambda").field(t2, 0, "terrain_slope", (0.0, 0.25))

    fig, axes = plt.subplots(2, 3, figsize=(16, 10.4))
    rs = grow.river_slope
    _slope_panels(fig, axes[0], highlands, lam, (0.0, 0.25), (rs.lo, rs.hi), "noise maps")
    _slope_panels(fig, axes[1], t2, lam2, (0.0, 0.25), (0.01, 0.10), "sketched maps")
    fig.tight_layout()
    save(fig, "rivernet_slopes.png")
    z1, z2 = highlands["elevation"], t2["elevation"]
    lam_in = lam.sample(seg.crest_xy)
    return [
        f"λ read back from the crests (coast-limited d) vs the map: max |difference| {err:.2e}",
        f"noise λ over the crests: {lam_in.min():.3f} .. {lam_in.max():.3f} "
        f"(map range {classify.terrain_slope.lo} .. {classify.terrain_slope.hi})",
        f"highest point: noise maps {float(z1.max()):.0f} m, sketched maps {float(z2.max()):.0f} m",
    ]


# ---- 6. levels of detail -----------------------------------------------------------------


def lod_figure(plt, island: Terrain, centre: tuple[float, float]) -> list[str]:  # type: ignore[no-untyped-def]
    m = island.attrs["rivernet"]
    tree, paths = m.tree, m.paths
    t0 = time.perf_counter()
    coarse = evaluate_grid(tree, origin=(45.0, 45.0), cell_size=120.0, shape=(256, 256))
    t1 = time.perf_counter()
    half, cell, n = 1000.0, 4.0, 500
    origin = (round(centre[0] - half) + 0.5 * cell, round(centre[1] - half) + 0.5 * cell)
    out = evaluate_grid(tree, origin=origin, cell_size=cell, shape=(n, n), layers=True)
    t2 = time.perf_counter()
    fine = out["elevation"]
    # agreement: every other cell of the 4 m tile is the 8 m tile; a window of the recipe's
    # grid evaluated alone is the same window of the layer
    half_res = evaluate_grid(tree, origin=origin, cell_size=2 * cell, shape=(n // 2, n // 2))
    d8 = float(np.abs(half_res["elevation"] - fine[::2, ::2]).max())
    win = evaluate_grid(tree, origin=(300 * 30.0, 420 * 30.0), cell_size=30.0, shape=(64, 80))
    dwin = float(np.abs(win["elevation"] - island["elevation"][420:484, 300:380]).max())
    # the cross-section: the row through the middle of the largest river in the tile's bed
    bed = (out["river_weight"] >= 1.0) & (out["river_path"] >= 0)
    ids = np.unique(out["river_path"][bed]).astype(np.int64)
    k = int(ids[np.argmax(paths.flow[ids])])
    rr, cc = np.nonzero(bed & (out["river_path"] == k))
    row = int(rr[np.argmin(np.abs(rr - n // 2))])  # the crossing nearest the tile's middle
    col = int(np.median(cc[rr == row]))
    xline = origin[0] + col * cell
    yline = origin[1] + row * cell

    fig = plt.figure(figsize=(19, 5.2))
    gs = fig.add_gridspec(1, 4, width_ratios=[1, 1, 1.1, 0.9])
    ax = fig.add_subplot(gs[0])
    zc = coarse["elevation"]
    ax.imshow(shaded(zc, 120.0), extent=km_extent((45.0, 45.0), 120.0, zc.shape))
    ax.add_patch(plt.Rectangle(((origin[0] - 2) / 1e3, (origin[1] - 2) / 1e3), 2.0, 2.0,
                               fill=False, ec="red", lw=1.5))  # fmt: skip
    ax.set_title("whole island: 256² at 120 m")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    bx = fig.add_subplot(gs[1])
    ext = km_extent(origin, cell, (n, n))
    bx.imshow(shaded(fine, cell, exaggeration=1.5), extent=ext)
    bx.axhline(yline / 1e3, color="red", lw=0.8)
    bx.plot([xline / 1e3], [yline / 1e3], "o", mfc="none", mec="red", ms=9)
    bx.set_title("red square: 2 km, 500² at 4 m")
    bx.set_xlabel("x (km)")
    cx = fig.add_subplot(gs[2])
    xs = origin[0] + cell * np.arange(n)
    cx.plot(xs / 1e3, fine[row], color="#5a4632", lw=1.0, label="4 m cells")
    xc = 45.0 + 120.0 * np.arange(256)
    rc = round((yline - 45.0) / 120.0)
    sel = (xc >= origin[0]) & (xc <= origin[0] + n * cell)
    cx.plot(xc[sel] / 1e3, zc[rc, sel], "o-", color="#2c7fb8", ms=3, lw=0.8,
            label="120 m cells (nearest row)")  # fmt: skip
    cx.axvline(xline / 1e3, color="red", lw=0.6, ls=":")
    cx.set_xlabel("x (km)")
    cx.set_ylabel("elevation (m)")
    label = RosgenType(int(paths.kind[k])).label
    cx.set_title("cross-section along the red line")
    cx.legend(fontsize=8)
    # the bed of the largest river, sampled every 0.25 m
    dx = fig.add_subplot(gs[3])
    sx = xline + np.arange(-60.0, 60.0, 0.25)
    dx.plot(sx - xline, evaluate_points(tree, sx, np.full(sx.size, yline))["elevation"],
            color="#08519c", lw=1.0, label="0.25 m samples")  # fmt: skip
    near = np.abs(xs - xline) <= 60.0
    dx.plot(xs[near] - xline, fine[row, near], ".", color="#5a4632", ms=4, label="4 m cells")
    dx.set_title(f"the circled type {label} river ({paths.flow[k]:.1f} m³/s)")
    dx.set_xlabel("distance (m)")
    dx.legend(fontsize=8)
    fig.tight_layout()
    save(fig, "rivernet_lod.png")
    return [
        f"tile origin {origin}; section y = {yline:.0f} m across path {k} (type {label}, "
        f"{paths.flow[k]:.2f} m³/s)",
        f"4 m tile vs the same tile at 8 m, every other cell: max |difference| {d8:g} m",
        f"a 64 x 80 window of the 30 m layer evaluated alone: max |difference| {dwin:g} m",
        f"one run: 256² at 120 m in {t1 - t0:.2f} s, 500² at 4 m in {t2 - t1:.2f} s",
    ]


# ---- 7. what the tree does ----------------------------------------------------------------


def tree_figure(plt, island: Terrain) -> list[str]:  # type: ignore[no-untyped-def]
    m = island.attrs["rivernet"]
    tree, paths = m.tree, m.paths
    terrain_set = tree.root.base.children[0]
    # a window on the largest river away from the sea: the polyline of largest flow whose
    # middle lies well inside the island
    mids = np.array(
        [paths.polyline(k)[len(paths.polyline(k)) // 2] for k in range(paths.n_polylines)]
    )
    far = m.contour.signed_distance(mids) > 4000.0
    k = int(np.flatnonzero(far)[np.argmax(paths.flow[far])])
    line = paths.polyline(k)
    i = len(line) // 2
    c = line[i]
    tan = line[min(i + 1, len(line) - 1)] - line[max(i - 1, 0)]
    tan /= np.hypot(*tan)
    nrm = np.array([-tan[1], tan[0]])
    half, cell = 750.0, 5.0
    n = int(2 * half / cell)
    x = c[0] - half + cell * (np.arange(n) + 0.5)
    y = c[1] - half + cell * (np.arange(n) + 0.5)
    h_t, _ = evaluate(Blend((terrain_set,)), x, y, background=tree.background, noise=tree.noise,
                      grid=True)  # fmt: skip
    h_all, _ = evaluate(tree, x, y, grid=True)
    s = np.linspace(-half, half, 601)
    px, py = c[0] + s * nrm[0], c[1] + s * nrm[1]
    p_t, _ = evaluate(Blend((terrain_set,)), px, py, background=tree.background, noise=tree.noise)
    p_all = evaluate_points(tree, px, py, layers=True)
    _, w_r = evaluate(tree.root.top, px, py, background=tree.background)
    vmax = float(max(h_t.max(), h_all.max()))
    fig = plt.figure(figsize=(16, 5.4))
    gs = fig.add_gridspec(1, 3, width_ratios=[1, 1, 1.25])
    ext = [(c[0] - half) / 1e3, (c[0] + half) / 1e3, (c[1] - half) / 1e3, (c[1] + half) / 1e3]
    for j, (h, title) in enumerate(((h_t, "terrain blend B({T}) alone"),
                                    (h_all, "whole tree C(B({T}), B({R}))"))):  # fmt: skip
        ax = fig.add_subplot(gs[j])
        ax.imshow(shaded(h, cell, zmax=vmax, exaggeration=1.5), extent=ext)
        ax.plot([px[0] / 1e3, px[-1] / 1e3], [py[0] / 1e3, py[-1] / 1e3], color="red", lw=0.8)
        ax.set_title(title)
        ax.set_xlabel("x (km)")
    cx = fig.add_subplot(gs[2])
    cx.plot(s, p_t, color="#8c6d46", lw=1.2, label="B({T}): terrain alone")
    cx.plot(s, p_all["elevation"], color="#08519c", lw=1.2, label="C(B({T}), B({R})): carved")
    cx.set_xlabel("distance across the river (m)")
    cx.set_ylabel("elevation (m)")
    label = RosgenType(int(paths.kind[k])).label
    cx.set_title(f"cross-section: type {label}, {paths.flow[k]:.1f} m³/s, "
                 f"{paths.width[paths.indptr[k] + i]:.1f} m wide")  # fmt: skip
    wx = cx.twinx()
    wx.plot(s, w_r, color="0.5", lw=0.8, ls="--", label="river weight w_R")
    wx.set_ylim(0, 1.05)
    wx.set_ylabel("river weight w_R")
    h1, l1 = cx.get_legend_handles_labels()
    h2, l2 = wx.get_legend_handles_labels()
    cx.legend(h1 + h2, l1 + l2, fontsize=8, loc="lower left")
    fig.tight_layout()
    save(fig, "rivernet_tree.png")
    bed = w_r >= 1.0
    return [
        f"river polyline {k}, type {label}, flow {paths.flow[k]:.2f} m³/s",
        f"w_R = 1 over {bed.sum() * (s[1] - s[0]):.1f} m of the section",
        f"deepest carve: {float((p_t - p_all['elevation']).max()):.2f} m below the terrain blend",
    ]


# ---- tables ------------------------------------------------------------------------------


def _verdict(r) -> str:  # type: ignore[no-untyped-def]
    """``fluvial-like, 5/6, fails Hack`` from the report's verdict sentence."""
    head, rest = r.verdict.split(":", 1)
    score = rest.split()[0]
    fails = rest.split("fail:")[1].strip() if "fail:" in rest else ""
    return f"{head}, {score}" + (f", fails {fails}" if fails else "")


def realism_tables(cache: dict[str, Terrain]) -> tuple[list[str], list[str]]:
    lines = [
        "| preset | seed | closed depressions | deep depressions | Hack h | θ_χ | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in PRESETS:
        recipe = load_preset(name)
        for seed in (1, 2, 3):
            t = run(dataclasses.replace(recipe, seed=seed))
            r = analyze(t["elevation"], cell_size=30.0, sea_level=0.0)
            lines.append(
                f"| {name} | {seed} | {r.depression_fraction:.4f} | "
                f"{r.deep_depression_fraction:.4f} | {r.hack_exponent:.2f} | "
                f"{r.concavity_chi:.2f} | {_verdict(r)} |"
            )
    sea_lines = [
        "| preset (shipped seed) | the sea | deep depressions | Hack h | θ_χ | verdict |",
        "|---|---|---|---|---|---|",
    ]
    for name in PRESETS:
        for sea in (0.0, None):
            r = analyze(cache[name]["elevation"], cell_size=30.0, sea_level=sea)
            sea_lines.append(
                f"| {name} | {'left out (sea_level=0)' if sea is not None else 'counted'} | "
                f"{r.deep_depression_fraction:.4f} | {r.hack_exponent:.2f} | "
                f"{r.concavity_chi:.2f} | {_verdict(r)} |"
            )
    return lines, sea_lines


def model_tables(cache: dict[str, Terrain]) -> tuple[list[str], list[str], list[str]]:
    counts = [
        "| preset | nodes | mouths | max order | terrain primitives (land + sea) "
        "| river primitives | tree file | elevation (m) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    types = [
        "| preset | " + " | ".join(RosgenType(k).label for k in range(9)) + " | deltas |",
        "|---|" + "---|" * 10,
    ]
    fit = [
        "| preset | path vertices | river surface > 1 m above the terrain blend "
        "| terrain blend > 10 m above the river | median, 99th percentile (m) |",
        "|---|---|---|---|---|",
    ]
    for name in PRESETS:
        t = cache[name]
        m = t.attrs["rivernet"]
        info, net, z = m.tree.info, m.network, t["elevation"]
        counts.append(
            f"| {name} | {net.n} | {net.mouths.size} | {int(net.order.max())} | "
            f"{info['terrain_primitives']:,} ({info['land_primitives']:,} + "
            f"{info['terrain_primitives'] - info['land_primitives']:,}) | "
            f"{info['river_primitives']:,} | {tree_size_bytes(m.tree) / 1e6:.2f} MB | "
            f"{float(z.min()):.0f} .. {float(z.max()):.0f} |"
        )
        c = np.bincount(m.classification.edge_type[net.parent >= 0].astype(np.int64), minlength=9)
        types.append(f"| {name} | " + " | ".join(str(v) for v in c)
                     + f" | {int(m.classification.delta.sum())} |")  # fmt: skip
        # how well the river surface fits the terrain it is carved into
        tree, p = m.tree, m.paths
        inland = m.contour.signed_distance(p.xy) > 500.0
        xy, zr = p.xy[inland], p.z[inland]
        h, _ = evaluate(Blend((tree.root.base.children[0],)), xy[:, 0], xy[:, 1],
                        background=tree.background, noise=tree.noise)  # fmt: skip
        d = h - zr
        fit.append(
            f"| {name} | {d.size:,} | {(d < -1).mean() * 100:.1f} % | "
            f"{(d > 10).mean() * 100:.1f} % | {np.median(d):.1f}, {np.percentile(d, 99):.1f} |"
        )
    return counts, types, fit


def timing_table() -> list[str]:
    """Seconds per step (best of 3, after a warm-up run), on this machine."""
    from landforge.recipe.run import apply_step

    rows = [
        "| preset | grow | classify | build | evaluate 1024² | total |",
        "|---|---|---|---|---|---|",
    ]
    for name in PRESETS:
        recipe = load_preset(name)
        steps = _resolved(recipe)
        best = None
        for _ in range(3):
            t = Terrain(recipe.domain.to_domain(), attrs={"seed": recipe.seed})
            times = []
            for rs in steps:
                t0 = time.perf_counter()
                t = apply_step(rs, t, Context.for_step(recipe.seed, rs.step.id))
                times.append(time.perf_counter() - t0)
            best = times if best is None else [min(a, b) for a, b in zip(best, times, strict=True)]
        assert best is not None
        rows.append(f"| {name} | " + " | ".join(f"{v:.2f}" for v in best) + f" | {sum(best):.2f} |")
    return rows


def resolution_check() -> str:
    """river-valley (a given contour) at 512², 60 m against every other cell at 1024², 30 m."""
    recipe = load_preset("river-valley")
    fine = run(recipe)["elevation"]
    coarse = run(recipe.with_domain(shape=(512, 512), cell_size=60.0))["elevation"]
    d = float(np.abs(fine[::2, ::2] - coarse).max())
    return (
        f"river-valley 512² at 60 m vs every other cell of 1024² at 30 m: max |difference| {d:g} m"
    )


def zeta_seeds() -> list[str]:
    rows = ["| seed | ζ = 0 | ζ = 20 m | ζ = 500 m |", "|---|---|---|---|"]
    for seed in (1, 2, 3, ORDER_SEED):
        shares = []
        for zeta in (0.0, 20.0, 500.0):
            _t, m = grow_classify(seed, zeta=zeta, **ORDER_GROW)
            a = m.segmentation.upstream_area[m.network.mouths]
            shares.append(f"{a.max() / a.sum() * 100:.0f} %")
        rows.append(f"| {seed} | " + " | ".join(shares) + " |")
    return rows


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    IMAGES.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    cache = presets(plt)
    tables = {"order": order_figure(plt), "zeta": zeta_figure(plt)}
    centre = rosgen_figure(plt, cache["river-island"])
    tables["slopes"] = slopes_figure(plt, cache["river-highlands"])
    tables["lod"] = lod_figure(plt, cache["river-island"], centre)
    tables["tree"] = tree_figure(plt, cache["river-island"])
    tables["zeta seeds"] = zeta_seeds()
    tables["models"], tables["types"], tables["fit"] = model_tables(cache)
    tables["realism"], tables["sea"] = realism_tables(cache)
    tables["resolution"] = [resolution_check()]
    tables["timings"] = timing_table()
    for key, rows in tables.items():
        print(f"\n## {key}\n")
        print("\n".join(rows))
    print(f"\ntotal {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
