"""grippers.hold_edge: the grippers clamp a whole side of a sheet or cloth, each its run of it."""

import numpy as np
import pytest

from deformbench import config, physics
from deformbench.config import topology
from deformbench.physics import GripperSpec, ObjectSpec, SceneSpec
from tests.support import invalid

CLOTH = ObjectSpec(kind="cloth", length=0.4, vertices=8, radius=0.003, young=1e5, mass=0.1, damping=0.05, height=0.5)
SHEET = ObjectSpec(kind="sheet", vertices=6, length=0.4, young=1e5, radius=0.01)
#: A 3D experiment: two grippers hold a cloth's top side in the air (no floor, gravity on).
CURTAIN = {"simulator": "mujoco", "duration": 0.1, "dt": 0.002,
           "team": {"shape": {"points": [[1, 0, 0], [-1, 0, 0]]}},
           "object": {"kind": "cloth", "length": 0.4, "vertices": 8, "height": 0.5},
           "floor": {"enabled": False}, "grippers": {"hold_edge": "top", "orientation_gain": 0.0}}


def steps(plant, n: int) -> None:
    for _ in range(n):
        plant.step()


def test_each_gripper_clamps_its_run_of_the_side_from_its_middle():
    scene = physics.build(SceneSpec(object=CLOTH, robots=2, grippers=GripperSpec(hold_edge="top"),
                                    gravity=(0.0, 0.0, -9.81)))
    top = topology.side(CLOTH, "top")  # ix * 8 + 7, ix from 7 down to 0
    assert top.tolist() == [63, 55, 47, 39, 31, 23, 15, 7]
    assert scene.grasp == (47, 23)  # the runs' middles, each the one nearer the side's middle
    # the rest of its run, then the grasp vertex's neighbour inward (iy = 6)
    assert scene.clamped.tolist() == [[47, 63, 55, 39, 46], [23, 31, 15, 7, 22]]


def test_every_vertex_of_the_held_side_stays_at_its_gripper_while_the_cloth_hangs():
    spec = SceneSpec(object=CLOTH, robots=2, grippers=GripperSpec(hold_edge="top"), gravity=(0.0, 0.0, -9.81),
                     ghosts=False)
    plant = physics.SpatialPlant(physics.build(spec))
    plant.apply(np.zeros((2, 3)))
    top = topology.side(CLOTH, "top")
    rest = plant.vertices()[top]
    worst = 0.0
    for _ in range(5):  # 0.6 s: the cloth falls from flat and swings below its held side
        steps(plant, 120)
        worst = max(worst, float(np.abs(plant.vertices()[top] - rest).max()))
        assert plant.grasp_error().max() < 1e-5
    assert worst < 1e-5  # m: each side vertex at its rest offset from its (still) gripper
    assert plant.vertices()[:, 2].min() < 0.5 - 0.2  # the far side hangs below the held one


def test_a_held_sheet_side_moves_with_its_grippers():
    spec = SceneSpec(object=SHEET, robots=2, grippers=GripperSpec(hold_edge="bottom"))
    plant = physics.MujocoPlant(physics.build(spec))
    assert plant.scene.clamped.tolist() == [[6, 0, 12], [24, 18, 30]]  # no inward neighbour in the plane
    plant.apply(np.array([[0.0, 0.02], [0.0, 0.02]]), omega=np.zeros(2))  # the side carried along y
    steps(plant, 100)
    plant.apply(np.zeros((2, 2)), omega=np.zeros(2))  # then held: the lag of a moving mocap grasp (MUJOCO4.md) is gone
    steps(plant, 50)
    bottom = topology.side(SHEET, "bottom")
    assert plant.positions()[:, 1] == pytest.approx([-0.196, -0.196], abs=2e-4)
    np.testing.assert_allclose(plant.vertices()[bottom, 1], plant.positions()[0, 1], atol=1e-5)
    assert plant.grasp_error().max() < 1e-5


def test_hold_edge_from_yaml_reaches_the_scene_and_records_every_clamped_vertex():
    cfg = config.validate(CURTAIN)
    assert cfg.scene_spec().grippers.hold_edge == "top"
    assert cfg.record_sizes()["K"] == 5  # 8 / 2 side vertices and the inward neighbour


@pytest.mark.parametrize("change, message", [
    ({"grippers": {"hold_edge": "front"}},
     "grippers.hold_edge: must be 'bottom', 'right', 'top' or 'left', got 'front'"),
    ({"object": {"kind": "cloth", "length": 0.4, "vertices": 9, "height": 0.5}},
     "grippers.hold_edge: top: its 9 vertices do not split evenly among 2 grippers: give object.vertices a "
     "multiple of 2"),
    ({"object": {"kind": "cloth", "length": 0.4, "vertices": 8, "height": 0.5, "grasp": [7, 63]}},
     "object.grasp: grippers.hold_edge: top places the grasps along that side: remove object.grasp"),
])
def test_a_bad_held_edge_is_refused_naming_the_key(change, message):
    assert message in invalid({**CURTAIN, **change, "grippers": {**CURTAIN["grippers"], **change.get("grippers", {})}})


def test_a_held_edge_on_a_rod_or_under_a_pin_is_refused():
    rod = {**CURTAIN, "team": {"shape": {"points": [[0, 0], [1, 0]]}}, "object": {"kind": "rod"}, "floor": None}
    assert invalid(rod).endswith("grippers.hold_edge: a rod has no sides: hold_edge is for a sheet or a cloth "
                                 "(remove it, or choose the vertices with object.grasp)")
    with pytest.raises(ValueError, match="grippers.hold_edge: a pin holds one vertex, an edge is clamped whole"):
        GripperSpec(grasp="pin", hold_edge="top")
