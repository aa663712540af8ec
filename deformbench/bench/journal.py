"""The journal's controller and object (issue 22): the decoupled law's cost per kinematic step
against the standard law's, and the MSM sheet's steps/s against the same run without it.

(a) The decoupled full controller U_f (eq. 18, every term on: alpha_h = alpha_0 = alpha_theta =
    alpha_s = 1 with all three targets given, alpha_g = 0 or 10) and the standard law (eq. 11),
    each as the policy of its own :class:`~deformbench.env.Environment` over the same kinematic
    plant from the same start (:func:`deformbench.bench.kinematic.loop_step`): one
    ``Environment.step`` each, the loop's whole step (the finiteness checks, the law, the Euler
    update, the observation).
(b) ``msm_sheet`` (4 robots carrying a 10 x 10 MSM sheet) under its own policy, one
    ``Environment.step`` (the law, the speed limit, the robots' and the sheet's steps), against
    the same experiment with ``object=null``; and both run whole (:func:`deformbench.runner.
    execute`'s wall time: the loop and the records derived after it) recording every step.
"""

from __future__ import annotations

import numpy as np

from deformbench import catalog, config, control, runner
from deformbench.bench.kinematic import loop_step, team
from deformbench.bench.stats import Effort, rounds
from deformbench.bench.timing import batch
from deformbench.env import environment

__all__ = ["LAW_CASES", "MSM_EXPERIMENT", "TARGETS", "decoupled", "laws", "msm_run", "msm_step"]

#: (N, alpha_g) of the decoupled law's rows.
LAW_CASES = ((4, 0.0), (4, 10.0), (10_000, 0.0), (10_000, 10.0))
#: The shipped experiment of the MSM rows.
MSM_EXPERIMENT = "msm_sheet"
#: The decoupled law's targets: a centroid, an angle (rad) and a size (m), all three steered.
TARGETS = {"centroid": (0.1, -0.2), "angle": 0.3, "size": 3.0}


def laws(n: int, alpha_g: float) -> tuple[control.Controller, control.Controller, np.ndarray]:
    """(the decoupled law, the standard law, the start q0 (n, 2)) of a row at N = n: the
    desired shape and start of :func:`deformbench.bench.kinematic.team`."""
    c, q0 = team(n, np.random.default_rng(0))
    return control.make("decoupled", c, alpha_g=alpha_g, **TARGETS), control.Standard(c), q0


def decoupled(n: int, alpha_g: float, effort: Effort) -> list[tuple[float, float]]:
    """(decoupled, standard) seconds per ``Environment.step`` at N = n, one pair per round."""
    law, standard, q0 = laws(n, alpha_g)
    min_time = 0.02 if effort.quick else 0.2
    return rounds([loop_step(law, q0, min_time), loop_step(standard, q0, min_time)], effort)


def _msm(sets=()) -> config.Config:
    return config.load(catalog.resolve(MSM_EXPERIMENT), ["render.enabled=false", *sets])


def _env_step(cfg: config.Config, min_time: float):
    """Seconds per ``Environment.step`` of ``cfg`` under its own policy (as a run's loop, reset
    at the episode's end)."""
    env = environment(cfg, reward=False)
    policy = env.default_policy()
    if getattr(policy, "observations", None) is not None:
        env.select(policy.observations)
    state = {"timestep": env.reset()}

    def step():
        timestep = env.step(policy(state["timestep"]))
        state["timestep"] = env.reset() if timestep.last() else timestep

    return batch(step, min_time=min_time)


def msm_step(effort: Effort) -> list[tuple[float, float]]:
    """(with the sheet, without) kinematic steps/s of ``msm_sheet``'s ``Environment.step``."""
    min_time = 0.02 if effort.quick else 0.2
    with_sheet, without = _env_step(_msm(), min_time), _env_step(_msm(["object=null"]), min_time)
    return [(1 / a, 1 / b) for a, b in rounds([with_sheet, without], effort)]


def msm_run(effort: Effort) -> tuple[list[tuple[float, float]], int]:
    """((with the sheet, without) steps/s of whole runs recording every step, one pair per round),
    and the steps of each run."""
    sets = [f"duration={0.25 if effort.quick else 2.0}", "record.every=null"]
    cfgs = (_msm(sets), _msm([*sets, "object=null"]))

    def rate(cfg):
        return lambda: cfg.steps / runner.execute(cfg).summary["wall_time"]

    return rounds([rate(cfg) for cfg in cfgs], effort), cfgs[0].steps
