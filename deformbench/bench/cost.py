"""Re-measure the step-cost model of :mod:`deformbench.config.cost` and print its table.

Each case is a shipped experiment of the object's kind with ``object.vertices`` = V (and a tube
thin enough for that spacing: a quarter of it at most), with or without a floor, its video off.
Its cost is the CPU time of this process per physics step of ``Environment.step`` driven by the
experiment's own policy (what a run's loop does, without the recording), after one controller
period of warm-up, over about ``seconds`` (at least two periods); the best of ``repeats`` (one
when a pass takes over twice ``seconds``). CPU time rather than wall time, so that other work on
the machine does not count (MuJoCo steps on one thread: on an idle machine the two agree); its
pressure on the caches still does. Each row (kind, floor) is then fitted by ``us = a + b V^p``
(:func:`fit`).

Run ``python -m deformbench.bench.cost`` (``--quick``: fewer, smaller sizes) and paste the
printed ``MEASURED`` and ``FIT`` into deformbench/config/cost.py with the machine it ran on.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import numpy as np

from deformbench import catalog, config

__all__ = ["EXPERIMENTS", "SIZES", "fit", "measure", "table"]

#: The shipped experiment each kind is measured on.
EXPERIMENTS = {"rod": "paper_fig2_rod", "ring": "ring_pentagon", "sheet": "sheet_square",
               "cloth": "cloth_lift", "cable": "cable_arc"}
#: Vertex counts (rod, ring, cable) or vertices per side (sheet, cloth) measured, full and quick.
SIZES = {"rod": (10, 40, 100, 200, 400), "ring": (10, 40, 100, 200, 400), "cable": (10, 40, 100, 200, 400),
         "sheet": (5, 11, 21, 31, 41, 61), "cloth": (5, 11, 21, 31, 41, 61)}
QUICK = {"rod": (10, 40, 100), "ring": (10, 40, 100), "cable": (10, 40, 100), "sheet": (5, 11, 21),
         "cloth": (5, 11, 21)}
#: Rows of the table: (kind, floor). The cloth and the cable always have one (3D objects).
ROWS = (("rod", False), ("rod", True), ("ring", False), ("ring", True), ("sheet", False), ("sheet", True),
        ("cloth", True), ("cable", True))


def case(kind: str, vertices: int, floor: bool) -> config.Config:
    """The experiment of ``kind`` at ``vertices`` (per side for sheet and cloth), floor or not."""
    path = catalog.resolve(EXPERIMENTS[kind])
    base = config.load(path)
    o = base.object
    spacing = o.length / vertices if kind == "ring" else o.length / (vertices - 1)
    sets = [f"object.vertices={vertices}", f"object.radius={min(o.radius, spacing / 4)!r}",
            "render.enabled=false", "budget_hours=10000"]  # a few steps are measured, not the run
    if kind in ("rod", "ring", "sheet"):
        sets.append("floor={}" if floor else "floor=null")
    return config.load(path, sets)


def measure(cfg: config.Config, seconds: float = 1.0, repeats: int = 2) -> float:
    """CPU seconds per physics step of ``cfg``'s environment under its own policy (module doc)."""
    from deformbench.env import environment

    env = environment(cfg, observations=("q", "t"), reward=False)
    policy = env.default_policy()
    best = float("inf")
    for _ in range(repeats):
        policy.reset()
        timestep = env.step(policy(env.reset()))  # warm-up: the first period
        t0, k0 = time.process_time(), env.k
        timestep = env.step(policy(timestep))
        period = time.process_time() - t0
        periods = int(np.clip(seconds / max(period, 1e-9), 1, 200))
        for _ in range(periods):
            if timestep.last():
                break
            timestep = env.step(policy(timestep))
        elapsed = time.process_time() - t0
        best = min(best, elapsed / (env.k - k0))
        if elapsed > 2 * seconds:  # a large model: one pass is enough (and long)
            break
    return best


def fit(sizes, us) -> tuple[float, float, float]:
    """(a, b, p) of ``us = a + b V^p`` (a, b >= 0): least squares in the relative error, each
    size weighted by V / max V (the large models, where the budget bites and which the estimate
    extrapolates to, fit best), p on a grid of 0.01 in [0.5, 4]."""
    v, y = np.asarray(sizes, dtype=float), np.asarray(us, dtype=float)
    w = np.sqrt(v / v.max())
    best = (np.inf, 0.0, 0.0, 1.0)
    for p in np.arange(0.5, 4.0001, 0.01):
        A = np.column_stack([np.ones_like(v), v**p]) / y[:, None] * w[:, None]
        a, b = np.linalg.lstsq(A, w, rcond=None)[0]
        if a < 0:  # the fixed cost cannot be negative: a pure power law
            a, b = 0.0, float(A[:, 1] @ w / (A[:, 1] @ A[:, 1]))
        error = float(np.sum((A @ [a, b] - w) ** 2))
        if error < best[0]:
            best = (error, float(a), float(b), round(float(p), 2))
    return best[1], best[2], best[3]


def table(quick: bool = False, log=print) -> tuple[dict, dict]:
    """(MEASURED, FIT): (kind, floor) -> ((V, us per step), ...) and -> (a, b, p)."""
    measured, fitted = {}, {}
    for kind, floor in ROWS:
        rows = []
        for n in (QUICK if quick else SIZES)[kind]:
            cfg = case(kind, n, floor)
            us = measure(cfg, 0.3 if quick else 1.0, 1 if quick else 2) * 1e6
            rows.append((cfg.object.vertex_count, round(us, 1)))
            log(f"# {kind}, floor {floor}: V = {rows[-1][0]}: {us:.1f} us/step")
        measured[(kind, floor)] = tuple(rows)
        a, b, p = fit(*zip(*rows))
        fitted[(kind, floor)] = (round(a, 1), float(f"{b:.4g}"), p)
    return measured, fitted


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m deformbench.bench.cost", description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer, smaller sizes (a smoke test)")
    args = parser.parse_args(argv)
    measured, fitted = table(args.quick, log=lambda line: print(line, file=sys.stderr))
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, {time.strftime('%Y-%m-%d')}")
    print("MEASURED = {")
    for key, rows in measured.items():
        print(f"    {key!r}: {rows!r},")
    print("}\nFIT = {")
    for key, abp in fitted.items():
        print(f"    {key!r}: {abp!r},")
    print("}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
