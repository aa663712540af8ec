"""MuJoCo's actuated bases (team.dynamics: double_integrator under simulator: mujoco): each
gripper is a body on slides x, y and a hinge, driven by motors (docs/dynamics.md, "In MuJoCo").

The bases' exact laws are checked with the grasp switched off (the base free of the object):
under MuJoCo's discrete integrator a held force F moves a base of mass m by the velocity step
v_k = F k h / m, x_k = F h^2 k (k + 1) / (2 m); velocity tracking is implicit in the motor's
gain, so the velocity error shrinks by 1 / (1 + h (k_v + b / m)) every step."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest
from dm_env import specs

from deformbench import config, physics
from deformbench.env import environment
from deformbench.physics import scene
from tests.support import EXPERIMENTS, free_plant, invalid, shortened

RAW = config.read(EXPERIMENTS / "actuated_ring.yaml")
HERGUEDAS = {"controller": {"law": "herguedas"},
             "phases": [{"strategy": "herguedas", "centroid": [0.1, 0.0], "size": 0.2}]}


def _raw(**dynamics) -> dict:
    raw = copy.deepcopy(RAW)
    raw["team"]["dynamics"] = {"model": "double_integrator", **dynamics}
    return raw


def _accelerations(raw: dict) -> dict:
    """raw under the herguedas law (accelerations): no speed limit, gain or tracking."""
    raw = copy.deepcopy(raw) | copy.deepcopy(HERGUEDAS)
    del raw["team"]["max_speed"]
    raw["team"]["dynamics"].pop("velocity_gain", None)
    return raw


@pytest.mark.parametrize("seed", range(5))
def test_a_held_motor_force_moves_a_free_base_by_the_discrete_constant_force_law(seed):
    rng = np.random.default_rng(seed)
    mass, n = rng.uniform(0.2, 5.0), int(rng.integers(1, 200))
    plant = free_plant(_accelerations(_raw(mass=mass, damping=0.0)))
    a = rng.uniform(-3.0, 3.0, size=(plant.N, 2))
    q0, h = plant.positions(), plant.dt
    plant.apply(a)
    plant.advance(n)
    t = n * h
    assert plant.input == "acceleration"
    np.testing.assert_allclose(plant.velocities(), a * t, rtol=0, atol=1e-12)
    # x = F t^2 / (2 m) + F h t / (2 m): the textbook law plus the velocity step's O(h) term
    np.testing.assert_allclose(plant.positions() - q0, a * t * (t + h) / 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plant.data.actuator_force[:3 * plant.N].reshape(plant.N, 3)[:, :2], mass * a,
                               rtol=1e-12, atol=0)


def test_the_bases_readouts_are_new_arrays_of_their_joints_state():
    plant = physics.plant(physics.build(config.validate(RAW).scene_spec()))
    plant.apply(np.full((plant.N, 2), 0.1), np.full(plant.N, 0.3))
    plant.advance(5)
    m, d, grippers = plant.model, plant.data, [scene.gripper(i) for i in range(plant.N)]

    def joint(dof: str, of: np.ndarray, address: str) -> np.ndarray:
        return of[[getattr(m.joint(f"{g}_{dof}"), address)[0] for g in grippers]]

    rest = np.array([m.body(g).pos[:2] for g in grippers])
    assert np.array_equal(plant.positions(), rest + np.column_stack([joint("x", d.qpos, "qposadr"),
                                                                     joint("y", d.qpos, "qposadr")]))
    assert np.array_equal(plant.velocities(), np.column_stack([joint("x", d.qvel, "dofadr"),
                                                               joint("y", d.qvel, "dofadr")]))
    assert np.array_equal(plant.heading(), plant.scene.theta0 + joint("yaw", d.qpos, "qposadr"))
    qpos, qvel = d.qpos.copy(), d.qvel.copy()
    for readout in (plant.positions(), plant.velocities(), plant.heading(), plant.raw()["gripper_yaw"]):
        readout[...] = 7.0  # a caller's to change: the plant's state stays as it was
    assert np.array_equal(d.qpos, qpos) and np.array_equal(d.qvel, qvel)


@pytest.mark.parametrize("seed", range(5))
def test_velocity_tracking_shrinks_the_error_by_one_over_one_plus_h_gain_each_step(seed):
    rng = np.random.default_rng(seed)
    gain, mass, damping = rng.uniform(1.0, 400.0), rng.uniform(0.2, 5.0), rng.uniform(0.0, 3.0)
    plant = free_plant(_raw(velocity_gain=gain, mass=mass, damping=damping))
    u = rng.uniform(-0.3, 0.3, size=(plant.N, 2))
    h, n = plant.dt, int(rng.integers(1, 100))
    plant.apply(u)
    plant.advance(n)
    # (m + h m k + h b) v+ = m v + h m k u: the fixed point u k / (k + b / m), the factor 1 / (1 + h (k + b / m))
    rate = gain + damping / mass
    settled = u * gain / rate
    expected = settled * (1.0 - (1.0 + h * rate) ** -n)
    np.testing.assert_allclose(plant.velocities(), expected, rtol=1e-10, atol=1e-14)


def test_a_saturated_motor_holds_its_force_limit_and_raises_at_limit():
    plant = free_plant(_raw(velocity_gain=50.0, mass=2.0, damping=0.0, max_accel=0.5))
    u = np.tile([[10.0, -10.0]], (plant.N, 1))  # far beyond what 0.5 m/s^2 reaches in 0.1 s
    plant.apply(u)
    plant.advance(50)
    force = plant.data.actuator_force[:3 * plant.N].reshape(plant.N, 3)[:, :2]
    assert np.array_equal(force, np.tile([[1.0, -1.0]], (plant.N, 1)))  # m max_accel per axis
    np.testing.assert_allclose(plant.velocities(), np.tile([[0.05, -0.05]], (plant.N, 1)), rtol=0, atol=1e-12)
    assert plant.at_limit()


def test_a_motor_within_its_limit_leaves_at_limit_down():
    plant = free_plant(_raw(velocity_gain=50.0, mass=2.0, max_accel=0.5))
    plant.apply(np.full((plant.N, 2), 1e-4))  # force m k_v u = 0.01 N < 1 N
    plant.advance(5)
    assert not plant.at_limit()


def test_the_hinge_halves_the_turn_rate_error_each_step_within_its_torque_limit():
    plant = free_plant(_raw(velocity_gain=20.0, max_torque=1e3))
    omega = np.linspace(-1.0, 1.0, plant.N)
    plant.apply(np.zeros((plant.N, 2)), omega)
    plant.advance(3)
    yaw = [plant.model.joint(f"gripper_{i}_yaw").dofadr[0] for i in range(plant.N)]
    np.testing.assert_allclose(plant.data.qvel[yaw], omega * (1 - 0.5 ** 3), rtol=1e-10, atol=1e-14)


def test_the_scene_gives_each_base_slides_a_hinge_mass_damping_and_limited_motors():
    m = physics.build(config.validate(_raw(velocity_gain=20.0, mass=3.0, damping=0.7, max_accel=2.0,
                                           max_torque=0.4)).scene_spec()).compile()
    joints = [m.joint(f"gripper_0_{dof}") for dof in ("x", "y", "yaw")]
    slide, hinge = int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)
    assert [int(j.type[0]) for j in joints] == [slide, slide, hinge]
    assert [float(m.dof_damping[j.dofadr[0]]) for j in joints] == [0.7, 0.7, 0.0]
    assert float(m.body("gripper_0").mass[0]) == 3.0
    motors = [m.actuator(f"gripper_0_{dof}_motor") for dof in ("x", "y", "yaw")]
    assert [list(a.forcerange) for a in motors] == [[-6.0, 6.0], [-6.0, 6.0], [-0.4, 0.4]]
    assert [float(a.gainprm[0]) for a in motors[:2]] == [60.0, 60.0]  # kv = m k_v


def test_the_acceleration_motors_apply_mass_times_the_commanded_acceleration():
    m = physics.build(config.validate(_accelerations(_raw(mass=3.0, max_accel=2.0))).scene_spec()).compile()
    motor = m.actuator("gripper_0_x_motor")
    assert (float(motor.gainprm[0]), list(motor.biasprm[:3]), list(motor.forcerange)) == (3.0, [0.0, 0.0, 0.0],
                                                                                          [-6.0, 6.0])


def test_the_action_spec_is_the_velocity_command_under_a_velocity_law():
    spec = environment(config.validate(_raw(velocity_gain=20.0, max_accel=2.0))).action_spec()
    assert (type(spec), spec.shape, spec.name) == (specs.BoundedArray, (5, 2), "velocity")


def test_the_action_spec_is_the_acceleration_bounded_by_max_accel_under_an_acceleration_law():
    env = environment(config.validate(_accelerations(_raw(max_accel=2.0))))
    spec = env.action_spec()
    assert (type(spec), spec.shape, spec.name) == (specs.BoundedArray, (5, 2), "acceleration")
    assert (float(np.min(spec.minimum)), float(np.max(spec.maximum))) == (-2.0, 2.0)
    assert "velocity" in env.observation_spec()


def test_the_shipped_actuated_ring_records_the_bases_velocities_and_at_limit(tmp_path):
    from deformbench import runner

    cfg = shortened("actuated_ring", 0.1)
    runner.run(cfg, tmp_path / "run", figure=False)
    with np.load(tmp_path / "run" / "timeseries.npz") as saved:
        velocity, at_limit, u = saved["velocity"], saved["at_limit"], saved["u"]
    assert velocity.shape == (len(u), 5, 2) and at_limit.dtype == np.int8 and at_limit.shape == (len(u),)
    assert np.abs(velocity).max() > 0.0 and np.abs(velocity).max() <= np.abs(u).max() + 1e-9


@pytest.mark.parametrize(("dynamics", "key", "fragment"), [
    ({"model": "double_integrator"}, "team.dynamics.velocity_gain",
     "missing: a double_integrator needs velocity_gain"),
])
def test_physics_refuses_dynamics_it_cannot_run(dynamics, key, fragment):
    raw = copy.deepcopy(RAW)
    raw["team"]["dynamics"] = dynamics
    message = invalid(raw)
    assert message.startswith(f"<config>: {key}: {fragment}")


def test_physics_refuses_actuated_bases_beside_position_servos():
    raw = copy.deepcopy(RAW)
    raw["grippers"]["actuation"] = "position"
    assert invalid(raw).startswith("<config>: grippers.actuation: team.dynamics gives the grippers actuated bases")


@pytest.mark.parametrize(("model", "key"), [("double_integrator", "mass"), ("double_integrator", "damping"),
                                            ("double_integrator", "max_torque"), ("unicycle", "mass")])
def test_the_kinematic_simulator_refuses_the_bases_keys(model, key):
    given = {"velocity_gain": 5.0} if model == "double_integrator" else {"offset": 0.05}
    raw = {"simulator": "kinematic", "duration": 1.0, "dt": 0.01,
           "team": {"shape": {"polygon": {"sides": 3, "radius": 1.0}},
                    "initial": {"points": [[0, 0], [1, 0], [0, 1]]},
                    "dynamics": {"model": model, **given, key: 1.0}}}
    assert invalid(raw).startswith(f"<config>: team.dynamics.{key}: {key} is a key of MuJoCo's actuated bases")


# ----------------------------------------------------------------- unicycle bases
def _unicycle(**dynamics) -> dict:
    return _raw(**{"model": "unicycle", "offset": 0.05} | dynamics)


@pytest.mark.parametrize("seed", range(4))
def test_a_unicycle_base_rolls_along_its_heading_at_the_halving_servo_law(seed):
    rng = np.random.default_rng(seed)
    headings = rng.uniform(-np.pi, np.pi, size=5)
    plant = free_plant(_unicycle(heading0_deg=np.degrees(headings).tolist(), mass=rng.uniform(0.5, 3.0)))
    speed, n = rng.uniform(-0.3, 0.3, size=5), int(rng.integers(1, 40))
    along = np.column_stack([np.cos(headings), np.sin(headings)])
    plant.apply(speed[:, None] * along)  # the offset points commanded along the headings: w = 0
    plant.advance(n)
    np.testing.assert_allclose(plant.velocities(), (speed * (1 - 0.5**n))[:, None] * along, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(plant.base_headings(), headings, rtol=0, atol=1e-12)


def test_a_turning_unicycle_base_slips_sideways_by_v_w_dt_and_turns_as_its_servo_allows():
    plant = free_plant(_unicycle())
    u = np.tile([[0.2, 0.1]], (5, 1))  # heading 0: v = 0.2 m/s, w = 0.1 / 0.05 = 2 rad/s
    plant.apply(u)
    plant.advance(200)
    h, offset, m, r = plant.dt, 0.05, 1.0, 0.03
    inertia = 0.5 * m * r**2
    turning = inertia + scene.WRIST_MASS * (inertia + m * offset**2)
    # the wrist's centripetal force m_w v w at l is a torque the heading servo (gain I / h) must carry
    w = 2.0 / (1.0 + scene.WRIST_MASS * m * 0.2 * offset * h / turning)
    np.testing.assert_allclose(plant.data.qvel[plant._gv[:, 2]], w, rtol=1e-6)
    np.testing.assert_allclose(plant.lateral_velocities(), -0.2 * w * h, rtol=2e-3)  # the step's lag of the heading


def test_a_unicycle_base_turn_rate_limit_clips_and_raises_at_limit():
    plant = free_plant(_unicycle(max_turn_rate=1.0))
    plant.apply(np.tile([[0.0, 0.2]], (5, 1)))  # w = 4 rad/s commanded
    plant.advance(60)
    np.testing.assert_allclose(plant.data.qvel[plant._gv[:, 2]], 1.0, rtol=1e-4)
    assert plant.take_at_limit() and not plant.take_at_limit()


# fast: the unicycle base tests above (its rolling, slip and limits, on one base); this runs a ring
@pytest.mark.slow
def test_the_unicycle_ring_follows_the_mocap_ring_within_5_mm(tmp_path):
    from deformbench import runner

    runs = {}
    for name, dynamics in (("unicycle", "{model: unicycle, offset: 0.05}"), ("mocap", "null")):
        runner.run(shortened("actuated_ring", 0.25, [f"team.dynamics={dynamics}"]), tmp_path / name, figure=False)
        runs[name] = dict(np.load(tmp_path / name / "timeseries.npz"))
    uni = runs["unicycle"]
    assert uni["heading"].shape == (len(uni["t"]), 5) and uni["at_limit"].dtype == np.int8
    assert "velocity" not in uni
    assert np.abs(uni["q"] - runs["mocap"]["q"]).max() < 0.005


def test_the_action_spec_of_unicycle_bases_is_the_offset_points_velocity():
    env = environment(config.validate(_unicycle()))
    spec = env.action_spec()
    assert (type(spec), spec.shape, spec.name) == (specs.BoundedArray, (5, 2), "velocity")
    assert {"velocity", "heading"} <= set(env.observation_spec())
