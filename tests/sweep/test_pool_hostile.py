"""The local backend's process pool (pebble) under hostile tasks: a worker that exits on its own
with a status, a task that raises in the worker rather than returning a failed run, a worker
that ignores SIGTERM when the caller stops reading, the pool's size, and a sweep on two workers
stopped by SIGINT or SIGTERM."""

from __future__ import annotations

import csv
import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from contextlib import suppress
from pathlib import Path

import pytest

from deformbench.config import grid
from deformbench.sweep import backends, engine
from tests.support import FORKSERVER, alive, family, team_file, write

TINY = team_file(duration=0.5, sides=4, record=0.05)
FAULTY_SEED = 1


def rows(folder: Path) -> list[dict]:
    with open(folder / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


class Swapped(backends.LocalBackend):
    """Two local workers that run ``point`` instead of engine.run_point."""

    def __init__(self, point):
        super().__init__(2)
        self.point = point

    def map(self, fn, tasks):
        return super().map(self.point, tasks)


def exiting_point(task: engine.Task) -> engine.Result:
    """engine.run_point, except that the worker running FAULTY_SEED exits with status 3."""
    if task.config["seed"] == FAULTY_SEED:
        os._exit(3)
    return engine.run_point(task)


def raising_point(task: engine.Task) -> engine.Result:
    """engine.run_point, except that FAULTY_SEED raises in the worker, outside any run."""
    if task.config["seed"] == FAULTY_SEED:
        raise RuntimeError("the worker failed outside the run")
    return engine.run_point(task)


@pytest.mark.slow
def test_a_worker_that_exits_with_status_3_fails_only_its_own_point(tmp_path):
    plan = engine.plan(write(tmp_path, TINY), [grid.parse_axis("seed=0,1,2")])
    out = tmp_path / "exited"
    report = engine.execute(plan, out, lambda n: Swapped(exiting_point))
    table = rows(out)
    assert [(r["point"], r["status"]) for r in table] == [
        ("seed-0", "completed"), ("seed-1", "error"), ("seed-2", "completed")]
    died = "WorkerDied: the worker process running this point died (exit status 3)"
    assert table[1]["message"] == died and table[1]["gamma_ratio"] == ""
    assert died in (out / "runs" / "seed-1" / "error.txt").read_text()
    assert report.counts == {"completed": 2, "error": 1} and report.exit_code == 1


@pytest.mark.slow  # worker processes
@FORKSERVER
def test_a_task_raising_in_a_worker_is_an_error_row_with_the_workers_traceback(tmp_path):
    plan = engine.plan(write(tmp_path, TINY), [grid.parse_axis("seed=0,1")])
    out = tmp_path / "raised"
    report = engine.execute(plan, out, lambda n: Swapped(raising_point))
    table = rows(out)
    assert [(r["point"], r["status"]) for r in table] == [("seed-0", "completed"), ("seed-1", "error")]
    assert table[1]["message"] == "RuntimeError: the worker failed outside the run"
    error = (out / "runs" / "seed-1" / "error.txt").read_text()
    # the frames of the worker come back with the exception (pebble's remote traceback)
    assert 'in raising_point\n    raise RuntimeError("the worker failed outside the run")' in error
    assert error.rstrip().endswith("RuntimeError: the worker failed outside the run")
    assert report.counts == {"completed": 1, "error": 1}


def exiting_task(x: int) -> int:
    """sys.exit(0) for task 1 (a library or a policy that exits), x * 10 for the others."""
    if x == 1:
        sys.exit(0)
    return 10 * x


@pytest.mark.slow  # worker processes; fast: test_sys_exit_inside_a_run_is_an_error_result_of_that_point
@FORKSERVER
def test_a_task_calling_sys_exit_in_a_worker_fails_that_task_and_not_the_caller():
    with backends.LocalBackend(2) as backend:
        outcome = dict(backend.map(exiting_task, [0, 1, 2, 3]))
    assert {i: outcome[i] for i in (0, 2, 3)} == {0: 0, 2: 20, 3: 30}
    assert isinstance(outcome[1], RuntimeError)
    assert str(outcome[1]) == "the task raised SystemExit(0) in its worker"


def test_sys_exit_inside_a_run_is_an_error_result_of_that_point(tmp_path, monkeypatch):
    plan = engine.plan(write(tmp_path, TINY), [grid.parse_axis("seed=0")])
    monkeypatch.setattr("deformbench.runner.execute", lambda *a, **k: sys.exit(0))  # a law that exits
    result = engine.run_point(engine.Task("seed-0", plan.configs["seed-0"]))
    assert (result.status, result.message) == ("error", "SystemExit: 0")
    assert result.error.rstrip().endswith("SystemExit: 0")


def meet(folder: str) -> int:
    """Say this task started, wait (at most 30 s) until two tasks have, and return this pid."""
    Path(folder, f"started-{os.getpid()}-{time.monotonic_ns()}").touch()
    deadline = time.monotonic() + 30
    while len(os.listdir(folder)) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    return os.getpid() if len(os.listdir(folder)) >= 2 else -1


@pytest.mark.slow  # worker processes
@FORKSERVER
def test_two_workers_run_two_tasks_at_once_in_two_processes_besides_the_caller(tmp_path):
    with backends.LocalBackend(2) as backend:
        pids = dict(backend.map(meet, [str(tmp_path)] * 2))
    assert sorted(pids) == [0, 1]
    assert -1 not in pids.values() and len(set(pids.values())) == 2 and os.getpid() not in pids.values()


def test_an_empty_task_list_yields_nothing_and_starts_no_worker():
    before = set(multiprocessing.active_children())
    with backends.LocalBackend(2) as backend:
        assert list(backend.map(os.getpid, [])) == []
    assert set(multiprocessing.active_children()) == before


def deaf(folder: str) -> int:
    """Task 0 returns at once; any other ignores SIGTERM, writes its pid and sleeps a minute."""
    if folder == "quick":
        return 0
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    Path(folder, "pid").write_text(str(os.getpid()))
    time.sleep(60)
    return 1


@pytest.mark.slow
def test_a_stream_closed_early_ends_a_worker_that_ignores_sigterm(tmp_path):
    backend = backends.LocalBackend(2)
    stream = backend.map(deaf, ["quick", str(tmp_path)])
    assert next(stream) == (0, 0)
    deadline = time.monotonic() + 30
    while not (tmp_path / "pid").exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    pid = int((tmp_path / "pid").read_text())
    t0 = time.monotonic()
    stream.close()
    assert time.monotonic() - t0 < 15  # SIGTERM, then SIGKILL after pebble's grace (3 s a worker)
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # killed and reaped: no such process


SCRIPT = Path(sys.executable).parent / "deformbench"
#: sitecustomize of a sweep whose run of seed 2 and later says it started, waits for its stop
#: signal, lets a second pass (the parent has stopped reading by then), and runs as interrupted
GATE = """import os, time
from deformbench import runner
_real = runner.execute
def execute(cfg, *a, stop, **k):
    if cfg.seed >= 2:
        open(os.path.join({gate!r}, f"started-{{cfg.seed}}"), "w").close()
        while stop() is None:
            time.sleep(0.01)
        time.sleep(1)
    return _real(cfg, *a, stop=stop, **k)
runner.execute = execute
"""


def started(gate: Path, out: Path) -> bool:
    """Whether seeds 0 and 1 are stored as completed and the two gated runs have started."""
    done = [json.loads(p.read_text() or "{}").get("status") for p in (out / "runs").glob("seed-[01]/summary.json")]
    return done == ["completed"] * 2 and len(list(gate.glob("started-*"))) == 2


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="finds the processes in Linux's /proc")
@pytest.mark.parametrize("signum, group", [(signal.SIGINT, True), (signal.SIGTERM, False)],
                         ids=["sigint-to-the-group", "sigterm-to-the-sweep"])
def test_a_signal_stops_a_two_worker_sweep_keeping_its_finished_points(tmp_path, signum, group):
    # SIGINT as a terminal's Ctrl-C sends it (to the whole process group); SIGTERM to the sweep only
    gate = tmp_path / "gate"
    gate.mkdir()
    (gate / "sitecustomize.py").write_text(GATE.format(gate=str(gate)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(gate), os.environ.get("PYTHONPATH", "")])}
    out = tmp_path / "sweep"
    args = [str(SCRIPT), "sweep", str(write(tmp_path, TINY)), "--grid", "seed=0:8", "--workers", "2",
            "--out", str(out)]
    proc = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    descendants: set[int] = set()
    try:
        deadline = time.monotonic() + 60
        while not started(gate, out) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None, f"the sweep ended before the signal: {proc.communicate()}"
        descendants = family(proc.pid)
        if group:
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        printed, err = proc.communicate(timeout=30)
        assert proc.returncode == 128 + signum, err
        name = signal.Signals(signum).name
        assert f"stopped by {name}: finished runs are kept; continue with --resume --out {out}\n" in printed
        # the two finished runs are kept; the stopped ones left nothing
        kept = {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/summary.json")}
        assert sorted(kept) == ["seed-0", "seed-1"]
        assert [(r["point"], r["status"]) for r in rows(out)][2:] == [(f"seed-{k}", "pending") for k in range(2, 8)]
        deadline = time.monotonic() + 10
        while any(alive(pid) for pid in descendants) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not [pid for pid in descendants if alive(pid)]
    finally:
        for pid in [proc.pid, *descendants]:
            with suppress(OSError):
                if alive(pid):
                    os.kill(pid, signal.SIGKILL)
    resumed = subprocess.run([*args, "--resume"], capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert "6 of 8 points to run (2 finished kept)" in resumed.stdout
    assert {r["status"] for r in rows(out)} == {"completed"} and len(rows(out)) == 8
    assert {name: (out / "runs" / name / "summary.json").stat().st_mtime_ns for name in kept} == kept
