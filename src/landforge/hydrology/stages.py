"""Hydrology stages (the entry-point module): flow stages and network stages."""

from landforge.hydrology.flow_stages import *  # noqa: F403
from landforge.hydrology.network_stages import *  # noqa: F403
