"""Where a physics run's time goes, per controller period: MuJoCo's steps against each Python
part of the loop (the law, the orientation law, the environment's checks, sensing, recording).

    python tools/period_costs.py [EXPERIMENT] [--repeat 3] [--set KEY=VALUE ...]

runs the experiment (default ``actuated_ring``, video off) in memory ``--repeat`` times with a
timer around each part, and prints the last run's microseconds per controller period of each,
and the Python left over (the run's wall time less its ``mj_step`` calls), the part that
``deformbench bench``'s shipped-rates rows set against bare ``mj_step``. The timers cost about a
microsecond a call, so the parts read a little high; their sum is not the whole (the loop and
the records derived after it are the rest). A measurement tool, not a benchmark: the bench's
interleaved rows are the speed claims.
"""

from __future__ import annotations

import argparse
import collections
import functools
import importlib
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


def costs(cfg, repeat: int = 1) -> tuple[float, collections.Counter]:
    """(wall_time, seconds per part and of ``mj_step``) of the last of ``repeat`` runs of
    ``cfg``, the parts timed only while it runs."""
    spent = collections.Counter()
    targets = [(getattr(importlib.import_module(module), cls), method, label) for module, cls, method, label in PARTS]
    targets.append((mujoco, "mj_step", "mj_step"))
    originals = [(owner, method, getattr(owner, method)) for owner, method, _ in targets]
    try:
        for owner, method, label in targets:
            setattr(owner, method, timed(spent, label, getattr(owner, method)))
        for _ in range(repeat):
            spent.clear()
            wall = runner.execute(cfg).summary["wall_time"]
    finally:
        for owner, method, original in originals:
            setattr(owner, method, original)
    return wall, spent


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("experiment", nargs="?", default="actuated_ring")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    cfg = config.load(catalog.resolve(args.experiment), ["render.enabled=false", *args.set])
    wall, spent = costs(cfg, args.repeat)
    periods = cfg.steps // cfg.control_every
    print(f"{args.experiment}: {periods} controller periods of {cfg.control_every} physics steps; "
          "microseconds per period:")
    print(f"  {'whole run (wall_time)':34s} {wall / periods * 1e6:8.1f}")
    for label, seconds in spent.most_common():
        print(f"  {label:34s} {seconds / periods * 1e6:8.1f}")
    python = wall - spent["mj_step"]
    print(f"  {'Python (whole run - mj_step)':34s} {python / periods * 1e6:8.1f}  "
          f"({python / spent['mj_step']:.1%} of mj_step)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
