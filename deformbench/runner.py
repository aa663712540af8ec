"""Run a validated experiment: in memory (:func:`execute`), then into a run folder (:func:`save`).

The pipeline of docs/design.md section 3 for one experiment: the config builds an environment
(:mod:`deformbench.env`), :func:`deformbench.loop.rollout` drives it with a policy (the
experiment's own law by default) while a :class:`Recording` observer fills the timeseries, and
:func:`execute` returns it all as a :class:`RunResult` without touching disk. :func:`save`
writes config.yaml, timeseries.npz, summary.json, figure.png (optional) and, for a physics run
that renders, video.mp4. :func:`run` is both, into a folder.

How a run ends is a :class:`~deformbench.errors.Status`:

- ``completed``: the run reached its duration.
- ``interrupted``: ``stop`` said so (the CLI's SIGINT / SIGTERM handler); the samples so far
  are kept.
- ``diverged``: the positions went non-finite or out of bounds, or the physics unstable; the
  samples before are kept.

Random draws come from independent streams spawned from ``seed`` (initial positions, then
noise), so the same config and seed give bit-identical arrays.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deformbench import __version__, figures, metrics, rundir, signals, sim, world
from deformbench.config import Config, dump
from deformbench.control.force import ForceFeedback
from deformbench.env import build_controller, build_noise, environment
from deformbench.errors import Status
from deformbench.loop import rollout
from deformbench.recorder import Recorder

__all__ = ["Recording", "RunResult", "build_controller", "build_noise", "execute", "run", "save", "summarize",
           "write_config"]


@dataclass(frozen=True, eq=False)
class RunResult:
    """A run in memory.

    Attributes:
        config: the experiment.
        status: how it ended; message: one line saying so.
        data: timeseries.npz's arrays (declared in :mod:`deformbench.timeseries`), one row
            per recorded sample.
        summary: summary.json's keys (:func:`summarize`, with the simulator's extras).
    """

    config: Config
    status: Status
    message: str
    data: dict[str, np.ndarray]
    summary: dict


class Recording:
    """The observer that records a run: every ``every`` physics steps and at the end (the final
    state at the duration), the state and the command; with a safety filter, what it did to the
    command (``safety_change``, max_i |u_i - u_nom,i|, m/s; ``safety_slack``, the violation it
    had to allow, 0 when every bound held; ``safety_status``, int8, the code of
    :data:`deformbench.control.safety.STATUS_CODES`: 0 ok, 1 active, 2 relaxed, 3 fallback, the
    most severe of the control periods since the previous sample) and :attr:`safety_counts`,
    how many commands ended in each status (every control period's, not only the samples');
    with force feedback, the scale sigma (``feedback_scale``).

    Args:
        env: the environment rolled out.
        policy: the policy (its ``phase(t)`` fills the ``phase`` key; 0 without it).
        recorder: the preallocated :class:`~deformbench.recorder.Recorder`.
        every: recording period in physics steps (a multiple of ``env.control_every``).
        sample: optional row -> None that fills the simulator's own keys of a row.
    """

    def __init__(self, env, policy, recorder: Recorder, every: int, sample: Callable[[int], None] | None = None):
        self.env, self.recorder, self.every, self.sample = env, recorder, every, sample
        self.phase = getattr(policy, "phase", lambda t: 0)
        self.safety = None if env.safety is None else tuple(
            recorder.add(key) for key in ("safety_change", "safety_slack", "safety_status"))
        #: Commands per safety status code (0 ok ... 3 fallback), (4,); None without a filter.
        self.safety_counts = None if env.safety is None else np.zeros(4, dtype=np.int64)
        self._worst = 0  # the most severe status code since the previous sample
        self.policy = policy if isinstance(policy, ForceFeedback) else None
        self.scale = None if self.policy is None else recorder.add("feedback_scale")

    def __call__(self, timestep, command) -> None:
        env = self.env
        if self.safety is not None:
            code = command.safety.status.code
            self.safety_counts[code] += 1
            self._worst = max(self._worst, code)
        if env.k % self.every and not timestep.last():
            return
        t = env.t
        row = self.recorder.append(t, env.plant.positions(), command.velocity, self.phase(t))
        if self.safety is not None:
            self.safety[0][row], self.safety[1][row] = command.safety.change, command.safety.slack
            self.safety[2][row], self._worst = self._worst, 0
        if self.scale is not None:
            self.scale[row] = self.policy.scale
        if self.sample is not None:
            self.sample(row)


class _Progress:
    """A tqdm bar of simulated time on stderr, advanced by an observer."""

    def __init__(self, config: Config):
        from tqdm import tqdm

        self.env_t = 0.0
        self.bar = tqdm(total=config.duration, desc=config.name, unit="s", file=sys.stderr, leave=False,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| t = {n:.2f}/{total:g} s "
                                   "[{elapsed}<{remaining}]")

    def observer(self, env):
        def update(timestep, command):
            t = env.t
            if t - self.env_t >= 0.01 * self.bar.total or timestep.last():
                self.bar.update(t - self.env_t)
                self.env_t = t
        return update


def execute(config: Config, policy=None, *, progress: bool = False,
            stop: Callable[[], str | None] | None = None,
            started: Callable[[], None] | None = None) -> RunResult:
    """Run ``config`` in memory and return its :class:`RunResult`.

    Args:
        config: a validated experiment.
        policy: timestep -> action for the experiment's environment (:mod:`deformbench.env`);
            None runs the experiment's own law and phases.
        progress: show a tqdm bar of simulated time on stderr.
        stop: returns a reason to end the run early (checked once per controller period).
        started: called once everything is built, just before the loop starts.
    """
    simulator = sim.get(config.simulator)
    with simulator.warnings() as warnings:  # MuJoCo's, from building the scene to the last step
        env = environment(config, reward=False)
        policy = env.default_policy() if policy is None else policy
        if getattr(policy, "observations", None) is not None:
            env.select(policy.observations)  # compute only what the policy reads
        recorder = Recorder(config.samples, config.N, config.dim)
        sample, derive = simulator.recording(env.plant, config.team.shape.geometry, recorder)
        recording = Recording(env, policy, recorder, config.record_every, sample)
        observers = [recording]
        bar = _Progress(config) if progress else None
        if bar is not None:
            observers.append(bar.observer(env))
        if started is not None:
            started()
        start = time.perf_counter()
        with np.errstate(over="ignore", invalid="ignore"):
            status, message = rollout(env, policy, observers=observers, stop=stop)
            if bar is not None:
                bar.bar.close()
            recorder.derive(config.team.shape.geometry)
            if derive is not None:
                derive(recorder.rows)
        wall = time.perf_counter() - start  # the loop and the records derived from it
        data = recorder.data()
        summary = summarize(data, config, status, message, wall, recording.safety_counts)
    summary |= simulator.extras(env.plant, warnings)
    return RunResult(config, status, message, data, summary)


def write_config(config: Config, folder: Path) -> None:
    """config.yaml: the experiment fully resolved, every default filled in."""
    header = (f"Fully resolved experiment (deformbench {__version__}): every default filled in.\n"
              "Rerun it with: deformbench run config.yaml")
    rundir.write_bytes(folder / "config.yaml",
                       dump(config.model_dump(mode="json", exclude_none=True), header).encode())


def save(result: RunResult, folder: str | Path, *, figure: bool = True) -> dict:
    """Write ``result`` into the prepared run folder ``folder``; returns the summary written.

    config.yaml (fully resolved), timeseries.npz, figure.png (unless not ``figure``), video.mp4
    (a run of a simulator that renders, with render.enabled, that was not interrupted; a failed
    video is reported in the summary's ``video`` and loses nothing else), and summary.json last.
    """
    folder, config = Path(folder), result.config
    write_config(config, folder)
    rundir.write_npz(folder / "timeseries.npz", result.data)
    summary = dict(result.summary)
    rundir.write_json(folder / "summary.json", summary)  # now, in case a slow step below is stopped
    simulator = sim.get(config.simulator)
    video = simulator.capabilities.render and config.render is not None and config.render.enabled
    if video and result.status != Status.INTERRUPTED:
        try:
            summary["video"] = simulator.render(config, result.data, folder / "video.mp4")
        except Exception as exc:  # a failed video must not lose the run's data
            summary["video"] = f"failed: {type(exc).__name__}: {exc}"
    if figure:
        rundir.write_bytes(folder / "figure.png", figures.png(result.data, config, result.status))
    rundir.write_json(folder / "summary.json", summary)
    return summary


def run(config: Config, folder: str | Path, *, force: bool = False, progress: bool = False,
        figure: bool = True, policy=None, stop: Callable[[], str | None] | None = None) -> RunResult:
    """:func:`execute`, then :func:`save` into ``folder`` (the result's summary is the one
    written); MuJoCo's warnings go to the folder's run.log.

    Args:
        folder: the run folder; an existing non-empty one needs ``force`` (RunFolderError).
        force: replace the run files of an existing folder (other files are left alone).
        progress, policy, stop: as for :func:`execute`; figure: as for :func:`save`.
    """
    folder = Path(folder)
    new = not os.path.lexists(folder)  # (a name the system refuses counts as new: prepare says why)
    target = rundir.prepare(folder, force)  # folder, or a staging folder in it (a rerun)
    began = []

    def started():  # config.yaml as the loop starts: a run killed on the way still says what it was
        began.append(True)
        write_config(config, target)

    try:
        with rundir.logging_to(target / "run.log"):
            result = execute(config, policy, progress=progress, stop=stop, started=started)
            if isinstance(stop, signals.Stop):
                stop.loop_ended()  # a signal while the files are written stops at once
            try:
                summary = save(result, target, figure=figure)
            except KeyboardInterrupt:  # the data and the summary so far are kept
                result = _interrupted_writing(result, target, stop)
                summary = result.summary
        rundir.commit(target, folder)
    except BaseException:
        rundir.discard(target, folder, created=new and not began)  # a run that never began leaves nothing
        raise
    return dataclasses.replace(result, summary=summary)


def _interrupted_writing(result: RunResult, folder: Path, stop) -> RunResult:
    """The result of a run stopped while its files were written: status interrupted, the
    files written so far kept, summary.json saying so."""
    reason = (stop() if stop is not None else None) or "interrupted"
    message = f"{reason} while writing the run folder (after: {result.message})"
    summary = result.summary | {"status": Status.INTERRUPTED, "message": message}
    rundir.write_json(folder / "summary.json", summary)
    return dataclasses.replace(result, status=Status.INTERRUPTED, message=message, summary=summary)


def _peak_speed(config: Config, data: dict[str, np.ndarray]) -> float:
    """The largest commanded speed, m/s; under a law that outputs accelerations, which commands
    none, the largest recorded speed of a robot (``velocity``)."""
    key = "velocity" if config.law_output == "acceleration" else "u"
    return float(np.max(np.linalg.norm(data[key], axis=-1)))


def _final_rotation(data: dict[str, np.ndarray], dim: int) -> dict:
    """The final rotation of H: its angle alpha_h (2D); its angle and unit axis (3D)."""
    rows = len(data["t"])
    if dim == 2:
        return {"alpha_h_final_deg": math.degrees(data["alpha_h"][-1]) if rows else None}
    w = data["rotation"][-1] if rows else None
    angle = None if w is None else float(np.linalg.norm(w))
    return {"rotation_final_deg": None if w is None else math.degrees(angle),
            "rotation_axis_final": None if not angle else (w / angle).tolist()}


def summarize(data: dict[str, np.ndarray], config: Config, status: str, message: str,
              wall_time: float, safety_counts: np.ndarray | None = None) -> dict:
    """summary.json: the run, its final state, every metric of :mod:`deformbench.metrics` and the
    violation counters (``violations``, :data:`deformbench.metrics.VIOLATIONS`); with a safety
    section, :func:`deformbench.metrics.safety_summary` of ``safety_counts``
    (:attr:`Recording.safety_counts`, (4,) commands per status code)."""
    rows = len(data["t"])
    t_final = float(data["t"][-1]) if rows else 0.0

    def at(key, k):
        return float(data[key][k]) if rows else None

    return {
        "name": config.name,
        "description": config.description,
        "status": status,
        "message": message,
        "version": __version__,
        "seed": config.seed,
        "simulator": config.simulator,
        "law": config.controller.law,
        "robots": config.N,
        "samples": rows,
        "duration": config.duration,
        "t_final": t_final,
        "wall_time": wall_time,
        "real_time_factor": t_final / wall_time if wall_time > 0 else None,
        "gamma_initial": at("gamma", 0),
        "gamma_final": at("gamma", -1),
        "s_d_final": at("s_d", -1),
        "s_q_final": at("s_q", -1),
        "dimension": config.dim,
        **_final_rotation(data, config.dim),
        "peak_speed": _peak_speed(config, data) if rows else None,
        **metrics.summarize(data),
        "violations": metrics.violations(world.flags(data, config.world_geometry, config.team.radius or 0.0)),
        **({} if config.safety is None else metrics.safety_summary(data, safety_counts, config.max_distances())),
    }
