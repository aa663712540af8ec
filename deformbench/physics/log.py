"""MuJoCo's warnings, routed to a Python logger and counted (never to MUJOCO_LOG.TXT).

MuJoCo's default log handler appends every warning to ``MUJOCO_LOG.TXT`` in the working
directory. :func:`install` (called when :mod:`deformbench.physics` is imported) replaces it with
a handler that sends each message to the ``deformbench.mujoco`` logger and counts it, and turns
the default handler's file output off in case another library restores it. Attach a
``logging.FileHandler`` to that logger to put the messages into a run's log.

MuJoCo reports each kind of simulation warning once per MjData (later occurrences only raise
``MjData.warning[kind].number``); :func:`counts` therefore counts messages, and a plant reads
its own MjData counters for the totals.
"""

from __future__ import annotations

import logging
import threading
from collections import Counter

import mujoco

__all__ = ["LOGGER", "counts", "install", "total"]

LOGGER = logging.getLogger("deformbench.mujoco")

_lock = threading.Lock()
_counts: Counter[str] = Counter()
_total = 0


def _handle(message: str) -> None:
    global _total
    text = message.strip()
    with _lock:
        _counts[text.split(". ")[0]] += 1
        _total += 1
    LOGGER.warning("MuJoCo: %s", text)


def install() -> None:
    """Route MuJoCo's warnings to :data:`LOGGER` and disable MUJOCO_LOG.TXT. Idempotent."""
    config = mujoco.MjLogConfig.get()
    config.logto_file = False
    config.set()
    mujoco.set_mju_user_warning(_handle)


def total() -> int:
    """Number of MuJoCo warning messages received since import (a cheap change detector)."""
    return _total


def counts() -> dict[str, int]:
    """Warning messages received so far, by their first sentence."""
    with _lock:
        return dict(_counts)
