"""Timing helpers for the benchmarks: a batch of calls long enough to time."""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["batch"]


def batch(fn: Callable[[], object], *, min_time: float = 0.2) -> Callable[[], float]:
    """A measurement of ``fn``: a function that calls it n times and returns the seconds per
    call, n found once (by doubling) so that a batch lasts about ``min_time`` seconds."""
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

    def measure() -> float:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        return (time.perf_counter() - t0) / n

    return measure
