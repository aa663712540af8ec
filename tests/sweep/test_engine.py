"""Sweeps: grids through the CLI, local and Dask backends, failures as rows, resume after a kill."""

from __future__ import annotations

import csv
import json
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from deformbench import cli, config, runner
from deformbench.config import grid
from deformbench.sweep import backends, engine
from tests.support import FORKSERVER, team_file

SCRIPT = Path(sys.executable).parent / "deformbench"

TINY = team_file(duration=1.0, sides=4, noise="{measurement_std: 0.01, actuation_std: 0.01}", record=0.05)


@pytest.fixture
def tiny(tmp_path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    return path


def rows(folder: Path) -> list[dict]:
    with open(folder / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def run_data(folder: Path) -> dict[str, bytes]:
    """Every point's timeseries.npz and config.yaml, by point: the bits a sweep must reproduce."""
    return {f"{p.name}/{name}": (p / name).read_bytes()
            for p in sorted((folder / "runs").iterdir()) for name in ("timeseries.npz", "config.yaml")}


def test_grid_expansion_and_naming_through_the_cli(tiny, tmp_path, capsys):
    out = tmp_path / "sweep"
    code = cli.main(["sweep", str(tiny), "--grid", "controller.gain=0.5,1e-0", "--grid", "seed=0:2",
                     "--workers", "1", "--out", str(out)])
    assert code == 0
    names = ["gain-0.5_seed-0", "gain-0.5_seed-1", "gain-1.0_seed-0", "gain-1.0_seed-1"]
    assert sorted(os.listdir(out / "runs")) == names
    table = rows(out)
    assert [r["point"] for r in table] == names
    assert list(table[0])[:5] == ["point", "controller.gain", "seed", "status", "message"]
    assert {r["status"] for r in table} == {"completed"}
    assert [(r["controller.gain"], r["seed"]) for r in table] == [("0.5", "0"), ("0.5", "1"), ("1.0", "0"),
                                                                 ("1.0", "1")]
    cfg = config.load(out / "runs" / "gain-1.0_seed-1" / "config.yaml")
    assert cfg.controller.gain == 1.0 and cfg.seed == 1 and cfg.sweep is None
    summary = json.loads((out / "runs" / "gain-0.5_seed-1" / "summary.json").read_text())
    assert float(table[1]["path_length"]) == summary["path_length"]  # full precision in the CSV
    printed = capsys.readouterr().out
    assert "controller.gain  runs" in printed and "0.5              2 ok" in printed
    assert f"4 completed; results: {out / 'results.csv'}" in printed


def test_the_files_sweep_section_and_its_errors(tiny, tmp_path):
    path = tmp_path / "swept.yaml"
    path.write_text(TINY + "sweep:\n  grid:\n    noise.measurement_std: [1e-3, 0.02]\n"
                           "    seed: {start: 3, stop: 7, step: 2}\n")
    plan = engine.plan(path)
    assert plan.keys == ("noise.measurement_std", "seed")
    assert [p.name for p in plan.points] == ["measurement-std-0.001_seed-3", "measurement-std-0.001_seed-5",
                                             "measurement-std-0.02_seed-3", "measurement-std-0.02_seed-5"]
    assert all("sweep" not in c for c in plan.configs.values())  # every point is one run
    assert plan.configs["measurement-std-0.02_seed-5"]["seed"] == 5
    # --grid replaces the section
    assert [p.name for p in engine.plan(path, [grid.parse_axis("seed=0:2")]).points] == ["seed-0", "seed-1"]
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY + "sweep: {grid: {controller.gain: [1, -2]}}\n")
    with pytest.raises(config.ConfigError, match=r"controller\.gain: must be > 0, got -2 "
                                                 r"\(set by sweep\.grid controller\.gain=-2\)"):
        engine.plan(bad)
    bad.write_text(TINY + "sweep: {grid: {seed: {start: 4, stop: 2}}}\n")
    with pytest.raises(config.ConfigError, match=r"sweep\.grid\.seed: a range start:stop\[:step\] needs start < stop"):
        config.load(bad)
    with pytest.raises(config.ConfigError, match="nothing to sweep: give --grid"):
        engine.plan(tiny)


def test_cli_refusals_come_before_anything_is_written(tiny, tmp_path, capsys):
    out = tmp_path / "never"
    for args, message in [
        (["--grid", "controller.gian=1,2"], "controller.gian: unknown key (did you mean 'gain'?)"),
        (["--grid", "gain"], "grid axis 'gain' must look like key.path=v1,v2"),
        (["--grid", "seed=0:2", "--address", "tcp://127.0.0.1:1"], "--address is for the dask backend"),
        (["--grid", "seed=0:2", "--scheduler", "local", "--backend", "local"], "--scheduler already picks"),
        (["--grid", "seed=0:2", "--resume", "--out", ""], "--resume needs --out DIR"),
    ]:
        argv = ["sweep", str(tiny), *args] + ([] if "--out" in args else ["--out", str(out)])
        assert cli.main(argv) == 2, args
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    assert not out.exists()


@pytest.mark.slow
def test_two_local_workers_and_dask_give_the_same_bits(tiny, tmp_path):
    plan = engine.plan(tiny, [grid.parse_axis("controller.law=deformation,distance"),
                              grid.parse_axis("seed=0:2")])
    folders = {}
    for name, make in [("one", lambda n: backends.LocalBackend(1)),
                       ("two", lambda n: backends.LocalBackend(2)),
                       ("dask", lambda n: backends.DaskBackend(None, workers=2))]:
        report = engine.execute(plan, tmp_path / name, make)
        assert report.counts == {"completed": 4} and report.ran == 4 and report.exit_code == 0
        folders[name] = tmp_path / name
    reference = run_data(folders["one"])
    assert len(reference) == 8
    for name in ("two", "dask"):
        assert run_data(folders[name]) == reference, name
        assert [{k: v for k, v in r.items() if k != "wall_time"} for r in rows(folders[name])] == \
               [{k: v for k, v in r.items() if k != "wall_time"} for r in rows(folders["one"])]


def test_failing_points_are_rows_and_the_sweep_goes_on(tiny, tmp_path, monkeypatch, capsys):
    real = runner.execute

    def flaky(cfg, *args, **kw):
        if cfg.seed == 1:
            raise RuntimeError("simulated simulator crash\nsecond line")
        return real(cfg, *args, **kw)

    monkeypatch.setattr(runner, "execute", flaky)  # one worker: the runs are in this process
    out = tmp_path / "faults"
    code = cli.main(["sweep", str(tiny), "--set", "duration=4", "--grid", "controller.gain=1,1000",
                     "--grid", "seed=0:2", "--workers", "1", "--out", str(out)])
    assert code == 1
    status = {r["point"]: (r["status"], r["message"]) for r in rows(out)}
    assert status["gain-1_seed-0"][0] == "completed"
    assert status["gain-1000_seed-0"][0] == "diverged" and "left the bound" in status["gain-1000_seed-0"][1]
    assert status["gain-1_seed-1"] == ("error", "RuntimeError: simulated simulator crash")
    crashed = out / "runs" / "gain-1_seed-1"
    assert "Traceback" in (crashed / "error.txt").read_text()
    assert json.loads((crashed / "summary.json").read_text())["status"] == "error"
    assert "1 completed, 2 error, 1 diverged; results:" in capsys.readouterr().out  # in grid order
    # a task the worker cannot even validate is a row too, not an exception
    result = engine.run_point(engine.Task("broken", {"duration": -1}))
    assert result.status == "error" and result.message.startswith("ConfigError: broken: ")


def stubborn(x: int) -> bytes:
    """A task that, like a run, catches SIGTERM and returns more than a pipe holds; task 2 kills
    its own worker process."""
    signal.signal(signal.SIGTERM, lambda *a: None)
    if x == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(0.3)
    return b"x" * 2**20


@pytest.mark.slow
def test_a_killed_worker_costs_only_its_task_and_a_stream_stopped_early_does_not_hang():
    out: dict = {}
    before = set(multiprocessing.active_children())

    def consume():
        with backends.LocalBackend(2) as backend:
            out.update(backend.map(stubborn, list(range(6))))
            stream = backend.map(stubborn, [0, 1])
            out["first"] = next(stream)
            stream.close()  # the other worker is inside its task, catching SIGTERM

    thread = threading.Thread(target=consume, daemon=True)
    thread.start()
    thread.join(timeout=60)
    assert not thread.is_alive(), "the backend hung"
    died = out.pop(2)
    assert isinstance(died, backends.WorkerDied) and died.exitcode == -signal.SIGKILL
    assert str(died) == "the worker process running this point died (killed by SIGKILL)"
    assert out.pop("first")[1] == b"x" * 2**20
    assert out == {i: b"x" * 2**20 for i in (0, 1, 3, 4, 5)}  # the others ran, some on the replacement
    assert set(multiprocessing.active_children()) == before  # every worker was ended and reaped


def worker_state(_) -> tuple[int, bool, list[str]]:
    """What a worker starts with: its parent process, SIGINT ignored, the preloaded modules."""
    return os.getppid(), signal.getsignal(signal.SIGINT) is signal.SIG_IGN, \
        [m for m in backends.PRELOAD if m in sys.modules]


def render_tiny(_) -> tuple:
    """Render one frame of a one-sphere scene (the check that GL works in a worker)."""
    import mujoco

    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    with mujoco.Renderer(model, 16, 16) as r:
        r.update_scene(mujoco.MjData(model))
        return r.render().shape


@pytest.mark.slow  # worker processes (every test that starts them is in the slow step)
@FORKSERVER
def test_workers_start_clean_with_the_run_modules_imported():
    with backends.LocalBackend(2) as backend:
        states = dict(backend.map(worker_state, [0, 1]))
    for parent, ignores_sigint, preloaded in states.values():
        assert parent != os.getpid()  # forked from a clean server, not from this process
        assert ignores_sigint and preloaded == list(backends.PRELOAD)


@pytest.mark.slow
def test_workers_render_after_the_caller_rendered():
    from deformbench.physics import render

    if not render.available().available:
        pytest.skip(render.available().reason)
    render_tiny(None)  # this process now holds GL state that a forked child would hang on
    out: dict = {}

    def consume():
        with backends.LocalBackend(2) as backend:
            out.update(backend.map(render_tiny, [0, 1]))

    thread = threading.Thread(target=consume, daemon=True)
    thread.start()
    thread.join(timeout=60)
    assert not thread.is_alive(), "a worker hung rendering after its caller rendered"
    assert out == {0: (16, 16, 3), 1: (16, 16, 3)}


@pytest.mark.slow
def test_resume_after_a_killed_sweep_runs_only_what_is_missing(tiny, tmp_path):
    out = tmp_path / "killed"
    args = ["sweep", str(tiny), "--grid", "seed=0:8", "--workers", "1", "--out", str(out)]
    # in the sweep to be killed, the run of seed 2 and later waits forever: the kill finds exactly
    # two runs finished, whatever the machine's speed
    gate = tmp_path / "gate"
    gate.mkdir()
    (gate / "sitecustomize.py").write_text(
        "import threading\nfrom deformbench import runner\n_real = runner.execute\n"
        "def execute(cfg, *a, **k):\n    if cfg.seed >= 2:\n        threading.Event().wait()\n"
        "    return _real(cfg, *a, **k)\nrunner.execute = execute\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(gate), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([str(SCRIPT), *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    deadline = time.monotonic() + 60
    done: list[Path] = []
    while len(done) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
        done = [p for p in (out / "runs").glob("*/summary.json")
                if json.loads(p.read_text() or "{}").get("status") == "completed"]
    assert proc.poll() is None, f"the sweep ended before it could be killed: {proc.stderr.read()}"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    proc.stderr.close()
    finished = {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/summary.json")
                if json.loads(p.read_text())["status"] == "completed"}
    assert len(finished) == 2
    # the folder is refused without --resume; with it, only the missing points run
    again = subprocess.run([str(SCRIPT), *args], capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and "pass --resume" in again.stderr
    resumed = subprocess.run([str(SCRIPT), *args, "--resume"], capture_output=True, text=True, timeout=60)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{8 - len(finished)} of 8 points to run ({len(finished)} finished kept)" in resumed.stdout
    assert {r["status"] for r in rows(out)} == {"completed"} and len(rows(out)) == 8
    for name, mtime in finished.items():  # kept runs were not touched
        assert (out / "runs" / name / "summary.json").stat().st_mtime_ns == mtime
    # a finished sweep resumed again does nothing and says so; a changed experiment reruns
    plan = engine.plan(tiny, [grid.parse_axis("seed=0:8")])
    log: list[str] = []
    report = engine.execute(plan, out, lambda n: pytest.fail("no backend is needed"), resume=True,
                            log=log.append)
    assert report.ran == 0 and report.kept == 8
    assert log == [f"nothing to do: all 8 points of {out} are finished (--force reruns them)"]
    changed = engine.plan(tiny, [grid.parse_axis("seed=0:1")], ["record.every=0.1"])
    report = engine.execute(changed, out, lambda n: backends.LocalBackend(1), resume=True)
    assert report.ran == 1 and config.load(out / "runs" / "seed-0" / "config.yaml").record.every == 0.1
