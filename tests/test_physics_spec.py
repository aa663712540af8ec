"""Specs validate with messages that say how to fix them; default grasps spread along the object."""

import re

import numpy as np
import pytest

from deformbench import physics
from deformbench.physics import topology
from deformbench.physics.spec import Floor, GripperSpec, ObjectSpec, SceneSpec


@pytest.mark.parametrize("kwargs, message", [
    ({"kind": "rope"}, "object.kind: must be one of rod, ring, sheet"),
    ({"vertices": 2}, "object.vertices"),
    ({"young": -1.0}, "object.young: must be a finite number > 0"),
    ({"poisson": 0.5}, "object.poisson: must be in"),
    ({"vertices": 200, "radius": 0.01}, "must exceed 2 * radius"),
    ({"grasp": (0, 0)}, "holds a vertex twice"),
    ({"grasp": (0, 99)}, "vertex indices in 0..40"),
    ({"start": np.zeros((3, 2))}, "must have shape (41, 2) or (41, 3)"),
])
def test_object_spec_rejects_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ObjectSpec(**kwargs)


def test_start_shape_must_keep_edge_lengths():
    bad = np.column_stack([np.linspace(-1, 1, 41), np.zeros(41)])  # twice the rod's length
    with pytest.raises(ValueError, match="resample the start shape"):
        ObjectSpec(start=bad)


def test_scene_and_gripper_specs_reject_bad_values():
    with pytest.raises(ValueError, match="grippers.actuation: must be one of mocap, position"):
        GripperSpec(actuation="velocity")
    with pytest.raises(ValueError, match="one grasp vertex per robot"):
        SceneSpec(object=ObjectSpec(grasp=(0, 10, 20)), robots=4)
    with pytest.raises(ValueError, match="scene.gravity: must stay zero with a floor"):
        SceneSpec(floor=Floor(), gravity=(0, 0, -9.81))
    with pytest.raises(ValueError, match="keep grasp vertices at least 2 apart"):
        physics.build(SceneSpec(object=ObjectSpec(grasp=(0, 1, 20, 40))))
    with pytest.raises(ValueError, match="not on the sheet's contour"):
        physics.build(SceneSpec(object=ObjectSpec(kind="sheet", vertices=5, size=0.5, grasp=(0, 12)),
                                robots=2))


def test_default_grasps():
    rod = ObjectSpec(kind="rod", vertices=41)
    assert topology.default_grasp(rod, 4) == (0, 13, 27, 40)
    ring = ObjectSpec(kind="ring", vertices=40, size=0.3)
    assert topology.default_grasp(ring, 5) == (0, 8, 16, 24, 32)
    sheet = ObjectSpec(kind="sheet", vertices=5, size=0.5)
    corners = topology.default_grasp(sheet, 4)
    x = topology.rest_vertices(sheet)[list(corners), :2]
    np.testing.assert_allclose(x, [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]])
    assert len(set(topology.default_grasp(sheet, 6))) == 6
