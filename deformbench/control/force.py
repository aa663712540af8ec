"""Force feedback for any team law: an admittance on the team's scale.

The law runs unchanged in a world scaled by sigma about the team's centroid q_o: it sees
x_i = q_o + (q_i - q_o) / sigma and its command C(x, t) moves x; the robots then move by the
chain rule of q_i = q_o + sigma (x_i - q_o),

    u_i = sigma C_i(x, t) + (dsigma/dt / sigma) q_io,                                        (1)

so a law with a target size (S1, Prop. 6, the baselines' held scale) reaches sigma times it, and
a scale-free one (the standard law, S2) grows or shrinks with sigma. sigma follows the measured
grasp forces f_i (the force each gripper exerts on the object) as an admittance with a spring
back to the nominal scale 1:

    dsigma/dt = -g w (F - F_max) / F_max     while F > F_max,
    dsigma/dt =  k (1 - sigma)               else,                                         (2)

with F = max_i |f_i| and w = sum_i f_i . q_io / |q_io| / sum_i |f_i| in [-1, 1] the share of
the grasp forces that pulls outward: the team shrinks when it stretches the object (w > 0),
widens when it compresses it, and holds its scale when the forces have no net pull (a sign of
w instead of w made the distance law chatter: 6.5 N and 166 over-stretched samples on
compare_rod, against 1.15 N and none). sigma is kept in [1/4, 4].

A scale cannot undo a stretch in one direction (the affine law's), so each gripper also yields
to its own force's excess, the destination admittance

    u_i -= c (|f_i| - F_max)_+ f_i / |f_i|                                                 (3)

(f_i is the force the gripper exerts on the object: moving against it relieves it).
"""

from __future__ import annotations

import math

import dm_env
import numpy as np

__all__ = ["ForceFeedback", "SCALE_RANGE"]

#: The range of the adapted scale sigma.
SCALE_RANGE = (0.25, 4.0)


class ForceFeedback:
    """A policy: the controller's command in a world scaled by the force-driven sigma (eq. 1).

    Args:
        controller: callable (q (N, d), t) -> u (N, d): a law or phases of laws.
        limit: F_max, N (> 0): the largest grasp force to allow.
        gain: g of eq. 2, 1/s: how fast sigma yields above the limit.
        recover: k of eq. 2, 1/s: how fast sigma returns to 1 below it.
        period: the control period, s (sigma is integrated over it).
        compliance: c of eq. 3, (m/s)/N: how fast a gripper yields to its own force's excess.

    Attributes:
        scale: sigma now (1 at the start of each episode).
    """

    observations = ("q", "t", "grasp_force")

    def __init__(self, controller, *, limit: float, gain: float, recover: float, period: float,
                 compliance: float = 0.0):
        for name, value in (("limit", limit), ("gain", gain), ("period", period)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        for name, value in (("recover", recover), ("compliance", compliance)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a number >= 0, got {value!r}")
        self.controller, self.limit, self.gain, self.recover, self.period = controller, limit, gain, recover, period
        self.compliance = compliance
        self.scale = 1.0

    def reset(self) -> None:
        self.scale = 1.0
        if hasattr(self.controller, "reset"):
            self.controller.reset()

    def phase(self, t: float) -> int:
        """Index of the controller's active phase at t (0 for a single law)."""
        return self.controller.index(t) if hasattr(self.controller, "index") else 0

    def rate(self, q: np.ndarray, f: np.ndarray) -> float:
        """dsigma/dt of eq. 2 for measured positions q, (N, d), and grasp forces f, (N, d)."""
        F = float(np.max(np.linalg.norm(f, axis=1)))
        if F <= self.limit:
            return self.recover * (1.0 - self.scale)
        q_io = q - q.mean(axis=0)
        outward = q_io / np.maximum(np.linalg.norm(q_io, axis=1, keepdims=True), 1e-12)
        share = float(np.sum(f * outward)) / float(np.sum(np.linalg.norm(f, axis=1)))  # in [-1, 1]
        return -self.gain * share * (F - self.limit) / self.limit

    def __call__(self, timestep: dm_env.TimeStep) -> np.ndarray:
        if timestep.first():
            self.reset()
        obs = timestep.observation
        q, t = obs["q"], obs["t"]
        lo, hi = SCALE_RANGE
        rate = self.rate(q, obs["grasp_force"])
        new = min(hi, max(lo, self.scale + self.period * rate))
        rate, self.scale = (new - self.scale) / self.period, new
        if self.scale == 1.0 and rate == 0.0:  # the nominal world: the law's command as it is
            return self.controller(q, t)
        q_o = q.mean(axis=0)
        q_io = q - q_o
        u = self.scale * self.controller(q_o + q_io / self.scale, t)
        f = obs["grasp_force"]
        F = np.linalg.norm(f, axis=1, keepdims=True)
        over = np.maximum(F - self.limit, 0.0)
        return u + (rate / self.scale) * q_io - self.compliance * over * f / np.maximum(F, 1e-12)  # eq. 3
