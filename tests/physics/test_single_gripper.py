"""One gripper from YAML (issue 24): a clamped rod under in-plane gravity sags as check-physics'
cantilever_weight row says, and the shipped cantilever_rod runs from the CLI."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from deformbench import cli, config, runner
from deformbench.physics import validation
from tests.support import EXPERIMENTS, write

REPO = Path(__file__).resolve().parents[2]
B = validation.BEAM
#: cantilever_weight's scene (validation.BEAM, gravity WEAK_GRAVITY) as an experiment: 2 s, past
#: the 850 steps the row takes to settle.
BEAM_FILE = f"""\
simulator: mujoco
duration: 2.0
dt: 0.002
control_dt: 0.01
team: {{shape: {{points: [[0, 0]]}}}}
object: {{kind: rod, length: {B['length']}, vertices: {B['vertices']}, radius: {B['radius']}, young: {B['young']},
          mass: {B['mass']}, damping: {B['damping']}}}
gravity: [0, {-validation.WEAK_GRAVITY}]
grippers: {{actuation: mocap, orientation_gain: 0}}
record: {{every: 0.02}}
"""


def test_a_yaml_single_gripper_rod_sags_as_the_check_physics_cantilever_row(tmp_path):
    row = next(r for r in json.loads((REPO / "docs" / "check-physics.json").read_text())["results"]
               if r["case"] == "cantilever_weight")
    result = runner.execute(config.load(write(tmp_path, BEAM_FILE)))
    v = result.data["object"][-1]  # (V, 3)
    sag = float(v[0, 1] - v[-1, 1])
    assert abs(sag / row["theory"] - 1.0) <= row["tolerance"]
    assert sag == pytest.approx(row["measured"], rel=2e-3)  # the row's own scene, held by the same grasp
    assert result.summary["robots"] == 1 and result.summary["gamma_final"] == 0.0


# the whole command with its figure; fast: test_a_yaml_single_gripper_rod_sags_as_the_check_physics_cantilever_row
@pytest.mark.slow
def test_the_shipped_cantilever_rod_runs_from_the_cli_with_its_summary_and_figure(tmp_path):
    out = tmp_path / "run"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no division (or matplotlib) warning
        assert cli.main(["run", str(EXPERIMENTS / "cantilever_rod.yaml"), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["status"], summary["robots"], summary["samples"]) == ("completed", 1, 101)
    assert (summary["gamma_final"], summary["min_distance"], summary["max_distance"]) == (0.0, None, None)
    assert (out / "figure.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ts = np.load(out / "timeseries.npz")
    np.testing.assert_allclose(ts["q"][-1, 0] - ts["q"][0, 0], [0.1, 0.0], rtol=0, atol=1e-12)  # carried 0.1 m
    np.testing.assert_array_equal(ts["H"], np.broadcast_to(np.eye(2), (101, 2, 2)))
