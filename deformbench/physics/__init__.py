"""The MuJoCo 4 physics layer: grippers rigidly grasping a deformable rod, ring or sheet.

Importing this package first picks the off-screen GL backend (``MUJOCO_GL``: egl, else osmesa,
else none; see :mod:`deformbench.physics.gl`) and routes MuJoCo's warnings to the
``deformbench.mujoco`` logger (no MUJOCO_LOG.TXT; :mod:`deformbench.physics.log`).

What it builds from, pure Python below it in the config layer (re-exported here):

- :mod:`~deformbench.config.objects`: ObjectSpec, the one object model; :mod:`~deformbench.
  config.scene`: GripperSpec, Floor, SceneSpec (validated).
- :mod:`~deformbench.config.topology`: rest vertices, default grasps, the clamped edges.
- :mod:`~deformbench.config.stiffness`: solref/solimp that make edges and grasps springs of a
  chosen stiffness (E A / l0 from the material, or the stiffest the step allows).

Its own modules:

- :mod:`~deformbench.physics.scene`: :func:`build` a spec into an MJCF :class:`Scene`.
- :mod:`~deformbench.physics.plant`: :class:`MujocoPlant`, the loop's Plant on the compiled model
  (planar grippers), on the shared :class:`~deformbench.physics.plant.FlexPlant`.
- :mod:`~deformbench.physics.plant3d`: :class:`SpatialPlant`, grippers that move and turn in 3D
  holding a cloth or a cable; :func:`plant` picks the plant of a scene.
- :mod:`~deformbench.physics.readout`: strain, grasp errors and wrenches, batched over samples.
- :mod:`~deformbench.physics.energy`: the rod's bending energy (MuJoCo's discrete elastic rod).
- :mod:`~deformbench.physics.render`: off-screen frames, video.mp4, re-rendering recorded states.

A custom controller, without the runner (velocities in m/s, forces in N)::

    import numpy as np
    from deformbench import physics

    spec = physics.SceneSpec(
        object=physics.ObjectSpec(kind="rod", length=1.0, vertices=21, young=1e6,
                                  stretch="inextensible"),  # default "material": E A / l0
        robots=4, grippers=physics.GripperSpec(actuation="mocap"))
    plant = physics.MujocoPlant(physics.build(spec))
    q0 = plant.positions()                   # (4, 2): the grasp points on the straight rod
    target = q0 * [0.8, 1.0] + [[0, 0], [0, 0.1], [0, 0.1], [0, 0]]   # closer, inner ones up
    for k in range(1000):                    # 2 s at dt = 2 ms
        if k % 5 == 0:                       # a 100 Hz controller
            plant.apply(2.0 * (target - plant.positions()))   # (4, 2) velocities
        plant.step()
    force = plant.grasp_force()              # (4, 2): force on the object from each gripper
    theta = plant.angles()                   # (4,) gripper angles, rad
    worst = np.abs(plant.strain()).max()     # edge stretch relative to rest length
    row = plant.sample()                     # every per-sample record, keyed for timeseries.npz

``plant.apply(v, omega)`` also turns the grippers at omega (N,) rad/s; eq. 31 is
:class:`deformbench.control.orientation.OrientationLaw` (``omega = law(q, theta)``), which the
environment of an experiment applies for you (:mod:`deformbench.env`: the whole experiment,
noise, phases and recording included). To re-render a run, record ``plant.render_state()`` (in
``sample()``) and pass the rows to :func:`deformbench.physics.render.rerender`.
"""

from deformbench.physics import gl as _gl

_gl.configure()

from deformbench.config.scene import Floor, GripperSpec, ObjectSpec, SceneSpec  # noqa: E402
from deformbench.physics import log as _log  # noqa: E402  (MuJoCo is imported from here on)
from deformbench.physics.plant import (  # noqa: E402
    GRASP_ERROR_LIMIT,
    RAW_ONLY,
    RENDER_STATE,
    STRAIN_LIMIT,
    MujocoPlant,
    PlantState,
)
from deformbench.physics.plant3d import SpatialPlant  # noqa: E402
from deformbench.physics.scene import Scene, build  # noqa: E402

_log.install()  # after dm_control's import, which installs a warning callback of its own


def plant(scene: Scene) -> MujocoPlant | SpatialPlant:
    """The plant of a built scene: :class:`SpatialPlant` for a 3D object (cloth, cable),
    :class:`~deformbench.physics.unicycle.UnicycleBasePlant` for unicycle bases,
    :class:`MujocoPlant` (planar grippers) otherwise."""
    if scene.spec.grippers.actuation == "unicycle":
        from deformbench.physics.unicycle import UnicycleBasePlant

        return UnicycleBasePlant(scene)
    return (SpatialPlant if scene.spec.object.spatial else MujocoPlant)(scene)


__all__ = [
    "GRASP_ERROR_LIMIT",
    "RAW_ONLY",
    "RENDER_STATE",
    "STRAIN_LIMIT",
    "Floor",
    "GripperSpec",
    "MujocoPlant",
    "ObjectSpec",
    "PlantState",
    "Scene",
    "SceneSpec",
    "SpatialPlant",
    "build",
    "plant",
]
