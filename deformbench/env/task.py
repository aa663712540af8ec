"""The task: what the team is asked to do, separate from the plant that simulates it.

Following dm_control's split (physics / task / environment), a :class:`Task` holds everything
of an experiment that is not physics: the desired shape c, how an episode starts, what the
policy observes, the reward, and the gripper orientation law (eq. 31), which is a replaceable
part of the task rather than of the plant.

Observations (N robots in d = 2 or 3 dimensions, V object vertices, E object edges; float64):

============  ========  ================================================================
key           shape     meaning
============  ========  ================================================================
q             (N, d)    measured robot positions (with the experiment's measurement noise), m
t             ()        time, s
c             (N, d)    the desired shape
gamma         ()        deformation of the measured positions (eq. 4), m^2
s_d           ()        destination size s_h sqrt(c_s / N) (eq. 7), m
alpha_h       ()        angle of H (eq. 6), rad (2D teams)
rotation      (3,)      rotation vector of R_h, axis times angle, rad (3D teams, in place of alpha_h)
============  ========  ================================================================

A plant adds its readouts (``plant.observables``: key -> readout, a part of the
:class:`deformbench.sim.Plant` protocol; none for point robots; ``velocity`` (N, d) and, for
unicycles, ``heading`` (N,) for robots with dynamics, docs/dynamics.md); the planar testbed's:

============  ========  ================================================================
theta         (N,)      gripper angles, rad
object        (V, 3)    object vertex positions, m
grasp_force   (N, 2)    force each gripper exerts on the object over the last step, N
grasp_moment  (N,)      moment about z of each gripper on the object, N m
strain        (E,)      edge stretch relative to rest length
============  ========  ================================================================

The reward of a step is taken at its end, from the true state:
r = -(w_gamma gamma + w_strain max_e |strain_e| + w_force max_i |f_i|), weights from the
experiment's ``reward:`` section (default: -gamma alone). The step on which the simulation
diverges ends the episode with the reward ``reward.diverged`` (default -1000), so that ending
an episode that way never pays.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from dm_env import specs

from deformbench.shape import Shape

__all__ = ["OBSERVATIONS", "PHYSICS_OBSERVATIONS", "Reward", "Task"]

#: Observation keys of every simulator.
OBSERVATIONS = ("q", "t", "c", "gamma", "s_d", "alpha_h")
#: Observation keys the planar physics plant adds (a plant lists its own in ``observables``).
PHYSICS_OBSERVATIONS = ("theta", "object", "grasp_force", "grasp_moment", "strain")


@dataclass(frozen=True)
class Reward:
    """Weights of the reward r = -(gamma w_gamma + max|strain| w_strain + max|f| w_force), and
    the reward of the step that diverges (a penalty: ending the episode must not pay)."""

    gamma: float = 1.0
    strain: float = 0.0
    force: float = 0.0
    diverged: float = -1000.0


class Task:
    """The shape-control task of an experiment.

    Args:
        shape: the desired geometry c, a :class:`~deformbench.shape.Shape` of the plant's N
            points; None for a controller without one (observations q and t only, no reward).
        initial: draws the initial positions (N, d) from a Generator at each reset; None starts
            the plant where it was built (the physics plant: where the grippers hold the object).
        orientation: the gripper turn rates, (q (N, d), heading) -> rad/s, called at every step
            with the true positions and the plant's ``heading()`` (planar: angles (N,), turn
            rates (N,)); with a ``reset`` method it is reset from the same at each episode;
            None holds the grippers' orientation (and is the only choice for a plant without
            turning grippers: see :class:`deformbench.sim.Capabilities`). Ignored when
            ``turn_by_policy``.
        turn_by_policy: the action carries the gripper turn rates (physics only).
        reward: the reward weights; None computes no reward (0.0: what the runner uses, to
            spend no time on it).
    """

    def __init__(self, shape: Shape | None, *, initial: Callable[[np.random.Generator], np.ndarray] | None = None,
                 orientation: Callable[[np.ndarray, np.ndarray], Sequence[float]] | None = None,
                 turn_by_policy: bool = False, reward: Reward | None = Reward()):
        self.shape, self.initial = shape, initial
        self.orientation, self.turn_by_policy, self.reward_weights = orientation, turn_by_policy, reward

    # ----------------------------------------------------------------- episode
    def initialize(self, plant, rng: np.random.Generator) -> None:
        """Put the plant at the start of an episode (initial positions drawn from ``rng``)."""
        if self.initial is None:
            plant.reset()
        else:
            plant.reset(self.initial(rng))
        if hasattr(self.orientation, "reset"):
            self.orientation.reset(plant.positions(), plant.heading())

    def turn_rates(self, plant):
        """(N,) gripper turn rates of the orientation law now, or None (angles held)."""
        if self.orientation is None:
            return None
        return self.orientation(plant.positions(), plant.heading())

    # ----------------------------------------------------------------- observation
    def observation_spec(self, plant, keys: Sequence[str]) -> dict[str, specs.Array]:
        """dm_env specs of the observation keys ``keys`` for this plant."""
        N, d = plant.positions().shape
        shapes = {"q": (N, d), "t": (), "c": (N, d), "gamma": (), "s_d": (), "alpha_h": (), "rotation": (3,)}
        shapes |= {key: np.shape(readout()) for key, readout in plant.observables.items()}
        return {k: specs.Array(shapes[k], np.float64, name=k) for k in keys}

    def available(self, plant) -> tuple[str, ...]:
        """Every observation key this plant supports (q and t alone without a shape)."""
        if self.shape is None:
            own = OBSERVATIONS[:2]
        else:
            own = OBSERVATIONS if self.shape.dim == 2 else OBSERVATIONS[:-1] + ("rotation",)
        return own + tuple(plant.observables)

    def observe(self, plant, q: np.ndarray, t: float, keys: Sequence[str]) -> dict[str, np.ndarray]:
        """The observation ``keys`` for measured positions q (N, d) at time t (new arrays)."""
        out: dict[str, np.ndarray] = {}
        fit = None
        for key in keys:
            if key == "q":
                out[key] = q
            elif key == "t":
                out[key] = np.float64(t)
            elif key == "c":
                out[key] = self.shape.c.copy()
            elif key in ("gamma", "s_d", "alpha_h"):
                fit = fit or self.shape.fit(q)
                out[key] = np.float64(getattr(fit, key))
            elif key == "rotation":
                fit = fit or self.shape.fit(q)
                out[key] = fit.rotation.copy()
            else:
                out[key] = plant.observables[key]()
        return out

    # ----------------------------------------------------------------- reward
    def reward(self, plant) -> float:
        """The reward of the plant's current (true) state; 0.0 without reward weights."""
        w = self.reward_weights
        if w is None or self.shape is None:
            return 0.0
        r = w.gamma * self.shape.fit(plant.positions()).gamma if w.gamma else 0.0
        if w.strain:
            r += w.strain * float(np.max(np.abs(plant.strain())))
        if w.force:
            r += w.force * float(np.max(np.linalg.norm(plant.grasp_force(), axis=1)))
        return -r
