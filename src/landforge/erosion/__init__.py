"""Erosion: thermal, droplet hydraulic, stream-power fluvial, hillslope diffusion."""
