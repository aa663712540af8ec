"""Phases: a sequence of controllers, each active until its end time."""

from __future__ import annotations

import bisect
from collections.abc import Sequence

import numpy as np

from deformbench.control.base import Controller

__all__ = ["Phased", "SecondOrderPhased"]


class Phased:
    """Switch between controllers over time: phase i runs while t < until_i.

    Args:
        phases: (until, controller) pairs with strictly increasing ``until`` times; the last
            phase also covers any time after its ``until``.

    Called like a controller, ``phased(q, t)``; :meth:`index` tells which phase runs at t.
    :attr:`output` is what every phase outputs (they must agree); phases of laws that output
    accelerations are a :class:`SecondOrderPhased`.
    """

    def __init__(self, phases: Sequence[tuple[float, Controller]]):
        if not phases:
            raise ValueError("Phased needs at least one (until, controller) phase")
        self.until = [float(u) for u, _ in phases]
        self._last = len(self.until) - 1  # the last phase's index: it also runs after its until
        self.controllers = [c for _, c in phases]
        if any(b <= a for a, b in zip(self.until, self.until[1:])):
            raise ValueError(f"phase end times must increase strictly, got {self.until}")
        shapes = {(c.shape.N, c.shape.dim) for c in self.controllers}
        if len(shapes) != 1:
            raise ValueError(f"every phase must control the same team, got (N, d) in {sorted(shapes)}")
        self.shape = self.controllers[0].shape
        outputs = {getattr(c, "output", "velocity") for c in self.controllers}
        if len(outputs) != 1:
            raise ValueError(f"every phase must output the same quantity, got {sorted(outputs)}")
        #: what every phase outputs: "velocity" or "acceleration"
        self.output = outputs.pop()

    def index(self, t: float) -> int:
        """The index of the phase active at time t."""
        return min(bisect.bisect_right(self.until, t), self._last)

    def reset(self) -> None:
        for c in self.controllers:
            c.reset()

    def __call__(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        return self.controllers[self.index(t)](q, t)


class SecondOrderPhased(Phased):
    """Phases of laws that output accelerations (:class:`~deformbench.control.SecondOrder`),
    called as they are: ``a = phased(q, t, v)`` with the velocities v, (N, d). (A class of its
    own so that the velocity laws' ``phased(q, t)`` stays as it was: it is on every run's hot
    path.)"""

    def __init__(self, phases: Sequence[tuple[float, Controller]]):
        super().__init__(phases)
        if self.output != "acceleration":
            raise ValueError(f"SecondOrderPhased takes laws that output accelerations, got {self.output} laws: "
                             "use Phased")

    def __call__(self, q: np.ndarray, t: float = 0.0, v: np.ndarray | None = None) -> np.ndarray:
        return self.controllers[self.index(t)](q, t, v)
