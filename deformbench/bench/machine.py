"""Where a bench ran: the machine, its load, the versions and the git commit (``--json``)."""

from __future__ import annotations

import os
import platform
import re
import statistics
import subprocess
import time
from pathlib import Path

__all__ = ["YARDSTICK_ADDITIONS", "commit", "cpu_model", "load", "machine", "versions", "yardstick"]

#: The folder holding the package: a git checkout's root when run from one.
ROOT = Path(__file__).resolve().parents[2]


def cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The CPU's model name from /proc/cpuinfo (else what :mod:`platform` says)."""
    if cpuinfo.is_file():
        names = re.findall(r"^model name\s*:\s*(.+)$", cpuinfo.read_text(), re.MULTILINE)
        if names:
            return names[0].strip()
    return platform.processor() or platform.machine()


def load() -> float:
    """The 1-minute load average now (how many jobs shared the cores)."""
    return round(os.getloadavg()[0], 2)


#: Integer additions of :func:`yardstick`'s loop (about a fifth of a second of CPython).
YARDSTICK_ADDITIONS = 2_000_000


def yardstick() -> float:
    """Seconds of a fixed pure-Python loop (:data:`YARDSTICK_ADDITIONS` integer additions), the
    median of three: how fast the machine runs interpreted code at this moment. A shared or
    virtual machine's speed moves (this one's by up to 2x within minutes on an idle guest), and
    a row's absolute time moves with it; its ratio against a reference measured beside it much
    less. Read a target in seconds against the yardstick of its run."""
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        total = 0
        for i in range(YARDSTICK_ADDITIONS):
            total += i
        runs.append(time.perf_counter() - t0)
    return round(statistics.median(runs), 4)


def machine(load_start: float, yardstick_start: float) -> dict:
    """CPU model, cores, OS, and the load average and :func:`yardstick` at the start (given)
    and now."""
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "os": f"{platform.system()} {platform.release()}",
            "load_start": load_start, "load_end": load(), "yardstick_start": yardstick_start,
            "yardstick_end": yardstick()}


def versions() -> dict[str, str]:
    """The versions that shape the figures: deformbench, MuJoCo, NumPy, Python."""
    import mujoco
    import numpy

    from deformbench import __version__

    return {"deformbench": __version__, "mujoco": mujoco.__version__, "numpy": numpy.__version__,
            "python": platform.python_version()}


def commit(root: Path = ROOT) -> dict | None:
    """{"sha": HEAD, "dirty": uncommitted changes} of the git checkout at ``root``; None when
    ``root`` is not one (an installed package) or git is missing."""
    try:
        sha = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                             check=True).stdout.strip()
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return {"sha": sha, "dirty": bool(status.strip())}
