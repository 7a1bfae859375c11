"""Crash-isolated worker processes: ``map(fn, items)`` in order, surviving dead workers.

`WorkerPool` runs each item in one of ``jobs`` spawned worker processes and yields the
results in input order. A worker that dies while running an item (SIGKILL, a segfault in
native code, ``os._exit``) or runs past the wall-time limit yields a `WorkerDied` or an
`EpisodeTimeout` for that item instead of a result, is replaced, and the others go on; an
exception that ``fn`` raises in the worker is yielded as that exception. Workers talk to
the parent through one pipe each (no shared queues, so no semaphores to leak), ignore
SIGINT (Ctrl-C reaches the whole process group; the parent alone stops them), die with the
parent (Linux ``PR_SET_PDEATHSIG``), and exit quietly when the parent's pipe closes.

With an ``affinity`` (item -> key), an idle worker takes the next item whose key is its
last item's, else one whose key no busy worker holds, among the next `AFFINITY_WINDOW`
pending items: episodes of one object go to the worker that has its compiled scene and
render context (`symgrasp.sim.scene_cache`), instead of two workers compiling the same
scene for two trials side by side. Results still come in input order.
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing
import os
import pickle
import signal
import time
from collections import deque
from collections.abc import Callable, Hashable, Iterable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from symgrasp.tasks.plugin_process import die_with_parent, exit_text

_POLL_S = 0.5  # longest wait between checks of the wall-time limits [s]
_STOP_S = 2.0  # a stopping worker gets this long before SIGKILL [s]
AFFINITY_WINDOW = 64  # pending items an idle worker looks through for its key


class WorkerDied(Exception):
    """The worker process running an item died (its exit status says how).

    Attributes:
        seconds: wall time from the item's start to the death [s] (0 if not started).
    """

    def __init__(self, message: str, seconds: float = 0.0):
        super().__init__(message)
        self.seconds = seconds


class EpisodeTimeout(WorkerDied):
    """An item ran longer than the pool's wall-time limit; its worker was killed."""


def _worker_main(conn: Connection, pickled_fn: bytes, parent: int) -> None:
    """A worker's loop: receive (number, item); send ("start", number) then
    ("done", number, result or exception)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
    if os.getppid() != parent:  # the parent died before the request above
        return
    fn = pickle.loads(pickled_fn)  # imports fn's module: seconds, hence after the request
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        number, item = message
        try:
            conn.send(("start", number))  # the wall-time limit counts from here
            try:
                reply = ("done", number, fn(item))
            except Exception as err:
                reply = ("done", number, err)
            try:
                conn.send(reply)
            except (BrokenPipeError, EOFError, OSError):
                raise
            except Exception as err:  # an unpicklable result or exception
                conn.send(("done", number, RuntimeError(f"{type(err).__name__}: {err}")))
        except (BrokenPipeError, EOFError, OSError):  # the parent has gone
            return


@dataclass
class _Worker:
    process: Any
    conn: Connection
    task: tuple[int, float | None] | None = None  # (item number, start time) while busy;
    # the start time is None until the worker says it has started the item
    key: Hashable = None  # the affinity key of its last item


class WorkerPool:
    """``jobs`` spawned worker processes running ``fn``; a context manager.

    Args:
        fn: a picklable (module-level) function of one item.
        jobs: number of worker processes (>= 1).
        timeout: wall-time limit per item [s], or None for none.
        affinity: item -> a key; items of one key go to one worker where they can
            (see the module), or None for plain input order.
    """

    def __init__(
        self,
        fn: Callable[[Any], Any],
        jobs: int,
        timeout: float | None = None,
        affinity: Callable[[Any], Hashable] | None = None,
    ):
        if jobs < 1:
            raise ValueError(f"jobs must be at least 1, got {jobs}")
        self.fn = fn
        self.jobs = jobs
        self.timeout = timeout
        self.affinity = affinity
        self._ctx = multiprocessing.get_context("spawn")
        self._workers: list[_Worker] = []
        self._pickled_fn = pickle.dumps(fn)

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _start(self) -> _Worker:
        ours, theirs = self._ctx.Pipe(duplex=True)
        process = self._ctx.Process(
            target=_worker_main, args=(theirs, self._pickled_fn, os.getpid()), daemon=True
        )
        process.start()
        theirs.close()
        worker = _Worker(process, ours)
        self._workers.append(worker)
        return worker

    def _retire(self, worker: _Worker, kill: bool) -> None:
        if kill and worker.process.is_alive():
            worker.process.kill()
        worker.process.join(_STOP_S)
        worker.conn.close()
        self._workers.remove(worker)

    def imap(self, items: Iterable[Any]) -> Iterator[Any]:
        """Results of ``fn`` on each item in order; a lost item yields its exception.

        Called again on the same pool, the workers of the earlier call (warm: imports, GL
        context) take the new items."""
        key = self.affinity or (lambda item: None)
        pending = deque((number, item, key(item)) for number, item in enumerate(items))
        total = len(pending)
        done: dict[int, Any] = {}
        next_out = 0

        def take(worker: _Worker) -> tuple[int, Any]:
            """The next item for `worker` (its key's first, see the module)."""
            if self.affinity is not None and len(pending) > 1:
                window = list(itertools.islice(pending, AFFINITY_WINDOW))
                busy = {w.key for w in self._workers if w.task is not None and w is not worker}
                mine = [i for i, (_, _, k) in enumerate(window) if k == worker.key]
                free = [i for i, (_, _, k) in enumerate(window) if k not in busy]
                chosen = (mine or free or [0])[0]
                pending.rotate(-chosen)
                number, item, worker.key = pending.popleft()
                pending.rotate(chosen)
                return number, item
            number, item, worker.key = pending.popleft()
            return number, item

        def assign(worker: _Worker) -> None:
            if not pending:
                worker.task = None
                return
            number, item = take(worker)
            try:
                worker.conn.send((number, item))
            except OSError:  # it died after its last reply: a fresh worker takes the item
                self._retire(worker, kill=True)
                key, worker = worker.key, self._start()
                worker.key = key
                worker.conn.send((number, item))
            worker.task = (number, None)

        for idle in [w for w in self._workers if w.task is None]:  # from an earlier imap
            assign(idle)
        while len(self._workers) < min(self.jobs, total):
            assign(self._start())
        while next_out < total:
            busy = [w for w in self._workers if w.task is not None]
            waits: list[Any] = [w.conn for w in busy] + [w.process.sentinel for w in busy]
            ready = set(wait(waits, timeout=_POLL_S)) if waits else set()
            now = time.monotonic()
            for worker in busy:
                number, started = worker.task  # type: ignore[misc]
                result: Any = _MISSING
                replace = False
                if worker.conn in ready or worker.process.sentinel in ready:
                    try:
                        message = worker.conn.recv()
                        if message[0] == "start":
                            worker.task = (number, time.monotonic())
                            continue
                        _, got, result = message
                        assert got == number
                    except (EOFError, OSError):
                        worker.process.join(_STOP_S)
                        code = exit_text(worker.process.exitcode)
                        seconds = 0.0 if started is None else now - started
                        result = WorkerDied(f"the worker process died ({code})", seconds)
                        replace = True
                elif (
                    self.timeout is not None
                    and started is not None
                    and now - started > self.timeout
                ):
                    limit = f"over the {self.timeout:g} s wall-time limit"
                    result = EpisodeTimeout(limit, now - started)
                    replace = True
                if result is _MISSING:
                    continue
                done[number] = result
                if replace:
                    self._retire(worker, kill=True)
                    if pending:
                        assign(self._start())
                else:
                    assign(worker)
            while next_out in done:
                yield done.pop(next_out)
                next_out += 1

    def close(self) -> None:
        """Stops every worker: idle ones by message, the others by SIGTERM, then SIGKILL."""
        for worker in self._workers:
            with contextlib.suppress(OSError, ValueError):
                if worker.task is None:
                    worker.conn.send(None)
                else:
                    worker.process.terminate()
        deadline = time.monotonic() + _STOP_S
        for worker in list(self._workers):
            worker.process.join(max(0.0, deadline - time.monotonic()))
            self._retire(worker, kill=True)


_MISSING = object()
