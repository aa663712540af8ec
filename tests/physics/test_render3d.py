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
