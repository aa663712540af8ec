"""The kinematic simulator of eq. 1: Euler steps, noise, bias, determinism, divergence."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import Noise, control, shape, simulate
from deformbench.blas import BLOCK as BLAS_BLOCK
from deformbench.env import ControllerPolicy, Environment, Task
from deformbench.kinematic import KinematicPlant


def pentagon(radius=1.0):
    a = 2 * np.pi * np.arange(5) / 5
    return radius * np.column_stack([np.cos(a), np.sin(a)])


class Recording(control.Controller):
    """A zero law that remembers what it saw."""

    name = "recording"

    def __init__(self, shape, **kwargs):
        super().__init__(shape, **kwargs)
        self.seen = []

    def velocity(self, q, t):
        self.seen.append((t, q.copy()))
        return np.zeros_like(q)


def test_euler_steps_are_exact(rng):
    c = pentagon()
    q0 = rng.normal(size=(5, 2))
    traj = simulate(control.Standard(c, gain=0.7), q0, dt=0.1, duration=3.0)
    assert traj.t.shape == (31,) and traj.q.shape == traj.u.shape == (31, 5, 2)
    np.testing.assert_array_equal(traj.t, 0.1 * np.arange(31))
    np.testing.assert_array_equal(traj.q[0], q0)
    np.testing.assert_allclose(traj.q[1:], traj.q[:-1] + 0.1 * traj.u[:-1], rtol=0, atol=1e-15)
    for q, u in zip(traj.q, traj.u):
        np.testing.assert_allclose(u, 0.7 * shape.fit(q, c).d, atol=1e-12)
    assert traj.status == "completed"


def test_control_and_record_periods(rng):
    law = Recording(pentagon())
    traj = simulate(law, pentagon(), dt=0.01, duration=1.0, control_every=5, record_every=10)
    assert len(law.seen) == 21  # t = 0, 0.05, ..., 1.0
    np.testing.assert_allclose([t for t, _ in law.seen], 0.05 * np.arange(21))
    np.testing.assert_allclose(traj.t, 0.1 * np.arange(11))


def test_measurement_noise_is_seen_by_the_controller_only():
    law = Recording(pentagon())
    traj = simulate(law, pentagon(), dt=0.01, duration=20.0, noise=Noise(measurement_std=0.05), seed=3)
    seen = np.array([q for _, q in law.seen])
    err = seen - pentagon()
    assert err.std() == pytest.approx(0.05, rel=0.02)
    assert abs(err.mean()) < 3 * 0.05 / np.sqrt(err.size)
    np.testing.assert_array_equal(traj.q[-1], pentagon())  # zero commands: robots never moved


def test_actuation_noise_and_bias_move_the_robots():
    law = Recording(pentagon())
    bias = Noise(actuation_std=0.1, bias_robot=2, bias_velocity=(0.02, -0.01))
    traj = simulate(law, pentagon(), dt=0.01, duration=10.0, noise=bias, seed=5)
    steps = np.diff(traj.q, axis=0) / 0.01  # executed velocities
    others = np.delete(steps, 2, axis=1)
    assert others.std() == pytest.approx(0.1, rel=0.03)
    np.testing.assert_allclose(steps[:, 2].mean(axis=0), [0.02, -0.01], atol=4 * 0.1 / np.sqrt(len(steps)))
    np.testing.assert_array_equal(traj.u, 0.0)  # commands are what the controller asked for


def test_bias_alone_is_a_systematic_drift():
    law = Recording(pentagon())
    traj = simulate(law, pentagon(), dt=0.1, duration=2.0, noise=Noise(bias_robot=0, bias_velocity=(1.0, 0.0)))
    np.testing.assert_allclose(traj.q[-1, 0], pentagon()[0] + [2.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(traj.q[-1, 1:], pentagon()[1:])


def test_same_seed_same_run_other_seed_other_run(rng):
    noise = Noise(measurement_std=0.01, actuation_std=0.01, bias_robot=1, bias_velocity=(0.0, 0.02))
    q0 = rng.normal(size=(5, 2))
    runs = [simulate(control.FixSize(pentagon(), size=1.0), q0, dt=0.01, duration=2.0, noise=noise, seed=s)
            for s in (7, 7, 8)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].u, runs[1].u)
    assert np.abs(runs[0].q - runs[2].q).max() > 1e-4


def test_the_paper_fig3_perturbations_keep_gamma_low():
    """Sec. VI: S1 to s_d = 1 with noise and a biased robot keeps the team near the shape."""
    c = pentagon(1.0)
    noise = Noise(measurement_std=0.01, actuation_std=0.01, bias_robot=1, bias_velocity=(0.05, 0.0))
    q0 = np.random.default_rng(0).normal(size=(5, 2))
    traj = simulate(control.FixSize(c, size=1.0), q0, dt=0.01, duration=40.0, noise=noise, seed=0)
    tail = [shape.fit(q, c) for q in traj.q[-500:]]
    assert max(f.gamma for f in tail) < 0.05 * shape.fit(q0, c).gamma
    assert np.mean([f.s_d for f in tail]) == pytest.approx(1.0, abs=0.05)


def test_a_diverging_run_stops_with_its_data():
    class Blowup(control.Controller):
        name = "blowup"

        def velocity(self, q, t):
            return np.full_like(q, np.inf)

    traj = simulate(Blowup(pentagon()), pentagon(), dt=1.0, duration=10.0)
    assert traj.status == "diverged"
    assert 0 < len(traj.t) < 11 and np.all(np.isfinite(traj.q))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(dt=0.0), "dt must be a positive number"),
        (dict(duration=-1.0), "duration must be a number of seconds >= 0"),
        (dict(q0=np.zeros((4, 2))), "q0 has shape (4, 2), the controller expects (5, 2)"),
        (dict(q0=np.full((5, 2), np.nan)), "must be finite"),
        (dict(record_every=0), "record_every must be an integer >= 1"),
        (dict(control_every=1.5), "control_every must be an integer >= 1"),
        (dict(noise=Noise(bias_robot=9, bias_velocity=(0.0, 0.0))), "bias robot must be an index in 0..4"),
        (dict(noise=Noise(bias_robot=0, bias_velocity=(0.0, 0.0, 1.0))), "bias velocity must have 2"),
    ],
)
def test_bad_simulator_input(kwargs, message):
    args = dict(controller=control.Standard(pentagon()), q0=pentagon(), dt=0.1, duration=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError) as err:
        simulate(args.pop("controller"), args.pop("q0"), **args)
    assert message in str(err.value)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(measurement_std=-0.1), "measurement_std must be a number >= 0"),
        (dict(actuation_std=np.nan), "actuation_std must be a number >= 0"),
        (dict(bias_robot=1), "give both bias_robot and bias_velocity"),
    ],
)
def test_bad_noise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Noise(**kwargs)


def test_plant_refuses_a_bad_step():
    with pytest.raises(ValueError, match="dt must be a positive"):
        KinematicPlant(pentagon(), dt=-1.0)
    plant = KinematicPlant(pentagon(), dt=0.1)
    with pytest.raises(ValueError, match=r"velocities must have shape \(5, 2\), got \(2,\)"):
        plant.apply(np.zeros(2))


@pytest.mark.parametrize("n", [5, BLAS_BLOCK // 2 + 3, BLAS_BLOCK + 1])  # 1, 2 and 3 BLAS blocks
def test_plant_steps_its_own_array_in_place(rng, n):
    q0, v = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    plant = KinematicPlant(q0, dt=0.1)
    q = plant.positions()
    plant.apply(np.asfortranarray(v))  # any layout
    plant.step()
    plant.step()  # v is held until the next apply
    assert plant.positions() is q
    np.testing.assert_allclose(q, q0 + 0.1 * v + 0.1 * v, rtol=0, atol=1e-15 * (1 + np.abs(q0).max()))
    plant.apply(v.astype(np.float32))  # any float type
    plant.step()
    np.testing.assert_allclose(q, q0 + 0.3 * v, rtol=0, atol=1e-6)


def test_divergence_is_found_in_any_robot_of_a_large_team():
    class LastRobotBlowsUp(control.Controller):
        name = "last_robot_blows_up"

        def velocity(self, q, t):
            u = np.zeros_like(q)
            if t >= 0.25:
                u[-1, 1] = np.nan  # the last coordinate: in the last BLAS block
            return u

    c = np.random.default_rng(0).normal(size=(BLAS_BLOCK + 1, 2))  # two blocks of coordinates
    env = Environment(KinematicPlant(c, dt=0.1), Task(None), control_every=1, steps=10)
    policy = ControllerPolicy(LastRobotBlowsUp(c))
    timestep = env.reset()
    for _ in range(4):  # steps 0..3: positions finite, the command at step 3 is not
        assert env.diverged is None
        timestep = env.step(policy(timestep))
    assert timestep.last() and timestep.discount == 0.0
    assert str(env.diverged) == "the action held non-finite velocities at step 3 (t = 0.3 s)"
    env.reset()  # and non-finite positions of the last robot (a NaN command no longer makes them)
    env.plant.q[-1, 1] = np.nan
    timestep = env.step(np.zeros_like(c))
    assert timestep.last() and str(env.diverged) == "robot positions became non-finite at step 1 (t = 0.1 s)"
