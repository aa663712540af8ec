"""The perspective camera frames a 3D scene: the cloth is in the middle of the picture."""

from __future__ import annotations

import numpy as np
import pytest

from deformbench.physics import ObjectSpec, SceneSpec, build, plant, render


@pytest.mark.skipif(not render.available().available, reason="no OpenGL here")
def test_the_perspective_camera_sees_the_cloth_in_the_middle():
    spec = SceneSpec(object=ObjectSpec(kind="cloth", length=0.3, vertices=5, radius=0.003, young=1e5),
                     robots=4, gravity=(0.0, 0.0, -9.81), width=160, height=120)
    p = plant(build(spec))
    with render.Renderer(p.model, 160, 120, camera="perspective") as r:
        frame = r.frame(p.render_state()).astype(int)
    orange = (frame[..., 0] > 150) & (frame[..., 1] < 130) & (frame[..., 2] < 100)  # the object material
    rows, cols = np.nonzero(orange)
    assert orange.sum() > 200
    assert abs(cols.mean() - 80) < 10 and 30 < rows.mean() < 100  # centred left to right, in view


@pytest.mark.skipif(not render.available().available, reason="no OpenGL here")
def test_ghost_spheres_are_drawn_where_given_and_only_there():
    """Three spheres above the cable, seen from a free camera looking down on them: the frame
    changes only with the spheres, to blue (the grippers are blue too: compare the two frames),
    in the upper, middle and lower thirds of the picture."""
    import mujoco

    spec = SceneSpec(object=ObjectSpec(kind="cable", length=0.4, vertices=9), robots=2, width=160, height=120)
    p = plant(build(spec))
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:], camera.distance, camera.azimuth, camera.elevation = [0.0, 0.0, 0.4], 0.4, 90.0, -89.0
    centres = np.array([[0.0, -0.12, 0.4], [0.0, 0.0, 0.4], [0.0, 0.12, 0.4]])
    with render.Renderer(p.model, 160, 120, camera=camera) as r:
        plain = r.frame(p.render_state()).astype(int)
        again = r.frame(p.render_state()).astype(int)
        marked = r.frame(p.render_state(), spheres=centres).astype(int)
    np.testing.assert_array_equal(plain, again)  # the spheres of one frame do not stay for the next
    changed = np.abs(marked - plain).max(axis=-1) > 30
    rows = np.nonzero(changed)[0]
    assert all(np.sum((rows >= lo) & (rows < lo + 40)) > 20 for lo in (0, 40, 80))
    assert (marked[changed][:, 2] > marked[changed][:, 0]).all()  # bluer than red where they are
