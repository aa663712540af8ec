"""Where the runs of a sweep execute: local processes (default) or a Dask cluster.

A backend maps a picklable function over tasks and yields ``(index, result)`` pairs as runs
finish, in any order. The function must not raise for a failed run: it returns a result that
says so (see :func:`deformbench.sweep.engine.run_point`), so one failure never ends a sweep.
When the worker itself fails (a process killed, a cluster worker lost), the pair carries the
exception instead of a result, and the caller records it.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from deformbench.errors import BackendError

__all__ = ["Backend", "BackendError", "DaskBackend", "LocalBackend", "check", "default_workers", "make_backend"]

BACKENDS = ("local", "dask")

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


class LocalBackend(Backend):
    """Processes on this machine. One worker runs in this process, with no pool at all.

    Workers are forked from a ``forkserver``: a fresh interpreter that the first pool of this
    process starts, which imports :data:`PRELOAD` once and then forks a worker per request. So
    no OpenGL or MuJoCo state of the caller reaches a worker (plain ``fork`` would copy it: a
    child forked from a process that has rendered hangs when it renders), and the imports a run
    needs (about 1 s of CPU) are paid once per process rather than in every ``spawn``-ed worker
    of every sweep. Where there is no forkserver (Windows), workers are spawned.

    Workers ignore SIGINT between tasks (a Ctrl-C in the terminal reaches the whole process
    group): a run in progress catches it itself and ends as interrupted, and the parent decides
    what happens next.

    When the caller stops reading before every task finished (an interrupted sweep), or a
    worker died (the pool is broken), the results still in flight are not wanted: the
    remaining workers are killed rather than waited for. (Waiting could deadlock: a worker
    inside a run catches the pool's SIGTERM, ends its run, then blocks sending a result that
    no one reads.)
    """

    def __init__(self, workers: int = 1):
        if int(workers) != workers or workers < 1:
            raise BackendError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = int(workers)
        self._pool = None
        self._processes: set = set()

    def map(self, fn, tasks):
        if self.workers == 1:
            for i, task in enumerate(tasks):
                yield i, fn(task)
            return
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=_context(), initializer=_ignore_sigint)
        before = set(multiprocessing.active_children())
        futures = {self._pool.submit(fn, task): i for i, task in enumerate(tasks)}
        self._processes |= set(multiprocessing.active_children()) - before  # spawned by the submits
        broken = False
        try:
            for fut in as_completed(futures):
                result = _outcome(fut)
                broken = broken or isinstance(result, BrokenProcessPool)
                yield futures[fut], result
        finally:
            for fut in futures:
                fut.cancel()
            if broken or not all(fut.done() for fut in futures):
                self._abandon()

    def _abandon(self) -> None:
        """Kill this pool's workers and drop the pool (a later map starts a new one)."""
        for process in self._processes:
            process.kill()
        self._processes = set()
        self.close()

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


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


def _ignore_sigint() -> None:
    """Pool worker initializer: SIGINT between tasks is the parent's business."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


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
            except (OSError, TimeoutError) as exc:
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
    """BackendError unless ``name`` is a backend and ``address`` fits it (only dask takes one)."""
    if name not in BACKENDS:
        raise BackendError(f"unknown backend {name!r}; allowed: {', '.join(BACKENDS)}")
    if name == "local" and address is not None:
        raise BackendError("--address is for the dask backend: add --backend dask")


def make_backend(name: str, workers: int = 1, address: str | None = None) -> Backend:
    """``local`` (processes on this machine) or ``dask`` (a cluster at address, else local)."""
    check(name, address)
    return LocalBackend(workers) if name == "local" else DaskBackend(address, workers)
