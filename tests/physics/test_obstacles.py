"""The world's obstacles in the MuJoCo testbed: columns the object collides with, moving ones
moved at every step, and the object_obstacle counter from the contacts MuJoCo solved."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from deformbench import config, runner, world
from deformbench.physics import scene as names
from tests.support import shortened, write

#: A 21-vertex rod held at its ends (x = -0.5 and 0.5, y = 0) and carried +y at 0.1 m/s for 1 s;
#: a column of radius 0.02 m stands 0.035 m in front of its middle; a box rides +y beside it.
PUSHED = """\
simulator: mujoco
duration: 1.0
dt: 0.002
control_dt: 0.01
team:
  shape: {points: [[0, 0], [1, 0]]}
controller: {gain: 1.0}
phases: [{strategy: standard, centroid_velocity: [0.0, 0.1]}]
object: {kind: rod, vertices: 21}
world:
  obstacles:
    - {shape: circle, center: [0.0, 0.06], radius: 0.02}
    - {shape: box, size: [0.05, 0.03], angle_deg: 30, waypoints: [{t: 0, at: [0.3, -0.2]}, {t: 0.5, at: [0.3, -0.1]}]}
record: {every: 0.02}
render: {enabled: false}
"""


@pytest.fixture(scope="module")
def pushed(tmp_path_factory):
    cfg = config.load(write(tmp_path_factory.mktemp("obstacles"), PUSHED))
    return cfg, runner.execute(cfg)


def test_a_column_stops_the_rod_pushed_against_it_and_the_rod_bends_around_it(pushed):
    cfg, result = pushed
    data, column = result.data, cfg.world_geometry.obstacles[0]
    gap = np.array([column.signed_distance(obj[:, :2], t).min() for obj, t in zip(data["object"], data["t"])])
    r = cfg.object.radius
    assert gap.min() > 0.95 * r  # the tube touches the column and goes no deeper than 5 % of its radius
    assert np.all(data["q"][-1, :, 1] == pytest.approx(0.1))  # the grippers went on
    assert data["object"][-1, 10, 1] == pytest.approx(0.06 - 0.02 - r, abs=0.05 * r)  # the middle stayed at the column
    touching = gap < 1.05 * r
    assert touching[-1] and not touching[0]


def test_the_object_obstacle_counter_is_the_samples_with_a_solved_contact(pushed):
    cfg, result = pushed
    contact = result.data["obstacle_contact"]
    assert contact.dtype == np.int8 and contact.shape == result.data["t"].shape
    assert result.summary["violations"]["object_obstacle"] == int(contact.sum()) > 10
    assert contact[0] == 0 and contact[-1] == 1  # from rest out of reach to held against the column
    # the geometric test a kinematic run uses counts none: no vertex goes inside
    geometric = {k: v for k, v in result.data.items() if k != "obstacle_contact"}
    assert not world.flags(geometric, cfg.world_geometry, 0.0)["object_obstacle"].any()


def test_a_moving_obstacle_is_where_its_motion_says_at_every_sample(pushed):
    cfg, result = pushed
    box = cfg.world_geometry.obstacles[1]
    model = config_model(cfg)
    body = model.body(names.obstacle(1)).id
    k = model.body_mocapid[body]
    column = model.nq + 3 * k  # render_state: qpos, then 3 numbers per mocap position
    at = result.data["render_state"][:, column:column + 3]
    np.testing.assert_array_equal(at[:, :2], box.motion.at(result.data["t"]))
    assert np.all(at[:, 2] == at[0, 2]) and at[-1, 1] == -0.1  # held after its last waypoint
    static = model.body(0)  # the column is a geom of the world body
    assert model.geom(names.obstacle(0)).bodyid == static.id


def test_obstacles_are_columns_that_collide_with_the_object_and_pads_only(pushed):
    cfg, _ = pushed
    model = config_model(cfg)
    for k, o in enumerate(cfg.world_geometry.obstacles):
        g = model.geom(names.obstacle(k))
        assert (g.contype, g.conaffinity) == names.OBSTACLE_BITS
        assert g.type == (mujoco.mjtGeom.mjGEOM_CYLINDER if o.shape == "circle" else mujoco.mjtGeom.mjGEOM_BOX)
        half = g.size[1] if o.shape == "circle" else g.size[2]
        standing = g.pos[2] if not o.motion.moves else model.body(names.obstacle(k)).pos[2]
        assert half == names.OBSTACLE_HALF_HEIGHT and standing == half  # on z = 0, up to 2 half
    flex = (model.flex_contype[0], model.flex_conaffinity[0])
    pad = names.JAW_BITS
    assert names.OBSTACLE_BITS[0] & flex[1] and pad[0] & names.OBSTACLE_BITS[1]  # object and pads
    assert not names.OBSTACLE_BITS[0] & pad[1]


def config_model(cfg) -> mujoco.MjModel:
    from deformbench import physics

    return physics.build(cfg.scene_spec()).compile()


def test_the_shipped_ring_between_columns_runs_shortened_and_records_its_contacts():
    result = runner.execute(shortened("obstacle_ring_mujoco", 0.05))
    assert result.status == "completed" and result.data["obstacle_contact"].shape == result.data["t"].shape
    assert set(result.summary["violations"]) == set(world.COUNTERS)


# fast: the shortened run above and test_a_column_stops_the_rod_pushed_against_it... (the contacts)
@pytest.mark.slow
def test_the_filter_keeps_the_bases_off_the_columns_and_without_it_one_is_held_at_a_column():
    """experiments/obstacle_ring_mujoco.yaml's claim: with the safety filter no base comes within
    team.radius of a column and the whole ring is carried through the gap (the columns stand at
    x = 0.6); without it a base drives into a column, whose body disc holds it there (the disc's
    contacts are counted), and the team ends behind the filtered one."""
    kept = runner.execute(shortened("obstacle_ring_mujoco", 1.0))
    free = runner.execute(shortened("obstacle_ring_mujoco", 1.0, ["safety=null"]))
    assert kept.summary["violations"]["robot_obstacle"] == 0 < free.summary["violations"]["robot_obstacle"]
    assert kept.data["object"][-1, :, 0].min() > 0.6 and kept.data["centroid"][-1, 0] > 0.8
    assert free.data["centroid"][-1, 0] < kept.data["centroid"][-1, 0] - 0.05
