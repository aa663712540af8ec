"""The 3D plant: readout shapes, force balance, the grasp frame, exact mocap turns, servos."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deformbench import quaternion
from deformbench.physics import GripperSpec, ObjectSpec, SceneSpec, SpatialPlant, build, plant
from deformbench.physics.plant3d import align
from deformbench.physics.validation import catenary
from deformbench.shape import rotation_vector

G = 9.81


def cloth(**kw) -> ObjectSpec:
    return ObjectSpec(**({"kind": "cloth", "length": 0.3, "vertices": 7, "radius": 0.003, "young": 1e5,
                          "mass": 0.05, "damping": 0.05} | kw))


def cable(**kw) -> ObjectSpec:
    return ObjectSpec(**({"kind": "cable", "length": 0.4, "vertices": 11, "radius": 0.005, "young": 1e6, "height": 0.0,
                          "mass": 0.05, "damping": 0.1} | kw))


def spatial(obj, robots, *, gravity=G, actuation="mocap") -> SpatialPlant:
    p = plant(build(SceneSpec(object=obj, robots=robots, ghosts=False, gravity=(0.0, 0.0, -gravity),
                              grippers=GripperSpec(actuation=actuation))))
    assert isinstance(p, SpatialPlant)
    return p


def test_readouts_have_their_3d_shapes():
    p = spatial(cloth(), 4)
    p.apply(np.zeros((4, 3)))
    p.advance(5)
    V, E = 49, 2 * 7 * 6 + 36
    shapes = {"orientation": (4, 4), "object": (V, 3), "grasp_force": (4, 3), "grasp_moment": (4, 3),
              "strain": (E,)}
    assert {k: np.shape(f()) for k, f in p.observables.items()} == shapes
    row = p.sample()
    assert {k: np.shape(row[k]) for k in shapes} == shapes
    assert row["sag"].shape == () and row["grasp_error"].shape == (4,) and "bending_energy" not in row
    assert p.positions().shape == (4, 3) and p.scene.clamped.shape == (4, 3)
    batch = p.readouts({k: np.stack([v, v]) for k, v in p.raw().items()})  # two samples at once
    assert batch["grasp_force"].shape == (2, 4, 3) and batch["orientation"].shape == (2, 4, 4)
    np.testing.assert_allclose(batch["grasp_force"][1], row["grasp_force"])


def test_hanging_cable_weighs_m_g_on_its_grippers():
    """Two grippers 0.3 m apart hold a 0.4 m cable that starts on its catenary: after 1 s the
    vertical grasp forces sum to m g (Newton) within 1e-3 (measured 1 - 4e-7) and the
    horizontal ones cancel."""
    a = catenary(0.4, 0.3)
    s = np.linspace(-0.2, 0.2, 11)
    start = np.column_stack([a * np.arcsinh(s / a), np.zeros(11), 0.5 + np.sqrt(a**2 + s**2)])
    p = spatial(cable(damping=0.3, start={"points": start.tolist()}), 2)
    p.apply(np.zeros((2, 3)))
    p.advance(500)
    f = p.grasp_force()
    assert f[:, 2].sum() == pytest.approx(0.05 * G, rel=1e-3)
    assert abs(f[:, :2].sum(axis=0)).max() < 1e-3 * 0.05 * G
    assert p.sag() > 0.05 and p.sample()["bending_energy"] > 0


def test_the_cloth_grasp_keeps_the_whole_local_frame():
    """A gripper on a cloth corner turns by 40 degrees about (0, 1, 1) in zero gravity: the
    corner's two grid edges turn with it (Kabsch rotation within 1e-3 rad of the command)."""
    p = spatial(cloth(), 1, gravity=0.0)
    axis = np.array([0.0, 1.0, 1.0]) / math.sqrt(2)
    angle = math.radians(40)
    p.apply(np.zeros((1, 3)), (angle / 0.5 * axis)[None])
    p.advance(250)
    p.apply(np.zeros((1, 3)))
    p.advance(50)
    rows = p.scene.clamped[0]
    rest = p.scene.rest[rows[1:]] - p.scene.rest[rows[0]]
    x = p.vertices()
    turned = align(rest, x[rows[1:]] - x[rows[0]])
    R = quaternion.to_matrix(quaternion.from_rotation_vector(angle * axis))
    assert np.linalg.norm(rotation_vector(turned @ R.T)) < 1e-3
    np.testing.assert_allclose(quaternion.to_matrix(p.heading()[0]), R, atol=1e-12)  # exact mocap turn
    assert p.grasp_error().max() < 1e-4


def test_mocap_turns_are_exact_and_snapshots_repeat_bit_for_bit():
    p = spatial(cable(), 2, gravity=0.0)
    omega = np.array([[0.3, -0.2, 0.5], [0.0, 0.0, -0.4]])
    p.apply(np.full((2, 3), 0.05), omega)
    state = p.save()
    p.advance(37)
    first = (p.heading(), p.vertices())
    expected = quaternion.multiply(quaternion.from_rotation_vector(omega * 37 * p.dt), quaternion.IDENTITY)
    np.testing.assert_allclose(first[0], expected, atol=1e-12)
    p.restore(state)
    p.advance(37)
    assert np.array_equal(p.heading(), first[0]) and np.array_equal(p.vertices(), first[1])


def test_servo_grippers_follow_their_commands_without_lag():
    """Position grippers (free bodies on Cartesian servos toward a mocap target) moving at
    5 cm/s and turning at 0.4 rad/s about x track the commanded pose after 0.5 s (measured
    3e-5 m and 1.1e-3 rad, the servos' compliance under the cable's pull)."""
    p = spatial(cable(), 2, actuation="position")
    q0 = p.positions()
    v, w = np.array([0.0, 0.03, 0.04]), np.array([0.4, 0.0, 0.0])
    p.apply(np.tile(v, (2, 1)), np.tile(w, (2, 1)))
    p.advance(250)
    np.testing.assert_allclose(p.positions(), q0 + 0.5 * v, atol=2e-4)
    R = quaternion.to_matrix(quaternion.from_rotation_vector(0.5 * w))
    for q in p.heading():
        assert np.linalg.norm(rotation_vector(quaternion.to_matrix(q) @ R.T)) < 2e-3


def test_bad_commands_say_the_shape_they_need():
    p = spatial(cable(), 2, gravity=0.0)
    with pytest.raises(ValueError, match=r"velocity commands must have shape \(2, 3\)"):
        p.apply(np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"angular velocities must have shape \(2, 3\)"):
        p.apply(np.zeros((2, 3)), np.zeros(2))
