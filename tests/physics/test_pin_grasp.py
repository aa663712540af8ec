"""grippers.grasp: pin holds one vertex at the gripper and lets the object turn freely about it;
clamp (the default) stays today's edge grasp."""

import math

import numpy as np
import pytest

from deformbench import config, physics
from deformbench.config import topology
from deformbench.physics import GripperSpec, ObjectSpec, SceneSpec, validation
from deformbench.physics import scene as names
from tests.support import invalid

ROD = ObjectSpec(kind="rod", vertices=11, length=0.5, radius=0.01, young=1e7, damping=0.1)
PIN = GripperSpec(grasp="pin")
#: A small planar experiment held by two grippers (validated by config.validate).
EXPERIMENT = {"simulator": "mujoco", "duration": 0.1, "dt": 0.002, "team": {"shape": {"points": [[0, 0], [1, 0]]}},
              "object": {"kind": "rod", "vertices": 21}}


def plant_of(obj=ROD, robots=1, grippers=PIN, **kw) -> physics.MujocoPlant:
    plant = physics.MujocoPlant(physics.build(SceneSpec(object=obj, robots=robots, grippers=grippers,
                                                        ghosts=False, **kw)))
    plant.apply(np.zeros((robots, 2)), omega=np.zeros(robots))
    return plant


def steps(plant, n: int) -> None:
    for _ in range(n):
        plant.step()


def rod_angle(plant) -> float:
    """The angle of the chord from the held end vertex to the free one, rad."""
    x = plant.vertices()
    return math.atan2(x[-1, 1] - x[0, 1], x[-1, 0] - x[0, 0])


def test_a_pin_is_one_connect_on_the_held_vertex_and_no_jaw_pads():
    scene = physics.build(SceneSpec(object=ROD, robots=2, grippers=PIN))
    assert scene.clamped.tolist() == [[0], [10]]
    m = scene.compile()
    connects = [m.equality(k).name for k in range(m.neq) if m.equality(k).name.startswith("grasp_")]
    assert connects == [names.grasp(0, 0), names.grasp(1, 0)]
    geoms = {m.geom(k).name for k in range(m.ngeom)}
    assert not any(names.pad(i, k) in geoms for i in range(2) for k in range(2))


def test_clamp_is_the_default_and_builds_the_same_model_as_before():
    default = physics.build(SceneSpec(object=ROD, robots=2)).mjcf.to_xml_string()
    clamp = physics.build(SceneSpec(object=ROD, robots=2, grippers=GripperSpec(grasp="clamp"))).mjcf.to_xml_string()
    assert GripperSpec().grasp == "clamp" and clamp == default
    assert physics.build(SceneSpec(object=ROD, robots=2)).clamped.tolist() == [[0, 1], [10, 9]]


@pytest.mark.parametrize("kind", ["rod", "ring", "sheet"])
def test_turning_a_pinned_gripper_leaves_the_object_where_it_was(kind):
    obj = {"rod": ROD,
           "ring": ObjectSpec(kind="ring", vertices=12, length=topology.ring_length(0.12, 12), radius=0.01, young=1e7),
           "sheet": ObjectSpec(kind="sheet", vertices=5, length=0.4, young=1e5, radius=0.01)}[kind]
    plant = plant_of(obj)
    before = plant.vertices()
    plant.apply(np.zeros((1, 2)), omega=np.array([math.pi]))  # 90 degrees in 0.5 s
    steps(plant, 250)
    turned = np.angle(np.exp(1j * (plant.angles()[0] - plant.scene.theta0[0])))
    assert np.degrees(turned) == pytest.approx(90.0, abs=0.01)
    np.testing.assert_allclose(plant.vertices(), before, atol=1e-9)
    np.testing.assert_allclose(plant.grasp_moment(), 0.0, atol=1e-12)


#: The tip push: F across the rod's free end for t = STEPS steps (0.5 s).
TIP_FORCE, STEPS = 0.01, 250


def pushed(grasp: str) -> physics.MujocoPlant:
    """The rod of ROD held at vertex 0 by one gripper (``grasp``), its tip pushed across by TIP_FORCE."""
    plant = plant_of(grippers=GripperSpec(grasp=grasp))
    plant.data.xfrc_applied[plant.model.body(names.vertex(10)).id, 1] = TIP_FORCE
    steps(plant, STEPS)
    return plant


def test_a_pinned_rod_swings_about_its_held_vertex_under_a_tip_force():
    """A rigid body about the held vertex: theta = F L t^2 / (2 I), I = sum_v m_v x_v^2 (V = 11
    vertices of m / V: 0.0714 rad; measured 1 % more, the rod bends a little as it swings); the
    pin carries no moment."""
    plant = pushed("pin")
    x = plant.scene.rest[:, 0] - plant.scene.rest[0, 0]
    inertia = float(np.sum(ROD.mass / ROD.vertices * x**2))
    t = STEPS * plant.dt
    assert rod_angle(plant) == pytest.approx(TIP_FORCE * ROD.length * t**2 / (2 * inertia), rel=0.02)
    force, moment = plant.grasp_wrench()
    assert np.abs(force).max() > 1e-3
    np.testing.assert_allclose(moment, 0.0, atol=1e-9 * np.abs(force).max())
    assert plant.grasp_error()[0] < 1e-6


def test_a_clamped_rod_only_bends_under_the_same_tip_force():
    """The clamp holds the tangent: the chord turns by at most the static F L^2 / (2 E I) = 0.016 rad."""
    assert 0.0 < rod_angle(pushed("clamp")) < 0.02


def test_a_pinned_vertex_follows_its_moving_gripper():
    plant = plant_of(grippers=GripperSpec(grasp="pin", actuation="position"))
    plant.apply(np.array([[0.1, -0.05]]), omega=np.zeros(1))
    steps(plant, 200)
    np.testing.assert_allclose(plant.vertices()[0, :2], plant.positions()[0], atol=1e-4)
    assert plant.grasp_error()[0] == pytest.approx(np.linalg.norm(plant.vertices()[0, :2] - plant.positions()[0]),
                                                   abs=1e-12)


def test_pinned_grippers_may_be_as_far_apart_as_the_whole_chain():
    spec = SceneSpec(object=ROD, robots=2, grippers=PIN)
    D = topology.grasp_rest_distances(spec)
    assert D[0, 1] == pytest.approx(0.5)
    clamp = topology.grasp_rest_distances(SceneSpec(object=ROD, robots=2))
    assert clamp[0, 1] == pytest.approx(0.5 - 2 * 0.05)  # each clamp's edge lies on the stretch


def test_grippers_grasp_pin_reaches_the_scene_and_records_one_clamped_vertex():
    cfg = config.validate({**EXPERIMENT, "grippers": {"grasp": "pin"}})
    assert cfg.scene_spec().grippers.grasp == "pin" and cfg.record_sizes()["K"] == 1
    based = config.validate({**EXPERIMENT, "grippers": {"grasp": "pin"},
                             "team": {**EXPERIMENT["team"], "dynamics": {"model": "double_integrator",
                                                                        "velocity_gain": 5.0}}})
    assert based.scene_spec().grippers.actuation == "base" and based.scene_spec().grippers.pinned
    assert config.validate(EXPERIMENT).scene_spec().grippers.grasp == "clamp"


def test_an_unknown_grasp_is_refused_naming_the_key():
    assert invalid({**EXPERIMENT, "grippers": {"grasp": "hinge"}}).endswith(
        "grippers.grasp: must be 'clamp' or 'pin', got 'hinge'")
    with pytest.raises(ValueError, match="grippers.grasp: must be one of clamp, pin, got 'hinge'"):
        GripperSpec(grasp="hinge")


def test_a_pin_on_a_3d_object_is_refused_naming_the_key():
    cable = {**EXPERIMENT, "team": {"shape": {"points": [[0, 0, 0], [1, 0, 0]]}}, "object": {"kind": "cable"},
             "grippers": {"grasp": "pin"}}
    assert invalid(cable).endswith("grippers.grasp: a pin holds a planar object (rod, ring, sheet); a cable's "
                                   "grippers clamp it (its edge or local frame): use grasp: clamp")


def test_the_pinned_elastica_rows_pass_with_the_full_length():
    rows = validation.run(["pinned_elastica", "pinned_moment"])
    assert [r.case for r in rows] == ["pinned_elastica"] * 4 + ["pinned_moment"]
    assert all(r.ok for r in rows), validation.format_table(rows)
    force = rows[1]  # V = 40: within 1e-3 of P = 4 K(m)^2 E I / L^2 for the whole L, not L - h
    assert force.ratio == pytest.approx(1.0, abs=1e-3)
    load, _ = validation.elastica(0.9)
    assert load > math.pi**2  # past Euler's load of the full length
