"""The kinematic simulator's experiment: the paper's point robots (eq. 1), optionally carrying a
Meshless Shape Matching object (``object: {model: msm, ...}``, :mod:`deformbench.msm`) with its
video (``render``).

``simulator: kinematic`` selects :class:`KinematicConfig`. The object is the one object spec of
:mod:`deformbench.config.objects`; each robot holds one particle (``object.grasp``, or the
particle nearest to its start), which is placed at the robot and follows it exactly.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, PrivateAttr, model_validator

from deformbench import timeseries
from deformbench.config import cost
from deformbench.config.models import MUJOCO_DYNAMICS_KEYS, SIMULATORS, Config, KinematicTeam, fail
from deformbench.config.objects import ObjectSpec, RenderSection, check_frame_rate

__all__ = ["KinematicConfig"]


class KinematicConfig(Config):
    """An experiment on the paper's point robots, dq_i/dt = u_i (eq. 1), by explicit Euler,
    optionally carrying an MSM object in the plane."""

    simulator: Annotated[Literal["kinematic"], Field(
        description="which simulator runs the file: kinematic (point robots)")] = "kinematic"
    team: Annotated[KinematicTeam, Field(description="the robots")]
    object: Annotated[ObjectSpec | None, Field(description=(
        "an object the robots carry: model: msm, Meshless Shape Matching particles (docs/msm.md; "
        "null: none)"))] = None
    render: Annotated[RenderSection | None, Field(description=(
        "video.mp4 of the robots and the MSM object (null: none)"))] = None
    _grasp: tuple[int, ...] = PrivateAttr(())

    @model_validator(mode="after")
    def _no_object_reward(self):
        for key in ("strain", "force"):
            if getattr(self.reward, key):
                raise fail("point robots hold no flex object: this weight is for simulator: mujoco",
                           "reward", key)
        if self.force_feedback is not None:
            raise fail("force feedback reads the grasp forces, and point robots hold no flex object: use "
                       "simulator: mujoco (or remove the section)", "force_feedback")
        return self

    def _resolve_simulator(self) -> None:
        """The dynamics', the object's and the video's cross-checks, and the grasp."""
        self._check_dynamics()
        if self.render is not None and self.render.enabled and self.object is None:
            raise fail("a video of point robots draws their object: add an MSM object (object.model: msm) "
                       "or set render.enabled: false", "render", "enabled")
        if self.render is not None:
            check_frame_rate(self.render, self.record.every)
        if self.object is None:
            return
        o = self.object
        if o.model != "msm":
            raise fail(f"point robots carry only MSM objects: set object.model: msm, or use simulator: mujoco "
                       f"for a {o.model} object", "object", "model")
        if self.dim != 2:
            raise fail("an MSM object lies in the plane: give team.shape 2D points [x, y]", "object", "kind")
        try:
            o.msm_body(self.dt)
        except ValueError as exc:
            raise fail(str(exc), "object", "drag") from None
        self._grasp = self._resolve_grasp()

    def _check_dynamics(self) -> None:
        """Refuse the keys of MuJoCo's actuated bases, a velocity tracking that overshoots in one
        step (velocity_gain dt > 1) and
        dynamics with an MSM object (its particles follow single integrators only, for now)."""
        dynamics = self.team.dynamics
        if dynamics is None or dynamics.model == "single_integrator":
            return
        for key in MUJOCO_DYNAMICS_KEYS:
            if getattr(dynamics, key) is not None:
                raise fail(f"{key} is a key of MuJoCo's actuated bases (a point robot has no mass, damping or hinge): "
                           "remove it, or run the team with simulator: mujoco", "team", "dynamics", key)
        self._check_tracking()
        gain = dynamics.velocity_gain
        if gain is not None and gain * self.dt > 1.0:
            raise fail(f"velocity_gain {gain:g} /s with dt = {self.dt:g} s is k_v dt = {gain * self.dt:.3g} > 1: "
                       "each step would overshoot the commanded velocity (and diverge at 2); lower velocity_gain "
                       f"to at most {1.0 / self.dt:g} or lower dt", "team", "dynamics", "velocity_gain")
        if self.object is not None:
            raise fail(f"an MSM object is carried by single integrators only: a {dynamics.model} team with an "
                       "object is not yet available; remove team.dynamics or the object", "team", "dynamics",
                       "model")

    def _resolve_grasp(self) -> tuple[int, ...]:
        """The particle each robot holds: object.grasp, or the nearest to its start."""
        o, n = self.object, self.N
        if o.grasp is not None:
            if len(o.grasp) != n:
                raise fail(f"{len(o.grasp)} grasp particles for a team of {n} robots: give one per robot",
                           "object", "grasp")
            return tuple(o.grasp)
        points = self.team.initial.points
        if points is None:
            raise fail("with a random start no particle is nearest to a robot: give object.grasp, one "
                       "particle index per robot", "object", "grasp")
        x0 = o.particles()
        q0 = np.array(points, dtype=float)
        nearest = np.argmin(((q0[:, None, :] - x0[None]) ** 2).sum(axis=-1), axis=1)
        if len(set(nearest.tolist())) != n:
            raise fail(f"the particles nearest to the robots' starts, {nearest.tolist()}, repeat: two robots "
                       "would hold one particle; give object.grasp, one particle per robot, or start the "
                       "robots farther apart", "object", "grasp")
        return tuple(int(i) for i in nearest)

    @property
    def grasp(self) -> tuple[int, ...]:
        """(N,) the particle each robot holds (empty without an object)."""
        return self._grasp

    @property
    def holds_object(self) -> bool:
        """Whether the robots carry an MSM object."""
        return self.object is not None

    def record_sizes(self) -> dict[str, int]:
        """V (the object's particles) and S (the render state) with an object (none without)."""
        if self.object is None:
            return {}
        return {"V": self.object.vertex_count, "S": self.render_state_size()}

    def render_state_size(self) -> int:
        """S, the numbers of one render state of the display model (:mod:`deformbench.physics.
        particles`): a position and a quaternion (7 numbers) per mocap body, the V particles,
        the N robots and their N ghost markers."""
        return 7 * (self.object.vertex_count + 2 * self.N)

    def _sample_values(self) -> int:
        """The point robots' numbers of a sample, their own records per robot
        (:func:`deformbench.timeseries.robot_values`: the velocities or headings of robots with
        dynamics, the ghost markers with an object), at_limit with dynamics and, with an object,
        its vertices (V, 3) and the render state."""
        base = (super()._sample_values() + timeseries.robot_values(self) * self.N
                + (self.team.model != "single_integrator"))
        if self.object is None:
            return base
        return base + 3 * self.object.vertex_count + self.render_state_size()

    def _step_cost(self) -> tuple[float, str, str]:
        """Point robots, or point robots carrying an MSM object (:data:`~deformbench.config.cost.
        MSM_STEP`, :data:`~deformbench.config.cost.MSM_PARTICLE`)."""
        if self.object is None:
            return super()._step_cost()
        each = cost.KINEMATIC_STEP + cost.MSM_STEP + cost.MSM_PARTICLE * self.object.vertex_count
        return (each, f"point robots carrying {self.object.vertex_count} MSM particles, docs/msm.md",
                ", use fewer object.vertices")

    def _recorded(self) -> str:
        """What a sample records, for messages: '4 robots' or '4 robots and a 100-particle msm sheet'."""
        if self.object is None:
            return super()._recorded()
        return f"{self.N} robots and a {self.object.vertex_count}-particle msm {self.object.kind}"


SIMULATORS["kinematic"] = KinematicConfig
