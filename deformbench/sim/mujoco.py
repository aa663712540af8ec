"""The MuJoCo simulator: grippers holding a deformable rod, ring, sheet, cable or cloth.

Its :class:`~deformbench.sim.Simulator` entry (:data:`SIMULATOR`): the plant of
:mod:`deformbench.physics` (planar :class:`~deformbench.physics.MujocoPlant` or 3D
:class:`~deformbench.physics.SpatialPlant`), the gripper orientation law (eq. 31, or the frame
law in 3D), the run's MuJoCo warnings, and the records, summary keys and video of
:mod:`deformbench.testbed`. MuJoCo is imported only when a plant is built, warnings are tallied
or a video is rendered, never by importing this module.
"""

from __future__ import annotations

import contextlib

from deformbench import sim, testbed
from deformbench.config import MujocoConfig
from deformbench.control.orientation import FrameLaw, OrientationLaw

__all__ = ["SIMULATOR", "orientation", "plant", "turn_by_policy", "warnings"]


def plant(config: MujocoConfig):
    """The :class:`~deformbench.physics.MujocoPlant` (planar) or
    :class:`~deformbench.physics.SpatialPlant` (3D object) of ``config``'s scene, the grippers
    holding the object in its start shape."""
    from deformbench import physics

    return physics.plant(physics.build(config.scene_spec()))


def orientation(config: MujocoConfig) -> OrientationLaw | FrameLaw | None:
    """The gripper orientation law with the config's k_a: eq. 31 in the plane, the frame law
    in 3D (None: k_a = 0 holds the orientations)."""
    if config.grippers.orientation_gain == 0:
        return None
    if config.spatial:
        return FrameLaw(config.grippers.orientation_gain, config.team.shape.geometry)
    return OrientationLaw(config.grippers.orientation_gain, closed=config.object.kind != "rod")


def turn_by_policy(config: MujocoConfig) -> bool:
    """Whether the experiment hands the gripper orientation to the policy."""
    return config.grippers.orientation == "policy"


def warnings() -> contextlib.AbstractContextManager:
    """A :class:`deformbench.physics.log.Tally` of the run's MuJoCo warnings, from building the
    scene to the last step."""
    from deformbench.physics import log

    return log.tally()


SIMULATOR = sim.register(sim.Simulator(
    name="mujoco",
    config=MujocoConfig,
    capabilities=sim.Capabilities(has_object=True, grasp_forces=True, gripper_orientation=True, render=True),
    plant=plant,
    orientation=orientation,
    turn_by_policy=turn_by_policy,
    warnings=warnings,
    recording=testbed.recording,
    extras=testbed.extras,
    render=testbed.render,
    render_shapes=testbed.shapes,
))
