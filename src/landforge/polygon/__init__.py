"""Voronoi polygon maps (seed 003): sites, Lloyd relaxation, the dual mesh, land anchors,
moisture, Whittaker biomes, mesh rivers, rasterising and vector export."""
