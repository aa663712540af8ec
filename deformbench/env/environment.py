"""A dm_env environment of one experiment: any controller drives the team, step by step.

``reset()`` starts an episode and ``step(action)`` runs one controller period (``control_every``
physics steps, which run inside). The experiment's actuation noise and bias perturb the
command before it reaches the plant; the observation's ``q`` carries its measurement noise.

Actions take one path, whatever their form (:meth:`Environment.command` shows its result):

1. **Form.** The (N, d) velocity command, m/s (the (N, d) acceleration, m/s^2, when the plant
   takes accelerations, ``plant.input == "acceleration"``: a double-integrator team under a law
   that outputs them; the plant clips it to max_accel itself); a dict ``{"velocity": (N, d),
   "turn_rate": (N,) or (N, 3)}`` (rad/s) when the experiment hands the gripper orientation to
   the policy; or a :class:`Command`, taken apart into those same parts (its ``safety`` is
   never read).
2. **Validation.** Each part must have its shape and a real numeric dtype: any float or
   integer dtype (converted to float64); bool, complex, object and text are refused.
   Otherwise :class:`~deformbench.errors.ActionError` names the spec it expects (shapes, keys,
   dtype, the speed limit) and nothing runs: a malformed action is the caller's mistake.
3. **Finiteness.** A well-formed action holding NaN or inf (a law that overflowed) is a failed
   control, not a malformed call: the step ends the episode as diverged ("the action held
   non-finite velocities", or turn rates) without running the plant, as any divergence does.
4. **Saturation.** A robot faster than its ``max_speed`` (one limit for every robot, or one per
   robot) is slowed to it, its direction kept.
5. **Safety.** The safety filter (if any) turns the velocities into safe ones, fed the
   environment's private copy of the measured positions (accelerations: the braking-distance
   barriers, fed the plant's velocities and the time too); ``Command.safety`` is what it did.

The :class:`Command` that :meth:`Environment.command` returns holds read-only arrays, and
:meth:`Environment.step` executes that very object as it is (it is what the one loop,
:func:`deformbench.loop.rollout`, steps with); any other Command goes the whole path again.

An episode ends with a LAST step at ``duration`` (discount 1: a time limit, not a terminal
state) or when the simulation diverges (discount 0; :attr:`Environment.diverged` holds the
reason). Divergence is: a non-finite action, non-finite positions, positions whose mean absolute
coordinate passes :data:`POSITION_BOUND`, or MuJoCo's bad-physics warnings.

Observations are new arrays at every step: the environment keeps no reference to them (what
the safety filter reads is its own copy), so a policy may change them in place.

Environments pickle and deep-copy at any point of an episode (the BLAS routines, MuJoCo's
model and data and the filter's solver settings are rebuilt on the way back): a copy steps on
exactly as the original does, bit for bit.

Random draws come from two streams spawned for each episode from the seed: the initial
positions, then the noise. The first episode of seed s therefore matches ``deformbench run``
with seed s bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, NamedTuple

import dm_env
import numpy as np
from dm_env import specs

from deformbench import blas, seeds
from deformbench.control.base import per_robot
from deformbench.env.task import Task
from deformbench.errors import ActionError, Diverged
from deformbench.noise import Noise

if TYPE_CHECKING:  # the filter's solver loads only for experiments with a safety section
    from deformbench.control.barrier import BarrierFilter
    from deformbench.control.safety import Intervention, SafetyFilter

__all__ = ["POSITION_BOUND", "Command", "Environment"]

#: Positions whose mean absolute coordinate passes this many metres have diverged.
POSITION_BOUND = 1.0e6
#: dtype kinds an action may have: floating point, signed and unsigned integers.
_REAL = "fiu"
#: What every part of an action must hold.
_NUMBERS = "real numbers: a float or integer dtype, not bool, complex, object or text"


class Command(NamedTuple):
    """An action as the environment accepted it (:meth:`Environment.command`), or an action
    in this form (its parts are then validated, saturated and filtered like any action's).

    Attributes:
        velocity: (N, d) velocities, m/s, each robot's speed bounded by its max_speed (read-only
            when the environment made it); the accelerations, m/s^2, when the plant takes them.
        turn_rate: gripper turn rates, rad/s ((N,) about z in the plane, (N, 3) angular
            velocities in 3D), when the policy turns them; else None.
        safety: what the environment's safety filter did to the velocities (None: no filter);
            the environment computes it, it never reads it from an action.
    """

    velocity: np.ndarray
    turn_rate: np.ndarray | None = None
    safety: Intervention | None = None


class Environment(dm_env.Environment):
    """A plant, a task and the time they run for, as a ``dm_env.Environment``.

    Args:
        plant: the simulated team, a :class:`deformbench.sim.Plant` (e.g.
            :class:`~deformbench.sim.kinematic.KinematicPlant`, :class:`~deformbench.physics.MujocoPlant`).
        task: the :class:`~deformbench.env.task.Task`.
        control_every: physics steps per environment step (>= 1).
        steps: physics steps of an episode (its duration / dt).
        noise: measurement and actuation perturbations (none by default).
        seed: an integer (Python or NumPy, 0 to 2**32 - 1) or SeedSequence (each episode
            spawns its own streams from it), or a Generator every draw of every episode comes from.
        observations: the observation keys (default: all the plant supports).
        max_speed: speed limit of the action, m/s: one number for every robot, or N (one per
            robot); None: none.
        default_policy: what :meth:`default_policy` returns (the experiment's own law).
        safety: a :class:`~deformbench.control.safety.SafetyFilter` every command passes
            through, fed the measured positions, or for a plant that takes accelerations a
            :class:`~deformbench.control.barrier.BarrierFilter`, fed the plant's velocities and
            the time too (its ``input`` must be the plant's, else ValueError; None: commands go
            as they are).

    A plant whose ``input`` is "acceleration" takes (N, d) accelerations as its action; it
    takes no speed limit nor bias (ValueError): they act on velocities. Its actuation noise
    perturbs the accelerations.

    Attributes:
        diverged: the :class:`~deformbench.errors.Diverged` that ended the episode, or None.
        k: physics steps taken in this episode; ``t`` = k dt.
    """

    def __init__(self, plant, task: Task, *, control_every: int, steps: int, noise: Noise | None = None,
                 seed: int | np.random.SeedSequence | np.random.Generator = 0, observations=None,
                 max_speed: float | Sequence[float] | None = None, default_policy=None,
                 safety: SafetyFilter | BarrierFilter | None = None):
        if int(control_every) != control_every or control_every < 1:
            raise ValueError(f"control_every must be an integer >= 1, got {control_every!r}")
        if int(steps) != steps or steps < 0:
            raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
        self.plant, self.task = plant, task
        self.control_every, self.steps = int(control_every), int(steps)
        self.noise = noise or Noise()
        self.N, self.dim = plant.positions().shape
        #: what an action holds: "velocity" (m/s) or "acceleration" (m/s^2), as the plant takes
        self.input = getattr(plant, "input", "velocity")
        if self.input == "acceleration" and (max_speed is not None or self.noise.bias_robot is not None):
            raise ValueError("this plant takes accelerations: a speed limit and a bias act on velocity commands; "
                             "bound the accelerations with the plant's max_accel")
        if safety is not None and safety.input != self.input:
            raise ValueError(f"this plant takes {self.input} commands and the safety filter filters "
                             f"{safety.input} ones: give a "
                             f"{'BarrierFilter' if self.input == 'acceleration' else 'SafetyFilter'}")
        self.noise.validate(self.N, self.dim)
        # gripper turn rates: about z in the plane, angular velocity vectors (world frame) in 3D
        self._turn_shape = (self.N,) if self.dim == 2 else (self.N, 3)
        # what ActionError says each part must be (formatted here once, not at every step)
        self._velocity_spec = f"(N, d) = {(self.N, self.dim)} " + (
            "velocities, m/s" if self.input == "velocity" else "accelerations, m/s^2")
        self._turn_spec = f"{self._turn_shape} turn rates, rad/s"
        self.max_speed = self._limits(max_speed)
        # a command at the bound up to rounding (the laws saturate there themselves) passes as it is
        self._speed_bound = None if max_speed is None else self.max_speed * (1.0 + 1e-12)
        self._max_speed2 = None if max_speed is None else float(np.min(self._speed_bound))**2
        self.select(observations)
        self._default_policy = default_policy
        self.safety = safety
        self._measured: np.ndarray | None = None  # with a filter, its input: what the sensors saw last (a copy)
        self._issued: tuple[Command, str | None] | None = None  # command()'s last result, until the next step
        self.seed(seed)
        self.k = 0
        self.diverged: Diverged | None = None
        self._rng: np.random.Generator | None = None
        self._asum, self._dot = blas.routine("dasum"), blas.routine("ddot")
        self._blocks = blas.blocks(self.N * self.dim)
        self._one_block = len(self._blocks) == 1  # then one BLAS call takes the whole vector
        self._bound = POSITION_BOUND * self.N * self.dim
        self._needs_reset = True

    # ----------------------------------------------------------------- pickling
    def __getstate__(self) -> dict:
        """Everything but the BLAS routines (rebuilt by ``__setstate__``) and command()'s last
        Command (a copy is another object: it takes the whole action path)."""
        state = self.__dict__.copy()
        del state["_asum"], state["_dot"]
        state["_issued"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._asum, self._dot = blas.routine("dasum"), blas.routine("ddot")

    # ----------------------------------------------------------------- episode
    def seed(self, seed: int | np.random.SeedSequence | np.random.Generator) -> None:
        """Seed the next episodes (an integer or SeedSequence spawns two streams per episode).
        ConfigError for an integer outside [0, 2**32 - 1] or anything else."""
        if isinstance(seed, np.random.Generator):
            self._seeds, self._generator = None, seed
        else:
            self._seeds = (seed if isinstance(seed, np.random.SeedSequence)
                           else np.random.SeedSequence(seeds.check(seed)))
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
        self.k, self.diverged, self._needs_reset, self._issued = 0, None, False, None
        return dm_env.restart(self._observe(self._sense()))

    def step(self, action) -> dm_env.TimeStep:
        """Run one controller period under ``action``; a LAST step ends the episode (reset next).
        ActionError (nothing runs) for an action that does not fit :meth:`action_spec`; a
        non-finite one ends the episode as diverged."""
        if self._needs_reset:
            return self.reset()
        command, problem = self._accept(action)
        self._issued = None
        if problem is not None:
            return self._diverge(Diverged(self.k, self.t, problem))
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
            return self._diverge(exc)
        observation = self._observe(q)
        reward = self.task.reward(self.plant)
        if self.k >= self.steps:
            self._needs_reset = True
            return dm_env.truncation(reward, observation)
        return dm_env.transition(reward, observation)

    def _diverge(self, exc: Diverged) -> dm_env.TimeStep:
        """End the episode on ``exc``: a LAST step of discount 0, the divergence penalty and a
        NaN observation."""
        self.diverged, self._needs_reset = exc, True
        penalty = 0.0 if self.task.reward_weights is None else self.task.reward_weights.diverged
        return dm_env.termination(penalty, self._observe(q=None))

    def command(self, action) -> Command:
        """The :class:`Command` that :meth:`step` would execute for ``action`` (an array, a dict
        or a Command: see the module's docstring): new read-only velocities (N, d), saturated
        at ``max_speed`` and passed through the safety filter (if any, with what it did), and
        the turn rates or None. ActionError if the action does not fit :meth:`action_spec`.
        A non-finite action is returned as it is (unsaturated; :meth:`step` ends the episode
        on it). Speeds above max_speed by less than 1e-12 of it (the rounding of a law that
        saturates at the bound itself) are left as they are."""
        self._issued = self._accept(action)
        return self._issued[0]

    def _accept(self, action) -> tuple[Command, str | None]:
        """(the Command of ``action``, why it cannot run: the reason of a divergence, or None)."""
        if self._issued is not None and action is self._issued[0]:
            return self._issued  # this environment's own, for this state, read-only
        v, omega = self._parts(action)
        power = self._square_sum(v.reshape(-1))  # sum |v_i|^2: finite unless v is not (or overflows it)
        if not (math.isfinite(power) or np.isfinite(v).all()):
            problem = "the action held non-finite velocities"
        elif omega is not None and not np.isfinite(omega).all():
            problem = "the action held non-finite turn rates"
        else:
            problem, v = None, self._saturate(v, power)
        safety = None
        if self.safety is not None:  # (a non-finite command comes back as the stop, status fallback)
            v, safety = self._filter(v), self.safety.last
        for part in (v, omega):
            if part is not None:
                part.setflags(write=False)
        return Command(v, omega, safety), problem

    def _filter(self, v: np.ndarray) -> np.ndarray:
        """The safety filter's command for ``v``, (N, d), at the measured positions and the time
        (moving obstacles), and for accelerations the plant's velocities."""
        if self.input == "acceleration":
            return self.safety(self._measured, v, velocity=self.plant.velocity.copy(), t=self.t)
        return self.safety(self._measured, v, t=self.t)

    def _parts(self, action) -> tuple[np.ndarray, np.ndarray | None]:
        """The velocities (N, d) and turn rates (or None) of ``action``, validated: new float64
        arrays. ActionError naming the expected spec otherwise."""
        N, d = self.N, self.dim
        if isinstance(action, Command):
            if self.task.turn_by_policy:
                action = {"velocity": action.velocity, "turn_rate": action.turn_rate}
            elif action.turn_rate is not None:
                raise ActionError("this experiment turns the grippers itself (its orientation law, or it holds "
                                  "them): a Command's turn_rate must be None, got "
                                  f"{type(action.turn_rate).__name__}")
            else:
                action = action.velocity
        if not self.task.turn_by_policy:
            return self._numbers(action, "the action", self._velocity_spec, (N, d)), None
        if not isinstance(action, Mapping) or set(action) != {"velocity", "turn_rate"}:
            got = f"keys {sorted(map(str, action))}" if isinstance(action, Mapping) else type(action).__name__
            raise ActionError("this experiment hands the gripper orientation to the policy: the action must be "
                              f'{{"velocity": {(N, d)}, "turn_rate": {self._turn_shape}}} (velocities, m/s; '
                              f"turn rates, rad/s); got {got}. {self._expected()}")
        return (self._numbers(action["velocity"], 'the action\'s "velocity"', self._velocity_spec, (N, d)),
                self._numbers(action["turn_rate"], 'the action\'s "turn_rate"', self._turn_spec, self._turn_shape))

    def _limits(self, max_speed) -> float | np.ndarray | None:
        """The validated speed limit: a float for every robot, a read-only (N,) array of one per
        robot, or None (ValueError unless one or N positive numbers)."""
        if max_speed is None:
            return None
        limit = per_robot(max_speed, self.N, "max_speed")
        if isinstance(limit, float):
            return limit
        limit = limit.reshape(self.N)
        limit.flags.writeable = False
        return limit

    def _expected(self) -> str:
        """What every part of an action must hold, and the speed limit."""
        if self.max_speed is None:
            limit = "speeds are not limited"
        elif isinstance(self.max_speed, float):
            limit = f"a robot faster than max_speed = {self.max_speed:g} m/s is slowed to it"
        else:
            each = ", ".join(f"{v:g}" for v in self.max_speed)
            limit = f"a robot faster than its own max_speed (robots 0..{self.N - 1}: {each} m/s) is slowed to it"
        return f"Expected {_NUMBERS}; {limit}"

    def _numbers(self, value, what: str, spec: str, shape: tuple[int, ...]) -> np.ndarray:
        """``value`` as a new float64 array of ``shape``; ActionError saying that ``what``
        must be ``spec`` and what it got otherwise."""
        try:
            a = np.asarray(value)
        except (TypeError, ValueError):  # ragged nested sequences
            raise ActionError(f"{what} must be {spec}; got a ragged {type(value).__name__}. "
                              f"{self._expected()}") from None
        kind = a.dtype.kind
        if kind not in _REAL:
            got = {"b": "bool values", "c": f"complex numbers ({a.dtype})", "U": "text", "S": "text",
                   "O": f"{type(value).__name__} that is not an array of numbers"}.get(kind, f"dtype {a.dtype}")
        elif a.shape != shape:
            got = f"shape {a.shape}"
        else:
            return a.astype(np.float64)
        raise ActionError(f"{what} must be {spec}; got {got}. {self._expected()}")

    def _saturate(self, v: np.ndarray, power: float) -> np.ndarray:
        """Finite velocities (N, d) with each robot's speed at most its max_speed, directions
        kept (``v`` itself when none is faster), of finite ``v`` whose squares sum to ``power``."""
        if self.max_speed is None:
            return v
        if power > self._max_speed2:  # some robot may be too fast (none is below the lowest limit)
            speed = np.hypot.reduce(v, axis=1)  # no overflow, even at 1e200 m/s
            if (speed > self._speed_bound).any():  # scale the faster ones down, directions kept
                v = v * (self.max_speed / np.maximum(speed, self.max_speed))[:, None]
        return v

    def _square_sum(self, x: np.ndarray) -> float:
        """sum x_i^2 of a flat (N d,) array by BLAS, in one call or block by block (finite
        exactly when every x_i is, unless it overflows: past 1e154)."""
        if self._one_block:
            return self._dot(x, x)
        return sum(self._dot(x, x, m, i, 1, i, 1) for i, m in self._blocks)

    def _abs_sum(self, x: np.ndarray) -> float:
        """sum |x_i| of a flat (N d,) array by BLAS, in one call or block by block (finite
        exactly when every x_i is, unless it overflows)."""
        if self._one_block:
            return self._asum(x)
        total, asum = 0.0, self._asum
        for i, m in self._blocks:
            total += asum(x, m, i, 1)
        return total

    # ----------------------------------------------------------------- sensing
    def _sense(self) -> np.ndarray:
        """The true positions (N, d), checked: Diverged if non-finite or out of bounds."""
        q = self.plant.positions()
        total = self._abs_sum(q.reshape(-1))  # (bounded positions cannot overflow it)
        if not math.isfinite(total):
            raise Diverged(self.k, self.t, "robot positions became non-finite")
        if total > self._bound:
            raise Diverged(self.k, self.t, f"robot positions left the bound: mean |coordinate| "
                                           f"{total / q.size:.3g} m > {POSITION_BOUND:g} m")
        return q

    def _observe(self, q: np.ndarray | None) -> dict[str, np.ndarray]:
        """The observation of true positions q (N, d), measured with the noise, in new arrays;
        without q (after a divergence) NaN in every key."""
        if q is None:
            out = {k: np.full(s.shape, np.nan) if s.shape else np.float64(np.nan)
                   for k, s in self.observation_spec().items()}
            if "t" in out:
                out["t"] = np.float64(self.t)
            return out
        y = self.noise.measure(q, self._rng)
        measured = q.copy() if y is q else y  # not the plant's array (the kinematic one's is updated in place)
        if self.safety is None:  # no filter reads it: the observation takes it
            return self.task.observe(self.plant, measured, self.t, self.observations)
        self._measured = measured
        return self.task.observe(self.plant, measured.copy(), self.t, self.observations)

    # ----------------------------------------------------------------- specs
    def action_spec(self):
        """(N, d) velocities, m/s, within +-max_speed per coordinate when it is set: one scalar
        bound for every robot, or (N, d) bounds whose row i is robot i's limit (the environment
        also bounds each robot's speed by it); with policy orientation a dict that adds
        ``turn_rate`` ((N,) in the plane, (N, 3) in 3D), rad/s. A plant that takes accelerations:
        (N, d) accelerations, m/s^2, within +-max_accel per coordinate when it is set (the plant
        bounds each robot's norm by it)."""
        N, d = self.N, self.dim
        if self.input == "acceleration":
            bound = self.plant.max_accel
            if bound is None:
                return specs.Array((N, d), np.float64, name="acceleration")
            return specs.BoundedArray((N, d), np.float64, -bound, bound, name="acceleration")
        if self.max_speed is None:
            velocity = specs.Array((N, d), np.float64, name="velocity")
        else:
            bound = self.max_speed if isinstance(self.max_speed, float) else np.repeat(self.max_speed[:, None], d, 1)
            velocity = specs.BoundedArray((N, d), np.float64, -bound, bound, name="velocity")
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
