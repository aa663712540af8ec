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

__all__ = ["ControllerPolicy"]


class ControllerPolicy:
    """A controller u = controller(q, t) (a law, or phases of laws) as a policy.

    Args:
        controller: callable (q (N, d), t) -> u (N, d), e.g. a
            :class:`~deformbench.control.Controller` or :class:`~deformbench.control.Phased`; one
            whose ``output`` is "acceleration" is called as (q, t, v) with the observed
            ``velocity`` v (N, d) and returns accelerations.
        orientation: an orientation law (:class:`~deformbench.control.orientation.OrientationLaw`)
            for an experiment that hands the gripper orientation to the policy: the action then
            also carries its turn rates, from the observed q and the observation key the law
            names in its ``observes`` attribute (the planar law: theta).
    """

    def __init__(self, controller, orientation=None):
        self.controller, self.orientation = controller, orientation
        self._heading = None if orientation is None else orientation.observes
        self._velocity = getattr(controller, "output", "velocity") == "acceleration"
        own = ("q", "t", "velocity") if self._velocity else ("q", "t")
        self.observations = own if orientation is None else (*own, self._heading)

    def reset(self) -> None:
        if hasattr(self.controller, "reset"):
            self.controller.reset()

    def phase(self, t: float) -> int:
        """Index of the controller's active phase at t (0 for a single law)."""
        return self.controller.index(t) if hasattr(self.controller, "index") else 0

    def __call__(self, timestep: dm_env.TimeStep):
        if timestep.first():  # a new episode: forget the last one (phase-start scales, ...)
            self.reset()
        obs = timestep.observation
        if self._velocity:
            u = self.controller(obs["q"], obs["t"], obs["velocity"])
        else:
            u = self.controller(obs["q"], obs["t"])
        if self.orientation is None:
            return u
        if timestep.first():
            self.orientation.reset(obs["q"], obs[self._heading])  # eq. 31 on a closed chain: its offsets
        return {"velocity": u, "turn_rate": np.asarray(self.orientation(obs["q"], obs[self._heading]))}
