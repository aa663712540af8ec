"""config: gravity in the plane of a planar object (``gravity: [g_x, g_y]``, MuJoCo)."""

from __future__ import annotations

import pytest

from deformbench import config
from deformbench.config import ConfigError

ROD = "experiments/paper_fig2_rod.yaml"


def test_gravity_in_the_plane_is_the_scenes_and_keeps_the_rod_in_its_plane():
    spec = config.load(ROD, ["gravity=[0, -9.81]"]).scene_spec()
    assert spec.gravity == (0.0, -9.81, 0.0) and spec.planar and spec.floor is None
    assert config.load(ROD).scene_spec().gravity == (0.0, 0.0, 0.0)  # none by default


@pytest.mark.parametrize("path, sets", [
    (ROD, ["gravity=[0, -9.81]", "floor={friction: 0.5}"]),
    ("experiments/cable_arc.yaml", ["gravity=[0, -9.81]"]),
])
def test_gravity_in_the_plane_with_a_floor_or_a_3d_object_is_refused(path, sets):
    with pytest.raises(ConfigError) as info:
        config.load(path, sets)
    assert ("gravity: gravity in the plane is for a planar object without a floor: remove gravity (a floor or a 3D "
            "object has gravity along -z: floor.gravity)") in str(info.value)


def test_gravity_is_two_numbers():
    with pytest.raises(ConfigError, match="gravity"):
        config.load(ROD, ["gravity=[0, -9.81, 0]"])
