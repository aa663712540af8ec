"""GL backend choice: a missing backend falls back, and without GL physics runs on, saying so once."""

import ctypes.util
import os
import subprocess
import sys

import pytest

PROBE = """
import numpy as np
from deformbench import physics
from deformbench.physics import render
rod = physics.ObjectSpec(vertices=11, length=0.5, radius=0.01, young=1e7)
plant = physics.MujocoPlant(physics.build(physics.SceneSpec(object=rod)))
plant.apply(np.zeros((4, 2)))
plant.step()
status = render.available()
print(status.available, status.backend)
print(status.reason)
"""


def probe(mujoco_gl: str) -> list[str]:
    env = {**os.environ, "MUJOCO_GL": mujoco_gl}
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                         timeout=120, check=True)
    return out.stdout.strip().splitlines()


def test_without_gl_physics_runs_and_the_notice_is_one_line():
    lines = probe("disable")
    assert lines[0] == "False disable"
    assert len(lines) == 2 and "running without video" in lines[1]


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is not None, reason="libOSMesa is installed here")
def test_a_backend_whose_library_is_missing_falls_back_instead_of_crashing_import():
    lines = probe("osmesa")  # `import mujoco` alone would raise inside PyOpenGL here
    assert "MUJOCO_GL=osmesa but libOSMesa is missing" in lines[1]
    assert lines[0].split()[1] in ("egl", "disable")
