"""Kinematic throughput of the standard law (eq. 11) against two references of the same run.

(a) a plain NumPy step as a newcomer would write it from the paper (recompute the centroids,
    c_s, h1, h2 and H c_io every step), and (b) the memory-bandwidth floor: the time to copy as
    many bytes as one step must move (read q and the desired shape's c_io, write q), measured
    with a copy of that size in the same process.

deformbench's step (one ``Environment.step`` under the law as a policy, the one loop's step),
for comparison, reads N-vectors nine times and writes three: the environment's finiteness
check (BLAS asum), the centroid, h of eq. 3 (BLAS zdotc), q_o - q into a new
array, + H c_io in place (BLAS zaxpy) and the Euler update q += dt u in place (BLAS daxpy).
Every BLAS call covers at most ``deformbench.blas.BLOCK`` elements, so it runs on the caller's thread.
"""

from __future__ import annotations

import numpy as np

from deformbench import control
from deformbench.bench.timing import batch
from deformbench.env import ControllerPolicy, Environment, Task
from deformbench.kinematic import KinematicPlant

__all__ = ["SIZES", "loop_step", "measures", "naive_step", "team"]

SIZES = (4, 100, 10_000, 100_000)
DT = 1e-3


def naive_step(q: np.ndarray, c: np.ndarray, k: float, dt: float) -> np.ndarray:
    """One Euler step of eq. 11 written straight from the paper's formulas (eqs. 3, 10)."""
    q_o, c_o = q.mean(axis=0), c.mean(axis=0)
    q_io, c_io = q - q_o, c - c_o
    c_s = np.sum(c_io**2)
    c_perp = np.column_stack([-c_io[:, 1], c_io[:, 0]])
    h1 = np.sum(q_io * c_io) / c_s
    h2 = np.sum(q_io * c_perp) / c_s
    H = np.array([[h1, -h2], [h2, h1]])
    d = c_io @ H.T - q_io
    return q + dt * k * d


def team(n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """(c, q0), (n, 2) each: a regular n-gon of radius 1 as the desired shape, and a start twice
    its size with noise of 0.1 m."""
    a = 2 * np.pi * np.arange(n) / n
    c = np.column_stack([np.cos(a), np.sin(a)])
    return c, c * 2.0 + rng.normal(size=(n, 2)) * 0.1


def loop_step(law, q0: np.ndarray, min_time: float):
    """A measurement (:func:`deformbench.bench.timing.batch`) of one ``Environment.step`` of a
    kinematic plant started at q0, (N, 2), under ``law`` as the policy (the one loop's step)."""
    env = Environment(KinematicPlant(q0, DT), Task(None, reward=None), control_every=1, steps=2**62, seed=0)
    policy = ControllerPolicy(law)
    state = {"timestep": env.reset()}

    def step():
        state["timestep"] = env.step(policy(state["timestep"]))

    return batch(step, min_time=min_time)


def measures(n: int, *, min_time: float = 0.2) -> dict:
    """Seconds-per-step measurements (:func:`deformbench.bench.timing.batch`) for N = n:
    ``ours`` (deformbench's loop), ``plain`` (:func:`naive_step`) and ``floor`` (a copy of the
    bytes one step moves, scaled to them)."""
    rng = np.random.default_rng(0)
    c, q0 = team(n, rng)
    state = {"q": q0.copy()}

    def plain():
        state["q"] = naive_step(state["q"], c, 1.0, DT)

    nbytes = 3 * q0.nbytes  # read q and c_io, write q
    src, dst = np.ones(nbytes // 16 * 2), np.empty(nbytes // 16 * 2)  # copy moves 2 x its size
    copy = batch(lambda: np.copyto(dst, src), min_time=min_time)
    scale = nbytes / (2 * src.nbytes)
    return {"ours": loop_step(control.Standard(c), q0, min_time), "plain": batch(plain, min_time=min_time),
            "floor": lambda: copy() * scale}
