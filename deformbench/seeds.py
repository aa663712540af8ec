"""Seeds: the integers every random draw of a run starts from, checked once for every entry
point (the config's ``seed``, ``--seed``, ``env.make(seed=)``, ``Environment.seed``, Gymnasium's
``reset(seed=)``).

A seed is a Python or NumPy integer from 0 to :data:`MAX_SEED` (bool is not a seed).
"""

from __future__ import annotations

import numpy as np

from deformbench.errors import ConfigError

__all__ = ["MAX_SEED", "check", "plain"]

#: Largest seed (a run's seed is 32 bits).
MAX_SEED = 2**32 - 1


def plain(value):
    """A NumPy integer as the Python int it holds; anything else as it is (for validators)."""
    return int(value) if isinstance(value, np.integer) else value


def check(seed, name: str = "seed") -> int:
    """``seed`` as a Python int; ConfigError naming ``name`` unless it is an integer in
    [0, MAX_SEED]."""
    seed = plain(seed)
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise ConfigError(f"{name}: expected an integer from 0 to {MAX_SEED}, got {type(seed).__name__} {seed!r}")
    if not 0 <= seed <= MAX_SEED:
        raise ConfigError(f"{name}: expected an integer from 0 to {MAX_SEED}, got {seed}")
    return seed
