"""Erosion stages (the entry-point module)."""

from landforge.erosion.analytic_stages import *  # noqa: F403
from landforge.erosion.droplet_stages import *  # noqa: F403
from landforge.erosion.fluvial_stages import *  # noqa: F403
from landforge.erosion.hillslope_stages import *  # noqa: F403
