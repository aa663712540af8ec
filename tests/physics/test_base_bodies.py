"""The actuated bases' body discs in MuJoCo (team.dynamics under simulator: mujoco): each base
carries a disc of radius team.radius (docs/dynamics.md, "In MuJoCo") that collides with the
obstacles and the other bases, never the object, and the robot_obstacle and robot_collisions
counters of a run on bases are the discs' solved contacts.

The discs are driven with the grasp switched off (each base free of the ring of
actuated_ring.yaml, as tests/physics/test_bases.py does), so what stops a base is its disc."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from deformbench import config, physics, runner, timeseries, world
from deformbench.physics import scene
from tests.support import EXPERIMENTS, free_plant, shortened

RAW = config.read(EXPERIMENTS / "actuated_ring.yaml")
#: The discs' radius (team.radius), m; the column's centre and radius, m, 0.25 m out along +x
#: from base 0 (the ring's vertex 0, at (0.25, 0)).
RADIUS, COLUMN, COLUMN_RADIUS = 0.04, (0.5, 0.0), 0.05


def _raw(radius: float | None = RADIUS, column: bool = True) -> dict:
    raw = copy.deepcopy(RAW)
    raw["team"]["radius"] = radius
    if column:
        raw["world"] = {"obstacles": [{"shape": "circle", "center": list(COLUMN), "radius": COLUMN_RADIUS}]}
    return raw


def _drive(plant: physics.MujocoPlant, velocity: np.ndarray, seconds: float) -> list[tuple[int, int]]:
    """Hold the velocity commands (N, 2) for ``seconds`` (the bases track them within 2 m/s^2);
    the plant's :meth:`base_contacts` after every 0.01 s."""
    plant.apply(velocity)
    seen = []
    for _ in range(int(round(seconds / 0.01))):
        plant.advance(5)
        seen.append(tuple(int(x) for x in plant.base_contacts()))
    return seen


def test_a_base_driven_into_a_column_stops_at_its_disc_radius():
    plant = free_plant(_raw())
    v = np.zeros((plant.N, 2))
    v[0] = (0.3, 0.0)
    seen = _drive(plant, v, 2.0)  # 0.6 m of travel asked, 0.16 m free
    stop = COLUMN[0] - COLUMN_RADIUS - RADIUS
    assert plant.positions()[0, 0] == pytest.approx(stop, abs=1e-3)
    assert plant.positions()[0, 1] == pytest.approx(0.0, abs=1e-6)
    assert seen[0] == (0, 0) and seen[-1] == (0, 1)  # out of reach, then held against the column


def test_two_bases_driven_together_stop_their_two_radii_apart():
    plant = free_plant(_raw(column=False))
    q = plant.positions()
    toward = (q[1] - q[0]) / np.linalg.norm(q[1] - q[0])
    v = np.zeros((plant.N, 2))
    v[0], v[1] = 0.2 * toward, -0.2 * toward
    seen = _drive(plant, v, 1.5)  # 0.29 m apart, 0.6 m of closing asked
    assert np.linalg.norm(plant.positions()[1] - plant.positions()[0]) == pytest.approx(2 * RADIUS, abs=1e-3)
    assert seen[0] == (0, 0) and seen[-1] == (1, 0)


def test_a_base_disc_meets_the_obstacles_and_other_bases_but_not_the_object_or_floor():
    model = physics.build(config.validate(_raw()).scene_spec()).compile()
    disc = model.geom(scene.base_body(0))
    assert disc.type == mujoco.mjtGeom.mjGEOM_CYLINDER and disc.size[0] == RADIUS
    assert disc.bodyid == model.body(scene.gripper(0)).id
    bits = (int(disc.contype[0]), int(disc.conaffinity[0]))
    assert bits == scene.BASE_BITS

    def meet(a, b):
        return bool(a[0] & b[1] or b[0] & a[1])

    flex = (int(model.flex_contype[0]), int(model.flex_conaffinity[0]))
    assert meet(bits, scene.OBSTACLE_BITS) and meet(bits, bits)
    assert not any(meet(bits, other) for other in (flex, scene.FLOOR_BITS, scene.JAW_BITS, scene.FLEX_BITS))
    assert meet(scene.OBSTACLE_BITS, scene.FLEX_BITS) and meet(scene.OBSTACLE_BITS, scene.JAW_BITS)  # as before


def test_a_base_disc_is_the_palms_radius_without_a_team_radius():
    model = physics.build(config.validate(_raw(radius=None)).scene_spec()).compile()
    assert model.geom(scene.base_body(3)).size[0] == physics.GripperSpec.SIZE == 0.03


def test_a_unicycle_base_carries_its_disc_on_its_axle():
    raw = _raw()
    raw["team"]["dynamics"] = {"model": "unicycle", "offset": 0.05}
    model = physics.build(config.validate(raw).scene_spec()).compile()
    disc = model.geom(scene.base_body(0))
    assert disc.bodyid == model.body(f"{scene.gripper(0)}_axle").id and disc.size[0] == RADIUS


def test_a_run_on_bases_records_the_discs_contacts():
    cfg = shortened("actuated_ring", 0.02)
    assert {"base_contact", "base_obstacle_contact"} <= set(timeseries.recorded(cfg))
    data = runner.execute(cfg).data
    for key in ("base_contact", "base_obstacle_contact"):
        assert data[key].dtype == np.int8 and data[key].shape == data["t"].shape and not data[key].any()


def test_the_counters_of_a_run_on_bases_are_its_discs_contacts():
    """Discs that touch count where the robots' points are far apart, and discs that do not
    count nothing where the points' radius says they overlap."""
    column = world.Obstacle(world.Motion.static([1.0, 0.0]), radius=0.1)
    data = {"t": np.array([0.0, 0.1]), "q": np.array([[[0.0, 0.0], [2.0, 0.0]], [[0.95, 0.0], [1.0, 0.0]]]),
            "base_contact": np.array([1, 0], np.int8), "base_obstacle_contact": np.array([1, 0], np.int8)}
    data["distance"] = np.linalg.norm(data["q"][:, :, None] - data["q"][:, None], axis=-1)
    flags = world.flags(data, world.World((column,)), 0.05)
    assert flags["robot_collisions"].tolist() == [True, False]
    assert flags["robot_obstacle"].tolist() == [True, False]
    points = {k: v for k, v in data.items() if not k.startswith("base_")}
    geometric = world.flags(points, world.World((column,)), 0.05)
    assert geometric["robot_collisions"].tolist() == [False, True]
    assert geometric["robot_obstacle"].tolist() == [False, True]
