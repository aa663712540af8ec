"""Every error deformbench raises on purpose, under one root, and how a run can end.

Catch :class:`Error` to handle them all (the ``deformbench`` command does, once, and prints
its message as one line with exit status 2):

- :class:`ConfigError`: an experiment file, override or argument that cannot be used;
- :class:`SpecError`: a physics spec value that cannot be used (its key path carried as data);
- :class:`RunFolderError`: a run or sweep folder that cannot be written as asked;
- :class:`BackendError`: a sweep backend that is missing or unreachable;
- :class:`ActionError`: an environment action of the wrong shape or kind (not real numbers);
- :class:`RecordingError`: a recording file (:mod:`deformbench.recordings`) that cannot be read
  or used;
- :class:`PhysicsError`: a model that cannot be built or stepped as configured; its subclass
  :class:`Diverged` is a simulation that went wrong on the way (non-finite state, unstable
  physics) and ends a run with :attr:`Status.DIVERGED`.

These six are also ``ValueError`` (bad input), so code written against the builtin keeps
working.
"""

from __future__ import annotations

import enum

__all__ = ["ActionError", "BackendError", "ConfigError", "Diverged", "Error", "PhysicsError", "RecordingError",
           "RunFolderError", "SpecError", "Status"]


class Error(Exception):
    """The root of every error deformbench raises on purpose."""


class ConfigError(Error, ValueError):
    """An experiment (file, override, argument) that cannot be used; the message says where and why.

    Where the problem is one value's, the error also carries its location as data, so a caller
    (an editor, a sweep's planner, a test) need not parse the message:

    Attributes:
        source: the file (or option, e.g. "--laws") the message names first; "" if none.
        at: the key path of the value at fault, section first, list indices as ints, e.g.
            ("phases", 1, "size"); () when the problem is not one value's (an unreadable file).
            For several problems, the first one's (the one the message describes in full).
        reason: what is wrong and how to fix it: the message after "source: key.path: ".
        detail: the message after "source: " (the key path and the reason).
    """

    def __init__(self, message: str, *, source: str = "", at: tuple[str | int, ...] = (), reason: str | None = None,
                 detail: str | None = None):
        super().__init__(message)
        self.source, self.at = source, tuple(at)
        self.reason = message if reason is None else reason
        self.detail = self.reason if detail is None else detail

    @classmethod
    def of(cls, source, exc: Exception) -> ConfigError:
        """``exc`` (raised while using the experiment ``source``) as a ConfigError of ``source``:
        "source: exc", keeping the key path of a ConfigError or SpecError."""
        return cls(f"{source}: {exc}", source=str(source), at=getattr(exc, "at", ()),
                   reason=getattr(exc, "reason", str(exc)), detail=str(exc))


class SpecError(Error, ValueError):
    """A value of a physics spec (:mod:`deformbench.config.scene`) that cannot be used.

    Args:
        at: the key path of the value, section first, e.g. ("object", "radius").
        reason: what is wrong with it and how to fix it; the message is "object.radius: reason".
    """

    def __init__(self, at: tuple[str, ...], reason: str):
        super().__init__(f"{'.'.join(at)}: {reason}")
        self.at, self.reason = at, reason


class RunFolderError(Error, ValueError):
    """A run or sweep folder that cannot be used as asked."""


class BackendError(Error, ValueError):
    """A sweep backend that is not installed or cannot be reached."""


class ActionError(Error, ValueError):
    """An action :class:`deformbench.env.Environment` cannot take (wrong shape, keys or dtype);
    the message names the action spec it expects."""


class RecordingError(Error, ValueError):
    """A recording (a DEFORM pickle, an .npz or .csv file of markers) that cannot be read or used;
    the message names the file, what is wrong and what was expected."""


class PhysicsError(Error):
    """A physics model that cannot be built or stepped as configured."""


class Diverged(PhysicsError):
    """The simulation went wrong (non-finite or unbounded state, unstable physics): it cannot go on.

    Args:
        step, t: the physics step and time where it was found.
        reason: what went wrong, e.g. "robot positions became non-finite".
    """

    def __init__(self, step: int, t: float, reason: str):
        super().__init__(f"{reason} at step {step} (t = {t:.6g} s)")
        self.step, self.t, self.reason = step, t, reason


class Status(enum.StrEnum):
    """How a run ended (summary.json ``status``; a sweep's results.csv adds the last two).

    It is a ``str``: ``Status.COMPLETED == "completed"`` and it is written as its value.
    """

    COMPLETED = "completed"  #: reached its duration
    DIVERGED = "diverged"  #: the state went non-finite, left its bounds, or the physics unstable
    INTERRUPTED = "interrupted"  #: SIGINT / SIGTERM arrived; the samples so far are kept
    ERROR = "error"  #: (sweeps) the run raised, or its worker died
    PENDING = "pending"  #: (sweeps) not run yet

    @property
    def finished(self) -> bool:
        """Whether a rerun would give the same result (completed or diverged: runs are
        deterministic for their seed), so a resumed sweep keeps it."""
        return self in (Status.COMPLETED, Status.DIVERGED)
