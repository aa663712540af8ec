"""Timing helpers for the benchmarks: best-of-repeats wall time per call."""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["per_call"]


def per_call(fn: Callable[[], object], *, min_time: float = 0.2, repeats: int = 5) -> float:
    """Seconds per call of ``fn``: the best of ``repeats`` batches of at least ``min_time`` s each.

    The batch size is found once by doubling; the minimum over batches is the figure least
    disturbed by other work on the machine.
    """
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        elapsed = time.perf_counter() - t0
        if elapsed >= min_time / 4 or n >= 1 << 24:
            break
        n *= 2
    n = max(1, int(n * min_time / max(elapsed, 1e-9)))
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best
