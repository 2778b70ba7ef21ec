"""Recipes: TOML load/dump, validation, JSON Schema, presets and the cached runner."""

from landforge.recipe.model import SCHEMA_VERSION, DomainSpec, Recipe, Step, parse_override
from landforge.recipe.presets import list_presets, load_preset, preset_text
from landforge.recipe.run import StepCache, StepTiming, run
from landforge.recipe.schema import recipe_schema, stage_schema
from landforge.recipe.toml import dump_recipe, load_recipe, loads_recipe, save_recipe
from landforge.recipe.validate import ResolvedStep, resolve_recipe, validate

__all__ = [
    "SCHEMA_VERSION",
    "DomainSpec",
    "Recipe",
    "ResolvedStep",
    "Step",
    "StepCache",
    "StepTiming",
    "dump_recipe",
    "list_presets",
    "load_preset",
    "load_recipe",
    "loads_recipe",
    "parse_override",
    "preset_text",
    "recipe_schema",
    "resolve_recipe",
    "run",
    "save_recipe",
    "stage_schema",
    "validate",
]
