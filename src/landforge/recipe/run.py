"""Running a recipe: step by step, with a cache keyed by upstream key, stage and parameters.

Editing step *k* of a recipe and running it again with the same :class:`StepCache`
reruns steps *k..n* only: each step's key hashes the key of the step before it,
the step's id (which seeds its RNG), its stage id, its full parameter set and its
layer renames.
"""

from __future__ import annotations

import hashlib
import json
import time
import tracemalloc
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from landforge.core.errors import LayerError, RecipeError
from landforge.core.stage import Context
from landforge.core.terrain import Terrain
from landforge.recipe.model import Recipe
from landforge.recipe.validate import ResolvedStep, validate

__all__ = ["StepCache", "StepTiming", "apply_step", "run", "step_keys"]

ProgressCallback = Callable[[str, int, int, float], None]
"""``progress(step_id, index, n_steps, fraction_of_step)``."""


@dataclass(frozen=True)
class StepTiming:
    """Wall time and peak traced memory of one step."""

    step: str
    stage: str
    seconds: float
    peak_bytes: int
    cached: bool

    def as_dict(self) -> dict[str, Any]:
        """Plain-data form, for provenance."""
        return {
            "step": self.step,
            "stage": self.stage,
            "seconds": round(self.seconds, 6),
            "peak_bytes": self.peak_bytes,
            "cached": self.cached,
        }


@dataclass
class StepCache:
    """An in-memory LRU cache of step results.

    Parameters
    ----------
    max_entries : int
        How many step results to keep (each shares unchanged arrays with its parent).

    Examples
    --------
    >>> from landforge.recipe import load_preset
    >>> cache = StepCache()
    >>> r = load_preset("default").with_domain(shape=(32, 32))
    >>> _ = run(r, cache=cache); _ = run(r, cache=cache)
    >>> cache.misses == len(r.steps) and cache.hits == len(r.steps)
    True
    """

    max_entries: int = 64
    hits: int = 0
    misses: int = 0
    _store: OrderedDict[str, Terrain] = field(default_factory=OrderedDict, repr=False)

    def get(self, key: str) -> Terrain | None:
        """The cached terrain for ``key``, or None."""
        t = self._store.get(key)
        if t is None:
            self.misses += 1
            return None
        self.hits += 1
        self._store.move_to_end(key)
        return t

    def put(self, key: str, terrain: Terrain) -> None:
        """Store a result, evicting the least recently used beyond ``max_entries``."""
        self._store[key] = terrain
        self._store.move_to_end(key)
        while len(self._store) > self.max_entries:
            self._store.popitem(last=False)


def _digest(*parts: Any) -> str:
    blob = json.dumps(parts, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


def step_keys(recipe: Recipe, steps: list[ResolvedStep]) -> list[str]:
    """The cache key of every step (each depends on all upstream steps)."""
    d = recipe.domain
    key = _digest(
        "landforge-recipe",
        recipe.schema_version,
        recipe.seed,
        list(d.shape),
        d.cell_size,
        list(d.origin),
    )
    keys = []
    for rs in steps:
        key = _digest(key, rs.step.id, rs.stage.id, rs.stage.to_params(), rs.reads, rs.writes)
        keys.append(key)
    return keys


def apply_step(rs: ResolvedStep, terrain: Terrain, ctx: Context) -> Terrain:
    """Apply one resolved step with its layer renames; checks the stage kept its contract."""
    stage = rs.stage
    view = terrain
    renamed = {src: terrain[dst] for src, dst in rs.reads.items() if dst in terrain}
    if renamed:
        view = terrain.with_layers(**renamed)
    try:
        result = stage.apply(view, ctx)
    except RecipeError as exc:
        # a value only checkable while the step runs (a slope map's range, a layer's
        # values): name the step, as recipe validation does for everything else
        if exc.step is not None:
            raise
        raise type(exc)(exc.detail, step=rs.step.id, key=exc.key) from None
    if not isinstance(result, Terrain):
        raise TypeError(f"stage {stage.id} returned {type(result).__name__}, not Terrain")
    if result.domain != terrain.domain:
        raise RuntimeError(f"stage {stage.id} changed the domain")
    declared = set(stage.writes())
    for name, arr in result.layers.items():
        if name not in declared and (name not in view.layers or arr is not view.layers[name]):
            raise RuntimeError(f"stage {stage.id} wrote layer '{name}' it does not declare")
    new = {}
    for name in stage.writes():
        if name not in result.layers:
            raise LayerError(f"stage {stage.id} did not write its declared layer '{name}'")
        new[rs.writes.get(name, name)] = result.layers[name]
    out = Terrain(terrain.domain, {**terrain.layers, **new}, result.attrs, result.history)
    return out.with_history(f"{rs.step.id}: {stage.describe()}")


def run(
    recipe: Recipe,
    *,
    cache: StepCache | None = None,
    progress: ProgressCallback | None = None,
    timings: bool = False,
) -> Terrain:
    """Validate ``recipe`` completely, then run its steps in order.

    Parameters
    ----------
    recipe : Recipe
        What to build.
    cache : StepCache, optional
        Reuse results of unchanged upstream steps across runs.
    progress : callable, optional
        ``progress(step_id, index, n_steps, fraction)``, called as work advances.
    timings : bool
        Measure each step's wall time and peak traced memory; stored in
        ``terrain.attrs["timings"]`` and in the provenance history.

    Returns
    -------
    Terrain
        The final terrain, with one provenance line per step.

    Examples
    --------
    >>> from landforge.recipe import load_preset
    >>> t = run(load_preset("default").with_domain(shape=(48, 64)))
    >>> t["elevation"].shape
    (48, 64)
    """
    steps = validate(recipe)
    keys = step_keys(recipe, steps)
    terrain = Terrain(recipe.domain.to_domain(), attrs={"seed": recipe.seed})
    records: list[StepTiming] = []
    n = len(steps)
    for i, (rs, key) in enumerate(zip(steps, keys, strict=True)):
        cached = cache.get(key) if cache is not None else None
        t0 = time.perf_counter()
        peak = 0
        if cached is not None:
            terrain = cached
        else:

            def report(
                fraction: float, message: str | None = None, _i: int = i, _id: str = rs.step.id
            ) -> None:
                if progress is not None:
                    progress(_id, _i, n, float(fraction))

            ctx = Context.for_step(recipe.seed, rs.step.id, report)
            report(0.0)
            if timings:
                tracemalloc.start()
                tracemalloc.reset_peak()
            try:
                terrain = apply_step(rs, terrain, ctx)
            finally:
                if timings:
                    peak = tracemalloc.get_traced_memory()[1]
                    tracemalloc.stop()
            report(1.0)
            if cache is not None:
                cache.put(key, terrain)
        if timings:
            records.append(
                StepTiming(
                    rs.step.id, rs.stage.id, time.perf_counter() - t0, peak, cached is not None
                )
            )
    if timings:
        terrain = terrain.with_attrs(timings=[r.as_dict() for r in records])
        for r in records:
            terrain = terrain.with_history(
                f"timing {r.step}: {r.seconds:.3f} s, peak {r.peak_bytes / 2**20:.1f} MiB"
                + (" (cached)" if r.cached else "")
            )
    return terrain
