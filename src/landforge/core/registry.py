"""The stage registry.

Built-in stages and plugins register the same way: a module listed under the
``landforge.stages`` entry-point group is imported, and every class in it
decorated with :func:`register_stage` is added. An unknown id fails with the
closest registered ids.
"""

from __future__ import annotations

import importlib
import re
import warnings
from collections.abc import Callable
from difflib import get_close_matches
from importlib.metadata import entry_points
from typing import TypeVar

from landforge.core.errors import UnknownStageError
from landforge.core.stage import Stage

__all__ = ["all_stages", "get_stage", "register_stage", "stage_ids"]

S = TypeVar("S", bound=type[Stage])

_REGISTRY: dict[str, type[Stage]] = {}
_LOADED = False
_ID = re.compile(r"^[a-z][a-z0-9_]*(\.[a-z][a-z0-9_]*)+$")
ENTRY_POINT_GROUP = "landforge.stages"
# Imported when the package is used from a source tree without installed metadata.
_BUILTIN_MODULES = (
    "landforge.noise.stages",
    "landforge.ops.stages",
    "landforge.io.stages",
    "landforge.hydrology.stages",
    "landforge.erosion.stages",
    "landforge.hydrodynamics.stages",
    "landforge.particles.stages",
    "landforge.biomes.stages",
    "landforge.polygon.stages",
    "landforge.rivernet.stages",
)


def register_stage(stage_id: str) -> Callable[[S], S]:
    """Class decorator adding a stage class to the registry under ``stage_id``.

    Parameters
    ----------
    stage_id : str
        ``concern.algorithm`` (dotted snake_case), e.g. ``"noise.fbm"``; it is API.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @register_stage("example.nothing")
    ... @dataclass(frozen=True, kw_only=True)
    ... class Nothing(Stage):
    ...     '''Does nothing.'''
    ...     def apply(self, terrain, ctx):
    ...         return terrain
    >>> get_stage("example.nothing") is Nothing
    True
    >>> _ = _REGISTRY.pop("example.nothing")
    """
    if not _ID.match(stage_id):
        raise ValueError(f"stage id {stage_id!r} must be dotted snake_case like 'noise.fbm'")

    def deco(cls: S) -> S:
        old = _REGISTRY.get(stage_id)
        if old is not None and old.__qualname__ != cls.__qualname__:
            raise ValueError(f"stage id {stage_id!r} already registered by {old.__qualname__}")
        cls.id = stage_id
        cls.params()  # fail early on a malformed parameter declaration
        _REGISTRY[stage_id] = cls
        return cls

    return deco


def _load() -> None:
    global _LOADED
    if _LOADED:
        return
    _LOADED = True
    seen = set()
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            ep.load()
            seen.add(ep.value)
        except Exception as exc:  # a broken plugin must not break landforge
            warnings.warn(
                f"landforge: could not load stage plugin {ep.name!r}: {exc}", stacklevel=2
            )
    for mod in _BUILTIN_MODULES:
        if mod not in seen:
            importlib.import_module(mod)


def get_stage(stage_id: str) -> type[Stage]:
    """The stage class registered as ``stage_id``.

    Raises
    ------
    UnknownStageError
        Listing the closest registered ids.
    """
    _load()
    try:
        return _REGISTRY[stage_id]
    except KeyError:
        close = get_close_matches(str(stage_id), list(_REGISTRY), n=3, cutoff=0.5)
        if not close:
            prefix = str(stage_id).split(".")[0]
            close = [s for s in sorted(_REGISTRY) if s.startswith(prefix + ".")][:3]
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise UnknownStageError(
            f"unknown stage '{stage_id}'{hint} (run `landforge stages` for the list)", key="use"
        ) from None


def stage_ids() -> list[str]:
    """Every registered stage id, sorted."""
    _load()
    return sorted(_REGISTRY)


def all_stages() -> dict[str, type[Stage]]:
    """Every registered stage class by id, sorted by id."""
    _load()
    return {k: _REGISTRY[k] for k in sorted(_REGISTRY)}
