"""Executors: where batches of trials run. Serial, a local process pool, or Dask.

The pool lives in :mod:`runtime.sweep.pool`. Every executor takes the same tasks (:func:`runtime.sweep.worker.run_batch` arguments)
and yields each batch's rows as it completes; the runner does the rest, so results
are the same whichever executor runs them (each trial depends only on its params and
seed). Dask is an optional extra (``pip install 'relbeh[dask]'``), imported only when
asked for.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from typing import Any, Protocol

from runtime.sweep.context import TrialContext
from runtime.sweep.kinds import TrialKind
from runtime.sweep.pool import PoolExecutor
from runtime.sweep.seeding import Root
from runtime.sweep.worker import Item, RowDict, run_batch

Task = tuple[TrialKind, Root, dict[int, dict[str, Any]], list[Item], dict[str, tuple[str, str]]]


class ExecutorError(Exception):
    """The executor could not start (missing extra, unreachable scheduler)."""


class Executor(Protocol):
    name: str
    workers: int
    # how trials are cut into tasks (see runner.batches): the smallest batch worth
    # one task's overhead, and the share of a worker's remaining work one task takes
    min_batch: int
    batch_fraction: float

    def run(self, tasks: Sequence[Task]) -> Iterator[list[RowDict]]:
        """Yield the rows of every task, in completion order."""
        ...

    def close(self) -> None: ...


def cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


class SerialExecutor:
    """Runs every batch in this process, in order (debugging, profiling, tiny runs)."""

    name = "serial"
    workers = 1
    min_batch = 8
    batch_fraction = 0.25

    def __init__(self) -> None:
        self._context = TrialContext()

    def run(self, tasks: Sequence[Task]) -> Iterator[list[RowDict]]:
        for task in tasks:
            yield run_batch(*task, context=self._context)

    def close(self) -> None:
        pass


# Settings for a LocalCluster we start ourselves. Our tasks are batches of
# millisecond trials on as few cores as there are workers, so every background
# timer in a worker's event loop takes the GIL from the trial thread and CPU from
# the other worker: the sampling profiler (every 10 ms), the event-loop tick
# monitor (20 ms) and the system and memory monitors (0.5 s, 0.1 s). None of them
# matters to a batch job without a dashboard. A remote scheduler (tcp://) keeps its
# own configuration: its operator chose it.
_LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "5s",
}


class DaskExecutor:
    """Dask distributed: ``address="local"`` starts a LocalCluster with one
    single-threaded worker process per core; ``tcp://HOST:PORT`` uses a running
    scheduler (its workers must have relbeh importable)."""

    name = "dask"
    # A Dask task costs about 5 ms of CPU (client, scheduler and worker together,
    # measured with no-op tasks on a LocalCluster) against well under 1 ms for the
    # pool: fewer, larger tasks; the scheduler hands each to the first free worker,
    # which keeps the tail short anyway.
    min_batch = 32
    batch_fraction = 0.5

    def __init__(self, address: str, workers: int | None = None) -> None:
        try:
            import dask
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise ExecutorError(
                "the Dask executor needs the optional extra: pip install 'relbeh[dask]' "
                "(dask[distributed])"
            ) from None
        self._cluster = None
        try:
            if address == "local":
                n = max(1, workers or cpu_count())
                # the nannies hand this configuration to the worker processes they start
                with dask.config.set(_LOCAL_CLUSTER_CONFIG):
                    self._cluster = LocalCluster(
                        n_workers=n,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        silence_logs=40,
                    )
                self._client = Client(self._cluster)
            else:
                self._client = Client(address, timeout="10s")
        except (OSError, ValueError, TypeError) as exc:
            # OSError/TimeoutError: nobody answers; ValueError/TypeError: not an address
            # Dask can parse (``tcp://[::1``, a bad port)
            if self._cluster is not None:
                self._cluster.close()
            raise ExecutorError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self.workers = max(1, len(self._client.scheduler_info().get("workers", {})))

    def run(self, tasks: Sequence[Task]) -> Iterator[list[RowDict]]:
        from dask.distributed import as_completed

        if not tasks:
            return
        futures = self._client.map(run_batch, *map(list, zip(*tasks, strict=True)), pure=False)
        # with_results: the client gathers finished batches in the background instead
        # of one blocking round trip per batch in this thread
        for fut, rows in as_completed(futures, with_results=True):
            fut.release()
            yield rows

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(kind: str, workers: int | None = None, dask: str | None = None) -> Executor:
    """``kind`` is ``serial``, ``pool`` or ``dask`` (then ``dask`` is the address)."""
    if dask is not None or kind == "dask":
        return DaskExecutor(dask or "local", workers)
    if kind == "serial":
        return SerialExecutor()
    if kind == "pool":
        return PoolExecutor(workers)
    raise ExecutorError(f"unknown executor {kind!r} (serial, pool, dask)")
