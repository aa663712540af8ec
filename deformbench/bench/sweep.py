"""Sweep scaling: the same sweep of short physics runs on one worker and on all cores.

Parallel efficiency = T(1 worker) / (workers x T(workers)), with the wall time of the whole
``deformbench sweep`` (:func:`deformbench.sweep.engine.execute`: worker start-up, runs, copying
run folders back, results.csv) on local processes.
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
    """Wall times of ``runs`` seeds of the rod experiment on 1 and on ``workers`` processes."""
    path = catalog.resolve("rod_transport")
    base = config.read(path)
    seconds = 0.5 if quick else 4.0
    with tempfile.TemporaryDirectory() as tmp:
        raw = config.scale_times(base, seconds / base["duration"])
        raw["render"] = {"enabled": False}
        short = Path(tmp) / "rod_transport.yaml"
        short.write_text(config.dump(raw, "benchmark: the rod, shortened"))
        sweep = engine.plan(short, [("seed", list(range(runs)))], ["noise.measurement_std=0.0001"])
        wall = {}
        for n in (1, workers):
            t0 = time.perf_counter()
            engine.execute(sweep, Path(tmp) / f"w{n}", lambda todo, n=n: LocalBackend(min(n, todo)))
            wall[n] = time.perf_counter() - t0
    return {"runs": runs, "wall_serial": wall[1], "wall_parallel": wall[workers],
            "efficiency": wall[1] / (workers * wall[workers])}
