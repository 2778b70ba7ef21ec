"""Deterministic random number generators derived from a recipe seed and a step id.

Each step gets its own :class:`numpy.random.Generator` seeded from the root seed
and a hash of the step's id, so inserting or removing a step never reshuffles the
random numbers of the others. No global RNG is ever used.
"""

from __future__ import annotations

import hashlib

import numpy as np

__all__ = ["MAX_SEED", "as_generator", "step_rng", "step_seed_sequence"]

MAX_SEED = 2**63 - 1


def step_seed_sequence(seed: int, step_id: str) -> np.random.SeedSequence:
    """The :class:`~numpy.random.SeedSequence` of step ``step_id`` under ``seed``.

    Examples
    --------
    >>> a = step_seed_sequence(1, "base").generate_state(2)
    >>> b = step_seed_sequence(1, "base").generate_state(2)
    >>> bool((a == b).all())
    True
    """
    if not 0 <= int(seed) <= MAX_SEED:
        raise ValueError(f"seed {seed} must be in 0..{MAX_SEED}")
    digest = hashlib.sha256(step_id.encode("utf-8")).digest()
    words = [int.from_bytes(digest[i : i + 4], "little") for i in range(0, 32, 4)]
    return np.random.SeedSequence([int(seed) & 0xFFFFFFFF, int(seed) >> 32, *words])


def step_rng(seed: int, step_id: str) -> np.random.Generator:
    """A fresh generator for step ``step_id`` under root ``seed``."""
    return np.random.Generator(np.random.PCG64(step_seed_sequence(seed, step_id)))


def as_generator(rng: np.random.Generator | int | None) -> np.random.Generator:
    """Accept a Generator or an integer seed (scikit-image convention); None is seed 0."""
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(0 if rng is None else int(rng))
