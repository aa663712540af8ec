"""Where the runs of a sweep execute: local processes (default) or a Dask cluster.

A backend maps a picklable function over tasks and yields ``(index, result)`` pairs as runs
finish, in any order. The function must not raise for a failed run: it returns a result that
says so (see :func:`deformbench.sweep.engine.run_point`), so one failure never ends a sweep.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

__all__ = ["Backend", "DaskBackend", "LocalBackend", "make_backend"]


class Backend:
    """Runs ``fn(task)`` for every task; :meth:`map` yields (index, result) as they finish."""

    workers: int

    def map(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
        raise NotImplementedError

    def close(self) -> None:
        """Release the workers."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class LocalBackend(Backend):
    """Processes on this machine. One worker runs in this process, with no pool at all.

    Workers are started with the ``spawn`` method: a fresh interpreter each, so no OpenGL or
    MuJoCo state is inherited from the parent.
    """

    def __init__(self, workers: int = 1):
        if int(workers) != workers or workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self.workers = int(workers)
        self._pool = None

    def map(self, fn, tasks):
        if self.workers == 1:
            for i, task in enumerate(tasks):
                yield i, fn(task)
            return
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"))
        futures = {self._pool.submit(fn, task): i for i, task in enumerate(tasks)}
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        finally:
            for fut in futures:
                fut.cancel()

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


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
            raise ValueError(
                "the dask backend needs dask.distributed: pip install 'deformbench[dask]'"
            ) from None
        self._cluster = None
        if address is None:
            self._cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                         dashboard_address=None)
            self._client = Client(self._cluster)
        else:
            self._client = Client(address)
        self.workers = len(self._client.scheduler_info()["workers"]) or workers

    def map(self, fn, tasks):
        from dask.distributed import as_completed as dask_completed

        futures = self._client.map(fn, list(tasks), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in dask_completed(futures):
                yield index[fut.key], fut.result()
        finally:
            self._client.cancel(futures)

    def close(self):
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_backend(name: str, workers: int = 1, address: str | None = None) -> Backend:
    """``local`` (processes on this machine) or ``dask`` (a cluster at address, else local)."""
    if name == "local":
        if address is not None:
            raise ValueError("--address is for the dask backend: add --backend dask")
        return LocalBackend(workers)
    if name == "dask":
        return DaskBackend(address, workers)
    raise ValueError(f"unknown backend {name!r}; allowed: local, dask")
