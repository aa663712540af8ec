"""The display model of a kinematic run carrying an MSM object: its video through the physics
video path.

An MSM object has no MuJoCo dynamics; to draw it like a physics object, :func:`build` makes a
display-only MJCF (the base scene's look, floor and cameras, :mod:`deformbench.physics.scene`)
of mocap bodies: one sphere per particle, the grippers' look at the robots (bodies
``gripper_<i>``) and the ghost markers of the desired shape, and the world's obstacles as the
physics scene draws them (:func:`deformbench.physics.scene.add_obstacles`, without contacts).
Its render state (qpos is empty) is every mocap body's position, then every one's quaternion,
the bodies in the order particles, robots, ghosts, moving obstacles: the kinematic simulator's
recording derives the first three into ``render_state``
(:func:`deformbench.sim.kinematic.recording`) and :func:`render` adds the moving obstacles'
poses at the recorded times, so that it replays a run exactly as
:func:`deformbench.physics.render.run_video` replays a physics run.
"""

from __future__ import annotations

import mujoco
import numpy as np
from dm_control import mjcf

from deformbench.physics import render as video
from deformbench.physics import scene as names

__all__ = ["PARTICLE", "build", "compile_model", "render", "with_obstacles"]

#: The name of particle v's mocap body.
PARTICLE = "particle_{}".format
#: A particle sphere's radius, in nearest-neighbour distances of the rest shape (at most).
RADIUS_OF_SPACING = 0.3


def build(rest: np.ndarray, robots: int, width: int, height: int, view: float | None = None, obstacles=()):
    """The display MJCF (a dm_control RootElement) of an object whose rest particles are ``rest``
    (V, 2), m, carried by ``robots`` robots among ``obstacles`` (:class:`~deformbench.world.Obstacle`),
    framed for ``width`` x ``height`` frames (``view``: half the framed square's side, m; None:
    fit the rest shape)."""
    root = mjcf.from_path(str(names.ASSETS / "scene.xml"))
    frame = getattr(root.visual, "global")
    frame.offwidth, frame.offheight = width, height
    view = names.fit_view(rest) if view is None else view
    root.worldbody.add("geom", name=names.FLOOR, type="plane", size=[names.FLOOR_SIZE * view] * 2 + [0.1],
                       material="ground", contype=0, conaffinity=0)
    names.cameras(root, width, height, view, 0.0)
    gap = np.sqrt(((rest[:, None] - rest[None]) ** 2).sum(-1) + np.diag(np.full(len(rest), np.inf))).min()
    radius = RADIUS_OF_SPACING * float(gap)
    for v, p in enumerate(rest):
        body = root.worldbody.add("body", name=PARTICLE(v), mocap=True, pos=[*p, 0.0])
        body.add("geom", type="sphere", size=[radius], material="object", contype=0, conaffinity=0)
    for i in range(robots):
        names.look(root.worldbody.add("body", name=names.gripper(i), mocap=True, pos=[0, 0, 0]), i, 0.0)
    for i in range(robots):
        g = root.worldbody.add("body", name=names.ghost(i), mocap=True, pos=[0, 0, 0])
        g.add("site", name=names.ghost(i), type="sphere", size=[names.GHOST_RADIUS], material="ghost", group=2)
    names.add_obstacles(root, obstacles, names.OBSTACLE_HALF_HEIGHT, contype=0, conaffinity=0)
    return root


def compile_model(root) -> mujoco.MjModel:
    """The display MJCF ``root`` compiled into a plain MjModel."""
    return mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())


def with_obstacles(states: np.ndarray, t: np.ndarray, obstacles) -> np.ndarray:
    """(T, 7 (B + K)) the render states ``states`` (T, 7 B) of B mocap bodies (positions, then
    quaternions) at the times ``t`` (T,), with the poses of the K moving ``obstacles`` among them
    appended as the last mocap bodies (:func:`build`)."""
    moving = [o for o in obstacles if o.motion.moves]
    if not moving:
        return states
    poses = [names.obstacle_pose(o, t, names.OBSTACLE_HALF_HEIGHT) for o in moving]
    b = states.shape[1] // 7
    pos = np.concatenate([states[:, :3 * b], *(p for p, _ in poses)], axis=1)
    quat = np.concatenate([states[:, 3 * b:], *(np.broadcast_to(q, (len(t), 4)) for _, q in poses)], axis=1)
    return np.concatenate([pos, quat], axis=1)


def render(rest: np.ndarray, robots: int, settings, data: dict[str, np.ndarray], path, obstacles=()) -> str:
    """Write the video of a recorded MSM run (its ``t`` and ``render_state``) among ``obstacles``
    to ``path`` as ``settings`` (a :class:`~deformbench.config.objects.RenderSection`) says;
    returns the one-line report of :func:`deformbench.physics.render.run_video`."""
    def model() -> mujoco.MjModel:
        return compile_model(build(rest, robots, settings.width, settings.height, settings.view, obstacles))

    states = with_obstacles(data["render_state"], data["t"], obstacles)
    return video.run_video(model, data["t"], states, path, settings, camera=settings.chosen(False))
