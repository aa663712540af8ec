"""The statistics of ``deformbench bench``: interleaved repeats, medians with ranges, targets.

A row is measured in rounds: each round calls its measurements in order (subject, then
reference: A B A B ...), after one warm-up round that is discarded, at least ``repeat`` rounds
and on until the row has used ``budget`` seconds. A machine that drifts over seconds then moves
both sides of a pair alike, and the ratio of each pair is what the row reports: the median of
the pairs' ratios, with their min-max range and the number of pairs.

As :mod:`timeit` does, the garbage collector is off inside each measurement: a collection
triggered by garbage the previous measurement (or the row's set-up) left lands in no one's time,
only between measurements. Without this, whole runs, which allocate, moved by up to 30 % from
pair to pair.

A target ("<= 1.05", ">= 0.9") is met only when the median meets it; the range *straddles* it
when its two ends fall on opposite sides of the bound (the runs disagree about the target).
"""

from __future__ import annotations

import dataclasses
import operator
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from deformbench import collector

__all__ = ["Effort", "Spread", "meets", "rounds", "spread", "straddles"]

_OPS = {"<=": operator.le, ">=": operator.ge}


@dataclass(frozen=True)
class Effort:
    """How hard a row is measured: at least ``repeat`` rounds, on for ``budget`` seconds;
    ``quick`` also shortens each measurement (the CI shape check)."""

    repeat: int = 5
    budget: float = 0.0
    quick: bool = False

    def at_least(self, repeat: int) -> Effort:
        """This effort with at least ``repeat`` rounds (unless quick: the CI shape check)."""
        return self if self.quick or self.repeat >= repeat else dataclasses.replace(self, repeat=repeat)


@dataclass(frozen=True)
class Spread:
    """The median of some samples, their least and greatest, and how many there were."""

    median: float
    low: float
    high: float
    n: int


def rounds(measures: Sequence[Callable[[], float | tuple[float, ...]]], effort: Effort, *, warmup: int = 1,
           clock: Callable[[], float] = time.perf_counter) -> list[tuple[float, ...]]:
    """Call every function of ``measures`` in turn, round after round: ``warmup`` rounds
    discarded, then at least ``effort.repeat`` rounds and more until ``effort.budget`` seconds
    have passed since the first measured one. Returns one tuple per measured round: what the
    functions returned (a float, or a tuple of floats for a measure of several parts), in order."""
    for _ in range(warmup):
        for measure in measures:
            _without_gc(measure)
    out, start = [], clock()
    while len(out) < effort.repeat or clock() - start < effort.budget:
        out.append(tuple(float(x) for measure in measures for x in np.atleast_1d(_without_gc(measure))))
    return out


def _without_gc(measure: Callable[[], float | tuple[float, ...]]):
    """``measure()`` with the garbage collector off while it runs (and back as it was after)."""
    with collector.paused():
        return measure()


def spread(samples: Sequence[float]) -> Spread:
    """Median, min, max and count of ``samples`` (a non-empty sequence of floats)."""
    x = np.asarray(samples, dtype=float)
    return Spread(float(np.median(x)), float(x.min()), float(x.max()), len(x))


def _target(target: str) -> tuple[Callable[[float, float], bool], float]:
    op, bound = target.split()
    return _OPS[op], float(bound)


def meets(value: float, target: str) -> bool:
    """Whether ``value`` meets ``target``, "<= B" or ">= B"."""
    op, bound = _target(target)
    return bool(op(value, bound))


def straddles(s: Spread, target: str) -> bool:
    """Whether the range of ``s`` has ends on both sides of ``target``'s bound (one end meets
    it, the other does not)."""
    return meets(s.low, target) != meets(s.high, target)
