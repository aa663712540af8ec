"""Physics-loop overhead: a whole deformbench run against bare ``mujoco.mj_step``.

The run is a shipped experiment without video; its wall time per step (what summary.json
reports: the loop and the records derived from it after the loop) is divided by the time per
step of ``mj_step`` alone, replaying the same inputs (mocap poses or actuator controls, step by
step: what :meth:`~deformbench.physics.MujocoPlant.advance` writes into MjData) on the same
compiled model from the same start state, so both integrate the same trajectory. A ratio of 1
means the testbed costs nothing beyond physics.

The same replay plus the least a Python controller can do at each step (read the gripper
positions, one (2N + 2, 2N) matrix product) is the floor of any per-step controller written in
Python, against which the run's ratio is to be read.
"""

from __future__ import annotations

import time

import numpy as np

from deformbench import runner
from deformbench.config import Config
from deformbench.env import environment

__all__ = ["CASES", "SHIPPED_RATES", "overhead", "replay_step_times"]

#: (label, experiment, --set overrides) of the cases measured.
CASES = (
    ("rod, mocap", "paper_fig2_rod", ()),
    ("rod, position servos", "paper_fig2_rod", ("grippers.actuation=position",)),
    ("ring, mocap", "ring_pentagon", ()),
    ("sheet, mocap", "sheet_square", ()),
)
#: The cases measured at the experiments' own controller and physics rates.
SHIPPED_RATES = (
    ("rod, mocap", "paper_fig2_rod", ()),
    ("rod, position servos", "paper_fig2_rod", ("grippers.actuation=position",)),
    ("ring, mocap", "ring_pentagon", ()),
)


def replay_step_times(cfg: Config, repeats: int = 3, *, least: bool = True) -> tuple[float, float | None]:
    """Seconds per step replaying the inputs a run of ``cfg`` gives the model: bare ``mj_step``,
    and (with ``least``, else None) ``mj_step`` after the least a Python controller does (read
    the gripper positions, multiply them by a (2N + 2, 2N) matrix; the result is not used, so
    the trajectory is the same replay). Each is the best of ``repeats``.
    """
    import mujoco

    env = environment(cfg, observations=("q", "t"), reward=False)
    plant, policy = env.plant, env.default_policy()
    m, d = plant.model, plant.data
    periods = []  # per controller period: its steps, the controls, what advance() wrote each step
    schedule = plant.schedule

    def spy(n):
        writes = schedule(n)
        periods.append((n, d.ctrl.copy(), [(target, values.copy()) for target, values in writes]))
        return writes

    policy.reset()
    timestep = env.reset()
    start = plant.save()
    plant.schedule = spy
    while not timestep.last():
        timestep = env.step(policy(timestep))
    del plant.schedule
    end = d.qpos.copy()
    matrix = np.ones((2 * plant.N + 2, 2 * plant.N))
    steps = sum(n for n, _, _ in periods)

    def best(controller: bool) -> float:
        out = float("inf")
        for _ in range(repeats):
            plant.restore(start)
            t0 = time.perf_counter()
            for n, ctrl, writes in periods:
                d.ctrl[:] = ctrl
                for j in range(n):
                    if controller:
                        matrix @ plant.positions().reshape(-1)
                    for target, values in writes:
                        target[:] = values[j]
                    mujoco.mj_step(m, d)
            out = min(out, (time.perf_counter() - t0) / steps)
            if not np.array_equal(d.qpos, end):
                raise RuntimeError("the replay did not end where the run did: its inputs are not the run's")
        return out

    return best(False), best(True) if least else None


def overhead(cfg: Config, repeats: int = 3, *, least: bool = False) -> dict:
    """Per-step wall time of a full run of ``cfg`` (in memory, :func:`deformbench.runner.execute`)
    and of bare mj_step, and their ratio; with ``least``, also mj_step with the least Python
    controller (:func:`replay_step_times`). Each is the best of ``repeats``, the runs and the
    replays alternating (a virtual machine's speed drifts over seconds)."""
    run = bare = floor = float("inf")
    for _ in range(repeats):
        run = min(run, runner.execute(cfg).summary["wall_time"] / cfg.steps)
        b, f = replay_step_times(cfg, 1, least=least)
        bare, floor = min(bare, b), (None if f is None else min(floor, f))
    out = {"run_step_us": run * 1e6, "bare_step_us": bare * 1e6, "ratio": run / bare, "steps": cfg.steps}
    if least:
        out |= {"least_step_us": floor * 1e6, "least_ratio": floor / bare}
    return out
