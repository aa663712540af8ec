"""examples/: each example runs, in-process, and does what its docstring says."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name: str):
    """The example examples/<name>.py as a module (examples/ is not a package)."""
    spec = importlib.util.spec_from_file_location(f"examples_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# fast: tests/control/test_force.py::test_grasp_forces_stay_near_the_limit_after_the_first_second (the
# example's policy, force feedback, on the same rod); this runs the example itself, two physics runs
@pytest.mark.slow
def test_force_feedback_holds_the_rod_more_gently_and_still_shapes_it(tmp_path, capsys):
    example = load("force_feedback")
    out = tmp_path / "run"
    result = example.main(["--out", str(out), "--duration", "1", "--no-video"])

    assert {"config.yaml", "timeseries.npz", "summary.json"} <= {p.name for p in out.iterdir()}
    assert not (out / "video.mp4").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary == result["policy"]
    # Measured at 1 s: 0.460 N against the law's own 0.883 N (a ratio of 0.52).
    assert summary["peak_grasp_force"] < 0.75 * result["plain"]["peak_grasp_force"]
    # Measured: gamma 0.193 -> 0.042 m^2.
    assert summary["gamma_final"] < 0.5 * summary["gamma_initial"]
    printed = capsys.readouterr().out
    assert str(out) in printed and "peak grasp force" in printed
