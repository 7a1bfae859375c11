"""The Ray backend of `symgrasp.running.batch.run_batch`: episodes as Ray tasks.

Optional extra ``symgrasp[ray]`` (``make`` installs it). Without an ``address`` a local
Ray runtime starts with ``jobs`` CPUs and stops at the end; with one (``auto``, or
``HEAD:6379`` of a cluster started with ``ray start --head`` and joined by ``ray start
--address HEAD:6379`` on each worker, symgrasp installed on every node) the tasks go to
that cluster. A runtime that is already up (``ray.init`` called by the caller) is used as
it is and left running.

Semantics are the local pool's (`symgrasp.running.workers.WorkerPool`): at most one task
per CPU of the runtime is in flight, results come back in batch order and go through the
same writer (so resume, the lock and the results file are the same), and an episode is
isolated in its task: one that raises yields that exception, one whose worker process dies
(segfault, SIGKILL, out of memory) a `WorkerDied`, and one that runs longer than
``timeout`` after it started is cancelled (its worker killed) and an `EpisodeTimeout`.
A task's start is reported by the task itself to a small actor (`_StartBoard`), so the
limit counts from the episode's start, as in the pool, not from the queueing or the
worker's start-up.
"""

from __future__ import annotations

import logging
import signal
import socket
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from symgrasp.running.workers import EpisodeTimeout, WorkerDied
from symgrasp.tasks.errors import EvaluationError

INSTALL_HINT = "pip install 'symgrasp[ray]'"
_POLL_S = 0.5  # longest wait between checks of the wall-time limits [s]
_REACH_S = 5.0  # how long a cluster address may take to accept a connection [s]


def import_ray() -> Any:
    """The ``ray`` module, or a one-line `EvaluationError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise EvaluationError(f"--backend ray needs Ray: {INSTALL_HINT}") from None
    return ray


class _StartBoard:
    """Ray actor: when each task started, on the actor's clock (one clock for every node)."""

    def __init__(self) -> None:
        self._started: dict[int, float] = {}

    def started(self, number: int) -> None:
        self._started[number] = time.monotonic()

    def running_for(self, numbers: list[int]) -> dict[int, float]:
        """Seconds since each of ``numbers`` started (those that have)."""
        now = time.monotonic()
        return {n: now - self._started[n] for n in numbers if n in self._started}


def _task(fn: Callable[[Any], Any], number: int, item: Any, board: Any) -> Any:
    """The body of one Ray task: report the start, then run ``fn(item)``."""
    board.started.remote(number)
    return fn(item)


def _connect(ray: Any, jobs: int, address: str | None) -> bool:
    """Joins ``address`` or starts a local runtime; True when this call started one."""
    if ray.is_initialized():
        return False
    if address:
        _check_reachable(address)
    options: dict[str, Any] = {"address": address} if address else {"num_cpus": jobs}
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        ray.init(
            **options,
            include_dashboard=False,
            log_to_driver=False,
            logging_level=logging.WARNING,
        )
    except (ConnectionError, ValueError, RuntimeError) as err:
        where = f"the Ray cluster at {address}" if address else "a local Ray runtime"
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise EvaluationError(f"cannot start or join {where}: {first}") from None
    finally:  # Ray installs its own (a stack dump on SIGTERM): the command's stand
        for sig, handler in handlers.items():
            if handler is not None:
                signal.signal(sig, handler)
    return True


def _check_reachable(address: str) -> None:
    """A one-line `EvaluationError` when ``HOST:PORT`` (or ``ray://HOST:PORT``) accepts no
    connection within `_REACH_S` (``ray.init`` would retry it for ever); ``auto`` and
    other forms are left to Ray."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit() or not host:
        return
    try:
        socket.create_connection((host, int(port)), timeout=_REACH_S).close()
    except OSError as err:
        why = err.strerror or type(err).__name__
        raise EvaluationError(f"cannot reach the Ray cluster at {address}: {why}") from None


def ray_map(
    fn: Callable[[Any], dict[str, Any]],
    specs: Sequence[Any],
    jobs: int,
    timeout: float | None,
    address: str | None,
) -> Iterator[dict[str, Any] | BaseException]:
    """``map(fn, specs)`` as Ray tasks, in order; a lost task yields its exception.

    Args:
        fn: a picklable (module-level) function of one item.
        specs: the items.
        jobs: CPUs of the local runtime started when none is up and ``address`` is None.
        timeout: wall-time limit of one task from its start [s], or None.
        address: the cluster to join (``ray.init(address=...)``), or None.
    """
    ray = import_ray()
    started_here = _connect(ray, jobs, address)
    running: dict[Any, int] = {}  # object ref -> item number
    try:
        board = ray.remote(num_cpus=0)(_StartBoard).remote()
        task = ray.remote(num_cpus=1, max_retries=0)(_task)
        width = max(1, int(ray.cluster_resources().get("CPU", jobs)))
        pending = deque(enumerate(specs))
        done: dict[int, Any] = {}
        next_out = 0
        while next_out < len(specs):
            while pending and len(running) < width:
                number, item = pending.popleft()
                running[task.remote(fn, number, item, board)] = number
            ready, _ = ray.wait(list(running), num_returns=1, timeout=_POLL_S)
            for ref in ready:
                done[running.pop(ref)] = _outcome(ray, ref)
            if timeout is not None and running:
                ages = ray.get(board.running_for.remote(list(running.values())))
                for ref, number in list(running.items()):
                    if ages.get(number, 0.0) > timeout:
                        ray.cancel(ref, force=True)
                        del running[ref]
                        limit = f"over the {timeout:g} s wall-time limit"
                        done[number] = EpisodeTimeout(limit, ages[number])
            while next_out in done:
                yield done.pop(next_out)
                next_out += 1
    finally:
        for ref in running:  # an interrupted run leaves no task behind
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()


def _outcome(ray: Any, ref: Any) -> Any:
    """A finished task's result, or the exception that stands for it."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as err:  # fn raised: the original exception
        cause = getattr(err, "cause", None)
        return cause if isinstance(cause, Exception) else RuntimeError(str(err))
    except ray.exceptions.RayError as err:  # the worker died (signal, OOM, node lost)
        return WorkerDied(f"the Ray worker process died ({type(err).__name__})")
