"""landforge: procedural terrain generation composed as TOML recipes.

Examples
--------
>>> import landforge
>>> recipe = landforge.load_preset("default").with_domain(shape=(64, 64))
>>> terrain = landforge.run(recipe)
>>> terrain["elevation"].dtype
dtype('float32')
"""

from landforge.core import (
    Context,
    LandforgeError,
    RasterDomain,
    Stage,
    Terrain,
    get_stage,
    register_stage,
    stage_ids,
)
from landforge.recipe import Recipe, dump_recipe, load_preset, load_recipe, run

__version__ = "0.1.0"

__all__ = [
    "Context",
    "LandforgeError",
    "RasterDomain",
    "Recipe",
    "Stage",
    "Terrain",
    "__version__",
    "dump_recipe",
    "get_stage",
    "load_preset",
    "load_recipe",
    "register_stage",
    "run",
    "stage_ids",
]
