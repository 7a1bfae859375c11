"""Evaluation batches: running the episodes of a plan, one JSON line per episode.

Each finished episode becomes one JSON line (the episode record plus the evaluation keys
``index``, ``trial`` and ``concave``, `symgrasp.tasks.spec.evaluation_keys`), written and
flushed as it ends, in episode order whatever the number of worker processes. An episode
that raises, kills its worker process or exceeds the wall-time limit is recorded as a
failure of kind ``crash`` and the batch goes on. Rerun on the same results file, a batch
resumes: the episodes already there are skipped (`run_batch`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import IO, Any

from symgrasp.reporting.results_reader import read_results
from symgrasp.running.plan import EvaluationPlan
from symgrasp.running.progress import ProgressBar
from symgrasp.running.results_file import ResultsFile
from symgrasp.running.workers import WorkerPool
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.spec import EpisodeSpec, run_spec, scene_affinity

MAX_RAY_JOBS = 4096  # Ray tasks in flight at most (--jobs with --backend ray)


def _matches(record: dict[str, Any], spec: EpisodeSpec) -> bool:
    """Whether a line already in the results file is the result of ``spec``."""
    if "spec_key" in record:
        return record["spec_key"] == spec.key()
    fields = ("object", "trial", "seed", "planner")  # a line from before spec_key
    return all(record.get(f) == getattr(spec, f) for f in fields) and record.get("mu") == spec.mu


def _recorded(records: Sequence[dict[str, Any]], specs: Sequence[EpisodeSpec], path: Path):
    """The lines of ``records`` by episode index, checked against the plan.

    Raises:
        EvaluationError: for a line of another evaluation (another plan or seed).
    """
    by_index = {spec.index: spec for spec in specs}
    done: dict[int, dict[str, Any]] = {}
    for number, record in enumerate(records, start=1):
        spec = by_index.get(record.get("index"))  # type: ignore[arg-type]
        if spec is None or not _matches(record, spec):
            raise EvaluationError(
                f"{path}: line {number} (index {record.get('index')}, {record.get('object')}, "
                f"{record.get('planner')}) is not an episode of this evaluation; "
                "use --restart to start over or another --out"
            )
        done.setdefault(spec.index, record)
    return done


def run_batch(
    specs: Sequence[EpisodeSpec],
    out_path: str | Path,
    jobs: int = 1,
    progress: IO[str] | None = None,
    runner: Callable[[EpisodeSpec], dict[str, Any]] = run_spec,
    restart: bool = False,
    isolate: bool | None = None,
    timeout: float | None = None,
    backend: str = "pool",
    address: str | None = None,
) -> list[dict[str, Any]]:
    """Runs the episodes not yet in ``out_path``, one JSON line each as it ends, in order.

    The results file is locked for the run (`symgrasp.running.results_file`): a second
    batch on it raises at once. Its lines are kept (a resume): an episode whose index and
    `spec_key` already have a line is skipped, the others are appended in batch order; a
    truncated last line from a killed run is dropped and that episode runs again. An
    episode whose worker dies or exceeds ``timeout`` is a ``crash`` record (`crash_record`
    of a `symgrasp.running.workers.WorkerDied` or ``EpisodeTimeout``) and the batch goes
    on.

    Args:
        specs: the episodes, e.g. `EvaluationPlan.episodes()`: anything with an ``index``,
            a ``key()`` naming it in the results file and ``lost(err, wall_s)`` giving
            its record when it raised or its worker was lost (`EpisodeSpec`, the clear
            task's `symgrasp.running.clear_batch.ClearSpec`).
        out_path: JSON lines file; created when missing, appended and flushed line by line.
        jobs: worker processes; output order is batch order whatever the number.
        progress: stream for the progress bar and notices; None for sys.stderr.
        runner: spec -> record dict (`run_spec`; tests pass a fake one). Picklable (a
            module-level function) when the episodes run in worker processes.
        restart: truncate ``out_path`` first instead of resuming.
        isolate: run the episodes in worker processes even for jobs = 1 (a segfault is
            then one crash record); default: only when jobs > 1.
        timeout: wall-time limit of one episode in a worker [s]; None for none.
        backend: ``"pool"`` (local worker processes) or ``"ray"`` (Ray tasks,
            `symgrasp.running.ray_backend`; needs ``pip install 'symgrasp[ray]'``).
        address: the Ray cluster to join (``ray.init(address=...)``); None starts a local
            Ray runtime.

    Returns:
        Every record of the plan, the earlier ones included, in batch order.
    """
    if not 1 <= jobs <= max_jobs(backend):
        raise EvaluationError(f"--jobs must be from 1 to {max_jobs(backend)}, got {jobs}")
    if timeout is not None and not timeout > 0:
        raise EvaluationError(f"--timeout must be positive, got {timeout}")
    if backend not in ("pool", "ray"):
        raise EvaluationError(f"unknown backend {backend!r}; choose pool or ray")
    if backend == "ray":
        from symgrasp.running.ray_backend import import_ray

        import_ray()  # without Ray: one line saying how to install it, before any file
    stream = sys.stderr if progress is None else progress
    out_path = Path(out_path)
    with ResultsFile(out_path, restart=restart, log=stream) as results:
        done = _recorded(results.records, specs, out_path)
        todo = [spec for spec in specs if spec.index not in done]
        if done:
            stream.write(
                f"resuming {out_path}: {len(done)} of {len(specs)} episodes already there, "
                f"{len(todo)} to run\n"
            )
        bar = ProgressBar(len(todo), stream)
        lines = _run(runner, todo, jobs, isolate, timeout, backend, address)
        with contextlib.closing(lines):  # an interrupt stops the workers here and now
            for spec, record in zip(todo, lines, strict=True):
                if isinstance(record, BaseException):
                    record = spec.lost(record, getattr(record, "seconds", 0.0))  # a lost worker's
                record.setdefault("spec_key", spec.key())
                results.append(record)
                done[spec.index] = record
                bar.update(record)
        bar.close()
    return [done[spec.index] for spec in specs]


def max_jobs(backend: str = "pool") -> int:
    """Most ``--jobs``: for local worker processes 4 x this machine's CPUs (more only
    thrash), for Ray tasks `MAX_RAY_JOBS`."""
    return MAX_RAY_JOBS if backend == "ray" else 4 * (os.cpu_count() or 1)


def _run(
    fn: Callable[[EpisodeSpec], dict[str, Any]],
    specs: Sequence[EpisodeSpec],
    jobs: int,
    isolate: bool | None,
    timeout: float | None,
    backend: str,
    address: str | None,
) -> Iterator[dict[str, Any] | BaseException]:
    """``map(fn, specs)`` in order: here, in `WorkerPool` processes, or as Ray tasks.

    A lost episode (dead worker, time limit) yields its exception. While the workers run,
    a SIGTERM that nothing else handles becomes a KeyboardInterrupt, so that the pool's
    (or the Ray backend's) exit stops its workers or tasks instead of leaving them
    orphaned.
    """
    if not specs:
        return
    if not (isolate or jobs > 1 or backend == "ray"):
        yield from map(fn, specs)
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous in (signal.SIG_DFL, None):
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        if backend == "ray":
            from symgrasp.running.ray_backend import ray_map

            yield from ray_map(fn, specs, jobs, timeout, address)
        else:
            with WorkerPool(fn, min(jobs, len(specs)), timeout, scene_affinity) as pool:
                yield from pool.imap(specs)
    finally:
        if previous in (signal.SIG_DFL, None):
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def load_records(path: str | Path, log: IO[str] | None = None) -> list[dict[str, Any]]:
    """The records of a results file, read by the one reader
    (`symgrasp.reporting.results_reader.read_results`): a malformed line is skipped and
    named in one notice on ``log`` (None for sys.stderr).

    Raises:
        EvaluationError: a missing path, not a regular file (a FIFO, a folder), a binary
            file.
    """
    read = read_results(path)
    notice = read.notice()
    if notice is not None:
        stream = sys.stderr if log is None else log
        stream.write(notice + "\n")
        stream.flush()
    return list(read.records)


def evaluate(plan: EvaluationPlan, out_path: str | Path, **options: Any) -> list[dict[str, Any]]:
    """Every episode of ``plan`` (`EvaluationPlan.episodes`), run by `run_batch` into the
    JSON lines file ``out_path`` (resumed when it holds some of them); ``options`` are
    `run_batch`'s (jobs, progress, restart, isolate, timeout, backend, address).

    Returns:
        Every record of the plan in batch order (JSON-ready dicts).
    """
    return run_batch(plan.episodes(), out_path, **options)
