"""Sweeps under faults: a worker killed in a run, a run raising in a worker, the sweep's own
process killed, a backend that cannot start, a folder that is not a sweep's, and grids or
comparisons too large to plan or naming an empty law. After each, results.csv says what happened
(or nothing was written at all)."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
from contextlib import suppress
from pathlib import Path
from unittest import mock

import pytest

from deformbench import cli, laws, runner
from deformbench.config import grid
from deformbench.sweep import backends, engine
from tests.support import FORKSERVER, alive, family, team_file, write

SCRIPT = Path(sys.executable).parent / "deformbench"

TINY = team_file(duration=0.5, sides=4, noise="{actuation_std: 0.01}", record=0.05)
KILLED_SEED, RAISING_SEED = 1, 2


def rows(folder: Path) -> list[dict]:
    with open(folder / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def explode(cfg, *args, **kwargs):
    raise RuntimeError("simulated crash inside a worker")


def faulty_point(task: engine.Task) -> engine.Result:
    """engine.run_point, except that the run of KILLED_SEED kills its worker process and the
    run of RAISING_SEED raises."""
    seed = task.config["seed"]
    if seed == KILLED_SEED:
        os.kill(os.getpid(), signal.SIGKILL)
    if seed == RAISING_SEED:
        with mock.patch.object(runner, "execute", explode):
            return engine.run_point(task)
    return engine.run_point(task)


class Faulty(backends.LocalBackend):
    """Local workers that run faulty_point instead of engine.run_point."""

    def map(self, fn, tasks):
        return super().map(faulty_point, tasks)


# worker processes; fast: tests/sweep/test_pool_hostile.py::test_sys_exit_inside_a_run_is_an_error_result_of_that_point
@pytest.mark.slow
@FORKSERVER
def test_a_killed_worker_fails_only_its_own_point(tmp_path):
    plan = engine.plan(write(tmp_path, TINY), [grid.parse_axis("seed=0,1,3,4,5")])
    out = tmp_path / "killed"
    report = engine.execute(plan, out, lambda n: Faulty(2))
    table = rows(out)
    assert {r["point"]: r["status"] for r in table} == {
        "seed-0": "completed", "seed-1": "error", "seed-3": "completed", "seed-4": "completed", "seed-5": "completed"}
    died = "WorkerDied: the worker process running this point died (killed by SIGKILL)"
    assert table[1]["message"] == died and table[1]["gamma_ratio"] == ""
    assert died in (out / "runs" / "seed-1" / "error.txt").read_text()
    assert all(float(r["gamma_ratio"]) > 0 for r in table if r["status"] == "completed")
    assert report.counts == {"completed": 4, "error": 1} and report.exit_code == 1


@pytest.mark.slow  # worker processes
@FORKSERVER
def test_a_runs_traceback_in_a_worker_reaches_error_txt(tmp_path):
    plan = engine.plan(write(tmp_path, TINY), [grid.parse_axis(f"seed=0,{RAISING_SEED}")])
    out = tmp_path / "raised"
    engine.execute(plan, out, lambda n: Faulty(2))
    assert [(r["point"], r["status"]) for r in rows(out)] == [("seed-0", "completed"), ("seed-2", "error")]
    assert rows(out)[1]["message"] == "RuntimeError: simulated crash inside a worker"
    error = (out / "runs" / "seed-2" / "error.txt").read_text()
    assert error.startswith("Traceback") and "in explode" in error and "in run_point" in error
    assert json.loads((out / "runs" / "seed-2" / "summary.json").read_text())["status"] == "error"


def command_line(pid: int) -> str:
    with suppress(OSError):
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    return ""


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="finds the processes in Linux's /proc")
def test_killing_the_sweep_ends_its_workers_forkserver_and_resource_tracker(tmp_path):
    # every run says it started, then waits forever: the kill finds both workers inside a run
    gate = tmp_path / "gate"
    gate.mkdir()
    (gate / "sitecustomize.py").write_text(
        "import os, threading\nfrom deformbench import runner\n"
        "def execute(cfg, *a, **k):\n"
        f"    open(os.path.join({str(gate)!r}, f'started-{{cfg.seed}}'), 'w').close()\n"
        "    threading.Event().wait()\n"
        "runner.execute = execute\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(gate), os.environ.get("PYTHONPATH", "")])}
    out = tmp_path / "sweep"
    proc = subprocess.Popen([str(SCRIPT), "sweep", str(write(tmp_path, TINY)), "--grid", "seed=0:4",
                             "--workers", "2", "--out", str(out)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    descendants: set[int] = set()
    try:
        deadline = time.monotonic() + 60
        while len(list(gate.glob("started-*"))) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None, f"the sweep ended before it could be killed: {proc.stderr.read()}"
        descendants = family(proc.pid)
        lines = [command_line(pid) for pid in descendants]
        assert len(descendants) >= 4, lines  # two workers, the forkserver, the resource tracker
        assert any("resource_tracker" in line for line in lines) and any("forkserver" in line for line in lines)
        proc.kill()
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10
        while any(alive(pid) for pid in descendants) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not [command_line(pid) for pid in descendants if alive(pid)]
        # results.csv was written before the runs started: every point is still pending
        assert [(r["point"], r["status"]) for r in rows(out)] == [(f"seed-{k}", "pending") for k in range(4)]
    finally:
        for pid in [proc.pid, *descendants]:
            with suppress(OSError):
                if alive(pid):
                    os.kill(pid, signal.SIGKILL)
        proc.stderr.close()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("args, message", [
    (["--scheduler", "not a url"], "'not a url' is not a Dask scheduler address: give tcp://HOST:PORT"),
    (["--backend", "dask", "--address", "tcp://host:port"], "'tcp://host:port' is not a Dask scheduler address"),
    pytest.param(["--scheduler", "UNREACHABLE"], "cannot reach the Dask scheduler at tcp://127.0.0.1:",
                 marks=pytest.mark.slow),  # Dask's client and its connect timeout
])
def test_a_bad_or_unreachable_scheduler_writes_nothing(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.setattr(backends, "CONNECT_TIMEOUT", 0.5)
    args = [f"tcp://127.0.0.1:{free_port()}" if a == "UNREACHABLE" else a for a in args]
    out = tmp_path / "never"
    assert cli.main(["sweep", str(write(tmp_path, TINY)), "--grid", "seed=0:2", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not out.exists()


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    return {str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in folder.rglob("*") if p.is_file()}


def test_resume_and_force_refuse_a_folder_that_is_not_a_sweep(tmp_path, capsys):
    path = write(tmp_path, TINY)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "results.csv").write_text("experiment,score\nmy own,42\n")
    (mine / "notes.txt").write_text("do not lose this\n")
    before = snapshot(mine)
    for flag in (["--resume"], ["--force"], []):
        assert cli.main(["sweep", str(path), "--grid", "seed=0:2", "--workers", "1", "--out", str(mine), *flag]) == 2
        err = capsys.readouterr().err
        assert f"{mine} is not empty and not a sweep folder (it has no sweep.json)" in err and err.count("\n") == 1
        assert snapshot(mine) == before, flag
    # a folder a sweep made is marked, and resumes
    made = tmp_path / "made"
    assert cli.main(["sweep", str(path), "--grid", "seed=0:2", "--workers", "1", "--out", str(made)]) == 0
    marker = json.loads((made / "sweep.json").read_text())
    assert marker["kind"] == "deformbench sweep" and marker["grid"] == ["seed"]
    capsys.readouterr()
    assert cli.main(["sweep", str(path), "--grid", "seed=0:2", "--workers", "1", "--out", str(made), "--resume"]) == 0
    assert "nothing to do: all 2 points" in capsys.readouterr().out


def test_too_large_grids_and_comparisons_and_empty_laws_are_refused(tmp_path, capsys):
    path = write(tmp_path, TINY)
    out = tmp_path / "never"
    n = len(laws.comparable())  # compare's default laws
    allowed = ", ".join(laws.available())
    for argv, message in [
        (["compare", "--seeds", "1000000"], f"--seeds: {n} laws x 1000000 seeds = {n * 1000000} runs, more than "
                                            f"the 100000 one comparison takes: give --seeds {100000 // n} or less"),
        (["compare", "--laws", ""], f"--laws: an empty name in ''; allowed: {allowed}"),
        (["compare", "--laws", "deformation, ,distance"], "--laws: an empty name in 'deformation,,distance'"),
        (["compare", "--laws", "deformaton"], "unknown law 'deformaton' (did you mean 'deformation'?)"),
        (["sweep", "--grid", "controller.gain=1,2", "--grid", "seed=0:50001"],
         "--grid: the grid has 100002 points (2 x 50001), more than the 100000 a sweep may have: split seed "
         "(50001 values) over several sweeps, each with its own --out"),
    ]:
        assert cli.main([argv[0], str(path), *argv[1:], "--out", str(out)]) == 2, argv
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    assert not out.exists()


def test_planning_shows_its_progress(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(engine, "PLAN_BAR_DELAY", 0)
    engine.plan(write(tmp_path, TINY), [grid.parse_axis("seed=0:3")], progress=True)
    assert "planning" in capsys.readouterr().err
