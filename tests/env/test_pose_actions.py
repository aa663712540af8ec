"""env.PoseActions: absolute poses as actions, reached exactly by point robots and mocap grippers."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import env, quaternion
from deformbench.control.orientation import wrap
from deformbench.errors import ActionError

ROD = ("paper_fig2_rod", ["duration=0.1", "render.enabled=false", "grippers.orientation=policy",
                          "object.vertices=16"])
CABLE = ("cable_arc", ["duration=0.1", "render.enabled=false", "grippers.orientation=policy",
                       "object.vertices=11"])


def test_point_robots_reach_the_given_positions_at_the_end_of_every_step(rng):
    e = env.PoseActions(env.make("kinematic_rotate", ["duration=0.2"]))
    assert e.action_spec().shape == (4, 2) and e.action_spec().name == "position"
    e.reset()
    for _ in range(10):
        target = e.env.plant.positions() + rng.uniform(-0.005, 0.005, size=(4, 2))  # within max_speed dt
        e.step(target)
        np.testing.assert_allclose(e.env.plant.positions(), target, rtol=0, atol=1e-15)


def test_mocap_grippers_reach_the_given_positions_and_angles_in_the_plane(rng):
    e = env.PoseActions(env.make(*ROD))
    spec = e.action_spec()
    assert spec["position"].shape == (4, 2) and spec["orientation"].shape == (4,)
    e.reset()
    plant = e.env.plant
    for _ in range(5):
        position = plant.positions() + rng.uniform(-0.001, 0.001, size=(4, 2))
        angle = wrap(plant.heading() + rng.uniform(-0.02, 0.02, size=4) + 2 * np.pi)  # any turn of 2 pi
        e.step({"position": position, "orientation": angle})
        np.testing.assert_allclose(plant.positions(), position, rtol=0, atol=1e-14)
        np.testing.assert_allclose(wrap(plant.heading() - angle), 0.0, atol=1e-13)


def test_mocap_grippers_reach_the_given_orientations_in_3d(rng):
    e = env.PoseActions(env.make(*CABLE))
    assert e.action_spec()["orientation"].shape == (3, 4)
    e.reset()
    plant = e.env.plant
    for _ in range(5):
        position = plant.positions() + rng.uniform(-0.001, 0.001, size=(3, 3))
        turn = quaternion.from_rotation_vector(rng.normal(size=(3, 3)) * 0.01)
        target = quaternion.multiply(turn, plant.heading())
        e.step({"position": position, "orientation": -target})  # -q is the same rotation
        np.testing.assert_allclose(plant.positions(), position, rtol=0, atol=1e-14)
        np.testing.assert_allclose(quaternion.to_matrix(plant.heading()), quaternion.to_matrix(target), atol=1e-12)


def test_the_velocity_of_a_pose_is_the_distance_over_the_period():
    e = env.PoseActions(env.make("kinematic_rotate", ["duration=0.2"]))
    e.reset()
    q = e.env.plant.positions()
    np.testing.assert_allclose(e.velocity(q + 0.001), np.full((4, 2), 0.001 / e.env.control_dt), rtol=1e-9)


@pytest.mark.parametrize("experiment, action, message", [
    (("kinematic_rotate", ["duration=0.2"]), np.zeros((3, 2)),
     "the pose action's position must be finite numbers of shape (4, 2); got shape (3, 2)"),
    (("kinematic_rotate", ["duration=0.2"]), np.full((4, 2), np.nan),
     "the pose action's position must be finite numbers of shape (4, 2); got non-finite numbers"),
    (ROD, np.zeros((4, 2)),
     'this experiment hands the gripper orientation to the policy: a pose action is {"position": (4, 2), '
     '"orientation": (4,)}; got ndarray'),
    (ROD, {"position": np.zeros((4, 2)), "orientation": np.zeros(3)},
     "the pose action's orientation must be finite numbers of shape (4,); got shape (3,)"),
])
def test_a_pose_action_that_does_not_fit_names_what_is_expected(experiment, action, message):
    e = env.PoseActions(env.make(*experiment))
    e.reset()
    with pytest.raises(ActionError) as info:
        e.step(action)
    assert str(info.value) == message
