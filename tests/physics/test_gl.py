"""GL backend choice: a missing backend falls back, and without GL physics runs on, saying so once.

The subprocess probes (a fresh interpreter, as MUJOCO_GL is read on import) run in the slow step;
the fast suite checks the same choice and notice in-process through gl.configure and gl.status."""

import ctypes.util
import os
import subprocess
import sys

import pytest

from deformbench.physics import gl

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


@pytest.mark.slow  # fast: test_disabled_gl_reports_one_line_without_video
def test_without_gl_physics_runs_and_the_notice_is_one_line():
    lines = probe("disable")
    assert lines[0] == "False disable"
    assert len(lines) == 2 and "running without video" in lines[1]


@pytest.mark.slow  # fast: test_configure_replaces_a_backend_whose_library_is_missing
@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is not None, reason="libOSMesa is installed here")
def test_a_backend_whose_library_is_missing_falls_back_instead_of_crashing_import():
    lines = probe("osmesa")  # `import mujoco` alone would raise inside PyOpenGL here
    assert "MUJOCO_GL=osmesa but libOSMesa is missing" in lines[1]
    assert lines[0].split()[1] in ("egl", "disable")


def libraries(monkeypatch, *present):
    """ctypes.util.find_library finds only the libraries named in ``present`` (e.g. "EGL")."""
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: f"lib{name}.so" if name in present else None)
    monkeypatch.setattr(gl, "_notice", "")


def test_configure_replaces_a_backend_whose_library_is_missing(monkeypatch):
    libraries(monkeypatch, "EGL")
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert gl.configure() == "egl" and os.environ["MUJOCO_GL"] == "egl"
    assert gl._notice == "MUJOCO_GL=osmesa but libOSMesa is missing, using egl; "


def test_configure_keeps_a_backend_whose_library_is_present_and_disables_without_any(monkeypatch):
    libraries(monkeypatch, "OSMesa")
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert gl.configure() == "osmesa" and gl._notice == ""
    libraries(monkeypatch)
    monkeypatch.delenv("MUJOCO_GL")
    assert gl.configure() == "disable" and os.environ["MUJOCO_GL"] == "disable" and gl._notice == ""


def test_disabled_gl_reports_one_line_without_video(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "disable")
    monkeypatch.setattr(gl, "_notice", "MUJOCO_GL=osmesa but libOSMesa is missing, using disable; ")
    status = gl.status.__wrapped__()  # uncached: this process's cached status is its real backend's
    assert status == gl.GLStatus(False, "disable", "MUJOCO_GL=osmesa but libOSMesa is missing, using disable; "
                                 "no OpenGL (neither libEGL nor libOSMesa found, or MUJOCO_GL disables it): "
                                 "running without video")
    assert "\n" not in status.reason
