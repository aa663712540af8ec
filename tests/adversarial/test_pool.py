"""The local backend's process pool (pebble) under hostile tasks: a worker that exits on its own
with a status, a task that raises in the worker rather than returning a failed run, a worker
that ignores SIGTERM when the caller stops reading, and the pool's size."""

from __future__ import annotations

import csv
import multiprocessing
import os
import signal
import time
from pathlib import Path

import pytest

from conftest import team_file, write
from deformbench.sweep import backends, engine, grid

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


def meet(folder: str) -> int:
    """Say this task started, wait (at most 30 s) until two tasks have, and return this pid."""
    Path(folder, f"started-{os.getpid()}-{time.monotonic_ns()}").touch()
    deadline = time.monotonic() + 30
    while len(os.listdir(folder)) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    return os.getpid() if len(os.listdir(folder)) >= 2 else -1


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
