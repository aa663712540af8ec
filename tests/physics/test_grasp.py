"""The rigid grasp holds position and tangent; grasp forces agree with physics one can compute."""

import math

import numpy as np
import pytest

from deformbench import physics
from deformbench.config.topology import ring_length
from deformbench.physics import GripperSpec, ObjectSpec, SceneSpec
from deformbench.physics import scene as names
from tests.support import EXPERIMENTS

OBJECTS = {
    "rod": ObjectSpec(kind="rod", vertices=11, length=0.5, radius=0.01, young=1e7),
    "ring": ObjectSpec(kind="ring", vertices=12, length=ring_length(0.12, 12), radius=0.01, young=1e7),
    "sheet": ObjectSpec(kind="sheet", vertices=5, length=0.4, young=1e5, radius=0.01),
}


def edge_angles(plant) -> np.ndarray:
    x = plant.vertices()
    d = x[plant.scene.edges[:, 1]] - x[plant.scene.edges[:, 0]]
    return np.arctan2(d[:, 1], d[:, 0])


def wrapped_degrees(a) -> np.ndarray:
    return np.degrees(np.angle(np.exp(1j * np.asarray(a))))


def run(plant, steps, v=None, omega=None):
    plant.apply(np.zeros((plant.N, 2)) if v is None else v, omega=omega)
    for _ in range(steps):
        plant.step()


@pytest.mark.parametrize("actuation", ["mocap", "position"])
@pytest.mark.parametrize("kind", ["rod", "ring", "sheet"])
def test_held_edge_follows_a_90_degree_turn(kind, actuation):
    spec = SceneSpec(object=OBJECTS[kind], robots=1, grippers=GripperSpec(actuation=actuation))
    plant = physics.MujocoPlant(physics.build(spec))
    before = edge_angles(plant)
    run(plant, 250, omega=math.pi)  # 90 degrees in 0.5 s
    run(plant, 150)
    turned = wrapped_degrees(plant.angles() - before)  # the servo yields a little to the load
    assert turned == pytest.approx([90.0], abs=0.01 if actuation == "mocap" else 2.5)
    assert wrapped_degrees(edge_angles(plant) - plant.angles()) == pytest.approx([0.0], abs=1.0)
    assert plant.grasp_error().max() < 1e-3


def test_every_grasp_holds_through_a_rigid_quarter_turn_of_the_team():
    spec = SceneSpec(object=ObjectSpec(kind="rod", vertices=21, length=0.6, radius=0.01, young=1e7), robots=4)
    plant = physics.MujocoPlant(physics.build(spec))
    c = plant.positions().mean(axis=0)
    w, steps = math.pi / 2, 500  # 90 degrees in 1 s
    turn = np.array([[math.cos(w * plant.dt), -math.sin(w * plant.dt)],
                     [math.sin(w * plant.dt), math.cos(w * plant.dt)]])
    for _ in range(steps):  # per step: the exact chord of the circle each gripper rides on
        r = plant.positions() - c
        plant.apply((r @ turn.T - r) / plant.dt, omega=w)
        plant.step()
    run(plant, 100)
    assert wrapped_degrees(edge_angles(plant) - plant.scene.theta0) == pytest.approx([90.0] * 4, abs=0.5)
    assert plant.grasp_error().max() < 1e-3
    assert np.abs(plant.strain()).max() < 1e-3


def test_hanging_rod_weight_is_carried_by_the_grasps():
    spec = SceneSpec(object=ObjectSpec(kind="rod", vertices=21, mass=0.1, radius=0.01, young=1e7), robots=4,
                     gravity=(0.0, 0.0, -9.81))
    plant = physics.MujocoPlant(physics.build(spec))
    run(plant, 400)
    force, _ = plant.grasp_wrench()
    np.testing.assert_allclose(force.sum(axis=0), [0.0, 0.0, 0.981], atol=1e-6)
    assert np.all(force[:, 2] > 0)  # each gripper pushes the object up


@pytest.mark.parametrize("actuation", ["mocap", "position"])
def test_two_grippers_pulling_apart_read_equal_and_opposite_forces(actuation):
    spec = SceneSpec(object=ObjectSpec(kind="rod", vertices=21, radius=0.01, young=1e7), robots=2,
                     grippers=GripperSpec(actuation=actuation))
    plant = physics.MujocoPlant(physics.build(spec))
    run(plant, 25, v=np.array([[-0.01, 0.0], [0.01, 0.0]]))  # 0.5 mm each: tension
    run(plant, 300)
    f = plant.grasp_force()
    assert f[0, 0] < -0.5 and f[1, 0] > 0.5  # each pulls the object towards itself
    np.testing.assert_allclose(f[0], -f[1], atol=1e-6 * abs(f[0, 0]) + 1e-9)
    np.testing.assert_allclose(plant.grasp_moment(), 0.0, atol=1e-9)


def momentum(plant):
    """A function giving the object's planar momentum (2,), kg m/s, of a planar scene."""
    m, d = plant.model, plant.data
    bodies = [m.body(names.vertex(v)).id for v in range(len(plant.scene.rest))]
    mass = m.body_mass[bodies][:, None]
    assert np.all(m.body_dofnum[bodies] == 2)  # a planar scene: x and y slides only
    dofs = m.jnt_dofadr[m.body_jntadr[bodies]][:, None] + np.arange(2)
    return lambda: (mass * d.qvel[dofs]).sum(axis=0)


def test_jaw_pad_contacts_count_in_the_grasp_forces():
    """In paper_fig2_rod a strand first touches a jaw pad at step 338: from then on the grasp
    forces, pads included, still sum to the object's momentum change (nothing else acts on it:
    self-contact is internal), and the pads' share is not negligible."""
    from deformbench import config
    from deformbench.control.orientation import OrientationLaw
    from deformbench.env import build_controller

    cfg = config.load(EXPERIMENTS / "paper_fig2_rod.yaml", ["render.enabled=false"])
    plant = physics.MujocoPlant(physics.build(cfg.scene_spec()))
    controller, law = build_controller(cfg), OrientationLaw(cfg.grippers.orientation_gain)
    p = momentum(plant)
    worst, touched = 0.0, 0.0
    for k in range(420):
        if k % cfg.control_every == 0:
            plant.apply(controller(plant.positions(), k * plant.dt), law(plant.positions(), plant.angles()))
        p0 = p()
        plant.step()
        pads = plant._contact_wrench()
        if np.abs(pads).max() > 0:
            force, _ = plant.grasp_wrench()
            worst = max(worst, np.abs(force.sum(axis=0)[:2] - (p() - p0) / plant.dt).max())
            touched = max(touched, np.abs(pads[:, 0]).max())
    assert touched > 0.01  # N: the pads pushed the rod
    assert worst < 1e-9


def test_sum_of_grasp_forces_is_the_objects_momentum_change():
    spec = SceneSpec(object=ObjectSpec(kind="rod", vertices=21, radius=0.01, young=1e7), robots=4)
    plant = physics.MujocoPlant(physics.build(spec))
    p = momentum(plant)
    worst, biggest = 0.0, 0.0
    for k in range(300):
        if k % 10 == 0:  # changing commands: the object accelerates
            plant.apply(0.05 * np.sin(0.1 * k + np.arange(4))[:, None] * [[1.0, 0.5]])
        p0 = p()
        plant.step()
        dp = (p() - p0) / plant.dt
        force, _ = plant.grasp_wrench()
        worst = max(worst, np.abs(force.sum(axis=0)[:2] - dp).max())
        biggest = max(biggest, np.abs(force).max())
    assert biggest > 1.0
    assert worst < 1e-9 * biggest + 1e-12
