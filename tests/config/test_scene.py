"""Specs validate with messages that say how to fix them; default grasps spread along the object."""

import re

import numpy as np
import pytest

from deformbench import physics
from deformbench.config import topology
from deformbench.config.scene import Floor, GripperSpec, ObjectSpec, SceneSpec
from deformbench.config.topology import ring_length


@pytest.mark.parametrize("kwargs, message", [
    ({"kind": "rope"}, "Input should be 'rod', 'ring', 'sheet', 'cloth', 'cable' or 'bar'"),
    ({"vertices": 2}, "vertices\n  Input should be greater than or equal to 3"),
    ({"kind": "ring", "vertices": 5}, "a ring needs at least 6 vertices, got 5"),
    ({"young": -1.0}, "young\n  Input should be greater than 0"),
    ({"poisson": 0.5}, "poisson\n  Input should be less than 0.5"),
    ({"vertices": 200, "radius": 0.01}, "must exceed 2 * radius"),
    ({"grasp": [0, 0]}, "[0, 0] holds a vertex twice: give one vertex per robot"),
    ({"grasp": [0, 99]}, "vertex 99 is not on this rod: give vertex indices in 0..39"),
    ({"start": {"points": [[0.0, 0.0]] * 3}}, "3 start points for the 40 vertices of this rod"),
    ({"kind": "ring", "start": {"arc_deg": 90.0}}, "an arc start shape is for the rod and the cable, not the ring"),
])
def test_object_spec_rejects_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ObjectSpec(**kwargs)


def test_start_shape_must_keep_edge_lengths():
    bad = np.column_stack([np.linspace(-1, 1, 41), np.zeros(41)])  # twice the rod's length
    with pytest.raises(ValueError, match="resample the start shape"):
        ObjectSpec(start={"points": np.asarray(bad).tolist()}, radius=0.01, young=1e7, vertices=41)


def test_scene_and_gripper_specs_reject_bad_values():
    with pytest.raises(ValueError, match="grippers.actuation: must be one of mocap, position"):
        GripperSpec(actuation="velocity")
    with pytest.raises(ValueError, match="object.grasp: 3 grasp vertices for a team of 4 robots: give one per robot"):
        SceneSpec(object=ObjectSpec(grasp=[0, 10, 20], radius=0.01, young=1e7, vertices=41), robots=4)
    with pytest.raises(ValueError, match="scene.gravity: must stay zero with a floor"):
        SceneSpec(floor=Floor(), gravity=(0, 0, -9.81))
    with pytest.raises(ValueError, match="keep grasp vertices at least 2 apart"):
        physics.build(SceneSpec(object=ObjectSpec(grasp=[0, 1, 20, 40], radius=0.01, young=1e7, vertices=41)))
    with pytest.raises(ValueError, match="not on the sheet's contour"):
        sheet = ObjectSpec(kind="sheet", vertices=5, length=0.5, grasp=[0, 12], radius=0.01, young=1e7)
        physics.build(SceneSpec(object=sheet, robots=2))


def test_default_grasps():
    rod = ObjectSpec(kind="rod", vertices=41, radius=0.01, young=1e7)
    assert topology.default_grasp(rod, 4) == (0, 13, 27, 40)
    ring = ObjectSpec(kind="ring", vertices=40, length=ring_length(0.3, 40), radius=0.01, young=1e7)
    assert topology.default_grasp(ring, 5) == (0, 8, 16, 24, 32)
    sheet = ObjectSpec(kind="sheet", vertices=5, length=0.5, radius=0.01, young=1e7)
    corners = topology.default_grasp(sheet, 4)
    x = topology.rest_vertices(sheet)[list(corners), :2]
    np.testing.assert_allclose(x, [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]])
    assert len(set(topology.default_grasp(sheet, 6))) == 6
