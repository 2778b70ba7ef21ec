"""Biomes: Whittaker classification from temperature and precipitation, its
Gaussian-smoothed lookup table (the Voronoi map paper's colour pipeline), and simple
climate fields (temperature from height, precipitation from moisture).

The stage ``biomes.whittaker`` lives in :mod:`landforge.biomes.stages`.
"""

from landforge.biomes.climate import precipitation_from_moisture, temperature_from_elevation
from landforge.biomes.whittaker import (
    BIOMES,
    LAND_CODES,
    PRECIPITATION_RANGE,
    TEMPERATURE_RANGE,
    WATER_CODES,
    Biome,
    BiomeCode,
    SmoothedLookup,
    biome_by_name,
    classify,
    colour_of,
    mark_water,
    palette,
    rigid_lookup,
    smoothed_lookup,
)

__all__ = [
    "BIOMES",
    "LAND_CODES",
    "PRECIPITATION_RANGE",
    "TEMPERATURE_RANGE",
    "WATER_CODES",
    "Biome",
    "BiomeCode",
    "SmoothedLookup",
    "biome_by_name",
    "classify",
    "colour_of",
    "mark_water",
    "palette",
    "precipitation_from_moisture",
    "rigid_lookup",
    "smoothed_lookup",
    "temperature_from_elevation",
]
