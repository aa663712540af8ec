"""Off-screen frames of a physics scene, video.mp4, and re-rendering from recorded states.

A frame depends only on the model and the render state (qpos and the mocap poses of grippers
and ghost markers; :data:`deformbench.physics.RENDER_STATE`), plus the grasp forces when arrows
are drawn. Recording ``plant.render_state()`` (and ``plant.grasp_force()`` for arrows) per sample
is therefore enough to re-render a run exactly: :class:`Renderer` draws every frame, live or
replayed, from those inputs through its own MjData, so both give identical pixels.

Rendering uses the classic ``mujoco.Renderer`` with shadows, reflections and multisample
anti-aliasing off by default (with software OpenGL, llvmpipe, 4 samples per pixel take about
2.5x the time of 1 for a frame that looks the same at 640 x 480 once encoded).
Without OpenGL, :func:`available` says so in one line and no Renderer can be made.
Videos are written with mediapy using imageio-ffmpeg's bundled ffmpeg, and read back with
``imageio_ffmpeg.read_frames`` (mediapy.read_video does not work with that ffmpeg build).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np

from deformbench.physics import gl
from deformbench.physics import scene as names
from deformbench.physics.plant import RENDER_STATE
from deformbench.rundir import writable

__all__ = ["ARROW_RGBA", "SPHERE_RGBA", "Renderer", "Video", "available", "read_video", "rerender", "run_video",
           "write_video"]

ARROW_RGBA = np.array([0.9, 0.1, 0.1, 0.9], dtype=np.float32)
#: Extra ghost spheres of a frame (:meth:`Renderer.frame`'s ``spheres``: recorded markers, say).
SPHERE_RGBA = np.array([0.1, 0.5, 0.95, 0.5], dtype=np.float32)


def available() -> gl.GLStatus:
    """Whether off-screen rendering works here; ``.reason`` is the one line to show the user."""
    return gl.status()


class Renderer:
    """Frames of a compiled scene model from a camera (the top-down ``top`` by default, or the
    ``perspective`` one that frames a 3D scene from the front and above).

    Args:
        model: the scene's MjModel (``plant.model``, or ``scene.compile()`` to re-render).
        width, height: frame size in pixels (at most the scene's off-screen size).
        camera: camera name, or a ``mujoco.MjvCamera`` (a free camera placed by the caller).
        shadows: render shadows (about 5x slower with llvmpipe).
        samples: multisample anti-aliasing, samples per pixel (MuJoCo's visual/quality
            ``offsamples`` for this renderer's context; the model is left as it was): 0 off.
        force_scale: arrow length per newton of grasp force, m/N (used when forces are given).
        option: the ``mujoco.MjvOption`` of what is drawn (None: MuJoCo's default).

    Raises RuntimeError with the one-line reason when no GL is available.
    """

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480, *,
                 camera: str | mujoco.MjvCamera = names.CAMERA, shadows: bool = False, samples: int = 0,
                 force_scale: float = 0.01, option: mujoco.MjvOption | None = None):
        status = available()
        if not status.available:
            raise RuntimeError(status.reason)
        self.model = model
        self.camera, self.option = camera, option
        self.force_scale = float(force_scale)
        self._data = mujoco.MjData(model)
        self._grip = np.array([model.body(names.gripper(i)).id for i in range(_count_grippers(model))])
        quality, given = model.vis.quality, model.vis.quality.offsamples
        quality.offsamples = samples  # read once, when the renderer's GL context is made
        try:
            self._renderer = mujoco.Renderer(model, height, width)
        finally:
            quality.offsamples = given
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0

    def frame(self, state: np.ndarray, forces: np.ndarray | None = None,
              spheres: np.ndarray | None = None) -> np.ndarray:
        """(height, width, 3) uint8 frame of a render state, with optional force arrows and
        ghost spheres.

        Args:
            state: (S,) a ``plant.render_state()`` row.
            forces: optional (N, 2) or (N, 3) grasp forces on the object, N: an arrow each,
                from the gripper, ``force_scale`` metres per newton.
            spheres: optional (K, 3) centres of translucent spheres (:data:`SPHERE_RGBA`, radius
                :data:`~deformbench.physics.scene.GHOST_RADIUS`), m: recorded markers, say.
        """
        m, d = self.model, self._data
        mujoco.mj_setState(m, d, np.asarray(state, dtype=float), RENDER_STATE)
        mujoco.mj_forward(m, d)
        self._renderer.update_scene(d, camera=self.camera, scene_option=self.option)
        if forces is not None:
            self._arrows(np.asarray(forces, dtype=float))
        if spheres is not None:
            self._spheres(np.asarray(spheres, dtype=float))
        return self._renderer.render()

    def _spheres(self, centres: np.ndarray) -> None:
        scn = self._renderer.scene
        size = np.array([names.GHOST_RADIUS, 0.0, 0.0])
        for p in centres[:max(scn.maxgeom - scn.ngeom, 0)]:
            mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, size, p, np.eye(3).ravel(),
                                SPHERE_RGBA)
            scn.ngeom += 1

    def _arrows(self, forces: np.ndarray) -> None:
        scn = self._renderer.scene
        for p, f in zip(self._data.xpos[self._grip], forces):
            if scn.ngeom >= scn.maxgeom:
                break
            tip = p.copy()
            tip[: f.shape[0]] += self.force_scale * f
            if np.allclose(tip, p):
                continue
            g = scn.geoms[scn.ngeom]
            mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                                np.eye(3).ravel(), ARROW_RGBA)
            mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, 0.006, p + [0, 0, 0.03], tip + [0, 0, 0.03])
            scn.ngeom += 1

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _count_grippers(model: mujoco.MjModel) -> int:
    n = 0
    while mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.gripper(n)) >= 0:
        n += 1
    return n


def _writer(path: Path, shape: tuple[int, int], fps: float):
    """mediapy's VideoWriter of (H, W) = ``shape`` frames into ``path``, on imageio-ffmpeg's ffmpeg.
    mediapy is imported here, not with this module: it loads matplotlib.pyplot and IPython
    (about a second), which a process that renders no video never needs."""
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    return mediapy.VideoWriter(path, shape=shape, fps=fps)


class Video:
    """video.mp4 written frame by frame (H.264, yuv420p): ``with Video(path, fps) as v: v.add(f)``."""

    def __init__(self, path, fps: float):
        self.path = Path(path)
        self.fps = float(fps)
        self.frames = 0
        self._writer = None

    def add(self, frame: np.ndarray) -> None:
        """Append a (H, W, 3) uint8 frame; the first fixes the size."""
        if self._writer is None:
            self._writer = _writer(self.path, frame.shape[:2], self.fps)
            self._writer.__enter__()
        self._writer.add_image(frame)
        self.frames += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.__exit__(None, None, None)
            self._writer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write_video(path, frames: Iterable[np.ndarray], fps: float) -> Path:
    """Write (H, W, 3) uint8 frames to an mp4 at ``fps``; returns the path."""
    with Video(path, fps) as v:
        for f in frames:
            v.add(f)
    return Path(path)


def rerender(model: mujoco.MjModel, states: np.ndarray, path, fps: float, *,
             forces: np.ndarray | None = None, width: int = 640, height: int = 480,
             shadows: bool = False, samples: int = 0, force_scale: float = 0.01,
             camera: str = names.CAMERA) -> Path:
    """Re-render recorded samples into a video.

    Args:
        model: the compiled scene model (rebuild it from the run's spec: ``build(spec).compile()``).
        states: (T, S) recorded ``plant.render_state()`` rows.
        path: the mp4 to write. fps: its frame rate.
        forces: optional (T, N, 2) or (T, N, 3) recorded grasp forces, N, for arrows.
        camera: the camera's name: ``top`` (looking down) or ``perspective`` (from the front
            and above, the default of 3D scenes; see :mod:`deformbench.physics.scene`).
    """
    with Renderer(model, width, height, shadows=shadows, samples=samples, force_scale=force_scale,
                  camera=camera) as r:
        frames = (r.frame(s, None if forces is None else forces[k]) for k, s in enumerate(states))
        return write_video(path, frames, fps)


def run_video(model: Callable[[], mujoco.MjModel], t: np.ndarray, states: np.ndarray, path, render, *,
              camera: str, forces: np.ndarray | None = None) -> str:
    """Write the video of a recorded run to ``path``; returns a one-line report.

    Frames are the recorded samples nearest to every 1 / render.fps of simulated time: the
    (T, S) ``states`` of ``model()`` (compiled only when a video is made) at the (T,) times
    ``t``, with the (T, N, d) grasp ``forces`` as arrows when given, framed and sized as
    ``render`` (a :class:`~deformbench.config.objects.RenderSection`) says. The file is written
    under a temporary name and renamed, so ``path`` is never half written. Without OpenGL
    nothing is written and the line says why.
    """
    path = writable(path)
    status = available()
    if not status.available:
        return status.reason
    if len(t) == 0:
        return "no samples recorded: no video"
    frames = np.searchsorted(t, np.arange(0.0, t[-1] + 1e-12, 1.0 / render.fps) - 1e-9)
    frames = np.minimum(frames, len(t) - 1)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.mp4")
    compiled = model()
    try:
        rerender(compiled, states[frames], tmp, render.fps, forces=None if forces is None else forces[frames],
                 width=render.width, height=render.height, shadows=render.shadows, samples=render.samples,
                 camera=camera)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return f"{len(frames)} frames at {render.fps} fps, {status.reason}"


def read_video(path) -> np.ndarray:
    """(T, H, W, 3) uint8 frames of a video, decoded with imageio-ffmpeg's ffmpeg."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    frames = [np.frombuffer(b, dtype=np.uint8).reshape(h, w, 3) for b in reader]
    return np.stack(frames) if frames else np.empty((0, h, w, 3), np.uint8)
