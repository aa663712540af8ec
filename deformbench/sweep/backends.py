"""Where the runs of a sweep execute: local processes (default) or a Dask cluster.

A backend maps a picklable function over tasks and yields ``(index, result)`` pairs as runs
finish, in any order. The function must not raise for a failed run: it returns a result that
says so (see :func:`deformbench.sweep.engine.run_point`), so one failure never ends a sweep.
When the worker itself fails (a process killed, a cluster worker lost), the pair carries the
exception instead of a result, and the caller records it.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.connection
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

#: What every run imports (the experiment models, the runner, MuJoCo and dm_control, the figure,
#: the BLAS routines of the loop):
#: the forkserver imports it once, and each worker is forked with it. Video (mediapy) is left out:
#: not every run renders.
PRELOAD = ("deformbench.sweep.engine", "deformbench.physics", "matplotlib.figure",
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
    """Processes on this machine. One worker runs in this process, with no pool at all.

    Workers are forked from a ``forkserver``: a fresh interpreter that the first worker of this
    process starts, which imports :data:`PRELOAD` once and then forks a worker per request. So
    no OpenGL or MuJoCo state of the caller reaches a worker (plain ``fork`` would copy it: a
    child forked from a process that has rendered hangs when it renders), and the imports a run
    needs (about 1 s of CPU) are paid once per process rather than in every ``spawn``-ed worker
    of every sweep. Where there is no forkserver (Windows), workers are spawned.

    Each worker runs one task at a time over its own pipe, so a worker that dies costs only its
    own task (reported as :class:`WorkerDied`): a new worker takes its place, and the other
    tasks go on. Workers ignore SIGINT between tasks (a Ctrl-C in the terminal reaches the
    whole process group): a run in progress catches it itself and ends as interrupted, and the
    parent decides what happens next. Workers end with the process that started them, however
    it ends: each watches a pipe that only that process writes to, and exits at its EOF (the
    forkserver and multiprocessing's resource tracker then exit too, as their last clients are
    gone). When the caller stops reading (an interrupted sweep), the workers still running are
    killed rather than waited for: their results are not wanted.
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
        todo = list(enumerate(tasks))[::-1]
        busy = {}  # worker -> the index of its task

        def give(worker: _Worker) -> None:
            busy[worker], task = todo.pop()
            worker.send(task)

        with contextlib.closing(_Pool(fn)) as pool:
            for _ in range(min(self.workers, len(todo))):
                give(pool.start())
            while busy:
                for worker in _ready(busy):
                    index, result = busy.pop(worker), worker.receive()
                    if todo:
                        give(pool.start() if isinstance(result, WorkerDied) else worker)
                    yield index, result


class _Pool:
    """The worker processes of one :meth:`LocalBackend.map`; closing it kills those still there."""

    def __init__(self, fn: Callable):
        self.fn, self.context, self.workers = fn, _context(), []
        self.lifeline, self._held = self.context.Pipe(duplex=False)  # _held never leaves this process

    def start(self) -> _Worker:
        self.workers.append(_Worker(self.context, self.fn, self.lifeline))
        return self.workers[-1]

    def close(self) -> None:
        for worker in self.workers:
            worker.process.kill()
            worker.process.join()
        self._held.close()
        self.lifeline.close()


def _ready(busy) -> list[_Worker]:
    """The busy workers that sent a result or ended (blocks until there is one)."""
    ready = set(multiprocessing.connection.wait([w.conn for w in busy] + [w.process.sentinel for w in busy]))
    return [w for w in busy if w.conn in ready or w.process.sentinel in ready]


class _Worker:
    """A local worker process and the pipe it receives tasks from and sends results back on."""

    def __init__(self, context, fn: Callable, lifeline):
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_serve, args=(fn, child, lifeline), name="deformbench-worker")
        self.process.start()
        child.close()

    def send(self, task) -> None:
        with contextlib.suppress(OSError):  # it died idle: its sentinel says so, and receive() reports it
            self.conn.send(task)

    def receive(self) -> object:
        """The result of the task sent last, or WorkerDied when the process ended before sending it."""
        with contextlib.suppress(EOFError, OSError):
            if self.conn.poll():
                return self.conn.recv()
        self.process.join()
        return WorkerDied(self.process.exitcode)


def _serve(fn: Callable, conn, lifeline) -> None:
    """A worker's loop: ``fn(task)`` for every task received, until the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # SIGINT between tasks is the parent's business
    threading.Thread(target=_exit_with_caller, args=(lifeline,), daemon=True).start()
    with contextlib.suppress(EOFError):
        while True:
            task = conn.recv()
            try:
                result = fn(task)
            except Exception as exc:  # the worker failed, not the run (run_point never raises)
                result = exc
            conn.send(result)


def _exit_with_caller(lifeline) -> None:
    """A worker's thread: end the worker when the process that started it has ended (the only
    holder of the lifeline's write end: its EOF)."""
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
