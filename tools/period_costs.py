"""Where a physics run's time goes, per controller period: MuJoCo's steps against each Python
part of the loop (the law, the orientation law, the environment's checks, sensing, recording).

    python tools/period_costs.py [EXPERIMENT] [--repeat 7] [--set KEY=VALUE ...]

runs the experiment (default ``actuated_ring``, video off) in memory ``--repeat`` times with a
timer around each part, and prints the median and range over the runs of each part's
microseconds per controller period, and of the Python left over (the run's wall time less its
``mj_step`` calls), the part that ``deformbench bench``'s shipped-rates rows set against bare
``mj_step``. The timers cost about a microsecond a call, so the parts read a little high; their
sum is not the whole (the loop and the records derived after it are the rest). A measurement
tool, not a benchmark: the bench's interleaved rows are the speed claims.
"""

from __future__ import annotations

import argparse
import collections
import functools
import importlib
import statistics
import time

import mujoco

from deformbench import catalog, config, runner

#: (module, class, method, label) of each part timed.
PARTS = (
    ("deformbench.env.environment", "Environment", "step", "environment step (with mj_step)"),
    ("deformbench.env.environment", "Environment", "command", "command checks (safety, limits)"),
    ("deformbench.env.environment", "Environment", "_sense", "sensing"),
    ("deformbench.env.environment", "Environment", "_observe", "observation"),
    ("deformbench.env.task", "Task", "turn_rates", "orientation law"),
    ("deformbench.env.policy", "ControllerPolicy", "__call__", "law (policy)"),
    ("deformbench.runner", "Recording", "__call__", "recording"),
)


def timed(spent: collections.Counter, label: str, fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            spent[label] += time.perf_counter() - t0
    return wrapper


def costs(cfg, repeat: int = 1) -> list[tuple[float, collections.Counter]]:
    """(wall_time, seconds per part and of ``mj_step``) of each of ``repeat`` runs of ``cfg``,
    the parts timed only while the runs go."""
    spent = collections.Counter()
    targets = [(getattr(importlib.import_module(module), cls), method, label) for module, cls, method, label in PARTS]
    targets.append((mujoco, "mj_step", "mj_step"))
    originals = [(owner, method, getattr(owner, method)) for owner, method, _ in targets]
    runs = []
    try:
        for owner, method, label in targets:
            setattr(owner, method, timed(spent, label, getattr(owner, method)))
        for _ in range(repeat):
            spent.clear()
            runs.append((runner.execute(cfg).summary["wall_time"], collections.Counter(spent)))
    finally:
        for owner, method, original in originals:
            setattr(owner, method, original)
    return runs


def _spread(values: list[float], periods: int) -> str:
    """Per-run seconds as microseconds per period: their median (min to max)."""
    us = [v / periods * 1e6 for v in values]
    return f"{statistics.median(us):8.1f} ({min(us):.1f} to {max(us):.1f})"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("experiment", nargs="?", default="actuated_ring")
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    cfg = config.load(catalog.resolve(args.experiment), ["render.enabled=false", *args.set])
    runs = costs(cfg, args.repeat)
    periods = cfg.steps // cfg.control_every
    print(f"{args.experiment}: {periods} controller periods of {cfg.control_every} physics steps; "
          f"microseconds per period, median (min to max) of {len(runs)} runs:")
    print(f"  {'whole run (wall_time)':34s} {_spread([wall for wall, _ in runs], periods)}")
    for label, _ in runs[0][1].most_common():
        print(f"  {label:34s} {_spread([spent[label] for _, spent in runs], periods)}")
    python = [wall - spent["mj_step"] for wall, spent in runs]
    share = statistics.median(p / spent["mj_step"] for p, (_, spent) in zip(python, runs))
    print(f"  {'Python (whole run - mj_step)':34s} {_spread(python, periods)}  (median {share:.1%} of mj_step)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
