"""Procedural noise: gradient, value, simplex and cellular noise, fractal sums, domain
warping, diamond-square, midpoint displacement and fault formation.

Kernels are pure functions of a grid placement returning float32 arrays; the
stages in :mod:`landforge.noise.stages` wrap them.

Examples
--------
>>> from landforge.noise import fbm
>>> fbm((16, 16), cell_size=10.0, wavelength=200.0, octaves=4).shape
(16, 16)
"""

from landforge.noise.generators import (
    Basis,
    WorleyReturn,
    billow,
    diamond_square,
    fault_formation,
    fbm,
    fbm_points,
    hybrid,
    midpoint_displacement,
    perlin,
    ridged,
    simplex,
    value,
    warp,
    worley,
)

__all__ = [
    "Basis",
    "WorleyReturn",
    "billow",
    "diamond_square",
    "fault_formation",
    "fbm",
    "fbm_points",
    "hybrid",
    "midpoint_displacement",
    "perlin",
    "ridged",
    "simplex",
    "value",
    "warp",
    "worley",
]
