"""A law that outputs accelerations on double integrators (controller.law: herguedas): the plant
takes them directly, the environment's action spec says so, the default policy reads the
velocities, copies step on bit for bit, and a short run drives gamma and the errors down."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest
import yaml
from dm_env import specs

from deformbench import config, control, dynamics, env, runner
from deformbench.env import ControllerPolicy
from deformbench.errors import ActionError
from deformbench.sim import kinematic
from deformbench.sim.kinematic import DoubleIntegratorPlant

SQUARE = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]
START = [[0.0, 0.5], [-2.0, 1.0], [-1.0, -1.5], [2.0, -1.0]]


def _raw(*, max_accel: float | None = 5.0, duration: float = 0.5, law: str = "herguedas", **phase) -> dict:
    """Four double integrators from an irregular start to a square, dt = 0.01 s."""
    dynamics = {"model": "double_integrator"} | ({} if max_accel is None else {"max_accel": max_accel})
    if law != "herguedas":
        dynamics["velocity_gain"] = 50.0
    return {"name": "acc", "duration": duration, "dt": 0.01, "simulator": "kinematic",
            "team": {"shape": {"points": SQUARE}, "initial": {"points": START}, "dynamics": dynamics},
            "controller": {"law": law},
            "phases": [{"strategy": "herguedas", **phase} if law == "herguedas" else {"strategy": "standard"}],
            "record": {"every": 0.05}}


def test_the_plant_takes_accelerations_under_an_acceleration_law():
    plant = kinematic.plant(config.validate(_raw()))
    assert type(plant) is DoubleIntegratorPlant and plant.input == "acceleration" and plant.gain is None
    assert kinematic.plant(config.validate(_raw(law="deformation"))).input == "velocity"


def test_the_acceleration_is_applied_exactly_and_clipped_to_max_accel():
    plant = DoubleIntegratorPlant(np.zeros((2, 2)), 0.1, None, 5.0, accelerations=True)
    a = np.array([[1.0, -2.0], [3.0, 4.0]])  # |a_1| = 5: at the limit, not over it
    plant.apply(a)
    plant.advance(3)
    assert plant.take_at_limit() is False
    np.testing.assert_allclose(plant.velocity, 0.3 * a, rtol=1e-15)
    np.testing.assert_allclose(plant.q, 0.5 * 0.3**2 * a, rtol=1e-14)
    plant.reset()
    plant.apply(np.array([[0.0, 10.0], [0.0, 0.0]]))
    plant.step()
    assert plant.take_at_limit() is True
    assert plant.velocity.tolist() == [[0.0, 0.5], [0.0, 0.0]]  # 10 m/s^2 clipped to 5, for 0.1 s
    assert plant.take_at_limit() is False


def test_a_velocity_plant_needs_its_tracking_gain():
    with pytest.raises(ValueError, match="a double integrator tracking velocity commands needs the tracking gain k_v"):
        DoubleIntegratorPlant(np.zeros((2, 2)), 0.1, None)


def test_the_action_spec_is_the_acceleration_bounded_by_max_accel():
    bounded = env.environment(config.validate(_raw())).action_spec()
    assert isinstance(bounded, specs.BoundedArray) and bounded.name == "acceleration" and bounded.shape == (4, 2)
    assert np.all(bounded.minimum == -5.0) and np.all(bounded.maximum == 5.0)
    free = env.environment(config.validate(_raw(max_accel=None))).action_spec()
    assert type(free) is specs.Array and free.name == "acceleration" and free.shape == (4, 2)
    velocity = env.environment(config.validate(_raw(law="deformation"))).action_spec()
    assert velocity.name == "velocity"


def test_a_malformed_action_is_refused_as_accelerations():
    e = env.environment(config.validate(_raw()))
    e.reset()
    with pytest.raises(ActionError, match=r"the action must be \(N, d\) = \(4, 2\) accelerations, m/s\^2; got shape"):
        e.step(np.zeros((4, 3)))


def test_a_step_drives_the_robots_by_the_action_acceleration():
    e = env.environment(config.validate(_raw(max_accel=None)))
    first = e.reset().observation
    a = np.array([[1.0, 0.0], [0.0, -1.0], [0.5, 0.5], [-2.0, 0.0]])
    observation = e.step(a).observation
    np.testing.assert_allclose(observation["velocity"], 0.01 * a, rtol=1e-15)
    np.testing.assert_allclose(observation["q"], first["q"] + 0.5 * 0.01**2 * a, rtol=1e-15, atol=1e-18)


def test_the_default_policy_passes_the_observed_velocity():
    e = env.environment(config.validate(_raw(centroid=[1.0, 1.0], size=1.5, angle_deg=30.0)))
    policy = e.default_policy()
    assert policy.observations == ("q", "t", "velocity")
    timestep = e.reset()
    for _ in range(3):
        timestep = e.step(policy(timestep))
    obs = timestep.observation
    law = e.default_policy().controller.controllers[0]
    assert np.array_equal(policy(timestep), law(obs["q"], obs["t"], obs["velocity"]))
    assert ControllerPolicy(control.Standard(SQUARE)).observations == ("q", "t")


def test_an_acceleration_environment_refuses_velocity_options():
    cfg = config.validate(_raw())
    parts = dict(plant=env.build_plant(cfg), task=env.build_task(cfg), control_every=1, steps=10)
    biased = env.build_noise(cfg).__class__(bias_robot=0, bias_velocity=(0.1, 0.0))
    for extra in ({"max_speed": 1.0}, {"noise": biased}):
        with pytest.raises(ValueError, match="this plant takes accelerations: a speed limit and a bias act on "
                                             "velocity commands"):
            env.Environment(**parts, **extra)


def test_actuation_noise_perturbs_the_accelerations():
    raw = _raw()
    raw["noise"] = {"actuation_std": 0.25}
    e = env.environment(config.validate(raw))
    e.reset()
    e.step(np.zeros((4, 2)))  # one step of dt = 0.01 s from rest: v = dt (0 + noise)
    draw = np.random.default_rng(np.random.SeedSequence(0).spawn(2)[1]).normal(0.0, 0.25, (4, 2))
    np.testing.assert_allclose(e.plant.velocity, 0.01 * draw, rtol=1e-12, atol=0)


def test_a_copied_or_pickled_environment_steps_on_bit_for_bit():
    e = env.environment(config.validate(_raw(centroid=[1.0, 1.0], size=1.5, angle_deg=30.0)))
    policy = e.default_policy()
    timestep = e.reset()
    for _ in range(7):
        timestep = e.step(policy(timestep))
    runs = []
    for x in [e, copy.deepcopy(e), pickle.loads(pickle.dumps(e))]:
        ts, states = timestep, []
        p = x.default_policy()
        for _ in range(5):
            ts = x.step(p(ts))
            states.append((x.plant.positions().copy(), x.plant.velocity.copy(), x.plant.take_at_limit()))
        runs.append(states)
    for other in runs[1:]:
        assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
                   for a, b in zip(runs[0], other))


def test_a_run_drives_gamma_and_the_errors_down():
    # k_0 critically damped at the double root -2 (the paper's 0.2, 1 leaves 12 % of e_g after 8 s)
    cfg = config.validate(_raw(duration=8.0, centroid=[1.0, 1.0], size=1.5, angle_deg=30.0, k_0=[4.0, 4.0]))
    result = runner.execute(cfg)
    data, shape = result.data, cfg.team.shape.geometry

    def errors(q: np.ndarray) -> tuple[float, float, float]:
        """|e_g|, |e_s|, |e_theta| of positions q, (4, 2)."""
        fit = shape.fit(q)
        return (float(np.hypot(*(q.mean(axis=0) - 1.0))), abs(fit.s_h - shape.scale_of(1.5)),
                abs(control.wrap(fit.alpha_h - math.radians(30.0))))

    start, end = errors(data["q"][0]), errors(data["q"][-1])
    assert data["gamma"][-1] < 1e-3 * data["gamma"][0]
    # e_g decays at the double root -2; e_s and e_theta at about -0.55 (D = k2s + k2t + k2g = 6)
    assert end[0] < 1e-4 * start[0] and end[1] < 0.02 * start[1] and end[2] < 0.02 * start[2]
    assert np.abs(data["velocity"][-1]).max() < 0.02  # (the size and angle still settling)


def test_the_summary_peak_speed_is_the_robots_and_u_records_the_accelerations():
    result = runner.execute(config.validate(_raw(duration=1.0, centroid=[1.0, 1.0])))
    data = result.data
    assert result.summary["peak_speed"] == float(np.max(np.linalg.norm(data["velocity"], axis=-1)))
    # u is the law's acceleration before the plant clips it to max_accel = 5 m/s^2 (at_limit: it did)
    assert np.max(np.linalg.norm(data["u"], axis=-1)) > 5.0 and data["at_limit"][1:].max() == 1


def test_the_gymnasium_action_space_is_the_bounded_acceleration(tmp_path):
    from deformbench.gym import DeformbenchEnv

    path = tmp_path / "acc.yaml"
    path.write_text(yaml.safe_dump(_raw(duration=0.1)))
    g = DeformbenchEnv(str(path))
    assert g.action_space.shape == (4, 2) and np.all(g.action_space.low == -5.0) and np.all(g.action_space.high == 5.0)
    obs, _ = g.reset()
    a = g.default_policy()(obs)
    obs, *_ = g.step(a)
    assert np.array_equal(obs["velocity"], 0.01 * dynamics.clip_norm(a, 5.0)[0])  # one step of dt = 0.01 s


def test_an_environment_refuses_a_safety_filter_of_the_other_input():
    from deformbench.control.barrier import BarrierFilter
    from deformbench.control.safety import SafetyFilter

    velocity_filter = SafetyFilter(4, 2, period=0.01, min_distance=0.1)
    barriers = BarrierFilter(4, period=0.01, max_accel=5.0, min_distance=0.1)
    for cfg, f, takes, filters, give in ((config.validate(_raw()), velocity_filter, "acceleration", "velocity",
                                          "BarrierFilter"),
                                         (config.validate(_raw(law="deformation")), barriers, "velocity",
                                          "acceleration", "SafetyFilter")):
        with pytest.raises(ValueError, match=f"this plant takes {takes} commands and the safety filter filters "
                                             f"{filters} ones: give a {give}"):
            env.Environment(env.build_plant(cfg), env.build_task(cfg), control_every=1, steps=10, safety=f)
