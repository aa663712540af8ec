"""The braking-distance barrier filter's cost per call (issue 23): N double integrators among
three obstacles (a static circle, a moving circle, a moving box) inside bounds, with the
minimum-distance barrier on every pair and the maximum-distance one on every pair, from a state
inside every barrier and a nominal command the filter must change (status ``active``).

Each row measures :class:`~deformbench.control.barrier.BarrierFilter` called on that state
against Clarabel solving the very program the call builds (the same matrices, built once):
the ratio is the filter's own overhead (the barriers, the sparse rows, the checks) over the
solver's work.
"""

from __future__ import annotations

import clarabel
import numpy as np

from deformbench import world
from deformbench.bench.stats import Effort, rounds
from deformbench.bench.timing import batch
from deformbench.control.barrier import BarrierFilter

__all__ = ["ALPHA", "CASES", "VIRTUAL", "calls", "scene"]

#: Team sizes of the rows; the issue's target (<= 1 ms a call) is for N = 5.
CASES = (4, 5, 10, 50, 100)
#: alpha_i, m/s^2; D_min and D_max, m; the clearance, m (herguedas_square's).
ALPHA, D_MIN, D_MAX, CLEARANCE = 5.0, 1.35, 5.0, 0.25
#: Virtual agents per edge of the row with them, at N = 5 (herguedas_pentagon's, the paper's 15).
VIRTUAL = 3


def scene(n: int, virtual_agents: int = 0) -> tuple[BarrierFilter, np.ndarray, np.ndarray, np.ndarray]:
    """(filter, positions (n, 2), velocities (n, 2), nominal accelerations (n, 2)): the robots on
    a circle 1.5 D_min apart, D_max on every pair (inf beyond the circle's neighbours for n > 5,
    so the state is inside every barrier), moving at 1 m/s towards the obstacles and pushed at
    2 alpha_i, so the program is solved (status active); ``virtual_agents`` on each edge of the
    team polygon."""
    radius = 1.5 * D_MIN / (2.0 * np.sin(np.pi / n))
    a = 2.0 * np.pi * np.arange(n) / n
    q = radius * np.column_stack([np.cos(a), np.sin(a)])
    obstacles = (world.Obstacle(world.Motion.static([radius + 2.0, 0.0]), radius=0.5),
                 world.Obstacle(world.Motion.constant([0.0, radius + 2.0], [0.0, -0.5]), radius=0.4),
                 world.Obstacle(world.Motion.constant([-radius - 2.0, 0.0], [0.5, 0.0]), half=np.array([0.4, 0.3])))
    bounds = world.Bounds(np.full(2, -radius - 6.0), np.full(2, radius + 6.0))
    gap = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    D = np.where(np.minimum(gap, n - gap) <= 1, D_MAX, np.inf) if n > 5 else D_MAX
    f = BarrierFilter(n, period=0.01, max_accel=ALPHA, min_distance=D_MIN, max_distance=D,
                      world=world.World(obstacles, bounds), clearance=CLEARANCE, virtual_agents=virtual_agents)
    v = q / np.linalg.norm(q, axis=1, keepdims=True)
    return f, q, v, 2.0 * ALPHA * v


def calls(n: int, effort: Effort, virtual_agents: int = 0) -> list[tuple[float, float]]:
    """(filter call, Clarabel on its program) seconds at N = n with ``virtual_agents`` on each
    edge, one pair per round."""
    f, q, v, u = scene(n, virtual_agents)
    f(q, u, velocity=v)
    if f.last.status != "active":
        raise RuntimeError(f"the bench scene at N = {n} ended {f.last.status}, not active")
    program = f.program()

    def solve():
        clarabel.DefaultSolver(*program).solve()

    min_time = 0.02 if effort.quick else 0.2
    return rounds([batch(lambda: f(q, u, velocity=v), min_time=min_time), batch(solve, min_time=min_time)], effort)
