"""MuJoCo's warnings, routed to a Python logger and counted (never to MUJOCO_LOG.TXT).

MuJoCo's default log handler appends every warning to ``MUJOCO_LOG.TXT`` in the working
directory. :func:`install` (called when :mod:`deformbench.physics` is imported) replaces it with
a handler that sends each message to the ``deformbench.mujoco`` logger and counts it, and turns
the default handler's file output off in case another library restores it. Attach a
``logging.FileHandler`` to that logger to put the messages into a run's log.

MuJoCo reports in two ways. It prints messages: the compiler's when a model compiles, and a
simulation warning (``mjtWarning``: an inertia too close to singular, a bad qacc, ...) the first
time it happens in an MjData, sometimes after a line explaining it (such as an ill-conditioned
flex stiffness). And it counts every occurrence of a simulation warning in
``MjData.warning[kind].number`` without printing again; :func:`counters` reads those.

What one run (or one check-physics case) caused is a :class:`Tally`: ``with tally() as t:``
collects the messages printed in this thread while the block runs, and the counters of every
plant's MjData made meanwhile (:func:`track`), so runs that share a process (a sweep worker, a
test session) are counted apart. A quiet tally keeps its messages from the logger (check-physics
reports its cases' counts instead of printing the lines).
"""

from __future__ import annotations

import contextlib
import logging
import re
import threading
from collections import Counter
from collections.abc import Iterator

import mujoco

__all__ = ["LOGGER", "Tally", "counters", "counts", "include", "install", "tally", "total", "track"]

LOGGER = logging.getLogger("deformbench.mujoco")

_lock = threading.Lock()
_counts: Counter[str] = Counter()
_total = 0
_local = threading.local()  # .tallies: the Tally objects open in this thread
_NUMBER = re.compile(r"\b\d[\w.+-]*")
_KINDS = [(name, int(w)) for name, w in mujoco.mjtWarning.__members__.items() if name != "mjNWARNING"]


def _kind(text: str) -> str:
    """A message's kind: its first sentence, numbers replaced by # (a residual, a dof index)."""
    return _NUMBER.sub("#", text.split(". ")[0])


class Tally:
    """MuJoCo's warnings during a :func:`tally` block.

    Attributes:
        messages: the messages printed, by kind (their first sentence, numbers replaced by #).
        first: the first message printed (None: none was).
    """

    def __init__(self, quiet: bool = False):
        self.messages: Counter[str] = Counter()
        self.first: str | None = None
        self.quiet = quiet
        self._datas: list[mujoco.MjData] = []
        self._holds: set[int] = set()  # ids of the tallies whose warnings this one has counted

    def _add(self, text: str) -> None:
        self.messages[_kind(text)] += 1
        if self.first is None:
            self.first = text

    def _merge(self, other: Tally) -> None:
        if id(other) in self._holds:  # it was open inside this one, or merged already
            return
        self._holds.add(id(other))
        self.messages.update(other.messages)
        self.first = self.first if self.first is not None else other.first
        self._datas += other._datas

    def counters(self) -> dict[str, int]:
        """The non-zero simulation-warning counters of the MjData tracked here, summed by name."""
        out: Counter[str] = Counter()
        for data in self._datas:
            out.update(counters(data))
        return dict(out)

    def summary(self) -> dict:
        """summary.json's warning keys: mujoco_warnings (the simulation-warning counters'
        total), mujoco_warning_counts (by name), mujoco_messages (the messages printed),
        mujoco_message_counts (by kind), mujoco_first_message (None: no message)."""
        warnings = self.counters()
        return {"mujoco_warnings": int(sum(warnings.values())), "mujoco_warning_counts": warnings,
                "mujoco_messages": int(sum(self.messages.values())),
                "mujoco_message_counts": dict(self.messages), "mujoco_first_message": self.first}


def _open() -> list[Tally]:
    if not hasattr(_local, "tallies"):
        _local.tallies = []
    return _local.tallies


@contextlib.contextmanager
def tally(quiet: bool = False) -> Iterator[Tally]:
    """A :class:`Tally` of the MuJoCo warnings in this thread while the block runs (nested
    blocks count in every open tally); ``quiet``: the messages go to the tally only, not to
    :data:`LOGGER`."""
    out = Tally(quiet)
    tallies = _open()
    for t in tallies:
        t._holds.add(id(out))  # an enclosing tally counts this one's warnings as they come
    tallies.append(out)
    try:
        yield out
    finally:
        tallies.remove(out)


def include(done: Tally) -> None:
    """Count a closed tally's warnings in every tally open in this thread that has not counted
    them yet (the warnings of a scene that an earlier block built and a later one reuses)."""
    for t in _open():
        t._merge(done)


def track(data: mujoco.MjData) -> None:
    """Count ``data``'s simulation-warning counters in every tally open in this thread."""
    for t in _open():
        t._datas.append(data)


def counters(data: mujoco.MjData) -> dict[str, int]:
    """The simulation-warning counters of ``data`` that are non-zero, by warning name."""
    number = data.warning.number
    return {name: int(number[w]) for name, w in _KINDS if number[w]}


def _handle(message: str) -> None:
    global _total
    text = message.strip()
    with _lock:
        _counts[_kind(text)] += 1
        _total += 1
    tallies = _open()
    for t in tallies:
        t._add(text)
    if not any(t.quiet for t in tallies):
        LOGGER.warning("MuJoCo: %s", text)


def install() -> None:
    """Route MuJoCo's warnings to :data:`LOGGER` and disable MUJOCO_LOG.TXT. Idempotent."""
    config = mujoco.MjLogConfig.get()
    config.logto_file = False
    config.set()
    mujoco.set_mju_user_warning(_handle)


def total() -> int:
    """Number of MuJoCo warning messages received in this process (a cheap change detector)."""
    return _total


def counts() -> dict[str, int]:
    """Warning messages received in this process so far, by kind (their first sentence, with
    numbers replaced by #)."""
    with _lock:
        return dict(_counts)
