"""Basic operations on layers: range mapping, curves, smoothing, combining and masks.

Kernels (pure array functions) live in :mod:`landforge.ops.kernels`,
:mod:`landforge.ops.filters` and :mod:`landforge.ops.masks`; the stages wrapping them
(``ops.rescale``, ``ops.smooth``, ``ops.combine``, ``ops.mask.radial``, ...) in
:mod:`landforge.ops.stages`, the module the ``landforge.stages`` entry point names.

Examples
--------
>>> import numpy as np
>>> from landforge.ops import rescale
>>> rescale(np.array([1.0, 3.0], np.float32), low=0.0, high=10.0)
array([ 0., 10.], dtype=float32)
"""

from landforge.ops.filters import BoundaryMode, smooth_box, smooth_gaussian
from landforge.ops.kernels import (
    CombineMode,
    clamp,
    combine_layers,
    normalize,
    offset,
    redistribute_power,
    rescale,
    scale,
    terrace,
)
from landforge.ops.masks import FalloffShape, MaskCurve, edge_falloff_mask, radial_mask

__all__ = [
    "BoundaryMode",
    "CombineMode",
    "FalloffShape",
    "MaskCurve",
    "clamp",
    "combine_layers",
    "edge_falloff_mask",
    "normalize",
    "offset",
    "radial_mask",
    "redistribute_power",
    "rescale",
    "scale",
    "smooth_box",
    "smooth_gaussian",
    "terrace",
]
