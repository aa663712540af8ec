"""The kinematic simulator carrying an MSM object: its config, plant, records, figure and video."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import config, runner
from deformbench.config import ConfigError, topology
from deformbench.measures import ObjectMeasure
from deformbench.sim import kinematic

CORNERS = [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]


def _raw(**object_keys) -> dict:
    """A short run of four robots at the corners of a 5 x 5 MSM sheet of side 0.4 m."""
    return {"name": "msm", "duration": 0.05, "dt": 0.001, "simulator": "kinematic",
            "team": {"shape": {"points": [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]},
                     "initial": {"points": CORNERS}},
            "object": {"model": "msm", "kind": "sheet", "length": 0.4, "vertices": 5} | object_keys,
            "record": {"every": 0.01}}


def test_the_default_grasp_is_the_particle_nearest_each_robot():
    assert config.validate(_raw()).grasp == (0, 4, 24, 20)


def test_grasped_particles_follow_their_robots_exactly():
    cfg = config.validate(_raw())
    plant = kinematic.plant(cfg)
    plant.reset(np.array(CORNERS) + 0.01)  # the held particles move onto the robots
    assert np.array_equal(plant.body.x[list(cfg.grasp)], plant.q)
    plant.apply(np.array([[-0.1, 0.0], [0.1, 0.0], [0.1, 0.2], [0.0, 0.0]]))
    for _ in range(7):
        plant.step()
        assert np.array_equal(plant.body.x[list(cfg.grasp)], plant.q)
    assert np.array_equal(plant.body.v[list(cfg.grasp)], plant._v.reshape(4, 2))


def test_an_unloaded_object_at_rest_stays_at_rest():
    plant = kinematic.plant(config.validate(_raw()))
    plant.apply(np.zeros((4, 2)))
    plant.advance(50)
    np.testing.assert_allclose(plant.vertices()[:, :2], plant.body.rest, atol=1e-15)
    assert np.array_equal(plant.rest_vertices()[:, :2], plant.body.rest)


def test_a_run_records_the_object_ghost_and_render_states():
    result = runner.execute(config.validate(_raw()))
    data = result.data
    assert data["object"].shape == (6, 25, 3) and np.all(data["object"][:, :, 2] == 0.0)
    np.testing.assert_array_equal(data["object"][:, [0, 4, 24, 20], :2], data["q"])
    assert data["ghost"].shape == (6, 4, 2)
    assert data["render_state"].shape == (6, 7 * (25 + 8))
    np.testing.assert_array_equal(data["render_state"][:, :75].reshape(6, 25, 3), data["object"])


def test_a_run_records_the_objects_measures_against_its_rest_shape():
    """gamma_obj and its rigid variant are those of the recorded particles against the rest
    grid (ObjectMeasure, as for a MuJoCo object), and the sheet's border never crosses itself."""
    cfg = config.validate(_raw())
    result = runner.execute(cfg)
    data = result.data
    expected = ObjectMeasure(cfg.object.particles(), *topology.boundary(cfg.object), planar=True)(data["object"])
    for key in ObjectMeasure.KEYS:
        np.testing.assert_array_equal(data[key], expected[key])
    assert data["gamma_obj"][0] == pytest.approx(0.0, abs=1e-12) and data["gamma_obj"].max() > 0
    assert result.summary["object_self_intersecting"] == 0
    assert result.summary["gamma_obj_max"] == data["gamma_obj"].max()


@pytest.mark.parametrize("keys, at, fragment", [
    ({"model": "flex"}, "object.model", "point robots carry only MSM objects"),
    ({"young": 1e5}, "object.young", "young is a key of flex objects"),
    ({"kind": "rod"}, "object.kind", "a rod is not an MSM object"),
    ({"kind": "bar", "rows": 1}, "object.mode", "collinear"),
    ({"polygon": [[0, 0], [1, 0], [0, 1]], "kind": "ring"}, "object.polygon", "polygon is for the msm sheet"),
    ({"grasp": [0, 1]}, "object.grasp", "2 grasp particles for a team of 4 robots"),
    ({"drag": 2000.0}, "object.drag", "use drag <= 1000"),
])
def test_a_kinematic_msm_object_refuses(keys, at, fragment):
    with pytest.raises(ConfigError) as exc:
        config.validate(_raw(**keys))
    assert at in str(exc.value) and fragment in str(exc.value)


def test_msm_keys_are_refused_on_a_flex_object():
    raw = {"duration": 0.1, "dt": 0.001, "simulator": "mujoco", "team": {"shape": {"polygon": {"sides": 3}}},
           "object": {"kind": "ring", "alpha": 0.5}}
    with pytest.raises(ConfigError, match=r"object\.alpha.*alpha is a key of msm objects"):
        config.validate(raw)


def test_an_msm_object_is_refused_under_mujoco():
    raw = {"duration": 0.1, "dt": 0.001, "simulator": "mujoco", "team": {"shape": {"polygon": {"sides": 4}}},
           "object": {"model": "msm", "kind": "sheet", "vertices": 5}}
    with pytest.raises(ConfigError, match=r"object\.model.*runs under simulator: kinematic"):
        config.validate(raw)


def test_a_video_without_an_object_is_refused():
    raw = _raw()
    del raw["object"]
    raw["render"] = {"enabled": True}
    with pytest.raises(ConfigError, match=r"render\.enabled.*draws their object"):
        config.validate(raw)


# fast: tests/test_figures.py's snapshot-row test (an object's figure) and test_runner.py's run-folder
# contract (the MSM experiments' folders); this saves a whole MSM run with its figure
@pytest.mark.slow
def test_a_saved_run_has_a_figure_with_the_object(tmp_path):
    result = runner.run(config.validate(_raw()), tmp_path / "run")
    assert result.status == "completed"
    assert (tmp_path / "run" / "figure.png").stat().st_size > 10_000
    assert "object" in np.load(tmp_path / "run" / "timeseries.npz").files


@pytest.mark.slow
def test_the_video_renders_live_and_from_the_folder(tmp_path):
    from deformbench import cli
    from deformbench.physics import render

    if not render.available().available:
        pytest.fail(render.available().reason)
    raw = _raw(drag=5.0) | {"render": {"enabled": True, "fps": 100, "width": 64, "height": 48}}
    runner.run(config.validate(raw), tmp_path / "run")
    live = render.read_video(tmp_path / "run" / "video.mp4")
    assert live.shape == (6, 48, 64, 3)
    assert cli.main(["render", str(tmp_path / "run"), "--output", str(tmp_path / "again.mp4")]) == 0
    assert np.array_equal(render.read_video(tmp_path / "again.mp4"), live)
    assert live[-1].std() > 5  # not a blank frame: floor, particles and grippers drawn


#: A static box and a circle moving at 1 m/s along +y, beside the sheet.
WORLD = {"obstacles": [{"shape": "box", "center": [-0.45, 0.0], "size": [0.1, 0.2], "angle_deg": 30},
                       {"shape": "circle", "center": [0.45, -0.1], "radius": 0.05, "velocity": [0.0, 1.0]}]}


def test_the_display_model_holds_the_worlds_obstacles_the_moving_one_last():
    from deformbench.physics import particles

    cfg = config.validate(_raw() | {"world": WORLD})
    obstacles = cfg.world_geometry.obstacles
    m = particles.compile_model(particles.build(cfg.object.particles(), cfg.N, 64, 48, None, obstacles))
    box, circle = m.geom("obstacle_0"), m.geom("obstacle_1")
    assert box.bodyid[0] == 0 and (box.contype[0], box.conaffinity[0]) == (0, 0)  # static: the world's, no contacts
    assert m.body_mocapid[circle.bodyid[0]] == m.nmocap - 1  # the moving one: the last mocap body
    np.testing.assert_allclose(box.size[:2], [0.05, 0.1])
    np.testing.assert_allclose(m.geom_quat[box.id], [np.cos(np.pi / 12), 0.0, 0.0, np.sin(np.pi / 12)])


def test_the_render_states_carry_the_moving_obstacle_at_each_recorded_time():
    from deformbench.physics import particles
    from deformbench.physics.scene import OBSTACLE_HALF_HEIGHT

    cfg = config.validate(_raw() | {"world": WORLD})
    data = runner.execute(cfg).data
    states = particles.with_obstacles(data["render_state"], data["t"], cfg.world_geometry.obstacles)
    b = data["render_state"].shape[1] // 7
    assert states.shape == (len(data["t"]), 7 * (b + 1))
    np.testing.assert_array_equal(states[:, :3 * b], data["render_state"][:, :3 * b])  # the recorded bodies kept
    np.testing.assert_array_equal(states[:, 3 * b + 3:3 * b + 3 + 4 * b], data["render_state"][:, 3 * b:])
    t = data["t"]
    expected = np.column_stack([np.full_like(t, 0.45), -0.1 + t, np.full_like(t, OBSTACLE_HALF_HEIGHT)])
    np.testing.assert_allclose(states[:, 3 * b:3 * b + 3], expected, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(states[:, -4:], np.tile([1.0, 0.0, 0.0, 0.0], (len(data["t"]), 1)))


@pytest.mark.slow  # two videos; fast: test_the_display_model_holds_the_worlds_obstacles_the_moving_one_last
def test_the_video_draws_the_obstacles_where_the_world_puts_them(tmp_path):
    from deformbench.physics import render

    if not render.available().available:
        pytest.fail(render.available().reason)
    raw = _raw() | {"render": {"enabled": True, "fps": 100, "width": 64, "height": 48}}
    for name, cfg in (("bare", config.validate(raw)), ("world", config.validate(raw | {"world": WORLD}))):
        kinematic.render(cfg, runner.execute(cfg).data, tmp_path / f"{name}.mp4")
    bare, world = (render.read_video(tmp_path / f"{name}.mp4") for name in ("bare", "world"))
    changed = np.abs(world.astype(int) - bare.astype(int)).sum(axis=-1) > 30  # (T, H, W) the obstacles' pixels
    assert changed[0, :, :32].any() and changed[0, :, 32:].any()  # the box on the left, the circle on the right
    rows = [np.flatnonzero(changed[k, :, 40:].any(axis=1)).mean() for k in (0, -1)]  # the circle's image rows
    assert rows[1] < rows[0] - 2  # it moved up the frame (+y) over the run
