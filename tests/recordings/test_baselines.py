"""The baselines of a recording (exact on the motions each one assumes), their scores, and the
tools/deform_baselines.py script on a synthetic DEFORM-format folder."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from deformbench.recordings import baselines
from tests.support import arc_markers, deform_pickle

HELD = ((0, 1), (12, 11))
REPO = Path(__file__).resolve().parents[2]


def yaw(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_a_taut_rope_whose_ends_move_is_its_straight_baseline():
    u = np.array([0.0, 0.02, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.98, 1.0])
    a = np.array([[0.0, 0.0, 0.5], [0.1, 0.0, 0.5], [0.2, 0.1, 0.6]])
    b = np.array([[1.0, 0.0, 0.5], [1.0, 0.3, 0.4], [0.9, 0.5, 0.9]])
    markers = a[:, None] + u[None, :, None] * (b - a)[:, None]
    assert np.abs(baselines.straight(markers, HELD) - markers).max() < 1e-15


def test_a_rope_carried_by_its_end_turning_about_z_is_its_rigid_baseline():
    shape = arc_markers(frames=1)[0]
    markers = np.stack([shape @ yaw(0.3 * k).T + [0.05 * k, -0.02 * k, 0.01 * k] for k in range(5)])
    assert np.abs(baselines.rigid(markers, HELD) - markers).max() < 1e-14  # rounding of the rotations
    assert np.abs(baselines.rigid(markers, HELD, end=1) - markers).max() < 1e-14
    assert np.abs(baselines.translated(markers, HELD) - markers).max() > 0.1


def test_a_translated_rope_is_its_translated_baseline():
    markers = arc_markers(frames=6)
    assert np.abs(baselines.translated(markers, HELD) - markers).max() < 1e-15


def test_the_scores_are_the_free_markers_mean_distance_and_the_mean_absolute_coordinate_error():
    markers = arc_markers()
    shifted = markers + [0.003, 0.004, 0.0]
    shifted[:, 0] += 1.0  # a held marker, 1 m off in each coordinate: in l1, not in the free error
    free = range(2, 11)
    assert np.abs(baselines.free_error(shifted, markers, free) - 0.005).max() < 1e-15
    assert abs(baselines.l1(shifted, markers) - (0.007 * 13 + 3.0) / 39) < 1e-15


def test_the_baselines_script_prints_each_file_and_the_means(tmp_path, capsys):
    folder = tmp_path / "DEFORM" / "data_set" / "DLO1" / "eval"
    folder.mkdir(parents=True)
    for name in ("7", "12"):
        (folder / f"{name}.pkl").write_bytes(deform_pickle(arc_markers()))
    spec = importlib.util.spec_from_file_location("deform_baselines", REPO / "tools" / "deform_baselines.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    assert tool.main([str(tmp_path / "DEFORM")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == ["file", "7.pkl", "12.pkl", "mean"]
    translated_mm = [float(line.split()[5]) for line in lines[1:]]
    assert translated_mm == [0.0, 0.0, 0.0]  # the fixture only translates
