"""The timeseries schema (deformbench.timeseries): every key a run records is declared, with the
declared shape and dtype; the recorder holds to it; the docs' table of recorded arrays is it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from deformbench import compare, env, metrics, runner, timeseries
from deformbench.physics.plant import BENDING
from deformbench.recorder import Recorder
from tests.support import shortened

DOCS = Path(__file__).resolve().parents[1] / "docs" / "outputs.md"

#: Tiny, short runs of every kind of recording: (experiment, time factor, --set expressions).
RUNS = {
    "kinematic 2D": ("kinematic_rotate", 0.01, []),
    "kinematic 3D": ("kinematic_3d", 0.01, []),
    "kinematic with safety": ("kinematic_rotate", 0.01, ["safety={min_distance: 0.1}"]),
    "planar rod": ("paper_fig2_rod", 0.001, ["render.enabled=false", "object.vertices=12"]),
    "planar ring on a floor": ("ring_pentagon", 0.001, ["render.enabled=false", "object.vertices=12",
                                                       "floor={friction: 0.5}"]),
    "planar sheet": ("sheet_square", 0.001, ["render.enabled=false", "object.vertices=5"]),
    "3D cable": ("cable_arc", 0.002, ["render.enabled=false", "object.vertices=11", "record.every=0.01"]),
    "3D cloth": ("cloth_lift", 0.002, ["render.enabled=false", "object.vertices=5", "record.every=0.01"]),
    "rod with force feedback": ("paper_fig2_rod", 0.001, ["render.enabled=false", "object.vertices=12",
                                                         "force_feedback={limit: 1.0}"]),
    "kinematic MSM sheet": ("msm_sheet", 0.01, ["render.enabled=false"]),
    "3D double integrators": ("kinematic_3d", 0.01, ["team.dynamics={model: double_integrator, velocity_gain: 20}"]),
    "unicycles": ("unicycle_pentagon", 0.01, []),
    "planar rod among obstacles": ("paper_fig2_rod", 0.001, [
        "render.enabled=false", "object.vertices=12",
        "world={obstacles: [{shape: circle, center: [0, 0.3], radius: 0.05, velocity: [0.01, 0]}]}"]),
    "actuated bases": ("actuated_ring", 0.015, []),
}


@pytest.mark.parametrize("name, factor, sets", RUNS.values(), ids=RUNS)
def test_every_key_a_run_records_is_declared_with_its_shape_and_dtype(name, factor, sets):
    cfg = shortened(name, factor, sets)
    data = runner.execute(cfg).data
    T = len(data["t"])
    assert T >= 3
    declared = {key: (T, *shape[1:]) for key, shape in timeseries.shapes(cfg).items()}
    assert {key: a.shape for key, a in data.items()} == declared  # none undeclared, none missing
    assert {key: a.dtype for key, a in data.items()} == {key: np.dtype(timeseries.KEYS[key].dtype) for key in data}


def test_the_runs_cover_every_declared_key_and_condition():
    seen = set()
    for name, factor, sets in RUNS.values():
        seen |= set(timeseries.recorded(shortened(name, factor, sets)))
    assert seen == set(timeseries.KEYS)
    assert {k.when for k in timeseries.KEYS.values()} == set(timeseries.WHEN)


def test_shapes_of_a_planar_physics_config_fill_in_n_d_v_e_s_and_k():
    cfg = shortened("paper_fig2_rod", 0.001, ["render.enabled=false", "object.vertices=12"])
    S = cfg.render_state_size()
    assert timeseries.sizes(cfg) == {"N": 4, "d": 2, "V": 12, "E": 11, "S": S, "K": 2}
    assert timeseries.shapes(cfg, ["grasp_moment", "render_state", "strain", "q", "sag", "rotation"]) == {
        "q": (None, 4, 2), "render_state": (None, S), "grasp_moment": (None, 4), "strain": (None, 11)}


def test_shapes_of_a_3d_team_take_the_3d_shape_and_rotation():
    cfg = shortened("kinematic_3d", 0.01)
    shapes = timeseries.shapes(cfg)
    assert list(shapes)[:8] == ["t", "q", "u", "phase", "gamma", "s_h", "rotation", "s_d"]
    assert shapes["rotation"] == (None, 3) and shapes["H"] == (None, 3, 3) and "alpha_h" not in shapes
    assert timeseries.row_shape("grasp_moment", {"N": 6, "d": 3}) == (6, 3)


def test_the_recorder_allocates_its_keys_from_the_schema():
    rec = Recorder(capacity=4, n=3, dim=3)
    assert list(rec.data()) == timeseries.team_keys(3)
    assert rec["phase"].dtype == np.int64 and rec["distance"].shape == (0, 3, 3)  # no rows recorded yet
    assert rec.add("safety_status").dtype == np.int8 and rec.add("safety_change").shape == (4,)


def test_the_recorder_refuses_an_undeclared_key():
    with pytest.raises(ValueError, match=r"^timeseries key 'thetas' is not declared in deformbench.timeseries; "
                                         r"declared: t, q, u, phase, "):
        Recorder(capacity=2, n=2).add("thetas", (2,))


def test_the_recorder_refuses_a_shape_other_than_declared():
    with pytest.raises(ValueError, match=r"^timeseries key 'theta': rows of shape \(3,\) and dtype float64, "
                                         r"declared \(N,\) float64 with \{'N': 2, 'd': 2\}$"):
        Recorder(capacity=2, n=2).add("theta", (3,))


def test_the_recorder_refuses_a_dtype_other_than_declared():
    with pytest.raises(ValueError, match=r"^timeseries key 'overstretched': rows of shape \(\) and dtype "
                                         r"float64, declared \(\) int8 "):
        Recorder(capacity=2, n=2).add("overstretched", (), np.float64)


def test_the_recorder_holds_a_symbol_to_the_size_its_first_key_set():
    rec = Recorder(capacity=2, n=2)
    rec.add("render_state", (17,))
    assert rec.sizes == {"N": 2, "d": 2, "S": 17}
    rec.add("strain", (5,))
    assert rec.sizes["E"] == 5


def test_every_key_metrics_and_compare_read_is_declared():
    needs = {k for m in metrics.METRICS for need in m.needs for k in (need if isinstance(need, tuple) else (need,))}
    assert needs <= set(timeseries.KEYS)
    assert all(timeseries.KEYS[k].shape == ("T",) for k in compare.SERIES)


def test_bending_energy_is_declared_for_the_kinds_the_physics_layer_bends():
    assert timeseries.BENDING == BENDING


def test_markdown_has_a_row_per_key_with_its_shape_and_escaped_bars():
    lines = timeseries.markdown().splitlines()
    assert lines[0] == "| key | shape | dtype | unit | recorded | description |"
    rows = [line for line in lines if line.startswith("| `")]
    assert [row.split("`")[1] for row in rows] == list(timeseries.KEYS)
    assert "| `grasp_moment` | (T, N); 3D: (T, N, 3) | float64 | N m | physics |" in timeseries.markdown()
    assert "| `distance` | (T, N, N) | float64 | m | always | inter-robot distances \\|q_ij\\| |" in lines


def test_write_markdown_replaces_only_what_lies_between_the_markers(tmp_path):
    path = tmp_path / "doc.md"
    path.write_text(f"head\n{timeseries.BEGIN}\nold table\n{timeseries.END}\ntail\n")
    assert timeseries.write_markdown(path) is True
    assert path.read_text() == f"head\n{timeseries.BEGIN}\n{timeseries.markdown()}{timeseries.END}\ntail\n"
    assert timeseries.write_markdown(path) is False


@pytest.mark.parametrize("text", ["no markers\n", f"{timeseries.END}\n{timeseries.BEGIN}\n",
                                  f"{timeseries.BEGIN}\n{timeseries.END}\n{timeseries.END}\n"])
def test_write_markdown_refuses_a_file_without_its_markers_once_each_in_order(tmp_path, text):
    path = tmp_path / "doc.md"
    path.write_text(text)
    with pytest.raises(ValueError, match="must hold <!-- timeseries:begin --> and then <!-- timeseries:end -->, "
                                         "once each"):
        timeseries.write_markdown(path)
    assert path.read_text() == text


def test_the_committed_docs_outputs_md_is_current(tmp_path):
    copy = tmp_path / "outputs.md"
    copy.write_text(DOCS.read_text())
    assert timeseries.write_markdown(copy) is False, "regenerate: python -c 'from deformbench import " \
                                                     "timeseries; timeseries.write_markdown(\"docs/outputs.md\")'"


#: Physics runs in pairs that differ by one gripper: (experiment, time factor, --set
#: expressions, the team's points with one robot fewer, the numbers a gripper adds to a sample:
#: planar ghost 2, theta, grasp_force 2, grasp_moment, grasp_error and raw grasp_connect and
#: grasp_arm 3 K each (K = 2), grasp_pads 10, gripper_xpos 3, gripper_yaw; in 3D ghost 3,
#: orientation 4, grasp_force 3, grasp_moment 3, grasp_error, raw 6 K (cable 2, cloth 3), 10, 3).
FEWER = {
    "planar rod": ("paper_fig2_rod", 0.001, RUNS["planar rod"][2], "[[0, 0], [0, 1], [1, 1]]", 33),
    "3D cable": ("cable_arc", 0.002, RUNS["3D cable"][2], "[[-1, 0, 0], [1, 0, 0]]", 39),
    "3D cloth": ("cloth_lift", 0.002, RUNS["3D cloth"][2], "[[-1, -1, 0], [1, -1, 0], [1, 1, 0]]", 45),
}


def _physics_numbers(cfg) -> int:
    """Numbers one sample of a run of ``cfg`` holds beyond the team's own keys and the render
    state, measured: the rows of the run's timeseries arrays and of its plant's raw buffers
    (what the recording gathers per sample, ``raw()``: the written keys among them counted once)."""
    data = runner.execute(cfg).data
    raw = env.build_plant(cfg).raw()
    rows = {k: v[0].size for k, v in data.items()} | {k: v.size for k, v in raw.items()}
    return sum(size for k, size in rows.items() if k not in timeseries.team_keys(cfg.dim) + ["render_state"])


@pytest.mark.parametrize("name, factor, sets, fewer, per_gripper", FEWER.values(), ids=FEWER)
def test_robot_values_is_what_one_more_gripper_adds_to_a_physics_sample(name, factor, sets, fewer, per_gripper):
    cfg = shortened(name, factor, sets)
    smaller = shortened(name, factor, [*sets, f"team.shape.points={fewer}"])
    assert smaller.N == cfg.N - 1
    measured = _physics_numbers(cfg) - _physics_numbers(smaller)
    assert measured == per_gripper
    assert timeseries.robot_values(cfg) == timeseries.robot_values(smaller) == per_gripper
