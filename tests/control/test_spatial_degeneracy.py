"""3D degeneracies are rules: a rotation about a collinear shape's own axis is refused (docs/spatial.md)."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench import config, runner, shape

LINE = """duration: 6.0
simulator: kinematic
dt: 0.01
seed: 1
team:
  shape: {{points: [[-1, 0, 0], [0, 0, 0], [1, 0, 0], [2, 0, 0]]}}
  initial: {{random: {{spread: 2.0, center: [0, 0, 1.5]}}}}
controller: {{law: deformation, gain: 2.0}}
phases:
  - {{until: 2.0, strategy: standard}}
  - {phase}
"""


def load(tmp_path, phase: str):
    path = tmp_path / "line.yaml"
    path.write_text(LINE.format(phase=phase))
    return config.load(path)


@pytest.mark.parametrize("phase, key", [
    ("{strategy: rotate, angle_deg: 60, axis: [1, 0, 0]}", "phases[1].axis"),
    ("{strategy: rotate, angle_deg: -30, axis: [-2, 0, 0]}", "phases[1].axis"),
    ("{strategy: rotate, rotation: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}", "phases[1].rotation"),
    ("{strategy: track, size: 1.0, angle_deg: 45, axis: [1, 0, 0]}", "phases[1].axis"),
])
def test_a_rotation_about_a_collinear_shapes_own_axis_is_refused_with_the_rule(tmp_path, phase, key):
    with pytest.raises(config.ConfigError) as info:
        load(tmp_path, phase)
    assert f"{key}: a rotation about a collinear shape's own axis is unobservable" in str(info.value)


def test_a_rotation_across_the_line_is_accepted_and_points_the_line_at_its_target(tmp_path):
    cfg = load(tmp_path, "{strategy: rotate, angle_deg: 60, axis: [0, 1, 0]}")
    result = runner.execute(cfg)
    H = result.data["H"][-1]
    R = H / np.sqrt(np.trace(H @ H.T) / 3.0)
    target = shape.rotation([0, 1, 0], np.radians(60.0)) @ [1.0, 0.0, 0.0]
    assert np.linalg.norm(R @ [1.0, 0.0, 0.0] - target) < 0.05  # exp(-4) of the initial error, measured 0.02


def test_a_collinear_3d_shape_may_still_track_the_identity_rotation(tmp_path):
    assert load(tmp_path, "{strategy: track, size: 1.0}").phases[1].size == 1.0


def test_a_planar_collinear_shape_turns_freely(tmp_path):
    text = (LINE.format(phase="{strategy: rotate, angle_deg: 60}").replace("[-1, 0, 0], [0, 0, 0], [1, 0, 0], "
            "[2, 0, 0]", "[-1, 0], [0, 0], [1, 0], [2, 0]").replace(", center: [0, 0, 1.5]", ""))
    path = tmp_path / "planar.yaml"
    path.write_text(text)
    data = runner.execute(config.load(path)).data
    error = np.abs(np.degrees(data["alpha_h"]) - 60.0)
    start = int(np.searchsorted(data["t"], 2.0))
    assert error[-1] < 0.05 * error[start]  # measured: 71 deg at t = 2 s, 1.9 deg at 6 s


def test_shape_line_is_the_direction_of_a_collinear_shape_and_none_otherwise():
    rng = np.random.default_rng(0)
    for _ in range(50):
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        c = rng.normal(size=(5, 1)) * a + rng.normal(size=3)
        line = shape.Shape(c).line
        assert line is not None and abs(abs(line @ a) - 1.0) < 1e-12
        assert shape.Shape(rng.normal(size=(5, 3))).line is None
    assert shape.Shape([[0, 0], [1, 1], [2, 2]]).line is not None
