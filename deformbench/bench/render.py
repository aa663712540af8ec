"""Rendering throughput: deformbench's video path against bare ``mujoco.Renderer`` + encoding.

Both render the same recorded states of a short physics run at the same size and encode them
with the same ffmpeg: deformbench through :func:`deformbench.testbed.render` (state restore,
ghost markers, force arrows, encode, atomic rename), the reference through ``mujoco.Renderer``
(``update_scene`` + ``render``) and the same encoder.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from deformbench import rundir, runner, testbed
from deformbench.config import Config

__all__ = ["throughput"]


def throughput(cfg: Config) -> dict:
    """Frames per second of both paths over the recorded samples of a run of ``cfg``."""
    from deformbench.physics import build, render  # sets MUJOCO_GL, then loads mujoco

    # isort: split
    import mujoco

    status = render.available()
    if not status.available:
        return {"skipped": status.reason}
    r = cfg.render
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "run"
        runner.run(cfg, folder)
        data = rundir.read_timeseries(folder)
        t0 = time.perf_counter()
        line = testbed.render(cfg, data, Path(tmp) / "ours.mp4")
        ours = time.perf_counter() - t0
        frames = int(line.split()[0])

        model = build(cfg.scene_spec()).compile()
        d = mujoco.MjData(model)
        states = data["render_state"][np.linspace(0, len(data["t"]) - 1, frames).round().astype(int)]
        t0 = time.perf_counter()
        with mujoco.Renderer(model, r.height, r.width) as renderer:
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            images = []
            for s in states:
                mujoco.mj_setState(model, d, s, int(render.RENDER_STATE))
                mujoco.mj_forward(model, d)
                renderer.update_scene(d, camera="top")
                images.append(renderer.render())
        render.write_video(Path(tmp) / "bare.mp4", images, r.fps)
        bare = time.perf_counter() - t0
    return {"frames": frames, "fps": frames / ours, "bare_fps": frames / bare, "ratio": bare / ours}
