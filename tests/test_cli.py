"""The command line: the console script and ``python -m`` through real subprocesses (version, a run),
its behaviour otherwise in-process through ``cli.main`` (the same code without a new interpreter)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from deformbench import __version__, cli, config, rundir
from tests.support import refused

REPO = Path(__file__).resolve().parent.parent
EXPERIMENTS = REPO / "experiments"
SCRIPT = Path(sys.executable).parent / "deformbench"
SHORT = ["--set", "duration=2", "--set", "phases[0].until=1"]  # kinematic_rotate in 2 s


def deformbench(*args, cwd=None) -> subprocess.CompletedProcess:
    """Run the installed console script; returns the finished process (text output)."""
    return subprocess.run([str(SCRIPT), *map(str, args)], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def usage_error(capsys, *argv, fragments=()) -> str:
    """Run the CLI on arguments argparse refuses: exit 2, a single line on stderr, no traceback."""
    with pytest.raises(SystemExit) as info:
        cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert info.value.code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


@pytest.mark.slow  # fast: test_version_in_process
def test_version_from_script_and_module():
    assert deformbench("--version").stdout == f"deformbench {__version__}\n"
    proc = subprocess.run([sys.executable, "-m", "deformbench", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout == f"deformbench {__version__}\n"


def test_version_in_process(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out == f"deformbench {__version__}\n"


def assert_rotated_run(out) -> None:
    """The folder of a kinematic_rotate run of 2 s at seed 5 with phases[1].angle_deg=-45 holds
    that config, and its summary a completed run on its way to -45 degrees."""
    cfg = config.load(out / "config.yaml")
    assert cfg.seed == 5 and cfg.duration == 2.0 and cfg.phases[1].angle_deg == -45.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["seed"] == 5
    assert abs(summary["alpha_h_final_deg"] + 45.0) < 45.0  # on its way from the start to -45


@pytest.mark.slow  # fast: test_run_in_process_writes_the_folder_and_reports_it (no figure)
def test_run_writes_the_folder_and_reports_it(tmp_path):
    out = tmp_path / "rotate"
    proc = deformbench("run", EXPERIMENTS / "kinematic_rotate.yaml", "--out", out, *SHORT,
                       "--set", "phases[1].angle_deg=-45", "--seed", 5)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # not a terminal: no progress bar
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("kinematic_rotate: completed 2 s in 200 steps (")
    assert f"  run folder: {out}" in lines and f"  figure:     {out / 'figure.png'}" in lines
    assert any(line.startswith(f"  data:       {out / 'timeseries.npz'} (41 samples)") for line in lines)
    assert sorted(os.listdir(out)) == ["config.yaml", "figure.png", "summary.json", "timeseries.npz"]
    assert_rotated_run(out)


def test_run_in_process_writes_the_folder_and_reports_it(tmp_path, capsys):
    out = tmp_path / "rotate"
    assert cli.main(["run", str(EXPERIMENTS / "kinematic_rotate.yaml"), "--out", str(out), "--no-figure", *SHORT,
                     "--set", "phases[1].angle_deg=-45", "--seed", "5"]) == 0
    printed, err = capsys.readouterr()
    assert err == ""  # not a terminal: no progress bar
    lines = printed.splitlines()
    assert lines[0].startswith("kinematic_rotate: completed 2 s in 200 steps (")
    assert f"  run folder: {out}" in lines and not any(line.startswith("  figure:") for line in lines)
    data = f"  data:       {out / 'timeseries.npz'} (41 samples), {out / 'summary.json'}, {out / 'config.yaml'}"
    assert data in lines
    assert sorted(os.listdir(out)) == ["config.yaml", "summary.json", "timeseries.npz"]
    assert_rotated_run(out)


def test_invalid_input_is_refused_before_anything_is_written(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((EXPERIMENTS / "kinematic_rotate.yaml").read_text().replace("size: 0.5", "size: -0.5"))
    out = tmp_path / "never"
    refused(capsys, "run", bad, "--out", out,
            fragments=[f"deformbench: error: {bad}: phases[0].size: must be > 0, got -0.5"])
    refused(capsys, "run", EXPERIMENTS / "kinematic_rotate.yaml", "--out", out, "--set", "dt",
            fragments=["--set dt: missing '='"])
    refused(capsys, "run", tmp_path / "missing.yaml", "--out", out, fragments=["missing.yaml: no such file"])
    usage_error(capsys, "run", "--out", out,
                fragments=["the following arguments are required: FILE", "(see deformbench run --help)"])
    assert not out.exists()


def test_non_empty_folder_is_left_untouched(tmp_path, capsys):
    out = tmp_path / "busy"
    out.mkdir()
    (out / "keep.txt").write_text("data")
    refused(capsys, "run", "kinematic_rotate", "--out", out, *SHORT, fragments=["is not empty: pass --force"])
    assert os.listdir(out) == ["keep.txt"]


# builds every shipped experiment; fast: tests/config/test_config.py::test_every_shipped_experiment_validates
@pytest.mark.slow
def test_validate_reports_each_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("duration: 1\ndt: 0.1\nteam: {shape: {polygon: {sides: 4}}, initial: {ranodm: {spread: 1}}}\n")
    assert cli.main(["validate", *map(str, sorted(EXPERIMENTS.glob("*.yaml"))), str(bad)]) == 2
    out, err = capsys.readouterr()
    assert out.count("ok: ") == len(list(EXPERIMENTS.glob("*.yaml")))
    assert "(kinematic, 5 robots, 30 s, 1 phase, 601 samples)" in out
    for path in EXPERIMENTS.glob("*.yaml"):  # each built (MuJoCo compiled) and reset, as run does first
        assert f"ok: {path} (" in out
    assert err == (f"deformbench: error: {bad}: team.initial.ranodm: unknown key (did you mean "
                   "'random'?); allowed here: points, random\n")


def test_list_shows_the_shipped_experiments(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    for path in EXPERIMENTS.glob("*.yaml"):
        cfg = config.load(path)
        robots = "1 robot" if cfg.N == 1 else f"{cfg.N} robots"  # cantilever_rod holds one
        assert f"{robots}, {cfg.duration:g} s: {cfg.description}" in out
        assert out.count(path.stem) >= 1
    assert cli.main(["list", "--names"]) == 0
    assert capsys.readouterr().out.split() == sorted(p.stem for p in EXPERIMENTS.glob("*.yaml"))


@pytest.mark.slow  # a figure.png; fast: test_run_in_process_writes_the_folder_and_reports_it
def test_plot_redraws_the_figure(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", "kinematic_rotate", "--out", str(out), "--quiet", "--no-figure", *SHORT]) == 0
    assert capsys.readouterr().out == f"{out}\n"
    assert not (out / "figure.png").exists()
    assert cli.main(["plot", str(out)]) == 0
    assert capsys.readouterr().out == f"{out / 'figure.png'}\n"
    assert (out / "figure.png").read_bytes()[:4] == b"\x89PNG"
    refused(capsys, "plot", tmp_path, fragments=["is not a run folder: it has no config.yaml"])


def test_diverged_run_exits_1_naming_the_step(tmp_path, capsys):
    assert cli.main(["run", "paper_fig3_pentagon_noiseless", "--out", str(tmp_path / "div"), "--quiet",
                     "--no-figure", "--set", "controller.gain=1000", "--set", "control_dt=0.1",
                     "--set", "record.every=0.1"]) == 1
    assert capsys.readouterr().err == (
        "deformbench: diverged: robot positions left the bound: mean |coordinate| "
        "4.02e+07 m > 1e+06 m at step 40 (t = 0.4 s); the samples before it are in "
        f"{tmp_path / 'div'}\n")
    assert len(rundir.read_timeseries(tmp_path / "div")["t"]) == 4


@pytest.mark.parametrize("name", [c.name for c in cli.COMMANDS])
def test_every_subcommand_has_help_with_examples(name, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main([name, "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert f"usage: deformbench {name}" in text and "examples:\n  deformbench " + name in text


def test_top_level_help_lists_subcommands(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = capsys.readouterr().out
    for name in ("run", "validate", "list", "plot", "schema"):
        assert f"    {name}" in text
    assert "exit status: 0 ok, 1 diverged run, 2 bad input, 130/143 interrupted" in text


def test_schema_command_prints_the_reference(capsys):
    assert cli.main(["schema"]) == 0
    assert capsys.readouterr().out == (REPO / "docs" / "schema.md").read_text()


def test_shipped_names_and_their_misspellings(tmp_path, capsys):
    assert cli.main(["run", "kinematic_rotate", "--out", str(tmp_path / "r"), "--quiet", "--no-figure", *SHORT]) == 0
    assert capsys.readouterr().out == f"{tmp_path / 'r'}\n"
    assert np.isfinite(rundir.read_timeseries(tmp_path / "r")["gamma"]).all()
    assert cli.main(["validate", "kinematic_rotat"]) == 2
    assert capsys.readouterr().err == (
        "deformbench: error: kinematic_rotat: no such file (did you mean the shipped experiment "
        "'kinematic_rotate'?); `deformbench list` shows the shipped experiments\n")


def test_usage_errors_are_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["swepe"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid choice: 'swepe'" in err
    with pytest.raises(SystemExit) as info:
        cli.main(["run", "x.yaml", "--seed", "one"])
    assert info.value.code == 2 and "argument --seed: invalid int value: 'one'" in capsys.readouterr().err


def test_recording_info_describes_each_file(tmp_path, capsys):
    from deformbench import recordings
    from tests.support import arc_markers, deform_pickle

    (tmp_path / "take.pkl").write_bytes(deform_pickle(arc_markers()))
    recordings.write(recordings.read(tmp_path / "take.pkl", held=((0, 1),)), tmp_path / "take.npz")
    assert cli.main(["recording", "info", str(tmp_path / "take.pkl"), str(tmp_path / "take.npz")]) == 0
    assert capsys.readouterr().out == (
        f"{tmp_path / 'take.pkl'}: 4 frames, 13 markers, 100 Hz, 0.03 s; rope length 0.75 m (min 0.75, max 0.75); "
        "held (0, 1), (12, 11)\n"
        f"{tmp_path / 'take.npz'}: 4 frames, 13 markers, 100 Hz, 0.03 s; rope length 0.75 m (min 0.75, max 0.75); "
        "held (0, 1)\n")


def test_recording_info_names_the_steps_where_frames_were_likely_dropped(tmp_path, capsys):
    from tests.support import arc_markers, deform_pickle

    markers = arc_markers(frames=12)
    markers[6:] += 0.02 * np.array([1.0, 0.0, 0.0])  # every marker steps 0.03 m between 5 and 6, 0.01 m elsewhere
    (tmp_path / "take.pkl").write_bytes(deform_pickle(markers))
    assert cli.main(["recording", "info", str(tmp_path / "take.pkl")]) == 0
    assert capsys.readouterr().out.endswith(
        "\n  likely dropped frames: every marker's step 1.8x or more its neighbouring steps at 5 -> 6 (3.0x)\n")


def test_recording_info_takes_the_rate_of_a_csv_from_its_flag(tmp_path, capsys):
    from deformbench import recordings
    from tests.support import arc_markers

    rec = recordings.Recording(t=np.arange(4) / 50.0, markers=arc_markers(), held=((0, 1), (12, 11)), rate=50.0,
                               source="made")
    recordings.write(rec, tmp_path / "take.csv")
    assert cli.main(["recording", "info", str(tmp_path / "take.csv"), "--rate", "50"]) == 0
    assert capsys.readouterr().out.startswith(f"{tmp_path / 'take.csv'}: 4 frames, 13 markers, 50 Hz, 0.06 s;")
    usage_error(capsys, "recording", "info", tmp_path / "take.csv", "--rate", "0",
                fragments=["argument --rate: expected samples per second > 0, got '0'"])


def test_recording_info_reports_a_bad_file_in_one_line_and_goes_on_to_the_next(tmp_path, capsys):
    from tests.support import arc_markers, deform_pickle

    (tmp_path / "good.pkl").write_bytes(deform_pickle(arc_markers()))
    (tmp_path / "cut.pkl").write_bytes(deform_pickle(arc_markers())[:100])
    assert cli.main(["recording", "info", str(tmp_path / "cut.pkl"), str(tmp_path / "good.pkl")]) == 2
    out, err = capsys.readouterr()
    assert out.startswith(f"{tmp_path / 'good.pkl'}: 4 frames") and out.count("\n") == 1
    assert err.startswith(f"deformbench: error: {tmp_path / 'cut.pkl'}: not a complete pickle") and err.count("\n") == 1
    refused(capsys, "recording", "info", tmp_path / "missing.npz",
            fragments=[f"{tmp_path / 'missing.npz'}: cannot read it: No such file or directory"])
