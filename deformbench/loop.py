"""The simulation loop, in named phases: sense -> control -> actuate -> step.

A plant is anything with ``positions()`` ((N, d) robot positions), ``apply(v)`` (velocity
commands, (N, d), held until the next call) and ``step()`` (advance one step of ``dt``): the
kinematic plant of eq. 1 and the MuJoCo testbed both are. The controller runs every
``control_every`` steps of the plant.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from deformbench import blas
from deformbench.noise import Noise

__all__ = ["Diverged", "Loop", "Plant"]


class Plant(Protocol):
    dt: float

    def positions(self) -> np.ndarray: ...

    def apply(self, v: np.ndarray) -> None: ...

    def step(self) -> None: ...


class Diverged(RuntimeError):
    """The simulation went wrong (non-finite state, unstable physics): the run cannot go on.

    Args:
        step, t: the step and time where it was found.
        reason: what went wrong, e.g. "robot positions became non-finite".
    """

    def __init__(self, step: int, t: float, reason: str):
        super().__init__(f"{reason} at step {step} (t = {t:.6g} s)")
        self.step, self.t = step, t


class Loop:
    """Drive a plant with a controller, one plant step at a time.

    Args:
        plant: the :class:`Plant`.
        controller: callable (q, t) -> u, (N, d) arrays (a Controller or Phased).
        control_every: controller period in plant steps (>= 1).
        noise: the perturbations applied between plant and controller.
        rng: the Generator every random draw comes from.

    After :meth:`tick`, ``u`` is the command computed at the step's start and ``v`` the
    velocity the plant executed.
    """

    def __init__(self, plant: Plant, controller, *, control_every: int = 1, noise: Noise | None = None,
                 rng: np.random.Generator):
        if int(control_every) != control_every or control_every < 1:
            raise ValueError(f"control_every must be an integer >= 1, got {control_every!r}")
        self.plant, self.controller = plant, controller
        self.control_every = int(control_every)
        self.noise = noise or Noise()
        self.rng = rng
        self.k = 0
        self.u = self.v = None
        self._asum = blas.routine("dasum")
        self._blocks = blas.blocks(plant.positions().size)

    @property
    def t(self) -> float:
        """Time of the plant's current state, k dt (no accumulated rounding)."""
        return self.k * self.plant.dt

    def sense(self) -> np.ndarray:
        q = self.plant.positions()
        x, asum = q.reshape(-1), self._asum
        total = 0.0  # sum |q_ij| by BLAS: one pass, finite exactly when every q_ij is (< 1e308)
        for i, m in self._blocks:
            total += asum(x, m, i, 1)
        if not math.isfinite(total):
            raise Diverged(self.k, self.t, "robot positions became non-finite")
        return self.noise.measure(q, self.rng)

    def control(self, y: np.ndarray) -> np.ndarray:
        return self.controller(y, self.t)

    def actuate(self, u: np.ndarray) -> np.ndarray:
        v = self.noise.actuate(u, self.rng)
        self.plant.apply(v)
        return v

    def update(self) -> None:
        """Sense, control and actuate if the controller is due at the current step."""
        if self.k % self.control_every == 0:
            self.u = self.control(self.sense())
            self.v = self.actuate(self.u)

    def step(self) -> None:
        self.plant.step()
        self.k += 1
