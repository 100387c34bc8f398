"""A local process pool whose workers die with the parent and whose deaths cost one trial.

Each worker is a process running :func:`_worker_main`: it owns a
:class:`runtime.sweep.context.TrialContext` (so compiled rules and parsed IR are shared
by the batches it runs, with no module-level cache) and answers the batches sent over
its own pipe in order. Two batches are in flight per worker, so a worker never waits
while the parent writes a results part; a reader thread in the worker takes each task
off the pipe as it comes, so neither side can block the other on a full pipe.

* **No orphans.** On Linux a worker asks the kernel for SIGKILL when its parent dies
  (``prctl(PR_SET_PDEATHSIG)``); elsewhere a watch thread exits when the parent is gone.
  Killing ``relbeh experiment`` with SIGKILL or SIGTERM therefore takes its workers too.
* **A dying worker is one error row, not a broken sweep.** When a worker process ends
  in the middle of a batch (a segfault or abort in C code, the OOM killer, ``os._exit``),
  the batch is split into single trials and run again on a fresh worker; the trial that
  kills its worker alone becomes an error row naming the signal or exit code, with its
  seed, and every other trial keeps its ordinary result.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import queue
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any

from runtime.sweep.seeding import seed_for
from runtime.sweep.worker import RowDict, run_batch

_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """Make this process end when ``parent`` does."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:  # the parent died before prctl took effect
                    os._exit(1)
                return
        except (OSError, AttributeError):
            pass

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="relbeh-parent-watch", daemon=True).start()


def _worker_main(conn: Connection, parent: int) -> None:
    """A worker's loop: run each batch received, send its rows; ``None`` ends it."""
    _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    from runtime.sweep.context import TrialContext

    context = TrialContext()
    inbox: queue.SimpleQueue[Any] = queue.SimpleQueue()

    def read() -> None:
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                task = None
            inbox.put(task)
            if task is None:
                return

    threading.Thread(target=read, name="relbeh-worker-inbox", daemon=True).start()
    while True:
        task = inbox.get()
        if task is None:
            return
        kind, root, points, items, modules = task  # a runtime.sweep.executors.Task
        conn.send(run_batch(kind, root, points, items, modules, context=context))


def _death_text(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"WorkerDied: the worker process was killed by {name} while running this trial"
    return f"WorkerDied: the worker process exited (code {code}) while running this trial"


def _death_rows(task: tuple[Any, ...], code: int | None) -> list[RowDict]:
    _kind, root, _points, items, _mods = task
    return [
        {
            "point": p,
            "replicate": r,
            "seed": seed_for(root, p, r),
            "status": "error",
            "error": _death_text(code),
            "wall_s": 0.0,
            "cpu_s": 0.0,
        }
        for p, r in items
    ]


class _Worker:
    def __init__(self, ctx: Any) -> None:
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(
            target=_worker_main, args=(child, os.getpid()), daemon=True, name="relbeh-worker"
        )
        self.proc.start()
        child.close()
        #: tasks sent and not answered, oldest (the running one) first, each with
        #: whether it is one trial split off a batch whose worker died
        self.tasks: deque[tuple[tuple[Any, ...], bool]] = deque()

    def stop(self, timeout: float = 5.0) -> None:
        if self.tasks:  # interrupted mid-batch: its rows are not wanted
            self.proc.kill()
        with contextlib.suppress(OSError, ValueError):
            self.conn.send(None)
        self.proc.join(timeout)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(timeout)
        self.conn.close()


class PoolExecutor:
    """A local process pool (default: every core), one batch in flight per worker."""

    name = "pool"
    min_batch = 8
    batch_fraction = 0.25

    def __init__(self, workers: int | None = None) -> None:
        from runtime.sweep.executors import cpu_count

        self.workers = max(1, workers or cpu_count())
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        self._ctx = multiprocessing.get_context(method)
        self._pool: list[_Worker] = []
        #: worker processes that died mid-batch during this executor's life
        self.deaths = 0

    def _start(self) -> None:
        while len(self._pool) < self.workers:
            self._pool.append(_Worker(self._ctx))

    #: batches sent to one worker before its first answer
    DEPTH = 2

    def run(self, tasks: Sequence[tuple[Any, ...]]) -> Iterator[list[RowDict]]:
        todo: deque[tuple[tuple[Any, ...], bool]] = deque((t, False) for t in tasks)
        if not todo:
            return
        self._start()
        while True:
            for w in self._pool:
                while todo and len(w.tasks) < (1 if todo[0][1] else self.DEPTH):
                    entry = todo.popleft()
                    w.tasks.append(entry)
                    try:
                        w.conn.send(entry[0])
                    except OSError:  # the worker died: its sentinel says so below
                        break
            busy = [w for w in self._pool if w.tasks]
            if not busy:
                return
            ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy])
            for w in busy:
                if w.conn in ready:
                    try:
                        rows = w.conn.recv()
                    except (EOFError, OSError):
                        rows = None  # died while sending: handled as a death below
                    if rows is not None:
                        w.tasks.popleft()
                        yield rows
                        continue
                if w.tasks and (w.proc.sentinel in ready or w.conn in ready):
                    yield from self._bury(w, todo)

    def _bury(
        self, w: _Worker, todo: deque[tuple[tuple[Any, ...], bool]]
    ) -> Iterator[list[RowDict]]:
        """A worker died: replace it; the batch it was running is split into single
        trials (first in line), a single trial becomes its error row, and the batches
        it had not started go back as they were."""
        w.proc.join(5.0)
        if w.proc.is_alive():  # the pipe broke but the process lives on
            w.proc.kill()
            w.proc.join(5.0)
        code = w.proc.exitcode
        self.deaths += 1
        w.conn.close()
        self._pool[self._pool.index(w)] = _Worker(self._ctx)
        (task, single), *unstarted = w.tasks
        todo.extendleft(reversed(unstarted))
        kind, root, points, items, mods = task
        if single or len(items) == 1:
            yield _death_rows(task, code)
        else:  # find the trial that kills: each one alone, first in line
            todo.extendleft(
                ((kind, root, {it[0]: points[it[0]]}, [it], mods), True) for it in reversed(items)
            )

    def close(self) -> None:
        for w in self._pool:
            w.stop()
        self._pool = []
