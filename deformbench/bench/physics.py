"""Physics-loop overhead: a whole deformbench run against bare ``mujoco.mj_step``.

The run is a shipped experiment with the controller at every physics step, recording at its
configured rate and no video; its wall time per step (what summary.json reports: the loop and
the records derived from it after the loop) is divided by the time per step of ``mj_step``
alone, replaying the same inputs (mocap poses or actuator controls, step by step) on the same
compiled model from the same start state, so both integrate the same trajectory. A ratio of 1
means the testbed costs nothing beyond physics.

The same replay plus the least a Python controller can do at each step (read the gripper
positions, one (2N + 2, 2N) matrix product) is the floor of any per-step controller written in
Python, against which the run's ratio is to be read.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from deformbench import runner
from deformbench.config import Config
from deformbench.loop import Loop

__all__ = ["CASES", "overhead", "replay_step_times"]

#: (label, experiment, --set overrides) of the cases measured.
CASES = (
    ("rod, mocap", "paper_fig2_rod", ()),
    ("rod, position servos", "paper_fig2_rod", ("grippers.actuation=position",)),
    ("ring, mocap", "ring_pentagon", ()),
    ("sheet, mocap", "sheet_square", ()),
)


def replay_step_times(cfg: Config, repeats: int = 3, *, least: bool = True) -> tuple[float, float | None]:
    """Seconds per step replaying the inputs a run of ``cfg`` gives the model: bare ``mj_step``,
    and (with ``least``, else None) ``mj_step`` after the least a Python controller does (read
    the gripper positions, multiply them by a (2N + 2, 2N) matrix; the result is not used, so
    the trajectory is the same replay). Each is the best of ``repeats``.
    """
    from deformbench.physics import MujocoPlant, build  # sets MUJOCO_GL, then loads mujoco

    import mujoco

    plant = MujocoPlant(build(cfg.scene_spec()))
    m, d = plant.model, plant.data
    start = plant.save()
    loop = Loop(plant, runner.build_controller(cfg), control_every=cfg.control_every,
                noise=runner.build_noise(cfg), rng=np.random.default_rng(cfg.seed))
    inputs = []  # (mocap_pos, mocap_quat, ctrl) in force at each step
    for _ in range(cfg.steps):
        loop.update()
        loop.step()  # the plant writes its inputs, then calls mj_step
        inputs.append((d.mocap_pos.copy(), d.mocap_quat.copy(), d.ctrl.copy()))
    matrix = np.ones((2 * plant.N + 2, 2 * plant.N))

    def best(controller: bool) -> float:
        out = float("inf")
        for _ in range(repeats):
            plant.restore(start)
            t0 = time.perf_counter()
            for pos, quat, ctrl in inputs:
                if controller:
                    matrix @ plant.positions().reshape(-1)
                d.mocap_pos[:] = pos
                d.mocap_quat[:] = quat
                d.ctrl[:] = ctrl
                mujoco.mj_step(m, d)
            out = min(out, (time.perf_counter() - t0) / len(inputs))
        return out

    return best(False), best(True) if least else None


def overhead(cfg: Config, repeats: int = 3, *, least: bool = False) -> dict:
    """Per-step wall time of a full run of ``cfg`` and of bare mj_step, and their ratio; with
    ``least``, also mj_step with the least Python controller (:func:`replay_step_times`)."""
    run = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            outcome = runner.run(cfg, Path(tmp) / str(k))
            run = min(run, outcome.summary["wall_time"] / cfg.steps)
    bare, floor = replay_step_times(cfg, repeats, least=least)
    out = {"run_step_us": run * 1e6, "bare_step_us": bare * 1e6, "ratio": run / bare, "steps": cfg.steps}
    if least:
        out |= {"least_step_us": floor * 1e6, "least_ratio": floor / bare}
    return out
