"""Where users wait: ``make demo`` in its parts, and the whole ``deformbench run`` command.

The demo (``make demo``: ``deformbench run paper_fig2_rod``) is measured in process as its four
parts, one after the other in each round: the simulation (:func:`deformbench.runner.execute`:
building the scene, the loop, the records), the video (:func:`deformbench.testbed.render`),
split into rendering (the time inside :meth:`deformbench.physics.render.Renderer.frame`) and
encoding (the rest of that call: the encoder, the scene's compile, the rename), and figure.png
(:func:`deformbench.figures.png`). A warm-up round on a one-second demo first loads what the
command's first call loads (matplotlib, OpenGL, ffmpeg), so the rounds measure steady state.

The whole command is ``python -m deformbench run FILE --out FOLDER --quiet`` in a new process
(start-up, imports, the run, its files and figure.png), against the same experiment's
environment and policy rolled out in this process without a recorder (the least a run does).
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from deformbench import config, figures, runner, testbed
from deformbench.bench.stats import Effort, rounds
from deformbench.config import Config
from deformbench.env import environment
from deformbench.loop import rollout

__all__ = ["command", "demo"]


@contextlib.contextmanager
def _time_frames(spent: list[float]):
    """Within the block, the seconds inside every ``Renderer.frame`` call are added to ``spent[0]``."""
    from deformbench.physics import render

    frame = render.Renderer.frame

    def timed(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return frame(self, *args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t0

    render.Renderer.frame = timed
    try:
        yield
    finally:
        render.Renderer.frame = frame


def _parts(cfg: Config, folder: Path) -> tuple[float, float, float, float]:
    """Seconds of (simulation, rendering, encoding, figure) of one run of ``cfg``."""
    t0 = time.perf_counter()
    result = runner.execute(cfg)
    simulation = time.perf_counter() - t0
    spent = [0.0]
    with _time_frames(spent):
        t0 = time.perf_counter()
        testbed.render(cfg, result.data, folder / "video.mp4")
        video = time.perf_counter() - t0
    t0 = time.perf_counter()
    figures.png(result.data, cfg, result.status)
    return simulation, spent[0], video - spent[0], time.perf_counter() - t0


def demo(cfg: Config, warmup: Config, effort: Effort) -> list[tuple[float, float, float, float]]:
    """(simulation, rendering, encoding, figure) seconds of the demo ``cfg`` per round, after
    one round of ``warmup`` (a short demo)."""
    with tempfile.TemporaryDirectory() as tmp:
        _parts(warmup, Path(tmp))
        return rounds([lambda: _parts(cfg, Path(tmp))], effort, warmup=0)


def command(raw: dict, effort: Effort) -> list[tuple[float, float]]:
    """(whole ``deformbench run`` command, rollout without a recorder) seconds per round, of the
    experiment ``raw`` (a validated experiment's raw mapping, written to a file for the command)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{raw['name']}.yaml"
        path.write_text(config.dump(raw, "benchmark: a shipped experiment, shortened"))
        cfg = config.load(path)

        def whole() -> float:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "deformbench", "run", str(path), "--out", str(Path(tmp) / "run"),
                            "--force", "--quiet"], check=True, capture_output=True)
            return time.perf_counter() - t0

        def bare() -> float:
            t0 = time.perf_counter()
            env = environment(cfg, reward=False)
            rollout(env, env.default_policy())
            return time.perf_counter() - t0

        return rounds([whole, bare], effort)
