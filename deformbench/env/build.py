"""An experiment's config turned into the parts of its environment: plant, task, policy, noise,
safety filter."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deformbench import laws
from deformbench.config import Config
from deformbench.control import Phased
from deformbench.control.orientation import FrameLaw, OrientationLaw
from deformbench.control.force import ForceFeedback
from deformbench.env.environment import Environment
from deformbench.env.policy import ControllerPolicy
from deformbench.env.task import Reward, Task
from deformbench.errors import ConfigError
from deformbench.noise import Noise
from deformbench.shape import distances

__all__ = ["FixedStart", "RandomStart", "build_controller", "build_noise", "build_plant", "build_policy",
           "build_safety", "build_task", "environment"]


def build_controller(config: Config) -> Phased:
    """The phases of the config as one :class:`~deformbench.control.Phased` controller."""
    law = laws.get(config.controller.law)
    shape = config.team.shape.geometry
    gain, max_speed, edges = config.controller.gain, config.team.max_speed, config.controller.edges
    return Phased([(p.until, law.controller(p, shape, gain=gain, max_speed=max_speed, edges=edges))
                   for p in config.phases])


def build_noise(config: Config) -> Noise:
    """The :class:`~deformbench.noise.Noise` of the config."""
    n, bias = config.noise, config.noise.bias
    return Noise(
        measurement_std=n.measurement_std,
        actuation_std=n.actuation_std,
        bias_robot=None if bias is None else bias.robot,
        bias_velocity=None if bias is None else tuple(bias.velocity),
    )


def build_plant(config: Config):
    """The plant of the config's simulator: point robots (eq. 1) or the MuJoCo testbed."""
    if config.simulator == "mujoco":
        from deformbench import physics

        return physics.plant(physics.build(config.scene_spec()))
    from deformbench.kinematic import KinematicPlant

    initial = config.team.initial
    q0 = np.zeros((config.N, config.dim)) if initial.points is None else np.array(initial.points, dtype=float)
    return KinematicPlant(q0, config.dt)


#: Draws of a random start with a minimum distance before the config is refused.
MAX_DRAWS = 10_000


def _initial(config: Config):
    """Draws the initial positions of a kinematic team at each reset (None: the plant's own)."""
    if config.simulator == "mujoco":
        return None
    initial = config.team.initial
    if initial.points is not None:
        return FixedStart(np.array(initial.points, dtype=float))
    random = initial.random
    return RandomStart(random.origin(config.dim), random.spread, (config.N, config.dim), random.min_distance)


@dataclass(frozen=True, eq=False)
class FixedStart:
    """The same initial positions, ``points`` (N, d), at every reset."""

    points: np.ndarray

    def __call__(self, rng: np.random.Generator) -> np.ndarray:
        return self.points


@dataclass(frozen=True, eq=False)
class RandomStart:
    """Initial positions (N, d) drawn uniformly in the square (cube) of side ``spread``, m,
    around ``center`` (d,), redrawn until no two are closer than ``min_distance`` (None: any)."""

    center: np.ndarray
    spread: float
    shape: tuple[int, int]
    min_distance: float | None

    def __call__(self, rng: np.random.Generator) -> np.ndarray:
        half = self.spread / 2.0
        if self.min_distance is None:
            return self.center + rng.uniform(-half, half, size=self.shape)
        pairs = np.triu_indices(self.shape[0], 1)
        for _ in range(MAX_DRAWS):
            q = self.center + rng.uniform(-half, half, size=self.shape)
            if distances(q)[pairs].min() >= self.min_distance:
                return q
        N, dim = self.shape
        raise ConfigError(f"team.initial.random: {MAX_DRAWS} draws of {N} robots in a "
                          f"{self.spread:g} m {'square' if dim == 2 else 'cube'} all put two robots closer "
                          f"than min_distance {self.min_distance:g} m: widen spread or lower min_distance")


def _orientation(config: Config) -> OrientationLaw | FrameLaw | None:
    """The gripper orientation law with the config's k_a: eq. 31 in the plane, the frame law
    in 3D (None: no grippers, or k_a = 0 holds the orientations)."""
    if config.simulator != "mujoco" or config.grippers.orientation_gain == 0:
        return None
    if config.spatial:
        return FrameLaw(config.grippers.orientation_gain, config.team.shape.geometry)
    return OrientationLaw(config.grippers.orientation_gain, closed=config.object.kind != "rod")


def _turned_by_policy(config: Config) -> bool:
    """Whether the experiment hands the gripper orientation to the policy."""
    return config.simulator == "mujoco" and config.grippers.orientation == "policy"


def build_task(config: Config, reward: bool = True) -> Task:
    """The config's :class:`~deformbench.env.task.Task` (without a reward if not ``reward``)."""
    by_policy = _turned_by_policy(config)
    r = config.reward
    return Task(config.team.shape.geometry, initial=_initial(config),
                orientation=None if by_policy else _orientation(config), turn_by_policy=by_policy,
                reward=Reward(r.gamma, r.strain, r.force, r.diverged) if reward else None)


def build_policy(config: Config):
    """The experiment's own policy: its phases of laws, with force feedback on the team's scale
    when the config asks for it, and the gripper turn rates when the policy sets them."""
    controller = build_controller(config)
    feedback = config.force_feedback
    if feedback is not None:
        return ForceFeedback(controller, limit=feedback.limit, gain=feedback.gain, recover=feedback.recover,
                             compliance=feedback.compliance, period=config.control_dt)
    return ControllerPolicy(controller, _orientation(config) if _turned_by_policy(config) else None)


def build_safety(config: Config):
    """The config's :class:`~deformbench.control.safety.SafetyFilter` on every command (None
    without a safety section; its conic solver is imported only then)."""
    safety = config.safety
    if safety is None:
        return None
    from deformbench.control.safety import SafetyFilter

    return SafetyFilter(config.N, config.dim, period=config.control_dt, min_distance=safety.min_distance,
                        max_distance=config.max_distances(), rate=safety.rate,
                        max_speed=safety.max_speed if safety.max_speed is not None else config.team.max_speed)


def environment(config: Config, *, seed=None, observations=None, reward: bool = True) -> Environment:
    """The :class:`~deformbench.env.Environment` of a validated experiment.

    Args:
        seed: replaces the config's seed (an int, SeedSequence or Generator).
        observations: observation keys (default: all the plant has).
        reward: compute the reward (False: 0.0 at every step).
    """
    policy = build_policy(config)
    return Environment(build_plant(config), build_task(config, reward), control_every=config.control_every,
                       steps=config.steps, noise=build_noise(config),
                       seed=config.seed if seed is None else seed, observations=observations,
                       max_speed=config.team.max_speed, default_policy=policy, safety=build_safety(config))
