"""Rendering throughput: deformbench's video path against bare ``mujoco.Renderer`` + encoding.

Both render the same recorded states of a short physics run at the same size and encode them
with the same ffmpeg: deformbench through :func:`deformbench.testbed.render` (state restore,
ghost markers, force arrows, encode, atomic rename), the reference through ``mujoco.Renderer``
(``update_scene`` + ``render``) and the same encoder.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from deformbench import runner, testbed
from deformbench.config import Config

__all__ = ["Frames"]


class Frames:
    """The recorded samples of a run of ``cfg`` (in memory), rendered on demand into ``folder``.

    :meth:`ours` and :meth:`bare` each render and encode the video once and return frames per
    second; :attr:`skipped` is why neither can (no OpenGL), else None.
    """

    def __init__(self, cfg: Config, folder: Path):
        from deformbench.physics import render  # sets MUJOCO_GL, then loads mujoco

        status = render.available()
        self.skipped = None if status.available else status.reason
        self.cfg, self.folder = cfg, Path(folder)
        self.data = runner.execute(cfg).data
        self.frames = 0

    def ours(self) -> float:
        """Frames per second of :func:`deformbench.testbed.render`."""
        t0 = time.perf_counter()
        line = testbed.render(self.cfg, self.data, self.folder / "ours.mp4")
        elapsed = time.perf_counter() - t0
        self.frames = int(line.split()[0])
        return self.frames / elapsed

    def bare(self) -> float:
        """Frames per second of bare ``mujoco.Renderer`` and the same encoder, on the frames of
        :meth:`ours` (run it first)."""
        from deformbench.physics import build, render

        # isort: split
        import mujoco

        r, data = self.cfg.render, self.data
        model = build(self.cfg.scene_spec()).compile()
        model.vis.quality.offsamples = r.samples  # as deformbench's renderer
        d = mujoco.MjData(model)
        states = data["render_state"][np.linspace(0, len(data["t"]) - 1, self.frames).round().astype(int)]
        t0 = time.perf_counter()
        with mujoco.Renderer(model, r.height, r.width) as renderer:
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            images = []
            for s in states:
                mujoco.mj_setState(model, d, s, int(render.RENDER_STATE))
                mujoco.mj_forward(model, d)
                renderer.update_scene(d, camera="top")
                images.append(renderer.render())
        render.write_video(self.folder / "bare.mp4", images, r.fps)
        return self.frames / (time.perf_counter() - t0)
