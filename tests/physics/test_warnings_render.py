"""MuJoCo's warnings counted per run and per check-physics case; ``deformbench render`` on every
kind of physics run folder, and the reason named where a folder cannot be rendered.

The scene crafted to warn is a planar rod of 160 thin vertices (r = 2 mm) bent on an arc: under
flexcomp ``dof="2d"`` MuJoCo 4.0's preconditioner of the flex stiffness solve does not converge,
and every step raises mjWARN_INERTIA (docs/physics.md, "MuJoCo's warnings"). MuJoCo 4.1 and 4.2
solve that step by Cholesky and raise nothing on it, nor on any other scene an experiment file
can describe (docs/notes.md, "MuJoCo 4.2"): what the scene raises is the table WARNING_SCENE, by
the installed version, and every test asserts that version's exact counts and messages.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from deformbench import cli, config, rundir, runner
from deformbench.physics import RENDER_STATE, MujocoPlant, ObjectSpec, SceneSpec, build, log, render, validation
from tests.support import EXPERIMENTS, shortened

needs_gl = pytest.mark.skipif(not render.available().available, reason=render.available().reason)

#: A 0.1 s two-gripper rod; WARNS makes it the thin 160-vertex arc MuJoCo warns on, CLEAN a
#: 16-vertex one it does not.
ROD = """\
simulator: mujoco
duration: 0.1
dt: 0.002
control_dt: 0.01
team:
  shape: {{points: [[0, 0], [1, 0]]}}
object: {{kind: rod, length: 1.0, {object}}}
record: {{every: 0.02}}
"""
WARNS = ROD.format(object="vertices: 160, radius: 0.002, young: 1.0e7, damping: 1.0, start: {arc_deg: 114.6}")
CLEAN = ROD.format(object="vertices: 16, start: {arc_deg: 90}")

FLEX = ("Flex stiffness is too ill-conditioned for the effective-metric block preconditioner: the M+K "
        "solve ran out of iterations at a relative residual of # and qacc_smooth is under-converged")
INERTIA = "Inertia matrix is too close to singular, or the effective-metric solve failed to converge, at DOF #"


@dataclass(frozen=True)
class Raised:
    """What the warning scene raises on one MuJoCo version.

    Attributes:
        per_forward: mjWARN_INERTIA counters per mj_forward or mj_step (1 or 0).
        messages: the kinds of the messages printed once per MjData, in order (the first in full
            starts with the first kind's text before its first number).
    """

    per_forward: int
    messages: tuple[str, ...]


#: The warning scene on each supported MuJoCo (major, minor): 4.0 warns at every step; 4.1 and 4.2
#: solve the discrete smooth step by Cholesky (changelog 4.1.0, "eliminating mjWARN_INERTIA
#: under-convergence") and raise nothing.
WARNING_SCENE = {(4, 0): Raised(1, (FLEX, INERTIA)), (4, 1): Raised(0, ()), (4, 2): Raised(0, ())}
RAISED = WARNING_SCENE[tuple(int(n) for n in mujoco.__version__.split(".")[:2])]
#: The warning scene's counters after its 50 steps: one per step, one for the start's mj_forward
#: (saved into the initial state) and one for the reset's.
WARNS_STEPS = 52 * RAISED.per_forward
MESSAGES = len(RAISED.messages)
#: The start of the first message (its first kind up to its first number), None when none is printed.
FIRST = RAISED.messages[0].split("#")[0] if RAISED.messages else None


def experiment(tmp_path, text: str, name: str):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return config.load(path)


def warning_keys(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k.startswith("mujoco_")}


def two_d_arc() -> MujocoPlant:
    """The 160-vertex thin rod on an arc, in the plane (dof "2d"), held at its end edges."""
    V = 160
    start, _ = validation.discrete_arc(V, 1.0 / (V - 1), 2.0)
    obj = ObjectSpec(kind="rod", length=1.0, vertices=V, radius=0.002, young=1e7, damping=1.0, mass=0.1,
                     start={"points": np.asarray(start).tolist()})
    return MujocoPlant(build(SceneSpec(object=obj, robots=2, ghosts=False)))


def warning_case(memo) -> list[validation.Measurement]:
    plant = two_d_arc()
    for _ in range(3):
        plant.step()
    return [validation.Measurement("V = 160", "steps", 3.0, 3.0)]


# --------------------------------------------------------------------------- counted per run
def test_a_run_that_warns_has_its_count_and_first_message_in_summary_json(tmp_path):
    runner.run(experiment(tmp_path, WARNS, "warns"), tmp_path / "run", figure=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    first = summary["mujoco_first_message"]
    assert warning_keys(summary) == {
        "mujoco_warnings": WARNS_STEPS,
        "mujoco_warning_counts": {"mjWARN_INERTIA": WARNS_STEPS} if WARNS_STEPS else {},
        "mujoco_messages": MESSAGES, "mujoco_message_counts": dict.fromkeys(RAISED.messages, 1),
        "mujoco_first_message": first}
    assert first is None if FIRST is None else first.startswith(FIRST)
    path = tmp_path / "run" / "run.log"
    assert path.exists() == bool(MESSAGES)
    log = path.read_text().splitlines() if MESSAGES else []
    assert [line.split(":")[0] for line in log] == ["WARNING deformbench.mujoco"] * MESSAGES
    assert log[:1] == ([f"WARNING deformbench.mujoco: MuJoCo: {first}"] if MESSAGES else [])


def test_a_clean_run_counts_zero_warnings_and_no_first_message(tmp_path):
    result = runner.run(experiment(tmp_path, CLEAN, "clean"), tmp_path / "run", figure=False)
    assert warning_keys(result.summary) == {
        "mujoco_warnings": 0, "mujoco_warning_counts": {}, "mujoco_messages": 0,
        "mujoco_message_counts": {}, "mujoco_first_message": None}
    assert not (tmp_path / "run" / "run.log").exists()


def test_counts_do_not_leak_between_two_runs_in_one_process(tmp_path):
    warns, clean = experiment(tmp_path, WARNS, "warns"), experiment(tmp_path, CLEAN, "clean")
    first = runner.execute(warns).summary
    after = runner.execute(clean).summary
    again = runner.execute(warns).summary
    assert (after["mujoco_warnings"], after["mujoco_messages"], after["mujoco_first_message"]) == (0, 0, None)
    assert warning_keys(again) == warning_keys(first)
    assert (again["mujoco_warnings"], again["mujoco_messages"]) == (WARNS_STEPS, MESSAGES)


def test_the_run_line_shows_the_count_and_the_first_message(tmp_path, capsys):
    path = tmp_path / "warns.yaml"
    path.write_text(WARNS)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "run"), "--no-figure"]) == 0
    line = [text for text in capsys.readouterr().out.splitlines() if text.startswith("  physics:")][0]
    first = json.loads((tmp_path / "run" / "summary.json").read_text())["mujoco_first_message"]
    shown = f", {MESSAGES} messages in run.log, the first: {first}" if MESSAGES else ""
    assert line.endswith(f", MuJoCo warnings {WARNS_STEPS}{shown}")


def test_the_run_line_of_a_clean_run_says_zero_warnings_only(tmp_path, capsys):
    path = tmp_path / "clean.yaml"
    path.write_text(CLEAN)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "run"), "--no-figure"]) == 0
    line = [text for text in capsys.readouterr().out.splitlines() if text.startswith("  physics:")][0]
    assert line.endswith(", over-stretched samples 0, MuJoCo warnings 0")


# --------------------------------------------------------------------------- check-physics
def test_check_physics_reports_a_cases_count_in_its_table_and_json_not_on_stderr(tmp_path, monkeypatch, capsys):
    case = validation.Case("warns", "steps = 3", 1e-9, "ratio", "a scene crafted to warn", warning_case)
    monkeypatch.setitem(validation.CASES, "warns", case)
    out = tmp_path / "physics.json"
    assert cli.main(["check-physics", "--case", "warns", "--json", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    lines = captured.out.splitlines()
    counters = 4 * RAISED.per_forward  # the start's mj_forward and the 3 steps
    cell = f"{counters}, {MESSAGES} messages" if MESSAGES else f"{counters}"
    assert lines[2] == f"| warns (V = 160) | 3 | 3 | 1 | +-1e-09 | yes | {cell} |"
    firsts = lines[3:3 + bool(MESSAGES)]
    assert [line.startswith(f"MuJoCo in warns: {FIRST}") for line in firsts] == [True] * bool(MESSAGES)
    assert lines[3 + bool(MESSAGES):] == ["1 of 1 within tolerance"]
    row, = json.loads(out.read_text())["results"]
    assert (row["mujoco_warnings"], row["mujoco_messages"]) == (counters, MESSAGES)
    assert [row["mujoco_first_message"]] == ([f.removeprefix("MuJoCo in warns: ") for f in firsts] or [None])


def test_a_scene_two_cases_share_counts_in_both(monkeypatch):
    def warning_arc(V):
        two_d_arc().step()
        return {"moment": 1.0, "energy": 1.0, "psi": 0.01, "note": ""}

    monkeypatch.setattr(validation, "_held_arc", warning_arc)
    rows = validation.run(["bending_moment", "bending_energy"])
    counts = {(r.case, r.mujoco_warnings, r.mujoco_messages) for r in rows}
    # three arcs (V = 40, 80, 160), each: the start's mj_forward and one step, and its messages
    w, n = 6 * RAISED.per_forward, 3 * MESSAGES
    assert counts == {("bending_moment", w, n), ("bending_energy", w, n)}


def test_a_tally_included_twice_or_from_inside_counts_its_warnings_once():
    with log.tally(quiet=True) as outer:
        with log.tally() as inner:
            two_d_arc()  # the start's mj_forward: one counter and the messages
        log.include(inner)
        log.include(inner)
    assert (inner.summary()["mujoco_warnings"], inner.summary()["mujoco_messages"]) == (RAISED.per_forward, MESSAGES)
    assert outer.summary() == inner.summary()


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
    assert captured.err == (f"deformbench: error: {tmp_path / 'run'}: a kinematic run has no physics "
                            "states to render\n")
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

