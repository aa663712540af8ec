"""The run folder survives faults and hostile paths: reruns replace results only once the new
ones exist, signals at any stage stop promptly with the data kept, bad paths are one line."""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from deformbench import cli, rundir, runner
from deformbench.errors import Status
from tests.support import shortened

SCRIPT = Path(sys.executable).with_name("deformbench")


def one_line_error(code: int, err: str, *needles: str) -> None:
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("deformbench: error: "), err
    for needle in needles:
        assert needle in lines[0], lines[0]


def main(capsys, *argv) -> tuple[int, str]:
    code = cli.main([str(a) for a in argv])
    return code, capsys.readouterr().err


def dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_a_failed_rerun_leaves_the_previous_run_as_it_was(tmp_path):
    cfg = shortened("kinematic_rotate", 0.05)
    folder = tmp_path / "run"
    runner.run(cfg, folder, figure=False)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}

    class Crash:
        def __call__(self, timestep):
            if timestep.observation["t"] > 0.1:
                raise RuntimeError("controller crashed")
            return np.zeros((cfg.N, 2))

    with pytest.raises(RuntimeError, match="controller crashed"):
        runner.run(cfg, folder, force=True, figure=False, policy=Crash())
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before  # nothing of the rerun


def test_a_rerun_removes_what_a_killed_run_left_and_keeps_the_users_files(tmp_path):
    cfg = shortened("kinematic_rotate", 0.05)
    folder = tmp_path / "run"
    runner.run(cfg, folder, figure=False)
    pid = dead_pid()
    (folder / f".deformbench-staging-{pid}").mkdir()
    (folder / f".deformbench-staging-{pid}" / "config.yaml").write_text("half a run")
    (folder / f".summary.json.{pid}.tmp").write_text("{")
    (folder / f".video.mp4.{pid}.tmp.mp4").write_bytes(b"\0")
    (folder / "notes.txt").write_text("mine")
    (folder / "video.mp4").write_bytes(b"an old video")  # of an earlier physics run: not rewritten
    runner.run(cfg, folder, force=True, figure=False)  # test_runner.py's --force test keeps figure.png
    assert sorted(os.listdir(folder)) == ["config.yaml", "notes.txt", "summary.json", "timeseries.npz"]


@pytest.mark.slow
def test_run_log_is_replaced_only_when_it_is_deformbenchs(tmp_path):
    cfg = shortened("kinematic_rotate", 0.05)
    mine, ours = tmp_path / "mine", tmp_path / "ours"
    for folder in (mine, ours):
        runner.run(cfg, folder)
    (mine / "run.log").write_text("my own notes about this run\n")
    (ours / "run.log").write_text("WARNING deformbench.mujoco: MuJoCo: an old warning\n")
    for folder in (mine, ours):
        runner.run(cfg, folder, force=True)  # logs nothing
    assert (mine / "run.log").read_text() == "my own notes about this run\n"
    assert not (ours / "run.log").exists()


def test_default_folders_of_runs_started_together_differ(tmp_path):
    folders = [rundir.default_folder("same", tmp_path) for _ in range(5)]
    assert len(set(folders)) == 5 and all(f.is_dir() and not any(f.iterdir()) for f in folders)


# a whole command in a subprocess, for each signal; fast: the signals in-process,
# tests/test_runner.py::test_signal_before_the_first_step_still_writes_a_valid_folder[2-130]
@pytest.mark.slow
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_the_figure_is_drawn_stops_at_once_and_keeps_the_data(tmp_path, signum, code):
    """figure.png waits forever here (a gate in sitecustomize): the signal arrives while it is
    drawn, after the loop; the run must stop with 128 + signal, the data and summary written."""
    gate = tmp_path / "gate"
    gate.mkdir()
    (gate / "sitecustomize.py").write_text(
        "import threading\nfrom deformbench import figures\n"
        "def png(*a, **k):\n    threading.Event().wait()\nfigures.png = png\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(gate), os.environ.get("PYTHONPATH", "")])}
    folder = tmp_path / "run"
    proc = subprocess.Popen([str(SCRIPT), "run", "kinematic_rotate", "--set", "duration=0.5", "--set",
                             "phases=[{until: 0.5, strategy: standard}]", "--out", str(folder), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    while not (folder / "summary.json").exists():  # written before the figure
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.02)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == code, err
    summary = json.loads((folder / "summary.json").read_text())
    name = signal.Signals(signum).name
    assert summary["status"] == "interrupted"
    assert summary["message"].startswith(f"interrupted by {name} while writing the run folder (after: completed")
    assert len(rundir.read_timeseries(folder)["t"]) == summary["samples"] == 11  # every 0.05 s
    assert sorted(os.listdir(folder)) == ["config.yaml", "summary.json", "timeseries.npz"]


def test_the_last_sample_is_at_the_duration(tmp_path):
    cfg = shortened("kinematic_rotate", 0.05, ["duration=1.05", "record.every=0.1",
                                                "phases=[{until: 1.05, strategy: standard}]"])
    result = runner.execute(cfg)
    t = result.data["t"]
    assert len(t) == cfg.samples == 12 and t[-1] == pytest.approx(1.05, abs=1e-12)
    np.testing.assert_allclose(t[:-1], np.arange(11) * 0.1, atol=1e-12)
    assert result.summary["t_final"] == pytest.approx(1.05, abs=1e-12)


@pytest.mark.parametrize("command", [["run"], ["sweep", "--grid", "seed=0,1"], ["compare", "--seeds", "1"]])
@pytest.mark.parametrize("where, needle", [
    ("file/run", "cannot create the folder"),
    ("/proc/deformbench-run", "cannot create the folder"),
    ("x" * 300, "cannot create the folder"),
    ("dangling", "dangling symbolic link"),
])
def test_bad_out_folders_are_one_line(tmp_path, capsys, monkeypatch, command, where, needle):
    monkeypatch.chdir(tmp_path)
    Path("file").write_text("a file")
    os.symlink(tmp_path / "nowhere", "dangling")
    code, err = main(capsys, command[0], "kinematic_rotate", *command[1:], "--set", "duration=0.05", "--set",
                     "phases=[{until: 0.05, strategy: standard}]", "--out", where, "--quiet")
    one_line_error(code, err, needle)
    assert not Path("nowhere").exists()


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plot") / "run"
    runner.run(shortened("kinematic_rotate", 0.05), folder, figure=False)  # the tests draw their own
    return folder


@pytest.mark.parametrize("output, needle", [
    ("{tmp}", "is a folder"),
    ("{tmp}/missing/figure.png", "does not exist"),
    ("/dev/null", "is not a regular file"),
])
def test_plot_refuses_outputs_it_must_not_write(run_folder, tmp_path, capsys, output, needle):
    code, err = main(capsys, "plot", run_folder, "--output", output.format(tmp=tmp_path))
    one_line_error(code, err, needle)
    assert Path("/dev/null").is_char_device()


@pytest.mark.parametrize("change, needle", [
    (lambda d: d.pop("gamma"), "no 'gamma' array"),
    (lambda d: d.update(q=d["q"][:, :2]), "'q' has shape"),
])
def test_plot_of_a_foreign_timeseries_is_one_line(run_folder, tmp_path, capsys, change, needle):
    folder = tmp_path / "copy"
    folder.mkdir()
    (folder / "config.yaml").write_bytes((run_folder / "config.yaml").read_bytes())
    data = rundir.read_timeseries(run_folder)
    change(data)
    rundir.write_npz(folder / "timeseries.npz", data)
    code, err = main(capsys, "plot", folder, "--output", tmp_path / "f.png")
    one_line_error(code, err, needle)


def test_plot_of_a_physics_folder_without_the_strain_it_draws_is_one_line(tmp_path, capsys):
    folder = tmp_path / "run"
    runner.run(shortened("paper_fig2_rod", 0.001, ["render.enabled=false", "object.vertices=12"]), folder,
               figure=False)
    data = rundir.read_timeseries(folder)
    del data["strain"]
    rundir.write_npz(folder / "timeseries.npz", data)
    code, err = main(capsys, "plot", folder, "--output", tmp_path / "f.png")
    assert (code, err) == (2, f"deformbench: error: {folder / 'timeseries.npz'}: no 'strain' array: not a "
                              "timeseries of this run (rerun it)\n")
    assert not (tmp_path / "f.png").exists()


def test_render_after_config_yaml_changed_the_object_is_one_line(tmp_path, capsys):
    cfg = shortened("paper_fig2_rod", 0.01, ["render.enabled=false"])
    folder = tmp_path / "run"
    runner.run(cfg, folder, figure=False)
    text = (folder / "config.yaml").read_text().replace("vertices: 40", "vertices: 30")
    (folder / "config.yaml").write_text(text)
    code, err = main(capsys, "render", folder, "--output", tmp_path / "v.mp4")
    one_line_error(code, err, "'render_state' has shape", "the run's config.yaml implies")


def test_mujoco_warnings_go_to_run_log_only(tmp_path):
    """dm_control puts a handler on the root logger; while a run logs into run.log, deformbench's
    messages must not reach it (the terminal)."""
    seen = []

    class Root(logging.Handler):
        def emit(self, record):
            seen.append(record.getMessage())

    root = Root()
    logging.getLogger().addHandler(root)
    try:
        with rundir.logging_to(tmp_path / "run.log"):
            logging.getLogger("deformbench.mujoco").warning("MuJoCo: a warning")
    finally:
        logging.getLogger().removeHandler(root)
    assert seen == []
    assert (tmp_path / "run.log").read_text() == "WARNING deformbench.mujoco: MuJoCo: a warning\n"


def test_a_run_folder_status_is_a_status(tmp_path):
    result = runner.run(shortened("kinematic_rotate", 0.05), tmp_path / "run", figure=False)
    assert result.status is Status.COMPLETED
    assert not (tmp_path / "run" / "figure.png").exists()
