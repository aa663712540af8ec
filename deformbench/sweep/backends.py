"""Where the runs of a sweep execute: local processes (default) or a Dask cluster.

A backend maps a picklable function over tasks and yields ``(index, result)`` pairs as runs
finish, in any order. The function must not raise for a failed run: it returns a result that
says so (see :func:`deformbench.sweep.engine.run_point`), so one failure never ends a sweep.
When the worker itself fails (a process killed, a cluster worker lost), the pair carries the
exception instead of a result, and the caller records it.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
import threading
import urllib.parse
from collections.abc import Callable, Iterator, Sequence

from deformbench.errors import BackendError

__all__ = ["Backend", "BackendError", "DaskBackend", "LocalBackend", "WorkerDied", "check", "default_workers",
           "make_backend"]

BACKENDS = ("local", "dask")
#: The protocols of a Dask scheduler's address.
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")

#: What every worker imports (the pool's worker loop, the experiment models, the runner, MuJoCo
#: and dm_control, the figure, the BLAS routines of the loop):
#: the forkserver imports it once, and each worker is forked with it. Video (mediapy) is left out:
#: not every run renders.
PRELOAD = ("pebble", "deformbench.sweep.engine", "deformbench.physics", "matplotlib.figure",
           "matplotlib.backends.backend_agg", "scipy.linalg.blas")


def default_workers() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class Backend:
    """Runs ``fn(task)`` for every task; :meth:`map` yields (index, result) as they finish."""

    workers: int

    def map(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
        """Yield ``(index, fn(tasks[index]))`` as tasks finish, or ``(index, exception)``."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the workers."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class WorkerDied(Exception):
    """A local worker process ended while it ran a task (killed by a signal, or exited)."""

    def __init__(self, exitcode: int):
        super().__init__(f"the worker process running this point died ({_ending(exitcode)})")
        self.exitcode = exitcode


def _ending(exitcode: int) -> str:
    """How a process ended, from its exit code (negative: the signal that killed it)."""
    if exitcode >= 0:
        return f"exit status {exitcode}"
    try:
        return f"killed by {signal.Signals(-exitcode).name}"
    except ValueError:  # a signal without a name (real-time)
        return f"killed by signal {-exitcode}"


class LocalBackend(Backend):
    """Processes on this machine, in a pebble ``ProcessPool``. One worker runs in this process,
    with no pool at all.

    Workers are forked from a ``forkserver``: a fresh interpreter that the first worker of this
    process starts, which imports :data:`PRELOAD` once and then forks a worker per request. So
    no OpenGL or MuJoCo state of the caller reaches a worker (plain ``fork`` would copy it: a
    child forked from a process that has rendered hangs when it renders), and the imports a run
    needs (about 1 s of CPU) are paid once per process rather than in every ``spawn``-ed worker
    of every sweep. Where there is no forkserver (Windows), workers are spawned.

    The pool runs one task at a time in each worker. A worker that dies costs only its own
    task (pebble's ProcessExpired, reported as :class:`WorkerDied`: how it ended): the pool
    starts a new worker in its place, and the other tasks go on. (Except exit status 0:
    pebble takes a worker that exits with 0 for one that retired, so a task whose worker calls
    ``os._exit(0)`` never finishes.) A task that raises comes back
    as its exception, the worker's traceback as its ``__cause__``. Workers ignore SIGINT between
    tasks (pebble's workers do; a Ctrl-C in the terminal reaches the whole process group): a
    run in progress catches it itself and ends as interrupted, and the parent decides what
    happens next. Workers end with the process that started them, however it ends: each
    watches a pipe that only that process writes to, and exits at its EOF (the forkserver and
    multiprocessing's resource tracker then exit too, as their last clients are gone). When the
    caller stops reading (an interrupted sweep), the pool is stopped rather than drained: the
    workers still running get SIGTERM (a run ends as interrupted), and SIGKILL if still there
    after pebble's grace of a few seconds.
    """

    def __init__(self, workers: int = 1):
        if int(workers) != workers or workers < 1:
            raise BackendError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = int(workers)

    def map(self, fn, tasks):
        if self.workers == 1:
            for i, task in enumerate(tasks):
                yield i, fn(task)
            return
        if not tasks:
            return
        import pebble  # here: one worker needs no pool

        context = _context()
        lifeline, held = context.Pipe(duplex=False)  # held never leaves this process
        pool = pebble.ProcessPool(min(self.workers, len(tasks)), initializer=_start_worker,
                                  initargs=(lifeline,), context=context)
        try:
            futures = {pool.schedule(fn, (task,)): i for i, task in enumerate(tasks)}
            for future in concurrent.futures.as_completed(futures):
                outcome = _outcome(future)
                if isinstance(outcome, pebble.ProcessExpired):
                    outcome = WorkerDied(outcome.exitcode)
                yield futures[future], outcome
        finally:
            pool.stop()
            pool.join()
            held.close()
            lifeline.close()


def _start_worker(lifeline) -> None:
    """A worker's initializer: a thread that ends the worker when the process that started the
    pool has ended (the only holder of the lifeline's write end: its EOF)."""
    threading.Thread(target=_exit_with_caller, args=(lifeline,), daemon=True).start()


def _exit_with_caller(lifeline) -> None:
    """Block until the lifeline's EOF, then end this process."""
    lifeline.poll(None)  # readable only at EOF: nothing is ever written
    os._exit(1)


def _context():
    """The forkserver context preloading :data:`PRELOAD`, or spawn where there is none."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(PRELOAD))  # takes effect when the server starts
    return context


def _outcome(future):
    """The result of a finished future, or the exception that ended it."""
    try:
        return future.result()
    except Exception as exc:  # the worker failed, not the run (run_point never raises)
        return exc
    except BaseException as exc:  # SystemExit or KeyboardInterrupt raised in the worker: the
        # caller must not exit on the task's behalf
        return RuntimeError(f"the task raised {type(exc).__name__}({', '.join(map(repr, exc.args))}) "
                            "in its worker")


#: Seconds to wait for a Dask scheduler given by address.
CONNECT_TIMEOUT = 10


class DaskBackend(Backend):
    """A Dask distributed cluster: an existing scheduler at ``address``, or a LocalCluster.

    Args:
        address: ``tcp://host:8786`` of a running scheduler, or None to start a LocalCluster of
            ``workers`` single-threaded worker processes on this machine.
        workers: worker processes of the LocalCluster (ignored with an address).
    """

    def __init__(self, address: str | None = None, workers: int = 1):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - depends on the install
            raise BackendError(
                "the dask backend needs dask.distributed: pip install 'deformbench[dask]'"
            ) from None
        self._cluster = None
        if address is None:
            self._cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                         dashboard_address=":0")  # a free port: never clash
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(address, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                raise BackendError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self.workers = len(self._client.scheduler_info()["workers"]) or workers

    def map(self, fn, tasks):
        from dask.distributed import as_completed as dask_completed

        futures = self._client.map(fn, list(tasks), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in dask_completed(futures):
                yield index[fut.key], _outcome(fut)
        finally:
            self._client.cancel(futures)

    def close(self):
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def check(name: str, address: str | None = None) -> None:
    """BackendError unless ``name`` is a backend and ``address`` fits it (only dask takes one,
    of the form PROTOCOL://HOST:PORT). Whether the address answers is found when connecting."""
    if name not in BACKENDS:
        raise BackendError(f"unknown backend {name!r}; allowed: {', '.join(BACKENDS)}")
    if name == "local" and address is not None:
        raise BackendError("--address is for the dask backend: add --backend dask")
    if address is not None and not _is_address(address):
        raise BackendError(f"{address!r} is not a Dask scheduler address: give tcp://HOST:PORT "
                           f"(protocols: {', '.join(SCHEMES)})")


def _is_address(address: str) -> bool:
    """Whether ``address`` reads PROTOCOL://HOST:PORT and nothing else."""
    try:
        parts = urllib.parse.urlsplit(address)
        port = parts.port
    except ValueError:  # a port out of range or not a number, a bad IPv6 literal
        return False
    return (parts.scheme in SCHEMES and bool(parts.hostname) and port is not None and not parts.username
            and not any(c.isspace() for c in address) and not (parts.path or parts.query or parts.fragment))


def make_backend(name: str, workers: int = 1, address: str | None = None) -> Backend:
    """``local`` (processes on this machine) or ``dask`` (a cluster at address, else local)."""
    check(name, address)
    return LocalBackend(workers) if name == "local" else DaskBackend(address, workers)
