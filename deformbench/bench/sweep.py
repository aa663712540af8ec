"""Sweep scaling: the same sweep of short physics runs on one worker and on all cores.

Parallel efficiency = T(1 worker) / (workers x T(workers)), with the wall time of the whole
``deformbench sweep`` (:func:`deformbench.sweep.engine.execute`: worker start-up, runs, copying
run folders back, results.csv) on local processes.

The sweeps run in the order 1, W, 1 and T(1) is the mean of its two: a virtual machine's speed
drifts by 10 to 30 % over the minute this takes (shared hosts), and a drift that is linear in
time cancels in that order, where one sweep after the other would count it as (in)efficiency.
(One parallel sweep only: a second in the same process would find its forkserver started.)
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from deformbench import catalog, config
from deformbench.sweep import engine
from deformbench.sweep.backends import LocalBackend

__all__ = ["efficiency"]


def efficiency(workers: int, runs: int, quick: bool) -> dict:
    """Wall times of ``runs`` seeds of the rod experiment on 1 (the mean of the sweeps before and
    after) and on ``workers`` processes, and the parallel efficiency."""
    path = catalog.resolve("rod_transport")
    base = config.read(path)
    seconds = 0.5 if quick else 4.0
    with tempfile.TemporaryDirectory() as tmp:
        raw = config.scale_times(base, seconds / base["duration"])
        raw["render"] = {"enabled": False}
        short = Path(tmp) / "rod_transport.yaml"
        short.write_text(config.dump(raw, "benchmark: the rod, shortened"))
        sweep = engine.plan(short, [("seed", list(range(runs)))], ["noise.measurement_std=0.0001"])

        def wall(n: int, out: str) -> float:
            t0 = time.perf_counter()
            engine.execute(sweep, Path(tmp) / out, lambda todo: LocalBackend(min(n, todo)))
            return time.perf_counter() - t0

        before, parallel, after = wall(1, "before"), wall(workers, "parallel"), wall(1, "after")
    serial = (before + after) / 2
    return {"runs": runs, "wall_serial": serial, "wall_parallel": parallel,
            "efficiency": serial / (workers * parallel)}
