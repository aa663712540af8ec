"""SIGINT and SIGTERM routed to a handler for the duration of a block."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable

__all__ = ["STOP_SIGNALS", "Stop", "handled"]

#: The signals that stop a run or a sweep cleanly.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Stop:
    """Remembers the first SIGINT / SIGTERM; a run's loop asks it once per controller period.

    ``handler`` is the signal handler (:func:`handled`); calling the object returns the reason
    to stop ("interrupted by SIGINT") or None; ``exit_status`` is 128 + the signal. Once
    :meth:`loop_ended` is called (the run is writing its files), a signal also raises
    KeyboardInterrupt at once, so a long write (a video) stops promptly too.
    """

    def __init__(self):
        self.signum: int | None = None
        self._raise = False

    def handler(self, signum, frame) -> None:
        if self.signum is None:
            self.signum = signum
        if self._raise:
            raise KeyboardInterrupt

    def loop_ended(self) -> None:
        """From now on a signal interrupts whatever runs."""
        self._raise = True

    def __call__(self) -> str | None:
        return None if self.signum is None else f"interrupted by {signal.Signals(self.signum).name}"

    @property
    def exit_status(self) -> int | None:
        return None if self.signum is None else 128 + self.signum


@contextlib.contextmanager
def handled(handler: Callable[[int, object], None]):
    """Send SIGINT and SIGTERM to ``handler(signum, frame)`` while the block runs, then restore
    the previous handlers. Outside the main thread (where Python allows no handler) it does
    nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, previous in old.items():
            signal.signal(s, previous)
