"""Run a validated experiment: build plant and controllers, loop, record, write the run folder.

``run(config, folder)`` is the whole pipeline of DESIGN.md section 3 for one experiment. It
writes config.yaml (fully resolved) before the loop starts and, whatever the ending,
timeseries.npz, summary.json and figure.png after it:

- ``completed``: the run reached its duration; exit status 0.
- ``interrupted``: SIGINT or SIGTERM arrived; the samples so far are kept; exit status
  128 + signal (130, 143).
- ``diverged``: the positions went non-finite or the physics unstable; the samples before
  are kept; exit status 1.

Random draws come from independent streams spawned from ``seed`` (initial positions, then
noise), so the same config and seed give bit-identical arrays.
"""

from __future__ import annotations

import contextlib
import logging
import math
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from deformbench import __version__, figures, laws, metrics, rundir, signals, testbed
from deformbench.config import Config, dump
from deformbench.control import Phased
from deformbench.kinematic import KinematicPlant
from deformbench.loop import Diverged, Loop, Plant
from deformbench.noise import Noise
from deformbench.recorder import Recorder

__all__ = ["SETUPS", "Outcome", "Simulation", "build_controller", "build_noise", "run", "summarize"]

#: Exit status of a diverged run (interrupted runs exit with 128 + the signal number).
EXIT_DIVERGED = 1

#: A sampler fills a simulator's own timeseries keys at a recorded row index.
Sampler = Callable[[int], None]


@dataclass
class Simulation:
    """What a simulator's setup provides to the runner.

    Attributes:
        plant: the :class:`~deformbench.loop.Plant` the loop drives.
        samplers: fill the simulator's own timeseries keys of a recorded row.
        derive: optional rows -> None, after the loop: fills the simulator's derived keys of the
            first ``rows`` rows from what its samplers recorded (all rows at once).
        extras: more summary.json keys, asked after the loop.
        finish: optional (data, folder) -> summary keys: writes further run files (video.mp4)
            after timeseries.npz; not called for an interrupted run.
    """

    plant: Plant
    samplers: list[Sampler] = field(default_factory=list)
    derive: Callable[[int], None] | None = None
    extras: Callable[[], dict] = dict
    finish: Callable[[dict, Path], dict] | None = None


#: A setup builds the simulation of a simulator: (config, rng, recorder) -> Simulation.
Setup = Callable[[Config, np.random.Generator, Recorder], Simulation]


def _kinematic(config: Config, rng: np.random.Generator, recorder: Recorder) -> Simulation:
    """Point robots (eq. 1) at the configured (or randomly drawn) initial positions."""
    initial = config.team.initial
    if initial.points is not None:
        q0 = np.array(initial.points, dtype=float)
    else:
        half = initial.random.spread / 2.0
        q0 = np.asarray(initial.random.center) + rng.uniform(-half, half, size=(config.N, 2))
    return Simulation(KinematicPlant(q0, config.dt))


def _mujoco(config: Config, rng: np.random.Generator, recorder: Recorder) -> Simulation:
    """The MuJoCo testbed (:mod:`deformbench.testbed`): grippers holding a flex object."""
    plant, samplers, derive = testbed.setup(config, rng, recorder)

    def finish(data: dict, folder: Path) -> dict:
        if not config.render.enabled:
            return {}
        try:
            return {"video": testbed.render(config, data, folder / "video.mp4")}
        except Exception as exc:  # a failed video must not lose the run's data
            return {"video": f"failed: {type(exc).__name__}: {exc}"}

    return Simulation(plant, samplers, derive, extras=lambda: testbed.extras(plant), finish=finish)


#: simulator name -> its setup.
SETUPS: dict[str, Setup] = {"kinematic": _kinematic, "mujoco": _mujoco}


@dataclass(frozen=True)
class Outcome:
    """How a run ended: its folder, status, a one-line message, the summary and exit status."""

    folder: Path
    status: str
    message: str
    summary: dict
    exit_code: int


def build_controller(config: Config) -> Phased:
    """The phases of the config as one :class:`~deformbench.control.Phased` controller."""
    law = laws.get(config.controller.law)
    shape = config.team.shape.geometry
    gain, max_speed, edges = config.controller.gain, config.team.max_speed, config.controller.edges
    return Phased([(p.until, law.controller(p, shape, gain=gain, max_speed=max_speed, edges=edges))
                   for p in config.phases])


def build_noise(config: Config) -> Noise:
    """The :class:`~deformbench.noise.Noise` of the config."""
    n, bias = config.noise, config.noise.bias
    return Noise(
        measurement_std=n.measurement_std,
        actuation_std=n.actuation_std,
        bias_robot=None if bias is None else bias.robot,
        bias_velocity=None if bias is None else tuple(bias.velocity),
    )


class _Stop:
    """Set by SIGINT / SIGTERM; the loop checks it once per step and ends cleanly."""

    def __init__(self):
        self.signum: int | None = None

    def __call__(self, signum, frame) -> None:
        self.signum = signum



def _progress(config: Config, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=config.duration, desc=config.name, unit="s", file=sys.stderr, leave=False,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| t = {n:.2f}/{total:g} s "
                           "[{elapsed}<{remaining}]")


def _loop(loop: Loop, recorder: Recorder, samplers: list[Sampler], config: Config, stop: _Stop,
          bar) -> tuple[str, str]:
    """Step the loop to the end, recording every ``record_every`` steps: (status, message)."""
    steps, every = config.steps, config.record_every
    plant, phase_of = loop.plant, loop.controller.index
    period = config.record.every
    try:
        for k in range(steps + 1):
            if stop.signum is not None:
                name = signal.Signals(stop.signum).name
                return "interrupted", f"interrupted by {name} at step {k} (t = {loop.t:.6g} s)"
            loop.update()
            if k % every == 0:
                t = loop.t
                row = recorder.append(t, plant.positions(), loop.u, phase_of(t))
                for sample in samplers:
                    sample(row)
                if bar is not None and k:
                    bar.update(period)
            if k < steps:
                loop.step()
    except Diverged as exc:
        return "diverged", f"diverged: {exc}"
    return "completed", f"completed {config.duration:g} s in {steps} steps"


def summarize(data: dict[str, np.ndarray], config: Config, status: str, message: str,
              wall_time: float) -> dict:
    """summary.json: the run, its final state and every metric of :mod:`deformbench.metrics`."""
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
        "alpha_h_final_deg": math.degrees(data["alpha_h"][-1]) if rows else None,
        "peak_speed": float(np.max(np.linalg.norm(data["u"], axis=-1))) if rows else None,
        **metrics.summarize(data),
    }


@contextlib.contextmanager
def _run_log(folder: Path, force: bool):
    """Prepare the run folder; deformbench's log messages (MuJoCo's warnings) go to its run.log.

    The file appears only when something is logged; while the run lasts, nothing of it reaches
    the terminal.
    """
    rundir.prepare(folder, force)
    handler = logging.FileHandler(folder / "run.log", delay=True, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    logger = logging.getLogger("deformbench")
    logger.addHandler(handler)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        handler.close()


def run(config: Config, folder: str | Path, *, force: bool = False, progress: bool = False) -> Outcome:
    """Run ``config`` into ``folder`` and write its outputs.

    Args:
        config: a validated experiment.
        folder: the run folder; an existing non-empty one needs ``force`` (RunFolderError).
        force: replace the run files of an existing folder (other files are left alone).
        progress: show a tqdm bar of simulated time on stderr.
    """
    folder = Path(folder)
    init_rng, noise_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(config.seed).spawn(2))
    recorder = Recorder(config.samples, config.N)
    sim = SETUPS[config.simulator](config, init_rng, recorder)
    loop = Loop(sim.plant, build_controller(config), control_every=config.control_every,
                noise=build_noise(config), rng=noise_rng)
    stop = _Stop()
    with signals.handled(stop), _run_log(folder, force):
        header = (f"Fully resolved experiment (deformbench {__version__}): every default filled in.\n"
                  "Rerun it with: deformbench run config.yaml")
        rundir.write_bytes(folder / "config.yaml",
                           dump(config.model_dump(mode="json", exclude_none=True), header).encode())
        bar = _progress(config, progress)
        start = time.perf_counter()
        with np.errstate(over="ignore", invalid="ignore"):
            status, message = _loop(loop, recorder, sim.samplers, config, stop, bar)
            if bar is not None:
                bar.close()
            recorder.derive(config.team.shape.geometry)
            if sim.derive is not None:
                sim.derive(recorder.rows)
            wall = time.perf_counter() - start  # the loop and the records derived from it
            data = recorder.data()
            rundir.write_npz(folder / "timeseries.npz", data)
            summary = summarize(data, config, status, message, wall) | sim.extras()
            if sim.finish is not None and status != "interrupted":
                summary |= sim.finish(data, folder)
            rundir.write_json(folder / "summary.json", summary)
            rundir.write_bytes(folder / "figure.png", figures.png(data, config, status))
    if status == "interrupted":
        code = 128 + stop.signum
    else:
        code = EXIT_DIVERGED if status == "diverged" else 0
    return Outcome(folder, status, message, summary, code)
