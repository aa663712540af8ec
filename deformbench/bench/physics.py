"""Physics-loop overhead: a whole deformbench run against bare ``mujoco.mj_step``.

The run is a shipped experiment with the controller at every physics step, recording at its
configured rate and no video; its wall time per step (what summary.json reports: the loop and
the records derived from it after the loop) is divided by the time per step of ``mj_step``
alone, replaying the same inputs (mocap poses or actuator controls, step by step) on the same
compiled model from the same start state, so both integrate the same trajectory. A ratio of 1
means the testbed costs nothing beyond physics.

:func:`least_python_step` is the same replay plus the least a Python controller can do at each
step (read the gripper positions, one (2N + 2, 2N) matrix product): the floor of any per-step
controller written in Python, against which the run's ratio is to be read.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from deformbench import runner
from deformbench.config import Config
from deformbench.loop import Loop

__all__ = ["CASES", "bare_step_time", "least_python_step", "overhead"]

#: (label, experiment, --set overrides) of the cases measured.
CASES = (
    ("rod, mocap", "paper_fig2_rod", ()),
    ("rod, position servos", "paper_fig2_rod", ("grippers.actuation=position",)),
    ("ring, mocap", "ring_pentagon", ()),
    ("sheet, mocap", "sheet_square", ()),
)


def bare_step_time(cfg: Config, repeats: int = 3, *, controller=False) -> float:
    """Seconds per ``mj_step`` replaying the inputs a run of ``cfg`` gives the model.

    With ``controller``, each step also reads the gripper positions and multiplies them by a
    (2N + 2, 2N) matrix, as the smallest Python controller would (its result is not used, so
    the trajectory is the same replay).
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
    n = plant.N
    matrix = np.ones((2 * n + 2, 2 * n))
    best = float("inf")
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
        best = min(best, (time.perf_counter() - t0) / len(inputs))
    return best


def least_python_step(cfg: Config, repeats: int = 3) -> dict:
    """Per-step time of the bare replay with and without the least Python controller."""
    bare = bare_step_time(cfg, repeats)
    least = bare_step_time(cfg, repeats, controller=True)
    return {"least_step_us": least * 1e6, "bare_step_us": bare * 1e6, "ratio": least / bare}


def overhead(cfg: Config, repeats: int = 3) -> dict:
    """Per-step wall time of a full run of ``cfg`` and of bare mj_step, and their ratio."""
    best = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            outcome = runner.run(cfg, Path(tmp) / str(k))
            best = min(best, outcome.summary["wall_time"] / cfg.steps)
    bare = bare_step_time(cfg, repeats)
    return {"run_step_us": best * 1e6, "bare_step_us": bare * 1e6, "ratio": best / bare,
            "steps": cfg.steps}
