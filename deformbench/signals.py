"""SIGINT and SIGTERM routed to a handler for the duration of a block."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable

__all__ = ["STOP_SIGNALS", "handled"]

#: The signals that stop a run or a sweep cleanly.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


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
