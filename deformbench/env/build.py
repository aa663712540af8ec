"""An experiment's config turned into the parts of its environment: plant, task, policy, noise,
safety filter. What depends on the simulator (the plant, its initial draw, the gripper
orientation law) comes from its :class:`~deformbench.sim.Simulator` entry."""

from __future__ import annotations

from deformbench import sim
from deformbench.config import Config
from deformbench.control import Phased
from deformbench.control.force import ForceFeedback
from deformbench.env.environment import Environment
from deformbench.env.policy import ControllerPolicy
from deformbench.env.task import Reward, Task
from deformbench.noise import Noise

__all__ = ["build_controller", "build_noise", "build_plant", "build_policy", "build_safety", "build_task",
           "environment"]


def build_controller(config: Config) -> Phased:
    """The phases of the config as one :class:`~deformbench.control.Phased` controller, not
    called yet (:meth:`~deformbench.config.Config.controller_for_run`: the first run takes the
    one the config's validation built)."""
    return config.controller_for_run()


def build_noise(config: Config) -> Noise:
    """The :class:`~deformbench.noise.Noise` of the config."""
    n, bias = config.noise, config.noise.bias
    return Noise(
        measurement_std=n.measurement_std,
        actuation_std=n.actuation_std,
        bias_robot=None if bias is None else bias.robot,
        bias_velocity=None if bias is None else tuple(bias.velocity),
    )


def build_plant(config: Config) -> sim.Plant:
    """The plant of the config's simulator (:attr:`deformbench.sim.Simulator.plant`)."""
    return sim.get(config.simulator).plant(config)


def build_task(config: Config, reward: bool = True) -> Task:
    """The config's :class:`~deformbench.env.task.Task` (without a reward if not ``reward``):
    its simulator's initial draw and gripper orientation law, unless the policy turns them."""
    simulator = sim.get(config.simulator)
    by_policy = simulator.turn_by_policy(config)
    r = config.reward
    return Task(config.team.shape.geometry, initial=simulator.initial(config),
                orientation=None if by_policy else simulator.orientation(config), turn_by_policy=by_policy,
                reward=Reward(r.gamma, r.strain, r.force, r.diverged) if reward else None)


def build_policy(config: Config):
    """The experiment's own policy: its phases of laws, with force feedback on the team's scale
    when the config asks for it, and the gripper turn rates when the policy sets them."""
    controller = build_controller(config)
    feedback = config.force_feedback
    if feedback is not None:
        return ForceFeedback(controller, limit=feedback.limit, gain=feedback.gain, recover=feedback.recover,
                             compliance=feedback.compliance, period=config.control_dt)
    simulator = sim.get(config.simulator)
    return ControllerPolicy(controller, simulator.orientation(config) if simulator.turn_by_policy(config) else None)


def build_safety(config: Config):
    """The config's safety filter on every command: the velocity one
    (:class:`~deformbench.control.safety.SafetyFilter`), or the braking-distance barriers
    (:class:`~deformbench.control.barrier.BarrierFilter`) under a law that outputs accelerations;
    None without a safety section (its conic solver is imported only then)."""
    safety = config.safety
    if safety is None:
        return None
    if config.law_output == "acceleration":
        from deformbench.control.barrier import BarrierFilter

        return BarrierFilter(config.N, period=config.control_dt, max_accel=config.team.dynamics.max_accel,
                             min_distance=safety.min_distance, max_distance=config.max_distances(),
                             world=config.world_geometry, clearance=config.safety_clearance,
                             gain=safety.value("barrier_gain"), stretch_gain=safety.value("stretch_gain"),
                             virtual_agents=safety.value("virtual_agents"))
    from deformbench.control.safety import SafetyFilter

    return SafetyFilter(config.N, config.dim, period=config.control_dt, min_distance=safety.min_distance,
                        max_distance=config.max_distances(), rate=safety.value("rate"), world=config.world_geometry,
                        clearance=config.safety_clearance, virtual_agents=safety.value("virtual_agents"),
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
