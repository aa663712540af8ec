"""The world section and team.radius: their defaults, the geometry they build, and every bad
section refused with the key it names."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from deformbench import config, timeseries
from deformbench.config import ConfigError
from tests.support import invalid

RAW = {"name": "w", "duration": 0.1, "dt": 0.01, "simulator": "kinematic",
       "team": {"shape": {"polygon": {"sides": 3}}, "initial": {"points": [[0, 0], [1, 0], [0, 1]]}}}
CIRCLE = {"shape": "circle", "center": [1.0, 2.0], "radius": 0.5}


def _with(world: dict, **top) -> dict:
    """RAW with the world section ``world`` and the top-level keys ``top``."""
    return copy.deepcopy(RAW) | {"world": world} | top


def _obstacle(obstacle: dict) -> dict:
    return _with({"obstacles": [obstacle]})


def test_no_world_and_point_robots_by_default():
    cfg = config.validate(copy.deepcopy(RAW))
    assert cfg.world is None and cfg.world_geometry is None and cfg.team.radius is None  # points


def test_a_circle_box_and_bounds_build_their_geometry():
    box = {"shape": "box", "center": [0.0, 0.0], "size": [2.0, 1.0], "angle_deg": 90.0, "velocity": [0.5, 0.0]}
    cfg = config.validate(_with({"obstacles": [CIRCLE, box], "bounds": {"min": [-3, -4], "max": [3, 4]}}))
    circle, moving = cfg.world_geometry.obstacles
    assert circle.shape == "circle" and circle.radius == 0.5 and not circle.motion.moves
    assert np.array_equal(circle.motion.at(7.0), [1.0, 2.0])
    assert moving.shape == "box" and np.array_equal(moving.half, [1.0, 0.5]) and moving.angle == math.pi / 2
    assert moving.motion.moves and np.array_equal(moving.motion.at(2.0), [1.0, 0.0])
    bounds = cfg.world_geometry.bounds
    assert np.array_equal(bounds.lo, [-3.0, -4.0]) and np.array_equal(bounds.hi, [3.0, 4.0])


def test_waypoints_place_the_centre_at_their_times():
    path = [{"t": 0, "at": [0.0, 0.0]}, {"t": 1.0, "at": [2.0, 0.0]}, {"t": 3.0, "at": [2.0, 4.0]}]
    motion = config.validate(_obstacle({"shape": "circle", "radius": 0.1, "waypoints": path})
                             ).world_geometry.obstacles[0].motion
    assert np.array_equal(motion.at(np.array([0.0, 1.0, 3.0, 0.5, 2.0, 10.0])),
                          [[0, 0], [2, 0], [2, 4], [1, 0], [2, 2], [2, 4]])


def test_team_radius_is_read():
    raw = copy.deepcopy(RAW)
    raw["team"]["radius"] = 0.25
    assert config.validate(raw).team.radius == 0.25


@pytest.mark.parametrize("obstacle, message", [
    ({"shape": "circle", "center": [0, 0]},
     "world.obstacles[0].radius: missing: a circle needs radius (circle: its radius, m)"),
    ({"shape": "box", "center": [0, 0]},
     "world.obstacles[0].size: missing: a box needs size (box: its sides [w, h] along its own axes, m)"),
    (CIRCLE | {"size": [1, 1]}, "world.obstacles[0].size: size is a key of a box, and shape is circle: remove it"),
    ({"shape": "box", "center": [0, 0], "size": [1, 1], "radius": 1},
     "world.obstacles[0].radius: radius is a key of a circle, and shape is box: remove it"),
    ({"shape": "triangle", "center": [0, 0]}, "world.obstacles[0].shape: must be 'circle' or 'box', got 'triangle'"),
    ({"shape": "circle", "radius": 1}, "world.obstacles[0].center: missing: give the obstacle's center [x, y] "
                                       "(or its waypoints)"),
    (CIRCLE | {"waypoints": [{"t": 0, "at": [0, 0]}]},
     "world.obstacles[0].center: waypoints place the obstacle at every time: remove center"),
    ({"shape": "circle", "radius": 1, "velocity": [1, 0], "waypoints": [{"t": 0, "at": [0, 0]}]},
     "world.obstacles[0].velocity: waypoints place the obstacle at every time: remove velocity"),
    ({"shape": "circle", "radius": 1, "waypoints": [{"t": 1, "at": [0, 0]}, {"t": 0.5, "at": [1, 0]}]},
     "world.obstacles[0].waypoints[1].t: 0.5 s does not come after 1 s: give increasing times"),
    (CIRCLE | {"colour": "red"}, "world.obstacles[0].colour: unknown key; allowed here: shape, center, radius, "
                                 "size, angle_deg, velocity, waypoints"),
    (CIRCLE | {"center": [0, 0, 1]}, "world.obstacles[0].center: takes at most 2 items, got 3"),
    (CIRCLE | {"radius": 0}, "world.obstacles[0].radius: must be > 0, got 0"),
])
def test_a_bad_obstacle_is_refused_naming_its_key(obstacle, message):
    assert invalid(_obstacle(obstacle)) == f"<config>: {message}"


def test_bounds_with_max_not_above_min_areinvalid():
    assert invalid(_with({"bounds": {"min": [0, 0], "max": [1, 0]}})) == (
        "<config>: world.bounds.max[1]: max y = 0 is not above min y = 0: give max above min on both axes")


def test_a_world_around_a_3d_team_isinvalid():
    raw = _with({"obstacles": [CIRCLE]})
    raw["team"] = {"shape": {"points": [[0, 0, 0], [1, 0, 0], [0, 1, 1]]},
                   "initial": {"points": [[0, 0, 0], [1, 0, 0], [0, 1, 1]]}}
    assert invalid(raw) == ("<config>: world: a world is planar (obstacles and bounds [x, y]) and this team is "
                             "3D: remove the world section or give team.shape 2D points")


def test_a_negative_radius_isinvalid():
    raw = copy.deepcopy(RAW)
    raw["team"]["radius"] = -0.1
    assert invalid(raw) == "<config>: team.radius: must be >= 0, got -0.1"


def test_obstacles_in_the_mujoco_testbed_are_the_scenes_and_bounds_are_counted():
    path = "experiments/paper_fig2_rod.yaml"
    held = config.load(path, ["world={obstacles: [{shape: circle, center: [0, 0.3], radius: 0.1}]}"])
    (column,) = held.scene_spec().obstacles
    assert column.shape == "circle" and column.radius == 0.1 and np.array_equal(column.motion.at(0.0), [0.0, 0.3])
    assert "obstacle_contact" in timeseries.recorded(held)
    bounded = config.load(path, ["world={bounds: {min: [-5, -5], max: [5, 5]}}"])
    assert bounded.world_geometry.obstacles == () and np.array_equal(bounded.world_geometry.bounds.hi, [5.0, 5.0])
    assert bounded.scene_spec().obstacles == () and "obstacle_contact" not in timeseries.recorded(bounded)
    with pytest.raises(ConfigError) as info:  # a 3D object
        config.load("experiments/cloth_lift.yaml",
                    ["world={obstacles: [{shape: circle, center: [0, 0], radius: 0.1}]}"])
    assert str(info.value).startswith("experiments/cloth_lift.yaml: world.obstacles: obstacles stand around a planar "
                                      "object; a cloth has none yet")


def test_the_resolved_config_of_a_world_validates_again():
    raw = _with({"obstacles": [CIRCLE, {"shape": "box", "size": [1, 1], "waypoints": [{"t": 0, "at": [0, 0]}]}],
                 "bounds": {"min": [-1, -1], "max": [1, 1]}})
    cfg = config.validate(raw)
    again = config.validate(cfg.model_dump(mode="json", exclude_none=True))
    assert again.world == cfg.world and again.team.radius is None
