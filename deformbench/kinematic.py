"""The paper's point robots, dq_i/dt = u_i (eq. 1), run by a controller: :func:`simulate`.

The plant itself, :class:`KinematicPlant` (explicit Euler), is the kinematic simulator's
(:mod:`deformbench.sim.kinematic`); :func:`simulate` drives it through the environment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deformbench.env import ControllerPolicy, Environment, Task
from deformbench.loop import rollout
from deformbench.noise import Noise
from deformbench.sim.kinematic import KinematicPlant

__all__ = ["KinematicPlant", "Trajectory", "simulate"]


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
