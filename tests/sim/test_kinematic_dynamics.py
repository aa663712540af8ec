"""Robots with dynamics in the kinematic simulator (team.dynamics): their plants, observations,
copies, records and runs under the paper's laws."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from deformbench import config, dynamics, env, runner
from deformbench.sim import kinematic
from deformbench.sim.kinematic import DoubleIntegratorPlant, KinematicPlant, UnicyclePlant
from tests.support import shortened

START = [[0.0, 0.5], [-1.0, 0.8], [-0.6, -0.9], [1.2, -0.6], [0.5, 1.1]]


def _raw(dynamics: dict | None, *, duration: float = 0.5, phases=None) -> dict:
    """A small pentagon of five robots from an irregular start, dt = 0.01 s, standard law."""
    team = {"shape": {"polygon": {"sides": 5}}, "initial": {"points": START}}
    if dynamics is not None:
        team["dynamics"] = dynamics
    return {"name": "dyn", "duration": duration, "dt": 0.01, "simulator": "kinematic", "team": team,
            "phases": phases or [{"strategy": "standard"}], "record": {"every": 0.05}}


DOUBLE = {"model": "double_integrator", "velocity_gain": 50.0, "max_accel": 4.0}
UNICYCLE = {"model": "unicycle", "offset": 0.05, "max_turn_rate": 3.0, "heading0_deg": [0, 45, 90, 135, 180]}


def test_the_plant_follows_the_model():
    assert type(kinematic.plant(config.validate(_raw(None)))) is KinematicPlant
    assert type(kinematic.plant(config.validate(_raw({"model": "single_integrator"})))) is KinematicPlant
    assert type(kinematic.plant(config.validate(_raw(DOUBLE)))) is DoubleIntegratorPlant
    assert type(kinematic.plant(config.validate(_raw(UNICYCLE)))) is UnicyclePlant


def test_a_single_integrator_team_is_bit_identical_to_a_team_without_dynamics():
    plain = runner.execute(config.validate(_raw(None, phases=[{"strategy": "fix_size", "size": 0.5}]))).data
    single = runner.execute(config.validate(_raw({"model": "single_integrator"},
                                                 phases=[{"strategy": "fix_size", "size": 0.5}]))).data
    assert list(single) == list(plain)
    assert all(np.array_equal(single[k], plain[k]) and single[k].dtype == plain[k].dtype for k in plain)


def test_the_observation_spec_lists_the_velocity_of_double_integrators():
    e = env.environment(config.validate(_raw(DOUBLE)))
    spec = e.observation_spec()
    assert spec["velocity"].shape == (5, 2) and "heading" not in spec
    e.reset()
    observation = e.step(np.ones((5, 2))).observation
    assert np.array_equal(observation["velocity"], e.plant.velocity)
    # one step of a = 50 (u - 0), clipped to 4 m/s^2 along (1, 1)
    np.testing.assert_allclose(observation["velocity"], np.full((5, 2), 0.01 * 4.0 / np.sqrt(2)), rtol=1e-15, atol=0)


def test_the_observation_spec_lists_the_velocity_and_heading_of_unicycles():
    e = env.environment(config.validate(_raw(UNICYCLE | {"max_turn_rate": None})))
    spec = e.observation_spec()
    assert spec["velocity"].shape == (5, 2) and spec["heading"].shape == (5,)
    first = e.reset().observation
    assert np.array_equal(first["heading"], np.radians([0, 45, 90, 135, 180]))
    assert np.array_equal(first["velocity"], np.zeros((5, 2)))
    u = np.array([[0.3, -0.2]] * 5)
    observation = e.step(u).observation
    # the offset point's velocity is the command at the heading the step started from, turned by w dt since
    v, w = dynamics.offset_command(u, first["heading"], 0.05)
    now = dynamics.offset_velocity(v, w, first["heading"] + w * 0.01, 0.05)
    np.testing.assert_allclose(observation["velocity"], now, rtol=0, atol=1e-15)
    np.testing.assert_allclose(observation["heading"], first["heading"] + 0.01 * w, rtol=0, atol=1e-15)


@pytest.mark.parametrize("dyn", [DOUBLE, UNICYCLE], ids=["double_integrator", "unicycle"])
def test_a_copied_or_pickled_environment_steps_on_bit_for_bit(dyn):
    e = env.environment(config.validate(_raw(dyn)))
    policy = e.default_policy()
    timestep = e.reset()
    for _ in range(7):
        timestep = e.step(policy(timestep))
    copies = [copy.deepcopy(e), pickle.loads(pickle.dumps(e))]
    runs = []
    for x in [e, *copies]:
        ts, qs = timestep, []
        p = x.default_policy()
        for _ in range(5):
            ts = x.step(p(ts))
            qs.append((ts.observation["q"].copy(), x.plant.positions().copy(), x.plant.take_at_limit()))
        runs.append(qs)
    for other in runs[1:]:
        assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
                   for a, b in zip(runs[0], other))


def test_reset_puts_double_integrators_at_rest_and_unicycles_at_their_initial_headings():
    di = kinematic.plant(config.validate(_raw(DOUBLE)))
    uni = kinematic.plant(config.validate(_raw(UNICYCLE)))
    for p in (di, uni):
        p.apply(np.full((5, 2), 2.0))
        p.advance(10)
        assert p.take_at_limit()
        p.reset()
        assert np.array_equal(p.positions(), np.array(START)) and not p.take_at_limit()
    assert np.array_equal(di.velocity, np.zeros((5, 2)))
    assert np.array_equal(uni.heading, np.radians([0, 45, 90, 135, 180]))
    assert np.array_equal(uni.observables["velocity"](), np.zeros((5, 2)))


def test_a_unicycle_positions_are_its_offset_points_ahead_of_the_axles():
    uni = kinematic.plant(config.validate(_raw(UNICYCLE)))
    uni.apply(np.array([[0.2, 0.1], [-0.1, 0.3], [0.0, 0.0], [0.5, -0.5], [0.1, 0.1]]))
    uni.advance(20)
    axles = dynamics.offset_point(uni.positions(), uni.heading, -0.05)
    np.testing.assert_allclose(np.linalg.norm(uni.positions() - axles, axis=1), 0.05, rtol=1e-12)


def test_a_double_integrator_run_records_its_velocities_and_whether_a_limit_clipped():
    data = runner.execute(config.validate(_raw(DOUBLE))).data
    assert data["velocity"].shape == (11, 5, 2) and data["at_limit"].dtype == np.int8
    assert np.array_equal(data["velocity"][0], np.zeros((5, 2)))
    assert data["at_limit"][0] == 0 and data["at_limit"][1] == 1  # a = 50 (u - 0) is far above 4 m/s^2 at first
    free = runner.execute(config.validate(_raw(DOUBLE | {"max_accel": None}))).data
    assert np.array_equal(free["at_limit"], np.zeros(11, dtype=np.int8))


def test_a_unicycle_run_records_its_headings_and_the_turn_rate_clips():
    data = runner.execute(config.validate(_raw(UNICYCLE | {"max_turn_rate": 0.01}))).data
    assert "velocity" not in data and data["heading"].shape == (11, 5)
    assert np.array_equal(data["heading"][0], np.radians([0, 45, 90, 135, 180]))
    assert np.array_equal(data["at_limit"], np.array([0] + [1] * 10, dtype=np.int8))
    # every robot turned at the limit on every step: 0.01 rad/s for 0.5 s
    np.testing.assert_allclose(np.abs(data["heading"][-1] - data["heading"][0]), 0.005, rtol=0, atol=1e-12)


def test_the_standard_law_on_double_integrators_with_a_large_gain_drives_gamma_down():
    data = runner.execute(config.validate(_raw({"model": "double_integrator", "velocity_gain": 50.0},
                                               duration=3.0))).data
    assert data["gamma"][-1] < 0.1 * data["gamma"][0]


def test_the_shipped_unicycle_pentagon_drives_gamma_down():
    data = runner.execute(shortened("unicycle_pentagon", 0.1)).data  # 3 s of the 30
    assert data["gamma"][-1] < 0.1 * data["gamma"][0]
    assert data["heading"].shape == (61, 5) and data["at_limit"].max() == 1
