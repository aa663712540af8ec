"""Choose the off-screen OpenGL backend before MuJoCo is imported, and report availability.

MuJoCo's Python package and dm_control read ``MUJOCO_GL`` once, when they are imported, and
``import mujoco`` itself crashes (AttributeError inside PyOpenGL) when ``MUJOCO_GL`` names a
backend whose library is missing. :func:`configure` (run first thing by
:mod:`deformbench.physics`) therefore keeps a value the user set only if its library is present
(or it is not egl/osmesa), and otherwise picks ``egl`` when libEGL is present, ``osmesa`` when
libOSMesa is, and ``disable`` when neither is (then there is no video, and :func:`status` says
so in one line).
"""

from __future__ import annotations

import ctypes.util
import functools
import os
import sys
from dataclasses import dataclass

__all__ = ["GLStatus", "configure", "status"]


_LIBRARY = {"egl": "EGL", "osmesa": "OSMesa"}
_notice = ""


def configure() -> str:
    """Set ``MUJOCO_GL`` (egl, else osmesa, else disable) unless the user's value can work.

    Returns the value in force. Call before MuJoCo or dm_control is imported.
    """
    global _notice
    requested = os.environ.get("MUJOCO_GL")
    wanted = (requested or "").lower().strip()
    if requested is not None and (wanted not in _LIBRARY or ctypes.util.find_library(_LIBRARY[wanted])):
        return requested
    chosen = next((b for b, lib in _LIBRARY.items() if ctypes.util.find_library(lib)), "disable")
    if requested is not None:
        _notice = f"MUJOCO_GL={requested} but lib{_LIBRARY[wanted]} is missing, using {chosen}; "
    os.environ["MUJOCO_GL"] = chosen
    return chosen


@dataclass(frozen=True)
class GLStatus:
    """Whether off-screen rendering works here.

    Attributes:
        available: a GL context could be created.
        backend: the MUJOCO_GL value in force.
        reason: one line for the user: what works, or why there is no video.
    """

    available: bool
    backend: str
    reason: str


@functools.cache
def status() -> GLStatus:
    """Probe once (a 16 x 16 context) whether MuJoCo can render off-screen in this process."""
    import mujoco  # after configure(), which the package runs on import

    backend = os.environ.get("MUJOCO_GL", "")
    if backend.lower() in ("disable", "disabled", "off", "false", "0"):
        return GLStatus(False, backend, f"{_notice}no OpenGL (neither libEGL nor libOSMesa found, "
                        "or MUJOCO_GL disables it): running without video")
    try:
        ctx = mujoco.GLContext(16, 16)
        ctx.make_current()
        ctx.free()
    except Exception as exc:  # any backend failure means: no rendering here
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        hint = " (install libosmesa6 or Mesa's EGL)" if sys.platform == "linux" else ""
        return GLStatus(False, backend, f"{_notice}no OpenGL with MUJOCO_GL={backend}: "
                        f"{first}{hint}; running without video")
    return GLStatus(True, backend, f"{_notice}off-screen rendering with MUJOCO_GL={backend}")
