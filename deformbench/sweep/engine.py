"""The one way to run many experiments: `deformbench sweep` and `deformbench compare` both end here.

A sweep is an experiment file, base ``--set`` overrides and the points of a grid
(:func:`deformbench.config.grid.expand`). :func:`plan` validates every point's experiment before
anything runs (a bad point is a ConfigError, exit status 2); :func:`execute` runs the points on
a backend (:mod:`deformbench.sweep.backends`) and writes the sweep folder::

    OUT/sweep.json           marks the folder as a sweep's (only such a folder is resumed or forced)
    OUT/results.csv          one row per point: point, parameters, status, message, metrics
    OUT/runs/<point name>/   the point's run folder (docs/design.md section 4)

Nothing is written before the folder is checked and the backend has started, so a refused
folder or an unreachable cluster leaves no trace.

Workers receive the point's resolved experiment as plain data, run it in memory with
:func:`deformbench.runner.execute` and send the :class:`~deformbench.runner.RunResult` back;
only the process that owns the sweep folder writes into it (workers on other hosts need no
shared file system): each point's run folder without figure.png unless ``figures`` (and with
video.mp4, rendered here, when the point's experiment renders). results.csv is rewritten
atomically as runs finish.

Statuses: ``completed`` and ``diverged`` are finished (a run is deterministic for its seed: a
rerun would diverge again); ``error`` (the run raised, or its worker died: error.txt has the
traceback, or how the worker ended), ``interrupted``
(SIGINT / SIGTERM) and ``pending`` (not run yet) are not. A point's summary.json is written last,
so a folder whose summary.json says finished and whose config.yaml is the planned experiment
holds a finished run; ``resume`` runs every other point and nothing else.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import json
import signal
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from deformbench import __version__, config, metrics, rundir, runner, signals
from deformbench.config import ConfigError, grid
from deformbench.config import overrides as _overrides
from deformbench.config.grid import Point
from deformbench.errors import Status
from deformbench.sweep.backends import Backend
from deformbench.sweep.stats import group, mean_ci, text_table

__all__ = ["FINISHED", "Plan", "Report", "Result", "SweepFolderError", "Task", "execute", "plan",
           "run_point", "summary_table"]

RESULTS = "results.csv"
RUNS = "runs"
#: The file that marks a sweep folder, and its ``kind``.
MARKER = "sweep.json"
KIND = "deformbench sweep"
ERROR_FILE = "error.txt"
#: Statuses of a run that a resumed sweep keeps.
FINISHED = tuple(s for s in Status if s.finished)
#: summary.json keys of results.csv besides the metrics of :data:`deformbench.metrics.COLUMNS`.
SUMMARY_COLUMNS = ("wall_time", "gamma_initial", "gamma_final")
#: Metrics of the table printed at the end of a sweep.
HEADLINE = ("gamma_ratio", "time_to_1pct", "path_length", "control_effort")
#: Shortest interval between two rewrites of results.csv while runs finish, s.
WRITE_EVERY = 1.0
#: Most groups the end-of-sweep table shows (results.csv has them all).
TABLE_ROWS = 40
#: Seconds of planning before its progress bar shows.
PLAN_BAR_DELAY = 1.0


class SweepFolderError(rundir.RunFolderError):
    """A sweep folder that cannot be used as asked (exists, and neither resume nor force)."""


@dataclass(frozen=True)
class Task:
    """What a worker needs for one point: its name and its resolved experiment (plain data)."""

    name: str
    config: dict


@dataclass(frozen=True)
class Result:
    """A point's run as a worker returns it.

    Attributes:
        name: the point. status, message: how the run ended (``error``: it raised).
        run: the run in memory (None for an error).
        error: the traceback of an error, else None.
        signum: the signal that interrupted the run, else None.
    """

    name: str
    status: Status
    message: str
    run: runner.RunResult | None = None
    error: str | None = None
    signum: int | None = None


def run_point(task: Task) -> Result:
    """Run one point in memory. Never raises for a failed run.

    A run that diverges or is interrupted (SIGINT / SIGTERM, caught while it runs) comes back
    with that status; one that raises (an experiment the runner cannot build, a simulator
    error) comes back as ``error`` with the exception as message and its traceback.
    """
    stop = signals.Stop()
    try:
        cfg = config.validate(task.config, task.name)
        with signals.handled(stop.handler):
            result = runner.execute(cfg, stop=stop)
        return Result(task.name, result.status, result.message, result, signum=stop.signum)
    except (Exception, SystemExit) as exc:  # sys.exit() in a law or policy fails its point, not the sweep
        message = f"{type(exc).__name__}: {exc}".splitlines()[0]
        return Result(task.name, Status.ERROR, message, error=traceback.format_exc())


@dataclass(frozen=True)
class Plan:
    """A validated sweep: the experiment, its grid keys, points and each point's experiment."""

    source: str
    name: str
    keys: tuple[str, ...]
    points: tuple[Point, ...]
    configs: Mapping[str, dict]


def plan(path: str | Path, axes: Sequence[tuple[str, list]] | None = None, overrides: Sequence[str] = (),
         option: str | Mapping[str, str] = "--grid", progress: bool = False,
         presets: Mapping[str, Mapping[str, Sequence[_overrides.Override]]] | None = None) -> Plan:
    """Expand the grid and validate the experiment of every point.

    Args:
        path: the experiment file.
        axes: (key path, values) axes; None takes the file's ``sweep.grid``.
        overrides: ``--set`` expressions applied before each point's parameters.
        option: how the axes were given, named in errors (``(set by --grid seed=3)``); one
            name, or one per key path.
        progress: a tqdm bar on stderr while validating, once it takes PLAN_BAR_DELAY.
        presets: axis key -> value -> the overrides the value stands for: a point applies them
            in place of setting the key (a comparison's ``arm`` axis, whose values are the names
            of ``compare.arms``).

    Raises ConfigError (one line: file, key path, what is wrong, the option that set it), also
    for a grid of more than :data:`~deformbench.config.grid.MAX_POINTS` points.
    """
    if axes is None:
        base = config.load(path, overrides)
        if base.sweep is None:
            raise ConfigError(f"{path}: nothing to sweep: give --grid KEY=V1,V2 or a sweep: section "
                              "(see deformbench schema)")
        axes, option = base.sweep.axes(), "sweep.grid"
    label = (lambda key: option[key]) if isinstance(option, Mapping) else (lambda key: option)
    dup = grid.repeated_key(axes)
    if dup is not None:
        raise ConfigError(f"{label(dup)} {dup}: given twice: merge its values into one "
                          f"{label(dup)} {dup}=V1,V2")
    try:
        points = grid.expand(axes)
    except ValueError as exc:  # too many points, or two sharing a folder name: every option shares it
        raise ConfigError(f"{', '.join(dict.fromkeys(label(k) for k, _ in axes))}: {exc}") from None
    configs, name = {}, None
    for point in _planning(points, progress):
        sets = [*overrides]
        for (key, value), expr in zip(point.params.items(), point.overrides):
            if key in (presets or {}):
                sets += presets[key][value]
            else:
                sets.append(dataclasses.replace(_overrides.parse(expr), option=label(key)))
        cfg = config.load(path, sets)
        name = name or cfg.name
        resolved = cfg.model_dump(mode="json", exclude_none=True)
        resolved.pop("sweep", None)  # a point is one run
        configs[point.name] = resolved
    return Plan(str(path), name, tuple(k for k, _ in axes), tuple(points), configs)


def _planning(points: list[Point], progress: bool):
    """The points, through a progress bar when asked."""
    if not progress:
        return points
    from tqdm import tqdm

    return tqdm(points, desc="planning", unit="point", file=sys.stderr, leave=False, delay=PLAN_BAR_DELAY)


@dataclass(frozen=True)
class Report:
    """How a sweep went: its folder and rows (plan order), what ran, and the stopping signal."""

    folder: Path
    plan: Plan
    rows: list[dict]
    ran: int
    kept: int
    signal: int | None

    @property
    def counts(self) -> dict[str, int]:
        """Number of rows per status."""
        out: dict[str, int] = {}
        for row in self.rows:
            out[row["status"]] = out.get(row["status"], 0) + 1
        return out

    @property
    def exit_code(self) -> int:
        """128 + signal when stopped; 1 if a run diverged or failed; else 0."""
        if self.signal is not None:
            return 128 + self.signal
        return 0 if set(self.counts) <= {Status.COMPLETED} else 1


def execute(plan: Plan, out: str | Path, backend: Callable[[int], Backend], *, resume: bool = False,
            force: bool = False, progress: bool = False, figures: bool = False,
            log: Callable[[str], None] = lambda s: None) -> Report:
    """Run the points of ``plan`` into the sweep folder ``out``.

    Args:
        backend: called with the number of runs to do (not at all when there are none) to make
            the backend that runs them; it is closed at the end.
        resume: keep the finished runs of an existing sweep folder and run the others.
        force: run every point, replacing the run files of an existing sweep folder.
        progress: a tqdm bar of runs on stderr (done, failed, remaining, time left).
        figures: draw each point's figure.png.
        log: receives one-line status messages (what is kept, what runs where).

    Raises SweepFolderError for a folder that is not a sweep's or not to be reused as asked,
    and whatever the backend raises when it cannot start (BackendError), before writing anything.
    SIGINT and SIGTERM stop the sweep after recording what finished (``Report.signal``).
    """
    out = Path(out)
    _check_folder(out, resume, force)
    runs = out / RUNS
    summaries = {p.name: _finished_summary(runs / p.name, plan.configs[p.name]) if resume else {}
                 for p in plan.points}
    todo = [p for p in plan.points if not summaries[p.name]]
    rows = {p.name: _row(p, summaries[p.name]) for p in plan.points}
    results = _Results(out / RESULTS, plan.keys, rows)
    kept = len(plan.points) - len(todo)
    if not todo:
        results.write()
        log(f"nothing to do: all {kept} points of {out} are finished (--force reruns them)")
        return Report(out, plan, list(rows.values()), 0, kept, None)
    points = {p.name: p for p in todo}
    stopped = None
    with backend(len(todo)) as engine, _signals() as caught:
        _create(out, plan)
        results.write()
        log(f"{plan.name}: {len(todo)} of {len(plan.points)} points to run"
            + (f" ({kept} finished kept)" if kept else "")
            + f" on {type(engine).__name__} with {engine.workers} worker{'s' if engine.workers > 1 else ''}")
        bar = _Bar(len(todo), plan.name, progress)
        finished = contextlib.closing(engine.map(run_point, [Task(p.name, plan.configs[p.name]) for p in todo]))
        try:
            with finished as stream:
                for i, result in stream:
                    if isinstance(result, BaseException):
                        result = _failed(todo[i].name, result)
                    summary = _store(runs / result.name, result, figures)
                    rows[result.name] = _row(points[result.name], summary)
                    results.write(throttle=True)
                    bar.update(result.status)
                    if result.signum is not None:  # the run caught SIGINT / SIGTERM
                        stopped = result.signum
                        break
        except KeyboardInterrupt:
            stopped = caught.signum or signal.SIGINT
        finally:
            bar.close()
            results.write()
    if stopped is not None:
        log(f"stopped by {signal.Signals(stopped).name}: finished runs are kept; "
            "continue with --resume --out " + str(out))
    return Report(out, plan, list(rows.values()), bar.done, kept, stopped)


def summary_table(report: Report) -> str:
    """The short table printed at the end: one line per grid point, seeds pooled (mean ± 95 % CI)."""
    keys = [k for k in report.plan.keys if k != "seed"]
    groups = group(report.rows, keys)
    body = []
    for values, rows in list(groups.items())[:TABLE_ROWS]:
        done = [r for r in rows if r["status"] == Status.COMPLETED]
        other = len(rows) - len(done)
        runs = f"{len(done)} ok" + (f", {other} not" if other else "")
        body.append([*values, runs, *(mean_ci(r[m] for r in done).format() for m in HEADLINE)])
    text = text_table([*keys, "runs", *HEADLINE], body)
    if len(groups) > TABLE_ROWS:
        text += f"\n... and {len(groups) - TABLE_ROWS} more: see {report.folder / RESULTS}"
    return text


def _failed(name: str, exc: BaseException) -> Result:
    """The error of a point whose worker failed (it died, or the cluster lost it)."""
    message = f"{type(exc).__name__}: {exc}".splitlines()[0]
    return Result(name, Status.ERROR, message, error="".join(traceback.format_exception(exc)))


def _check_folder(out: Path, resume: bool, force: bool) -> None:
    """SweepFolderError unless ``out`` is missing, empty, or a sweep folder to resume or force."""
    if resume and force:
        raise SweepFolderError("--resume keeps finished runs and --force reruns them: pass only one")
    with rundir.creating(out):
        if not out.exists() or not any(out.iterdir()):
            return
    if not _is_sweep(out):
        raise SweepFolderError(f"{out} is not empty and not a sweep folder (it has no {MARKER}): "
                               "pick another --out")
    if not (resume or force):
        raise SweepFolderError(f"{out} exists and is not empty: pass --resume to continue the sweep in it, "
                               "--force to rerun every point, or pick another --out")


def _is_sweep(out: Path) -> bool:
    """Whether ``out`` holds the marker a sweep writes when it creates its folder."""
    try:
        marker = json.loads((out / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(marker, dict) and marker.get("kind") == KIND


def _create(out: Path, plan: Plan) -> None:
    """Make the sweep folder, marked as a sweep's first (when it is new), and its runs/."""
    with rundir.creating(out):
        out.mkdir(parents=True, exist_ok=True)
    if not _is_sweep(out):
        rundir.write_json(out / MARKER, {"kind": KIND, "deformbench": __version__, "experiment": plan.name,
                                         "file": plan.source, "grid": list(plan.keys)})
    (out / RUNS).mkdir(exist_ok=True)


def _finished_summary(folder: Path, planned: dict) -> dict:
    """The summary of a finished run of the planned experiment in ``folder``, else {}."""
    summary = rundir.read_summary(folder)
    if summary.get("status") not in FINISHED:
        return {}
    try:
        same = config.read(folder / "config.yaml") == planned
    except ConfigError:
        same = False
    return summary if same else {}


def _store(folder: Path, result: Result, figure: bool) -> dict:
    """Write a point's run folder, summary.json last; return the summary."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("summary.json", *rundir.OUTPUTS, ERROR_FILE):
        (folder / name).unlink(missing_ok=True)
    if result.run is not None:
        return runner.save(result.run, folder, figure=figure)
    if result.error is not None:
        rundir.write_bytes(folder / ERROR_FILE, result.error.encode())
    summary = {"name": result.name, "status": result.status, "message": result.message}
    rundir.write_json(folder / "summary.json", summary)
    return summary


def _row(point: Point, summary: Mapping) -> dict:
    """One row of results.csv: point, parameters, status, message, summary columns, metrics."""
    return {
        "point": point.name,
        **point.params,
        "status": summary.get("status", Status.PENDING),
        "message": summary.get("message", ""),
        **{k: summary.get(k) for k in SUMMARY_COLUMNS},
        **metrics.columns(summary),
    }


class _Results:
    """results.csv, rewritten atomically (at most every WRITE_EVERY s while runs finish)."""

    def __init__(self, path: Path, keys: Sequence[str], rows: dict[str, dict]):
        self.path, self.rows = path, rows
        self.columns = ["point", *keys, "status", "message", *SUMMARY_COLUMNS, *(m.name for m in metrics.COLUMNS)]
        self._last = -float("inf")

    def write(self, throttle: bool = False) -> None:
        now = time.monotonic()
        if throttle and now - self._last < WRITE_EVERY:
            return
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for row in self.rows.values():
            w.writerow(_cell(row[c]) for c in self.columns)
        rundir.write_bytes(self.path, buf.getvalue().encode())
        self._last = now


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, (str, float)) and not isinstance(value, bool):
        return str(value)
    return grid.yaml_text(value)


class _Bar:
    """A tqdm bar over runs (TTY only): done / total, failed, remaining, elapsed < left."""

    def __init__(self, total: int, name: str, enabled: bool):
        self.total, self.done, self.failed = total, 0, 0
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=name, unit="run", file=sys.stderr, leave=False,
                             bar_format="{desc}: {n_fmt}/{total_fmt} runs done{postfix} |{bar}| "
                                        "[{elapsed}<{remaining} left]")
            self._postfix()

    def _postfix(self) -> None:
        self._bar.set_postfix_str(f"failed {self.failed}, remaining {self.total - self.done}", refresh=False)

    def update(self, status: Status) -> None:
        self.done += 1
        self.failed += status not in FINISHED
        if self._bar is not None:
            self._postfix()
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


class _Caught:
    signum: int | None = None


@contextlib.contextmanager
def _signals():
    """SIGTERM raises KeyboardInterrupt like SIGINT while a sweep runs (main thread only)."""
    caught = _Caught()

    def handler(signum, frame):
        caught.signum = signum
        raise KeyboardInterrupt

    with signals.handled(handler):
        yield caught
