"""3D teams from experiment files: loading, the strategies they select, bad input, and the
recorded outputs of a run (q, u (T, N, 3), H (T, 3, 3), rotation (T, 3))."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from deformbench import config, control, runner, shape
from deformbench.config import ConfigError
from deformbench.env import make
from deformbench.env.build import build_controller
from tests.support import refused, write

#: A 3D team of five robots: a square with an apex (a pyramid), from a random start in a cube.
BASE = """duration: 4.0
dt: 0.01
team:
  shape: {points: [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1]]}
  initial: {random: {spread: 2.0, center: [0, 0, 1]}}
"""


def load(tmp_path, text, sets=()):
    return config.load(write(tmp_path, text), sets)


def error(tmp_path, text, sets=()) -> str:
    with pytest.raises(ConfigError) as info:
        load(tmp_path, text, sets)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_points_with_three_coordinates_make_a_3d_team(tmp_path):
    cfg = load(tmp_path, BASE + """phases:
  - {until: 1.0, strategy: standard}
  - {until: 2.0, strategy: fix_size, size: 1.2}
  - {until: 3.0, strategy: rotate, angle_deg: 30, axis: [1, 0, 0], k_r: -2.0}
  - {until: 3.5, strategy: spin, rate_deg_s: 20, axis: [0, 0, 2], centroid_velocity: [0, 0, 0.1]}
  - {strategy: track, size: 0.8, angle_deg: 45, axis: [0, 1, 0]}
""")
    assert (cfg.N, cfg.dim, cfg.team.shape.c.shape) == (5, 3, (5, 3))
    laws = build_controller(cfg).controllers
    kinds = [control.Standard, control.FixSize3, control.Rotate3, control.Spin3, control.Track3]
    assert [type(law) for law in laws] == kinds
    np.testing.assert_allclose(laws[2].target, shape.rotation([1, 0, 0], math.radians(30)), atol=1e-15)
    assert laws[2].k_r == -2.0
    np.testing.assert_allclose(laws[3].omega, [0, 0, math.radians(20)], atol=1e-15)
    np.testing.assert_array_equal(laws[3].centroid_velocity, [0, 0, 0.1])
    s_1 = 0.8 / math.sqrt(cfg.team.shape.geometry.c_s / 5)
    np.testing.assert_allclose(laws[4].H1, s_1 * shape.rotation([0, 1, 0], math.radians(45)), atol=1e-15)


def test_a_target_rotation_matrix_is_taken_exactly_orthonormal(tmp_path):
    R = shape.rotation([1, 2, 3], 0.7)
    rows = np.round(R, 8).tolist()  # written to 8 decimals
    cfg = load(tmp_path, BASE + f"phases: [{{strategy: rotate, rotation: {json.dumps(rows)}}}]\n")
    target = build_controller(cfg).controllers[0].target
    np.testing.assert_allclose(target @ target.T, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(target, R, atol=1e-8)


@pytest.mark.parametrize("body, fragment", [
    (BASE.replace("[0, 0, 1]]}", "[0, 0]]}"),
     "team.shape.points[4]: desired point 4 has 2 coordinates but desired point 0 has 3"),
    (BASE.replace("{random: {spread: 2.0, center: [0, 0, 1]}}", "{points: [[0, 0], [1, 0], [0, 1], [1, 1], [2, 2]]}"),
     "team.initial.points: team.initial.points has 2 coordinates but the team is a 3D team (desired "
     "points [x, y, z]): give 3"),
    (BASE.replace("center: [0, 0, 1]", "center: [0, 0]"),
     "team.initial.random.center: team.initial.random.center has 2 coordinates but the team is a 3D team"),
    (BASE + "phases: [{strategy: rotate, angle_deg: 30}]\n",
     "phases[0].axis: a 3D team needs the axis of the rotation: add axis: [x, y, z]"),
    (BASE + "phases: [{strategy: spin, rate_deg_s: 30}]\n",
     "phases[0].axis: a 3D team needs the axis of the spin: add axis: [x, y, z]"),
    (BASE + "phases: [{strategy: track, size: 1.0, angle_deg: 10}]\n",
     "phases[0].axis: a 3D team needs the axis of the rotation"),
    (BASE + "phases: [{strategy: rotate, angle_deg: 30, axis: [0, 0, 0]}]\n",
     "phases[0].axis: axis has zero length: give a direction such as [0, 0, 1]"),
    (BASE + "phases: [{strategy: rotate, angle_deg: 30, axis: [0, 1]}]\n",
     "phases[0].axis: needs at least 3 items, got 2"),
    (BASE + "phases: [{strategy: rotate}]\n",
     "phases[0].angle_deg: missing: the target angle_deg (or, for a 3D team, a rotation matrix)"),
    (BASE + "phases: [{strategy: rotate, angle_deg: 10, rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}]\n",
     "phases[0].rotation: give the target as angle_deg (with axis in 3D) or as rotation, not both"),
    (BASE + "phases: [{strategy: rotate, rotation: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}]\n",
     "phases[0].rotation: rotation is a reflection (det < 0)"),
    (BASE + "phases: [{strategy: rotate, rotation: [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]}]\n",
     "phases[0].rotation: rotation is not orthonormal (R R^T - I up to 0.1)"),
    (BASE + "phases: [{strategy: standard, centroid_velocity: [0, 1]}]\n",
     "phases[0].centroid_velocity: centroid_velocity has 2 coordinates but the team is a 3D team"),
    (BASE + "noise: {bias: {robot: 1, velocity: [0.1, 0]}}\n",
     "noise.bias.velocity: noise.bias.velocity has 2 coordinates but the team is a 3D team"),
])
def test_bad_3d_input_is_one_located_line(tmp_path, body, fragment):
    assert fragment in error(tmp_path, body)


PLANAR = BASE.replace("[[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1]]",
                      "[[1, 0], [0, 1], [-1, 0], [0, -1], [0.5, 0.5]]").replace("center: [0, 0, 1]", "center: [0, 0]")


@pytest.mark.parametrize("phase, fragment", [
    ("{strategy: rotate, angle_deg: 30, axis: [0, 0, 1]}",
     "phases[0].axis: a planar team turns about z: remove axis"),
    ("{strategy: spin, rate_deg_s: 3, axis: [0, 0, 1]}", "phases[0].axis: a planar team turns about z"),
    ("{strategy: rotate, rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}",
     "phases[0].rotation: a planar team's target is angle_deg: rotation is for 3D teams"),
    ("{strategy: track, size: 1.0, k_r: -1.0}", "phases[0].k_r: a planar team tracks H_1 by eq. 28"),
    ("{strategy: standard, centroid_velocity: [0, 0, 1]}",
     "centroid_velocity has 3 coordinates but the team is a planar team (desired points [x, y]): give 2"),
])
def test_3d_options_on_a_planar_team_are_refused(tmp_path, phase, fragment):
    assert fragment in error(tmp_path, PLANAR + f"phases: [{phase}]\n")


def test_the_cli_gives_one_line_and_exit_2(tmp_path, capsys):
    path = write(tmp_path, BASE + "phases: [{strategy: rotate, angle_deg: 30}]\n")
    refused(capsys, "run", path, "--out", tmp_path / "r", fragments=["add axis: [x, y, z]"])


def test_a_3d_run_records_3d_outputs(tmp_path):
    """q, u (T, N, 3), H (T, 3, 3) with rotation (T, 3) its rotation vector, no alpha_h; the
    random start lies in the cube around the centre; summary.json gives the final rotation."""
    cfg_text = BASE + """controller: {gain: 4.0}
phases:
  - {until: 2.0, strategy: standard}
  - {strategy: rotate, angle_deg: 40, axis: [1, 1, 0], k_r: -3.0}
"""
    cfg = load(tmp_path, cfg_text, ["record.every=0.1"])
    result = runner.execute(cfg)
    data, T = result.data, 41
    assert str(result.status) == "completed"
    assert data["q"].shape == data["u"].shape == (T, 5, 3)
    assert data["H"].shape == (T, 3, 3) and data["rotation"].shape == (T, 3) and data["centroid"].shape == (T, 3)
    assert "alpha_h" not in data
    assert np.all(np.abs(data["q"][0] - [0, 0, 1]) <= 1.0)
    S = cfg.team.shape.geometry
    for k in (0, 20, 40):
        f = S.fit(data["q"][k])
        np.testing.assert_allclose(data["H"][k], f.H, atol=1e-12)
        R = shape.rotation(data["rotation"][k], np.linalg.norm(data["rotation"][k]))
        np.testing.assert_allclose(R, f.H / f.s_h, atol=1e-9)
    target = shape.rotation([1, 1, 0], math.radians(40))
    start, final = (data["H"][k] / data["s_h"][k] for k in (20, 40))
    error = [np.linalg.norm(shape.rotation_vector(target @ R.T)) for R in (start, final)]
    assert error[1] / error[0] == pytest.approx((1 - 3.0 * 0.01) ** 200, rel=0.02)  # S2 at the shape, by Euler
    # S2 keeps the scale to first order: Euler's growth of s_h halves with the step
    growth = [data["s_h"][-1] / data["s_h"][20] - 1]
    half = runner.execute(config.load(write(tmp_path, cfg_text), ["record.every=0.1", "dt=0.005"])).data
    growth.append(half["s_h"][-1] / half["s_h"][20] - 1)
    assert 0 < growth[0] < 0.05 and growth[0] / growth[1] == pytest.approx(2.0, rel=0.05)
    assert np.all(data["distance"] >= data["distance_lower"] - 1e-9)  # Prop. 3
    assert np.all(data["distance"] <= data["distance_upper"] + 1e-9)
    s = result.summary
    assert s["dimension"] == 3 and "alpha_h_final_deg" not in s
    assert s["rotation_final_deg"] == pytest.approx(math.degrees(np.linalg.norm(data["rotation"][-1])))
    np.testing.assert_allclose(s["rotation_axis_final"], data["rotation"][-1] / np.linalg.norm(data["rotation"][-1]))


def test_the_environment_observes_the_rotation_of_a_3d_team(tmp_path):
    path = write(tmp_path, BASE + "phases: [{strategy: spin, rate_deg_s: 30, axis: [0, 0, 1]}]\n")
    env = make(str(path))
    spec = env.observation_spec()
    assert set(spec) == {"q", "t", "c", "gamma", "s_d", "rotation"}
    assert spec["q"].shape == (5, 3) and spec["rotation"].shape == (3,)
    first = env.reset()
    policy = env.default_policy()
    step = env.step(policy(first))
    f = env.task.shape.fit(step.observation["q"])
    np.testing.assert_allclose(step.observation["rotation"], f.rotation)
    # the first episode is bit for bit the run of the same seed
    result = runner.execute(config.load(path, ["duration=0.01"]))
    np.testing.assert_array_equal(result.data["q"][-1], step.observation["q"])
