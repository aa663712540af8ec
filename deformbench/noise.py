"""Perturbations of the paper's Fig. 3: measurement noise, actuation noise, a velocity bias."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Noise"]


@dataclass(frozen=True)
class Noise:
    """Gaussian sensing and actuation noise and a systematic velocity error on one robot.

    Attributes:
        measurement_std: standard deviation (m) of the Gaussian noise added to every coordinate
            of the positions the controller sees.
        actuation_std: standard deviation (m/s) of the Gaussian noise added to every coordinate
            of every commanded velocity, drawn anew at each control update.
        bias_robot: index of the robot with a systematic velocity error, or None.
        bias_velocity: that error, a (d,) velocity added to the robot's command.

    Every draw comes from the numpy Generator passed in, measurement first, so one seed fixes
    a run.
    """

    measurement_std: float = 0.0
    actuation_std: float = 0.0
    bias_robot: int | None = None
    bias_velocity: tuple[float, ...] | None = None

    def __post_init__(self):
        for name in ("measurement_std", "actuation_std"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a number >= 0, got {v!r}")
        if (self.bias_robot is None) != (self.bias_velocity is None):
            raise ValueError("give both bias_robot and bias_velocity, or neither")
        if self.bias_velocity is not None and not np.all(np.isfinite(self.bias_velocity)):
            raise ValueError(f"bias_velocity must be finite, got {self.bias_velocity!r}")

    def validate(self, n: int, dim: int) -> None:
        """Check the bias against a team of n robots in dim dimensions."""
        if self.bias_robot is None:
            return
        if not (0 <= self.bias_robot < n):
            raise ValueError(f"bias robot must be an index in 0..{n - 1}, got {self.bias_robot}")
        if len(self.bias_velocity) != dim:
            raise ValueError(f"bias velocity must have {dim} components, got {len(self.bias_velocity)}")

    def measure(self, q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """(N, d) positions the controller sees: a new array, or q itself without noise."""
        if self.measurement_std > 0:
            return q + rng.normal(0.0, self.measurement_std, q.shape)
        return q

    def actuate(self, u: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """(N, d) velocities the robots execute for commands u: a new array, or u itself when
        there is neither actuation noise nor bias."""
        if self.actuation_std > 0:
            v = u + rng.normal(0.0, self.actuation_std, u.shape)
        elif self.bias_robot is not None:
            v = u.copy()
        else:
            return u
        if self.bias_robot is not None:
            v[self.bias_robot] += self.bias_velocity
        return v
