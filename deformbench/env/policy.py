"""Policies: what chooses the action of each step, ``action = policy(timestep)``.

Any callable of a ``dm_env.TimeStep`` returning an action of the environment's
:meth:`~deformbench.env.Environment.action_spec` is a policy. Optionally it has ``reset()``
(called before each episode by :func:`deformbench.loop.rollout`), ``phase(t)`` (the index of its
active phase, recorded in timeseries.npz ``phase``; 0 without it) and ``observations`` (the
observation keys it reads, so the environment computes no others).
"""

from __future__ import annotations

import dm_env
import numpy as np

from deformbench.control.orientation import OrientationLaw
from deformbench.env.environment import Command

__all__ = ["ControllerPolicy"]


class ControllerPolicy:
    """A controller u = controller(q, t) (a law, or phases of laws) as a policy.

    Args:
        controller: callable (q (N, 2), t) -> u (N, 2), e.g. a
            :class:`~deformbench.control.Controller` or :class:`~deformbench.control.Phased`.
        orientation: an :class:`~deformbench.control.orientation.OrientationLaw` for an
            experiment that hands the gripper orientation to the policy: the action then also
            carries its turn rates, from the observed q and theta.
        bounded: the controller bounds each robot's speed by the environment's max_speed
            itself (the experiment's laws do), so its commands need no second check: the
            policy returns them as :class:`~deformbench.env.environment.Command`s.
    """

    def __init__(self, controller, orientation: OrientationLaw | None = None, *, bounded: bool = False):
        self.controller, self.orientation, self.bounded = controller, orientation, bounded
        self.observations = ("q", "t") if orientation is None else ("q", "t", "theta")

    def reset(self) -> None:
        if hasattr(self.controller, "reset"):
            self.controller.reset()

    def phase(self, t: float) -> int:
        """Index of the controller's active phase at t (0 for a single law)."""
        return self.controller.index(t) if hasattr(self.controller, "index") else 0

    def __call__(self, timestep: dm_env.TimeStep):
        obs = timestep.observation
        u = self.controller(obs["q"], obs["t"])
        if self.orientation is None:
            return Command(u) if self.bounded else u
        if timestep.first():
            self.orientation.reset(obs["q"], obs["theta"])
        omega = np.asarray(self.orientation(obs["q"], obs["theta"]))
        return Command(u, omega) if self.bounded else {"velocity": u, "turn_rate": omega}
