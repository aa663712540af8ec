"""A standard environment for any controller: ``deformbench.env.make(experiment)``.

One experiment (a YAML path or a shipped name, as ``deformbench run`` takes) becomes a
``dm_env.Environment`` (:class:`Environment`): ``reset()`` and ``step(action)`` return
``TimeStep``s, one step per controller period; the action is the team's (N, d) velocity
command (or a dict adding the gripper turn rates); observations, reward, episode ends, what
an action may be (:class:`~deformbench.errors.ActionError`), pickling and seeds are documented in
:mod:`deformbench.env.task` and :mod:`deformbench.env.environment`. ::

    from deformbench import env

    e = env.make("paper_fig2_rod")
    policy = e.default_policy()            # the experiment's own law and phases
    timestep = e.reset()
    while not timestep.last():
        timestep = e.step(policy(timestep))

Gymnasium users: ``import deformbench.gym`` registers ``deformbench/<experiment>-v0``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from deformbench.env.build import build_controller, build_noise, build_plant, build_task, environment
from deformbench.env.environment import POSITION_BOUND, Command, Environment
from deformbench.env.policy import ControllerPolicy
from deformbench.env.poses import PoseActions
from deformbench.env.task import OBSERVATIONS, PHYSICS_OBSERVATIONS, Reward, Task

__all__ = ["OBSERVATIONS", "PHYSICS_OBSERVATIONS", "POSITION_BOUND", "Command", "ControllerPolicy", "Environment",
           "PoseActions", "Reward", "Task", "build_controller", "build_noise", "build_plant", "build_task",
           "environment", "make"]


def make(experiment: str, overrides: str | Iterable[str] = (), seed: int | None = None, *,
         observations: Sequence[str] | None = None, reward: bool = True) -> Environment:
    """The environment of an experiment file or shipped experiment name.

    Args:
        experiment: a YAML path, or a shipped experiment's name (``deformbench list``).
        overrides: ``KEY=VALUE`` expressions, as ``deformbench run --set`` takes (a single str
            is one expression).
        seed: replaces the file's seed (a Python or NumPy integer from 0 to 2**32 - 1).
        observations: observation keys to compute (default: all).
        reward: compute the reward (False: 0.0 at every step, for speed).

    Raises :class:`deformbench.errors.ConfigError` for an experiment that cannot be used.
    """
    from deformbench import catalog, config

    cfg = config.load(catalog.resolve(experiment), overrides, seed)
    return environment(cfg, observations=observations, reward=reward)
