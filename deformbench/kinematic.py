"""The paper's point robots: dq_i/dt = u_i (eq. 1), integrated by explicit Euler."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deformbench import blas
from deformbench.loop import rollout
from deformbench.noise import Noise
from deformbench.shape import as_points

__all__ = ["KinematicPlant", "Trajectory", "simulate"]


class KinematicPlant:
    """N point robots integrated with explicit Euler, q <- q + dt v.

    Args:
        q0: (N, d) initial positions.
        dt: the integration step, s (> 0).
    """

    def __init__(self, q0, dt: float):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        self._axpy = blas.routine("daxpy")
        self.q = as_points(q0, "initial positions q0").copy()
        self.dt = float(dt)
        self._q = self.q.reshape(-1)  # a flat view of q, (N d,)
        self._v = np.zeros_like(self._q)  # the held velocities, flat, (N d,)
        self._blocks = blas.blocks(self._q.size)
        self._q0 = self.q.copy()

    def __getstate__(self) -> dict:
        """The positions, step, held velocities and start: not the BLAS routine nor the flat
        view of q (``__setstate__`` rebuilds them; a pickled view would be a copy)."""
        return {"q": self.q, "dt": self.dt, "v": self._v, "q0": self._q0}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["q"], state["dt"])
        self._v, self._q0 = state["v"], state["q0"]

    def reset(self, q0=None) -> None:
        """Back to the initial positions (or to q0, (N, d), which become the initial ones), at rest."""
        if q0 is not None:
            q0 = as_points(q0, "initial positions q0")
            if q0.shape != self.q.shape:
                raise ValueError(f"initial positions must have shape {self.q.shape}, got {q0.shape}")
            self._q0 = q0.copy()
        self.q[:] = self._q0
        self._v = np.zeros_like(self._q)

    def positions(self) -> np.ndarray:
        """The (N, d) positions: the plant's own array, updated in place by :meth:`step`."""
        return self.q

    def apply(self, v: np.ndarray) -> None:
        """Hold the (N, d) velocities v until the next call.

        v is held by reference, not copied (a copy would cost a pass over N d numbers): it must
        not change before the steps that use it. The loop's commands never do: a controller
        returns a new array every call.
        """
        v = np.asarray(v, dtype=np.float64)
        if v.shape != self.q.shape:
            raise ValueError(f"velocities must have shape {self.q.shape}, got {v.shape}")
        self._v = v.reshape(-1)

    def step(self) -> None:
        """q <- q + dt v (eq. 1) in place: one pass of BLAS axpy over q and v."""
        v, q, dt, axpy = self._v, self._q, self.dt, self._axpy
        for i, m in self._blocks:
            axpy(v, q, m, dt, i, 1, i, 1)  # q[i:i+m] += dt v[i:i+m]

    def advance(self, n: int) -> None:
        """n Euler steps under the held velocities."""
        for _ in range(n):
            self.step()


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated run: sample k holds the state at t[k] and the command issued then.

    Attributes:
        t: (T,) times, s.
        q: (T, N, d) robot positions.
        u: (T, N, d) commanded velocities (what the controller output, before actuation noise).
        status: "completed", or "diverged" when the state went non-finite (data kept up to it).
    """

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    status: str = "completed"


def simulate(controller, q0, *, dt: float, duration: float, noise: Noise | None = None,
             seed: int | np.random.Generator = 0, control_every: int = 1,
             record_every: int = 1) -> Trajectory:
    """Run a controller on point robots (eq. 1) and return the :class:`Trajectory`.

    The robots go through the environment (:class:`deformbench.env.Environment`) and the one
    loop (:func:`deformbench.loop.rollout`) every run takes.

    Args:
        controller: callable (q, t) -> u for (N, d) arrays, e.g. ``control.Standard(c)``.
        q0: (N, d) initial positions.
        dt: Euler step, s. ``duration`` is rounded to a whole number of steps.
        noise: measurement/actuation noise and velocity bias (none by default).
        seed: seed of (or a) numpy Generator: every random draw comes from it.
        control_every: controller period in steps; record_every: sampling period in steps
            (a multiple of control_every).
    """
    from deformbench.env import ControllerPolicy, Environment, Task

    plant = KinematicPlant(q0, dt)
    if hasattr(controller, "shape") and (controller.shape.N, controller.shape.dim) != plant.q.shape:
        raise ValueError(f"q0 has shape {plant.q.shape}, the controller expects "
                         f"({controller.shape.N}, {controller.shape.dim})")
    if not (np.isfinite(duration) and duration >= 0):
        raise ValueError(f"duration must be a number of seconds >= 0, got {duration!r}")
    for name, value in (("control_every", control_every), ("record_every", record_every)):
        if int(value) != value or value < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    if record_every % control_every:
        raise ValueError(f"record_every must be a multiple of control_every = {control_every}, "
                         f"got {record_every!r}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    env = Environment(plant, Task(None, reward=None), control_every=control_every,
                      steps=int(round(duration / dt)), noise=noise, seed=rng)
    t, q, u = [], [], []

    def record(timestep, command) -> None:
        if env.k % record_every == 0:
            t.append(env.t)
            q.append(plant.q.copy())
            u.append(command.velocity.copy())

    status, _ = rollout(env, ControllerPolicy(controller), observers=[record])
    shape = (0, *plant.q.shape)
    return Trajectory(
        t=np.array(t),
        q=np.array(q).reshape(-1, *plant.q.shape) if q else np.empty(shape),
        u=np.array(u).reshape(-1, *plant.q.shape) if u else np.empty(shape),
        status=str(status),
    )
