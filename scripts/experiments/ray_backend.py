"""The Ray backend of `scripts.experiments.batch.run_batch`: episodes as Ray tasks.

Optional: ``pip install 'symgrasp[ray]'``. Without an ``address`` a local Ray runtime
starts with ``jobs`` CPUs; with one (``ray://host:10001`` or ``auto``) the tasks go to
that cluster (start it with ``ray start --head`` on one machine and ``ray start
--address HEAD:6379`` on each worker, each with symgrasp installed). Results come back in
batch order and go through the same writer as the local pool's, so resume, the lock and
crash records are the same; a task whose worker dies is a `WorkerDied`, one that takes
longer than ``timeout`` to come back once it is awaited is cancelled and an
`EpisodeTimeout`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

from scripts.experiments.errors import EvaluationError
from scripts.experiments.workers import EpisodeTimeout, WorkerDied

INSTALL_HINT = "pip install 'symgrasp[ray]'"


def import_ray() -> Any:
    """The ``ray`` module, or a one-line `EvaluationError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise EvaluationError(f"--backend ray needs Ray: {INSTALL_HINT}") from None
    return ray


def ray_map(
    fn: Callable[[Any], dict[str, Any]],
    specs: Sequence[Any],
    jobs: int,
    timeout: float | None,
    address: str | None,
) -> Iterator[dict[str, Any] | BaseException]:
    """``map(fn, specs)`` as Ray tasks, in order; a lost task yields its exception."""
    ray = import_ray()
    if not ray.is_initialized():
        options = {"address": address} if address else {"num_cpus": jobs}
        ray.init(**options, log_to_driver=False, include_dashboard=False)
    task = ray.remote(num_cpus=1, max_retries=0)(fn)
    refs = [task.remote(spec) for spec in specs]
    try:
        for ref in refs:
            try:
                yield ray.get(ref, timeout=timeout)
            except ray.exceptions.GetTimeoutError:
                ray.cancel(ref, force=True)
                yield EpisodeTimeout(f"over the {timeout:g} s wall-time limit")
            except (ray.exceptions.WorkerCrashedError, ray.exceptions.TaskCancelledError) as err:
                yield WorkerDied(f"the Ray worker died ({type(err).__name__})")
            except ray.exceptions.RayTaskError as err:
                cause = getattr(err, "cause", None)
                yield cause if isinstance(cause, Exception) else RuntimeError(str(err))
    finally:
        for ref in refs:  # an interrupted run leaves no task behind
            ray.cancel(ref, force=True)
