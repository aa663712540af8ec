"""A dm_env environment of one experiment: any controller drives the team, step by step.

``reset()`` starts an episode and ``step(action)`` runs one controller period (``control_every``
physics steps, which run inside). The action is the (N, d) velocity command, m/s (a dict
``{"velocity": (N, d), "turn_rate": (N,) or (N, 3)}`` when the experiment hands the gripper orientation
to the policy); a command faster than ``max_speed`` is scaled down to it, keeping its
direction. The experiment's actuation noise and bias perturb it before it reaches the plant;
the observation's ``q`` carries its measurement noise.

An episode ends with a LAST step at ``duration`` (discount 1: a time limit, not a terminal
state) or when the simulation diverges (discount 0; :attr:`Environment.diverged` holds the
reason). Divergence is: non-finite positions, positions whose mean absolute coordinate passes
:data:`POSITION_BOUND`, or MuJoCo's bad-physics warnings.

Random draws come from two streams spawned for each episode from the seed: the initial
positions, then the noise. The first episode of seed s therefore matches ``deformbench run``
with seed s bit for bit.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import dm_env
import numpy as np
from dm_env import specs

from deformbench import blas
from deformbench.env.task import Task
from deformbench.errors import Diverged
from deformbench.noise import Noise

if TYPE_CHECKING:  # the filter's solver loads only for experiments with a safety section
    from deformbench.control.safety import Intervention, SafetyFilter

__all__ = ["POSITION_BOUND", "Command", "Environment"]

#: Positions whose mean absolute coordinate passes this many metres have diverged.
POSITION_BOUND = 1.0e6


class Command(NamedTuple):
    """An action as the environment accepted it (:meth:`Environment.command`).

    Attributes:
        velocity: (N, d) velocities, m/s, each robot's speed bounded by max_speed.
        turn_rate: gripper turn rates, rad/s ((N,) about z in the plane, (N, 3) angular
            velocities in 3D), when the policy turns them; else None.
        safety: what the environment's safety filter did to the velocities (None: no filter).
    """

    velocity: np.ndarray
    turn_rate: np.ndarray | None = None
    safety: Intervention | None = None


class Environment(dm_env.Environment):
    """A plant, a task and the time they run for, as a ``dm_env.Environment``.

    Args:
        plant: the simulated team (:class:`~deformbench.kinematic.KinematicPlant` or
            :class:`~deformbench.physics.MujocoPlant`).
        task: the :class:`~deformbench.env.task.Task`.
        control_every: physics steps per environment step (>= 1).
        steps: physics steps of an episode (its duration / dt).
        noise: measurement and actuation perturbations (none by default).
        seed: an int or SeedSequence (each episode spawns its own streams from it), or a
            Generator every draw of every episode comes from.
        observations: the observation keys (default: all the plant supports).
        max_speed: per-robot speed limit of the action, m/s (None: none).
        default_policy: what :meth:`default_policy` returns (the experiment's own law).
        safety: a :class:`~deformbench.control.safety.SafetyFilter` every command passes
            through, fed the measured positions (None: commands go as they are).

    Attributes:
        diverged: the :class:`~deformbench.errors.Diverged` that ended the episode, or None.
        k: physics steps taken in this episode; ``t`` = k dt.
    """

    def __init__(self, plant, task: Task, *, control_every: int, steps: int, noise: Noise | None = None,
                 seed: int | np.random.SeedSequence | np.random.Generator = 0, observations=None,
                 max_speed: float | None = None, default_policy=None, safety: SafetyFilter | None = None):
        if int(control_every) != control_every or control_every < 1:
            raise ValueError(f"control_every must be an integer >= 1, got {control_every!r}")
        if int(steps) != steps or steps < 0:
            raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
        self.plant, self.task = plant, task
        self.control_every, self.steps = int(control_every), int(steps)
        self.noise = noise or Noise()
        self.N, self.dim = plant.positions().shape
        self.noise.validate(self.N, self.dim)
        # gripper turn rates: about z in the plane, angular velocity vectors (world frame) in 3D
        self._turn_shape = (self.N,) if self.dim == 2 else (self.N, 3)
        self.max_speed = max_speed
        # a command at the bound up to rounding (the laws saturate there themselves) passes as it is
        self._speed_bound = None if max_speed is None else max_speed * (1.0 + 1e-12)
        self._max_speed2 = None if max_speed is None else self._speed_bound**2
        self.select(observations)
        self._default_policy = default_policy
        self.safety = safety
        self._measured: np.ndarray | None = None  # what the sensors saw last: the filter's input
        self.seed(seed)
        self.k = 0
        self.diverged: Diverged | None = None
        self._rng: np.random.Generator | None = None
        self._asum = blas.routine("dasum")
        self._blocks = blas.blocks(self.N * self.dim)
        self._bound = POSITION_BOUND * self.N * self.dim
        self._needs_reset = True

    # ----------------------------------------------------------------- episode
    def seed(self, seed: int | np.random.SeedSequence | np.random.Generator) -> None:
        """Seed the next episodes (an int or SeedSequence spawns two streams per episode)."""
        if isinstance(seed, np.random.Generator):
            self._seeds, self._generator = None, seed
        else:
            self._seeds = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
            self._generator = None

    def select(self, observations=None) -> None:
        """Compute only the observation keys ``observations`` from now on (None: all)."""
        available = self.task.available(self.plant)
        keys = available if observations is None else tuple(observations)
        unknown = [k for k in keys if k not in available]
        if unknown:
            raise ValueError(f"unknown observation {unknown[0]!r}; this plant has: {', '.join(available)}")
        self.observations = keys

    @property
    def t(self) -> float:
        """Time of the current state, k dt, s (no accumulated rounding)."""
        return self.k * self.plant.dt

    @property
    def control_dt(self) -> float:
        """Simulated time of one step, s."""
        return self.control_every * self.plant.dt

    def reset(self) -> dm_env.TimeStep:
        """Start an episode: the initial state and its observation (a FIRST step)."""
        if self._generator is not None:
            init_rng = self._rng = self._generator
        else:
            init_rng, self._rng = (np.random.default_rng(s) for s in self._seeds.spawn(2))
        self.task.initialize(self.plant, init_rng)
        self.k, self.diverged, self._needs_reset = 0, None, False
        return dm_env.restart(self._observe(self._sense()))

    def step(self, action) -> dm_env.TimeStep:
        """Run one controller period under ``action``; a LAST step ends the episode (reset next)."""
        if self._needs_reset:
            return self.reset()
        command = self.command(action)
        v, omega = self.noise.actuate(command.velocity, self._rng), command.turn_rate
        if omega is None and not self.task.turn_by_policy:
            omega = self.task.turn_rates(self.plant)
        if omega is None:
            self.plant.apply(v)
        else:
            self.plant.apply(v, omega)
        n = min(self.control_every, self.steps - self.k)
        try:
            try:
                self.plant.advance(n)
            finally:
                self.k += n
            q = self._sense()
        except Diverged as exc:
            self.diverged, self._needs_reset = exc, True
            penalty = 0.0 if self.task.reward_weights is None else self.task.reward_weights.diverged
            return dm_env.termination(penalty, self._observe(q=None))
        observation = self._observe(q)
        reward = self.task.reward(self.plant)
        if self.k >= self.steps:
            self._needs_reset = True
            return dm_env.truncation(reward, observation)
        return dm_env.transition(reward, observation)

    def command(self, action) -> Command:
        """The :class:`Command` of ``action`` (which :meth:`step` also takes as its action):
        velocities (N, d), saturated at ``max_speed`` and then passed through the safety
        filter (if any, with what it did), and the turn rates or None.
        ValueError if the action does not fit :meth:`action_spec`. A Command is taken as it
        is (it is the environment's own). Speeds above max_speed by less than 1e-12 of it (the
        rounding of a law that saturates at the bound itself) are left as they are."""
        if isinstance(action, Command):
            return action
        N, d = self.N, self.dim
        omega = None
        if self.task.turn_by_policy:
            if not isinstance(action, dict) or set(action) != {"velocity", "turn_rate"}:
                raise ValueError("this experiment hands the gripper orientation to the policy: the action "
                                 f'must be {{"velocity": {(N, d)}, "turn_rate": {self._turn_shape}}}')
            omega = np.asarray(action["turn_rate"], dtype=np.float64)
            if omega.shape != self._turn_shape:
                raise ValueError(f"turn_rate must have shape {self._turn_shape}, got {omega.shape}")
            action = action["velocity"]
        try:
            v = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"the action must be (N, d) = ({N}, {d}) velocities, m/s; got "
                             f"{type(action).__name__} that is not an array of numbers") from None
        if v.shape != (N, d):
            raise ValueError(f"the action must be (N, d) = ({N}, {d}) velocities, m/s; got shape {v.shape}")
        if self.max_speed is not None:
            x = v.reshape(-1)
            if x @ x > self._max_speed2:  # some robot may be too fast (each is when all are slow)
                speed = np.hypot.reduce(v, axis=1)  # no overflow, even at 1e200 m/s
                if speed.max() > self._speed_bound:  # scale the faster ones down, directions kept
                    with np.errstate(invalid="ignore"):  # an infinite speed: NaN, then divergence
                        v = v * (self.max_speed / np.maximum(speed, self.max_speed))[:, None]
        if self.safety is None:
            return Command(v, omega)
        v = self.safety(self._measured, v)
        return Command(v, omega, self.safety.last)

    # ----------------------------------------------------------------- sensing
    def _sense(self) -> np.ndarray:
        """The true positions (N, 2), checked: Diverged if non-finite or out of bounds."""
        q = self.plant.positions()
        x, asum = q.reshape(-1), self._asum
        total = 0.0  # sum |q_ij| by BLAS: one pass, finite exactly when every q_ij is
        for i, m in self._blocks:
            total += asum(x, m, i, 1)
        if not math.isfinite(total):
            raise Diverged(self.k, self.t, "robot positions became non-finite")
        if total > self._bound:
            raise Diverged(self.k, self.t, f"robot positions left the bound: mean |coordinate| "
                                           f"{total / x.size:.3g} m > {POSITION_BOUND:g} m")
        return q

    def _observe(self, q: np.ndarray | None) -> dict[str, np.ndarray]:
        """The observation of measured q; without q (after a divergence) NaN in every key."""
        if q is None:
            out = {k: np.full(s.shape, np.nan) if s.shape else np.float64(np.nan)
                   for k, s in self.observation_spec().items()}
            if "t" in out:
                out["t"] = np.float64(self.t)
            return out
        y = self._measured = self.noise.measure(q, self._rng)
        if y is q:  # the plant's own array (the kinematic plant's): the observation keeps a copy
            y = q.copy()
        return self.task.observe(self.plant, y, self.t, self.observations)

    # ----------------------------------------------------------------- specs
    def action_spec(self):
        """(N, 2) velocities, m/s, within +-max_speed per coordinate when it is set (the
        environment also bounds each robot's speed by it); with policy orientation a dict that
        adds ``turn_rate`` ((N,) in the plane, (N, 3) in 3D), rad/s."""
        N, d = self.N, self.dim
        if self.max_speed is None:
            velocity = specs.Array((N, d), np.float64, name="velocity")
        else:
            velocity = specs.BoundedArray((N, d), np.float64, -self.max_speed, self.max_speed, name="velocity")
        if not self.task.turn_by_policy:
            return velocity
        return {"velocity": velocity, "turn_rate": specs.Array(self._turn_shape, np.float64, name="turn_rate")}

    def observation_spec(self) -> dict[str, specs.Array]:
        """The observation keys (see :mod:`deformbench.env.task`) and their specs."""
        return self.task.observation_spec(self.plant, self.observations)

    def reward_spec(self) -> specs.Array:
        return specs.Array((), np.float64, name="reward")

    def discount_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((), np.float64, 0.0, 1.0, name="discount")

    def default_policy(self):
        """The experiment's own law and phases as a policy (timestep -> action)."""
        if self._default_policy is None:
            raise ValueError("this environment was built without a default policy: build it with "
                             "deformbench.env.make(experiment)")
        return self._default_policy
