"""Python's cyclic garbage collector paused over a stretch of work that allocates much and frees
little: :func:`paused`.

A collection that falls inside such a stretch walks every live object of the process, so its cost
grows with the process, not with the work: drawing figure.png (thousands of matplotlib artists)
spent 7 to 9 % of its time in collections, and a benchmark's measurement would take the cost
of the garbage its predecessor left (:mod:`deformbench.bench.stats`). Nothing is lost: what the
stretch leaves is collected after it, as usual.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator

__all__ = ["paused"]


@contextlib.contextmanager
def paused() -> Iterator[None]:
    """The collector off inside the ``with`` block, and back as it was after (on only if it was)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
