"""MuJoCo's warnings counted per run and per check-physics case; ``deformbench render`` on every
kind of physics run folder, and the reason named where a folder cannot be rendered.

The warning is provoked the same way on every supported MuJoCo (4.0.1 to 4.2.x): the fixture
bad_ctrl puts a NaN into the first servo's control before the plant steps, and MuJoCo raises
mjWARN_BADCTRL at every step (its counter +1 per step, its message once per MjData) and steps
on; measured alike on 4.0.1 and 4.2.0, so every test asserts one set of exact counts, messages
and lines. (MuJoCo 4.0 alone also warns on a thin 160-vertex planar arc: docs/physics.md,
"MuJoCo's warnings".)
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from deformbench import cli, config, rundir, runner
from deformbench.physics import (
    RENDER_STATE,
    GripperSpec,
    MujocoPlant,
    ObjectSpec,
    SceneSpec,
    build,
    log,
    render,
    validation,
)
from tests.support import EXPERIMENTS, shortened

needs_gl = pytest.mark.skipif(not render.available().available, reason=render.available().reason)

#: A 0.1 s (50 steps) two-gripper rod; WARNS has servo grippers (what bad_ctrl poisons), CLEAN
#: mocap ones (no actuators: it never warns).
ROD = """\
simulator: mujoco
duration: 0.1
dt: 0.002
control_dt: 0.01
team:
  shape: {{points: [[0, 0], [1, 0]]}}
object: {{kind: rod, length: 1.0, vertices: 16, start: {{arc_deg: 90}}}}
grippers: {{actuation: {actuation}}}
record: {{every: 0.02}}
"""
WARNS = ROD.format(actuation="position")
CLEAN = ROD.format(actuation="mocap")

#: What MuJoCo prints the first time a step of an MjData meets the NaN control (the first step
#: of a run is at t = 0), and that message's kind.
BADCTRL = "Nan, Inf or huge value in CTRL at ACTUATOR 0. The simulation is unstable. Time = 0.0000."
BADCTRL_KIND = "Nan, Inf or huge value in CTRL at ACTUATOR #"
#: The counters of a WARNS run: one per physics step.
WARNS_STEPS = 50


@pytest.fixture
def bad_ctrl(monkeypatch):
    """Make MuJoCo raise mjWARN_BADCTRL at every physics step of a servo-gripped MujocoPlant
    (mocap-gripped plants, which have no actuators, are left alone)."""
    advance = MujocoPlant.advance

    def poisoned(plant: MujocoPlant, n: int) -> None:
        if not plant.mocap:
            # A servo plant writes ctrl only in apply(), _place_start() and restore(); its
            # schedule() is empty, so advance() writes nothing between its n steps: each meets this NaN.
            plant.data.ctrl[0] = np.nan
        advance(plant, n)

    monkeypatch.setattr(MujocoPlant, "advance", poisoned)


def experiment(tmp_path, text: str, name: str):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return config.load(path)


def warning_keys(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k.startswith("mujoco_")}


def servo_rod() -> MujocoPlant:
    """A straight 16-vertex rod held at its ends by servo grippers."""
    obj = ObjectSpec(kind="rod", length=1.0, vertices=16)
    return MujocoPlant(build(SceneSpec(object=obj, robots=2, grippers=GripperSpec(actuation="position"),
                                       ghosts=False)))


def warning_case(memo) -> list[validation.Measurement]:
    plant = servo_rod()
    for _ in range(3):
        plant.step()
    return [validation.Measurement("V = 16", "steps", 3.0, 3.0)]


# --------------------------------------------------------------------------- counted per run
def test_a_run_that_warns_has_its_count_and_first_message_in_summary_json(tmp_path, bad_ctrl):
    runner.run(experiment(tmp_path, WARNS, "warns"), tmp_path / "run", figure=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert warning_keys(summary) == {
        "mujoco_warnings": WARNS_STEPS, "mujoco_warning_counts": {"mjWARN_BADCTRL": WARNS_STEPS},
        "mujoco_messages": 1, "mujoco_message_counts": {BADCTRL_KIND: 1}, "mujoco_first_message": BADCTRL}
    assert (tmp_path / "run" / "run.log").read_text().splitlines() == [
        f"WARNING deformbench.mujoco: MuJoCo: {BADCTRL}"]


def test_a_clean_run_counts_zero_warnings_and_no_first_message(tmp_path):
    result = runner.run(experiment(tmp_path, CLEAN, "clean"), tmp_path / "run", figure=False)
    assert warning_keys(result.summary) == {
        "mujoco_warnings": 0, "mujoco_warning_counts": {}, "mujoco_messages": 0,
        "mujoco_message_counts": {}, "mujoco_first_message": None}
    assert not (tmp_path / "run" / "run.log").exists()


def test_counts_do_not_leak_between_two_runs_in_one_process(tmp_path, bad_ctrl):
    warns, clean = experiment(tmp_path, WARNS, "warns"), experiment(tmp_path, CLEAN, "clean")
    first = runner.execute(warns).summary
    after = runner.execute(clean).summary
    again = runner.execute(warns).summary
    assert (after["mujoco_warnings"], after["mujoco_messages"], after["mujoco_first_message"]) == (0, 0, None)
    assert warning_keys(again) == warning_keys(first)
    assert (again["mujoco_warnings"], again["mujoco_messages"]) == (WARNS_STEPS, 1)


def test_the_run_line_shows_the_count_and_the_first_message(tmp_path, capsys, bad_ctrl):
    path = tmp_path / "warns.yaml"
    path.write_text(WARNS)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "run"), "--no-figure"]) == 0
    line = [text for text in capsys.readouterr().out.splitlines() if text.startswith("  physics:")][0]
    assert line.endswith(f", MuJoCo warnings {WARNS_STEPS}, 1 message in run.log, the first: {BADCTRL}")


def test_the_run_line_of_a_clean_run_says_zero_warnings_only(tmp_path, capsys):
    path = tmp_path / "clean.yaml"
    path.write_text(CLEAN)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "run"), "--no-figure"]) == 0
    line = [text for text in capsys.readouterr().out.splitlines() if text.startswith("  physics:")][0]
    assert line.endswith(", over-stretched samples 0, MuJoCo warnings 0")


# --------------------------------------------------------------------------- check-physics
def test_check_physics_reports_a_cases_count_in_its_table_and_json_not_on_stderr(tmp_path, monkeypatch, capsys,
                                                                                  bad_ctrl):
    case = validation.Case("warns", "steps = 3", 1e-9, "ratio", "a scene crafted to warn", warning_case)
    monkeypatch.setitem(validation.CASES, "warns", case)
    out = tmp_path / "physics.json"
    assert cli.main(["check-physics", "--case", "warns", "--json", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    assert captured.out.splitlines()[2:] == [
        "| warns (V = 16) | 3 | 3 | 1 | +-1e-09 | yes | 3, 1 message |",  # one counter per step
        f"MuJoCo in warns: {BADCTRL}",
        "1 of 1 within tolerance"]
    row, = json.loads(out.read_text())["results"]
    assert (row["mujoco_warnings"], row["mujoco_messages"], row["mujoco_first_message"]) == (3, 1, BADCTRL)


def test_a_scene_two_cases_share_counts_in_both(monkeypatch, bad_ctrl):
    def warning_arc(V):
        servo_rod().step()
        return {"moment": 1.0, "energy": 1.0, "psi": 0.01, "note": ""}

    monkeypatch.setattr(validation, "_held_arc", warning_arc)
    rows = validation.run(["bending_moment", "bending_energy"])
    counts = {(r.case, r.mujoco_warnings, r.mujoco_messages) for r in rows}
    # three arcs (V = 40, 80, 160), each one step: one counter and its message
    assert counts == {("bending_moment", 3, 3), ("bending_energy", 3, 3)}


def test_a_tally_included_twice_or_from_inside_counts_its_warnings_once(bad_ctrl):
    with log.tally(quiet=True) as outer:
        with log.tally() as inner:
            servo_rod().step()  # one counter and the message
        log.include(inner)
        log.include(inner)
    assert (inner.summary()["mujoco_warnings"], inner.summary()["mujoco_messages"]) == (1, 1)
    assert outer.summary() == inner.summary()


@pytest.mark.slow  # check-physics rows; fast: test_a_clean_run_counts_zero_warnings_and_no_first_message
def test_the_shipped_bending_arcs_no_longer_warn():
    rows = validation.run(["bending_moment"])
    assert [(r.label, r.mujoco_warnings, r.mujoco_messages, r.ok) for r in rows] == [
        ("V = 40", 0, 0, True), ("V = 80", 0, 0, True), ("V = 160", 0, 0, True)]


# --------------------------------------------------------------------------- render
@pytest.mark.parametrize("name, sets", [
    ("paper_fig2_rod", []),
    ("paper_fig2_rod", ["grippers.actuation=position"]),
    ("paper_fig2_rod", ["floor={friction: 0.5}"]),
    ("ring_pentagon", []),
    ("sheet_square", ["grippers.actuation=position"]),
    ("cable_arc", []),
    ("cable_arc", ["grippers.actuation=position"]),
    ("cloth_lift", []),
    ("cloth_lift", ["grippers.actuation=position"]),
])
def test_the_render_state_size_the_config_implies_is_the_compiled_models(name, sets):
    cfg = config.load(EXPERIMENTS / f"{name}.yaml", sets)
    model = build(cfg.scene_spec()).compile()
    assert cfg.render_state_size() == mujoco.mj_stateSize(model, RENDER_STATE)


def rendered(tmp_path, capsys, folder) -> np.ndarray:
    out = tmp_path / "again.mp4"
    assert cli.main(["render", str(folder), "--output", str(out), "--fps", "10"]) == 0
    assert capsys.readouterr().out == f"{out}: 4 frames at 10 fps, {render.available().reason}\n"
    return render.read_video(out)


@needs_gl
# fast: [cable_arc-11] (a 3D run folder rendered to video, the same path for the cloth)
# a whole render command writing its video (fast: tests/physics/test_render3d.py's frames of the same scenes)
@pytest.mark.slow
@pytest.mark.parametrize("name, vertices", [("cable_arc", 11), ("cloth_lift", 5)])
def test_render_of_a_3d_run_folder_writes_a_non_empty_video(tmp_path, capsys, name, vertices):
    cfg = shortened(name, 0.02, ["render.enabled=false", f"object.vertices={vertices}",
                                 "render.width=160", "render.height=120", "render.forces=true"])
    runner.run(cfg, tmp_path / "run", figure=False)
    assert rundir.read_timeseries(tmp_path / "run", ["grasp_force"])["grasp_force"].shape[2] == 3
    frames = rendered(tmp_path, capsys, tmp_path / "run")
    assert frames.shape == (4, 120, 160, 3)
    assert frames.std() > 5  # not blank: object, grippers and table differ


def test_render_of_a_kinematic_folder_names_the_reason_with_exit_2(tmp_path, capsys):
    runner.run(shortened("kinematic_rotate", 0.05), tmp_path / "run", figure=False)
    assert cli.main(["render", str(tmp_path / "run")]) == 2
    captured = capsys.readouterr()
    assert captured.err == (f"deformbench: error: {tmp_path / 'run'}: a kinematic run without an object has "
                            "no states to render (an MSM object, object: {model: msm, ...}, records them)\n")
    assert not (tmp_path / "run" / "video.mp4").exists()


def test_render_of_a_folder_without_render_state_names_the_reason_with_exit_2(tmp_path, capsys):
    folder = tmp_path / "run"
    runner.run(experiment(tmp_path, CLEAN, "clean"), folder, figure=False)
    data = rundir.read_timeseries(folder)
    del data["render_state"]
    rundir.write_npz(folder / "timeseries.npz", data)
    assert cli.main(["render", str(folder)]) == 2
    assert capsys.readouterr().err == (
        f"deformbench: error: {folder / 'timeseries.npz'}: no render_state recorded: the video needs the "
        "states a physics run records (rerun it)\n")


def test_render_of_a_3d_folder_whose_forces_do_not_fit_the_config_names_the_key_with_exit_2(tmp_path, capsys):
    folder = tmp_path / "run"
    cfg = shortened("cable_arc", 0.01, ["render.enabled=false", "object.vertices=11", "render.forces=true"])
    runner.run(cfg, folder, figure=False)
    data = rundir.read_timeseries(folder)
    data["grasp_force"] = data["grasp_force"][..., :2]  # a planar run's forces
    rundir.write_npz(folder / "timeseries.npz", data)
    T = len(data["t"])
    assert cli.main(["render", str(folder)]) == 2
    assert capsys.readouterr().err == (
        f"deformbench: error: {folder / 'timeseries.npz'}: 'grasp_force' has shape ({T}, 3, 2), the run's "
        f"config.yaml implies ({T}, 3, 3): not a timeseries of this run (rerun it)\n")

