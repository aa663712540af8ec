"""Sweep scaling: the same sweep of short physics runs on one worker and on all cores.

Parallel efficiency = T(1 worker) / (workers x T(workers)), with the wall time of the whole
``deformbench sweep`` (:func:`deformbench.sweep.engine.execute`: worker start-up, runs, copying
run folders back, results.csv) on local processes.

The sweeps alternate 1, W, 1, W, ..., 1 and each parallel sweep's T(1) is the mean of the serial
sweeps just before and after it: a virtual machine's speed drifts by 10 to 30 % over the minute
this takes (shared hosts), and a drift that is linear in time cancels in that order, where one
sweep after the other would count it as (in)efficiency. A warm-up pair comes first, so that
every measured parallel sweep finds the process's forkserver started (the first would pay its
start alone).
"""

from __future__ import annotations

import itertools
import tempfile
import time
from pathlib import Path

from deformbench import catalog, config
from deformbench.bench.stats import Effort, rounds
from deformbench.sweep import engine
from deformbench.sweep.backends import LocalBackend

__all__ = ["efficiency"]


def efficiency(workers: int, runs: int, effort: Effort) -> list[tuple[float, float]]:
    """(parallel wall s, drift-cancelled serial wall s / workers) per measured parallel sweep
    of ``runs`` seeds of the rod experiment on ``workers`` processes: their ratio, serial over
    parallel, is the parallel efficiency."""
    path = catalog.resolve("rod_transport")
    base = config.read(path)
    seconds = 0.5 if effort.quick else 4.0
    with tempfile.TemporaryDirectory() as tmp:
        raw = config.scale_times(base, seconds / base["duration"])
        raw["render"] = {"enabled": False}
        short = Path(tmp) / "rod_transport.yaml"
        short.write_text(config.dump(raw, "benchmark: the rod, shortened"))
        sweep = engine.plan(short, [("seed", list(range(runs)))], ["noise.measurement_std=0.0001"])
        count = itertools.count()

        def wall(n: int) -> float:
            t0 = time.perf_counter()
            engine.execute(sweep, Path(tmp) / f"sweep{next(count)}", lambda todo: LocalBackend(min(n, todo)))
            return time.perf_counter() - t0

        wall(workers)  # warm-up: starts the forkserver
        before = wall(1)
        pairs = rounds([lambda: wall(workers), lambda: wall(1)], effort, warmup=0)
    serial = [before, *(after for _, after in pairs)]
    return [(parallel, (serial[i] + serial[i + 1]) / 2 / workers) for i, (parallel, _) in enumerate(pairs)]
