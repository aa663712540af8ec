"""Fit a cable's material to recorded ropes (``deformbench calibrate``, docs/recordings.md
"Calibrate"; issue 24).

The objective of a set of object parameters (:data:`PARAMETERS`, named on ``--params``) is the
mean over the train recordings of one replay score (:data:`METRICS`: the free markers' mean
Euclidean error, mm, or DEFORM's L1, m), every recording replayed by :mod:`deformbench.replay`'s
machinery (:func:`~deformbench.replay.plan`, :func:`~deformbench.replay.execute`,
:func:`~deformbench.replay.scores`) with those parameters in its ``object:`` section. The
recordings of one evaluation run in parallel on a sweep backend (local processes or Dask).
scipy's bounded Nelder-Mead minimises it over the parameters normalised to [0, 1] (log10 for
the parameters that span decades), at most ``budget`` evaluations, starting from the object's
values. The calibration folder::

    FOLDER/object.yaml    the best parameters as an ``object:`` section (replay --object, or
                          run with the --set lines in its header)
    FOLDER/history.csv    every evaluation: its parameters, objective and seconds
    FOLDER/objective.png  the objective over evaluations (:func:`figure`)
    FOLDER/eval/          the eval recordings replayed with the fitted object (a replay folder
                          with table.md), when eval recordings are given
    FOLDER/work/          the train recordings' trajectory.npz files the workers read
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from deformbench import config, figures, recordings, replay, rundir
from deformbench.config import ConfigError
from deformbench.config.objects import ObjectSpec
from deformbench.errors import Error
from deformbench.sweep.backends import Backend

__all__ = ["METRICS", "PARAMETERS", "Calibration", "CalibrationError", "Parameter", "calibrate", "describe", "figure",
           "parameters", "set_expressions", "subsample"]


class CalibrationError(Error):
    """A calibration that cannot start or finish (an evaluation whose replays failed)."""


@dataclass(frozen=True)
class Parameter:
    """A parameter calibrate can fit: the object key, its bounds, whether it is fitted on a log
    scale, its value where the object's is out of bounds (a drag of 0), unit and meaning."""

    key: str
    lo: float
    hi: float
    log: bool
    start: float
    unit: str
    doc: str

    def to_unit(self, value: float) -> float:
        """The value's position in [0, 1] between the bounds (log10 when :attr:`log`)."""
        value = min(max(value, self.lo), self.hi)
        if self.log:
            return (math.log10(value) - math.log10(self.lo)) / (math.log10(self.hi) - math.log10(self.lo))
        return (value - self.lo) / (self.hi - self.lo)

    def from_unit(self, u: float) -> float:
        """The value at position ``u`` in [0, 1] (clipped) between the bounds."""
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return 10.0 ** (math.log10(self.lo) + u * (math.log10(self.hi) - math.log10(self.lo)))
        return self.lo + u * (self.hi - self.lo)


#: The parameters --params names, by name (each an ``object:`` key of the cable).
PARAMETERS = {
    "young": Parameter("young", 1e3, 1e9, True, 1e6, "Pa", "Young's modulus: bending stiffness E I"),
    "damping": Parameter("damping", 1e-5, 1.0, True, 0.01, "s", "Rayleigh damping of the elasticity"),
    "drag": Parameter("drag", 1e-3, 100.0, True, 0.1, "1/s", "velocity drag c: the force -c m v on each vertex"),
    "mass": Parameter("mass", 1e-3, 10.0, True, 0.1, "kg", "the cable's mass (its mass per length times "
                      "its length; under gravity alone it trades against young: E I / m sets the shape)"),
    "poisson": Parameter("poisson", 0.0, 0.49, False, 0.3, "", "Poisson's ratio: the bending / twist stiffness "
                         "ratio E I / (G J) = 1 + nu"),
}
#: The objectives --metric names: the replay summary key averaged over the train recordings.
METRICS = {"error": "error_mean_mm", "l1": "l1_m"}
#: The first simplex's step from the start along each parameter, in the [0, 1] scale.
STEP = 0.1
OBJECT, HISTORY, FIGURE, EVAL, WORK = "object.yaml", "history.csv", "objective.png", "eval", "work"


@dataclass(frozen=True)
class Calibration:
    """A finished calibration: the fitted ``object:`` section, the best objective, and every
    evaluation (its parameter values by name, objective and seconds)."""

    section: dict
    best: dict[str, float]
    objective: float
    history: list[dict]


def parameters(text: str) -> list[str]:
    """The parameter names of ``--params`` (comma separated); ConfigError naming the allowed
    ones for an unknown or repeated name."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in PARAMETERS]
    if unknown or not names or len(set(names)) != len(names):
        what = f"unknown parameter {unknown[0]!r}" if unknown else "give each parameter once"
        raise ConfigError(f"--params: {what}; allowed: {', '.join(PARAMETERS)} (comma separated, e.g. "
                          "--params young,damping)")
    return names


def subsample(recs: Sequence[recordings.Recording], *, every: int = 1,
              frames: int | None = None) -> list[recordings.Recording]:
    """Every ``every``-th recording, each cut to its first ``frames`` frames (None: all)."""
    out = []
    for rec in recs[::every]:
        if frames is not None and frames < rec.frames:
            rec = recordings.Recording(t=rec.t[:frames], markers=rec.markers[:frames], held=rec.held,
                                       rate=rec.rate, source=rec.source)
        out.append(rec)
    return out


def set_expressions(section: dict, keys: Sequence[str]) -> list[str]:
    """The --set expressions that give an experiment the ``keys`` of the ``object:`` section."""
    return [f"object.{k}={section[k]!r}" for k in keys]


def calibrate(train: Sequence[recordings.Recording], names: Sequence[str], out: str | Path, backend: Backend, *,
              obj: dict | None = None, overrides: Sequence[str] = (), velocity: bool = False,
              metric: str = "error", budget: int = 40, log: Callable[[str], None] = print,
              progress: bool = True, skip: Callable[[str], None] | None = None) -> Calibration:
    """Fit the parameters ``names`` to the ``train`` recordings and write FOLDER's object.yaml,
    history.csv and objective.png (the module's docstring); the calibration.

    Args:
        train: the recordings (:func:`subsample` them first to make it cheap).
        names: :data:`PARAMETERS` names; out: the calibration folder.
        backend: where each evaluation's replays run (one task per recording).
        obj: the start ``object:`` section (:func:`deformbench.replay.object_section`);
            overrides: --set expressions for every replay; velocity: start with the markers'
            velocity. metric: a :data:`METRICS` name; budget: most evaluations (>= 1).
        log: where the time estimate and each evaluation's line go; progress: a tqdm bar of
            evaluations on stderr (a terminal only).
        skip: leave out the train recordings that cannot be replayed, each reason given to it
            (:func:`deformbench.replay.plan`); None: such a recording is an error.
    """
    out = Path(out)
    key = METRICS[metric]
    planned = _plan(train, out / WORK, obj, overrides, velocity, skip)
    params = [PARAMETERS[n] for n in names]
    start = _start_values(planned[0].config["object"], names)
    history: list[dict] = []

    def evaluate(values: dict[str, float]) -> float:
        began = time.perf_counter()
        objective = _objective(planned, values, backend, key)
        history.append({**values, "objective": objective, "seconds": time.perf_counter() - began})
        return objective

    first = evaluate(start)
    seconds = history[0]["seconds"]
    log(f"calibrate: {len(planned)} recordings x {budget} evaluations; one evaluation took {seconds:.1f} s "
        f"(its recordings in parallel), so about {seconds * budget / 60:.1f} min in all")
    log(_line(1, history[0], names, key))
    if budget > 1:
        _minimise(params, names, start, first, evaluate, budget, history, key, log, progress)
    best = min(history, key=lambda row: row["objective"])
    section = {k: v for k, v in planned[0].config["object"].items() if k not in replay.SET_BY_REPLAY} | \
        {n: best[n] for n in names}
    write(out, section, names, history, key, len(planned))
    return Calibration(section, {n: best[n] for n in names}, best["objective"], history)


def _plan(train, work: Path, obj, overrides, velocity, skip) -> list[replay.Replay]:
    """The train recordings' replays (their trajectories under ``work``; ``skip``: as
    :func:`deformbench.replay.plan`'s)."""
    by_source = {rec.source: rec for rec in train}
    if len(by_source) != len(train):
        raise ConfigError("calibrate: a train recording is given twice: give each file once")
    return replay.plan(list(by_source), work, obj=obj, overrides=overrides, velocity=velocity, force=True,
                       read=by_source.__getitem__, skip=skip)


def _start_values(section: dict, names: Sequence[str]) -> dict[str, float]:
    """Each parameter's start: the object's value (validated, so defaults count) within its
    bounds, else the parameter's start."""
    spec = ObjectSpec.model_validate({k: v for k, v in section.items() if k != "start"} | {"start": None})
    out = {}
    for n in names:
        p, value = PARAMETERS[n], float(getattr(spec, PARAMETERS[n].key))
        out[n] = value if p.lo <= value <= p.hi else p.start
    return out


def _objective(planned: Sequence[replay.Replay], values: dict[str, float], backend: Backend, key: str) -> float:
    """The mean of summary ``key`` over the replays with the object's parameters ``values``;
    CalibrationError when a replay fails."""
    runs = [dataclasses.replace(r, config=r.config | {"object": r.config["object"] | values}) for r in planned]
    scores = []
    for i, result in replay.execute(runs, backend):
        if isinstance(result, str):
            raise CalibrationError(f"{planned[i].recording.source}: the replay with {describe(values)} failed: "
                                   f"{result}; narrow the parameters or change the start object")
        scores.append(replay.scores(runs[i].recording, replay.simulated(runs[i], result))[1][key])
    return float(np.mean(scores))


class _Budget(Exception):
    """The evaluation budget is spent (stops scipy's minimiser)."""


def _minimise(params, names, start, first, evaluate, budget, history, key, log, progress) -> None:
    """scipy's bounded Nelder-Mead from ``start`` (evaluated: ``first``) until ``budget``
    evaluations; each logged and counted on a tqdm bar."""
    from scipy.optimize import minimize
    from tqdm import tqdm

    x0 = np.array([p.to_unit(start[n]) for p, n in zip(params, names)])
    simplex = np.vstack([x0] + [x0 + np.where(np.arange(len(x0)) == i, STEP if x0[i] + STEP <= 1 else -STEP, 0.0)
                                for i in range(len(x0))])
    shown = progress and sys.stderr.isatty()
    bar = tqdm(total=budget, initial=1, desc="calibrate", unit="evaluation", file=sys.stderr, disable=not shown,
               leave=False)

    def f(x: np.ndarray) -> float:
        values = {n: p.from_unit(u) for p, n, u in zip(params, names, x)}
        if np.allclose(x, x0, rtol=0, atol=1e-12):
            return first
        if len(history) >= budget:
            raise _Budget
        objective = evaluate(values)
        bar.update()
        bar.set_postfix_str(f"best {min(r['objective'] for r in history):.4g}")
        (bar.write if shown else log)(_line(len(history), history[-1], names, key))
        return objective

    try:
        minimize(f, x0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(x0),
                 options={"initial_simplex": simplex, "maxfev": budget, "xatol": 1e-3, "fatol": 0.0})
    except _Budget:
        pass
    finally:
        bar.close()


def describe(values: dict[str, float]) -> str:
    """The parameters as text: name=value unit."""
    return ", ".join(f"{n}={v:.4g}{(' ' + PARAMETERS[n].unit) if PARAMETERS[n].unit else ''}"
                     for n, v in values.items())


def _line(k: int, row: dict, names: Sequence[str], key: str) -> str:
    """One evaluation's line."""
    return (f"evaluation {k}: {describe({n: row[n] for n in names})}: {key} {row['objective']:.4g} "
            f"({row['seconds']:.1f} s)")


def write(out: Path, section: dict, names: Sequence[str], history: Sequence[dict], key: str, count: int) -> None:
    """FOLDER/object.yaml, history.csv and objective.png."""
    best = min(history, key=lambda row: row["objective"])
    date = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    header = (f"deformbench calibrate, {date}: {', '.join(names)} fitted on {count} recordings, {key} "
              f"{best['objective']:.4g} (evaluation {history.index(best) + 1} of {len(history)}).\n"
              f"deformbench replay RECORDING... --object {OBJECT}, or for run: "
              + " ".join(f"--set {s}" for s in set_expressions(section, names)))
    rundir.write_bytes(out / OBJECT, config.dump({"object": section}, header).encode())
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["evaluation", *names, key, "seconds"])
    for k, row in enumerate(history, start=1):
        w.writerow([k, *(repr(row[n]) for n in names), repr(row["objective"]), f"{row['seconds']:.3f}"])
    rundir.write_bytes(out / HISTORY, buf.getvalue().encode())
    rundir.write_bytes(out / FIGURE, figure([row["objective"] for row in history], key))


def figure(objective: Sequence[float], key: str) -> bytes:
    """objective.png: each evaluation's objective and the best so far, over evaluations."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    k = np.arange(1, len(objective) + 1)
    fig = Figure(figsize=(7, 4), facecolor="white")
    ax = fig.add_subplot()
    ax.plot(k, objective, "o", mfc="none", label="evaluation")
    ax.plot(k, np.minimum.accumulate(objective), "-", label="best so far")
    ax.set(xlabel="evaluation", ylabel=f"mean {key} over the train recordings", title="calibration")
    ax.legend(loc="upper right")
    fig.subplots_adjust(left=0.14, right=0.97, bottom=0.13, top=0.9)
    buf = io.BytesIO()
    with matplotlib.rc_context(figures.RASTER):
        FigureCanvasAgg(fig)
        fig.savefig(buf, format="png", dpi=figures.DPI)
    return buf.getvalue()
