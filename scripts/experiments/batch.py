"""Evaluation batches: the plan of episodes, running them, one JSON line per episode.

An evaluation is the product objects x trials x mu values x planners. Episode ``i`` of a
batch is fully determined by its `EpisodeSpec`; the pose seed depends only on the base
seed and the trial index, so every planner and every mu sees the same poses (a paired
comparison). Each finished episode becomes one JSON line (the episode record plus the
evaluation keys ``index``, ``trial`` and ``concave``), written and flushed as it ends, in
episode order whatever the number of worker processes. An episode that raises is recorded
as a failure of kind ``crash`` and the batch goes on.
"""

from __future__ import annotations

import itertools
import json
import math
import multiprocessing
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from controllers.failures import Failure, FailureKind
from scripts.experiments.episode import EpisodeConfig, run_episode
from scripts.experiments.errors import EvaluationError
from scripts.experiments.planners import PLANNERS
from scripts.experiments.progress import ProgressBar
from sim import novel
from sim.errors import SimError
from sim.objects import list_objects, load_object

MU_STREAM = 7  # third seed word of the per-trial mu draw (independent of the pose seed)


def resolve_objects(text: str) -> list[tuple[str, bool]]:
    """Objects of an ``--objects`` argument with their concavity flags.

    Args:
        text: comma-separated items, each ``all`` (every built-in object), a built-in name,
            a mesh path, ``novel:N`` (the first N novel objects of the report range,
            `sim.novel.REPORT_SEEDS`), ``novel:A..B`` (novel objects A to B inclusive; the
            tuning range is `sim.novel.TUNING_SEEDS`) or ``novel:K..K`` for one.

    Returns:
        (name or path, concave) pairs in the given order.

    Raises:
        SimError: for an unknown name or an unreadable mesh (from `sim.objects`).
    """
    names = [name for item in text.split(",") for name in _expand(item.strip())]
    if not names:
        raise EvaluationError("--objects names no object")
    return [(name, bool(load_object(name).concave)) for name in names]


def _expand(item: str) -> list[str]:
    """One ``--objects`` item as object names (see `resolve_objects`)."""
    if item == "all":
        return list(list_objects())
    if not novel.is_novel(item):
        return [item] if item else []
    arg = item[len(novel.NOVEL_PREFIX) :]
    try:
        if ".." in arg:
            low, high = (int(x) for x in arg.split(".."))
        else:
            low = novel.REPORT_SEEDS.start
            high = low + int(arg) - 1
    except ValueError:
        raise EvaluationError(f"--objects: {item!r} is not novel:N or novel:A..B") from None
    if low < 0 or high < low:
        raise EvaluationError(f"--objects: {item!r} names no novel object")
    return [f"{novel.NOVEL_PREFIX}{k}" for k in range(low, high + 1)]


def trial_seed(base_seed: int, trial: int) -> int:
    """The pose seed of trial ``trial`` of an evaluation seeded with ``base_seed`` (>= 0)."""
    if int(base_seed) != base_seed or base_seed < 0:
        raise SimError(f"seed must be a non-negative integer, got {base_seed}")
    return int(np.random.SeedSequence([int(base_seed), int(trial)]).generate_state(1)[0])


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode of an evaluation batch.

    Attributes:
        index: position in the batch (and in the results file).
        object: built-in object name or mesh path.
        trial: trial index (pose number) for this object.
        seed: pose seed, from `trial_seed`.
        mu: pad-object sliding friction coefficient.
        planner: one of `PLANNERS`.
        concave: whether the object's outline has concavities.
        mass: the object's mass [kg], or None for the catalogue's density.
        grip_force: the pads' squeeze force limit [N], or None for the model's.
    """

    index: int
    object: str
    trial: int
    seed: int
    mu: float
    planner: str
    concave: bool
    mass: float | None = None
    grip_force: float | None = None


@dataclass(frozen=True)
class EvaluationPlan:
    """The batch: objects x trials x masses x grip forces x mu values x planners.

    Attributes:
        objects: object names or mesh paths.
        concave: for each object, whether it has concavities.
        trials: poses per object.
        mus: friction coefficients.
        planners: planner names from `PLANNERS`.
        seed: base seed.
        masses: object masses [kg] (None: the catalogue's density).
        grip_forces: squeeze force limits [N] (None: the model's 30 N).
        mu_range: (low, high): instead of `mus`, one mu per trial drawn uniformly from
            the trial's seed (every planner, mass and force of a trial sees the same mu).
    """

    objects: tuple[str, ...]
    concave: tuple[bool, ...]
    trials: int
    mus: tuple[float, ...]
    planners: tuple[str, ...]
    seed: int = 0
    masses: tuple[float | None, ...] = (None,)
    grip_forces: tuple[float | None, ...] = (None,)
    mu_range: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not self.objects:
            raise EvaluationError("no objects to evaluate")
        if len(self.concave) != len(self.objects):
            raise EvaluationError("need one concavity flag per object")
        if self.trials < 1:
            raise EvaluationError(f"--trials must be at least 1, got {self.trials}")
        if self.mu_range is None and not self.mus:
            raise EvaluationError("no mu values to evaluate")
        if any(not (mu > 0 and math.isfinite(mu)) for mu in self.mus):
            raise EvaluationError(f"every mu must be positive and finite, got {list(self.mus)}")
        for label, values in (("mass", self.masses), ("grip force", self.grip_forces)):
            bad = [v for v in values if v is not None and not (v > 0 and math.isfinite(v))]
            if not values or bad:
                raise EvaluationError(f"every {label} must be positive and finite, got {bad}")
        if self.mu_range is not None:
            low, high = self.mu_range
            if not (0 < low <= high and math.isfinite(high)):
                raise EvaluationError(f"mu range needs 0 < low <= high, got {low}:{high}")
        unknown = [p for p in self.planners if p not in PLANNERS]
        if not self.planners or unknown:
            raise EvaluationError(
                f"unknown planner(s) {unknown}; choose from {', '.join(PLANNERS)}"
            )

    def trial_mus(self, trial: int) -> tuple[float, ...]:
        """The mu values of one trial: `mus`, or one draw from `mu_range`."""
        if self.mu_range is None:
            return self.mus
        rng = np.random.default_rng([int(self.seed), int(trial), MU_STREAM])
        return (round(float(rng.uniform(*self.mu_range)), 4),)

    def episodes(self) -> list[EpisodeSpec]:
        """All episodes in batch order: object, trial, mass, grip force, mu, planner."""
        specs: list[EpisodeSpec] = []
        for (name, concave), trial in itertools.product(
            zip(self.objects, self.concave, strict=True), range(self.trials)
        ):
            seed = trial_seed(self.seed, trial)
            for mass, force, mu, planner in itertools.product(
                self.masses, self.grip_forces, self.trial_mus(trial), self.planners
            ):
                specs.append(
                    EpisodeSpec(len(specs), name, trial, seed, mu, planner, concave, mass, force)
                )
        return specs


def run_spec(spec: EpisodeSpec) -> dict[str, Any]:
    """Runs one episode and returns its JSON line as a dict; never raises for the episode.

    A `SymgraspError` or any other exception inside the episode becomes a failed record
    of kind ``crash`` (text ``"crash: <ExceptionType>: <first line of the message>"``).
    """
    t0 = time.perf_counter()
    try:
        config = EpisodeConfig(
            object=spec.object,
            seed=spec.seed,
            mu=spec.mu,
            planner=spec.planner,
            mass=spec.mass,
            grip_force=spec.grip_force,
        )
        record = run_episode(config).to_dict()
    except Exception as err:  # an evaluation never loses results
        record = crash_record(spec, err)
    record.update(evaluation_keys(spec, time.perf_counter() - t0))
    return record


def crash_record(spec: EpisodeSpec, err: BaseException) -> dict[str, Any]:
    """The failed record of an episode that raised ``err``."""
    message = str(err).strip().splitlines()[0] if str(err).strip() else ""
    name = type(err).__name__
    failure = Failure(FailureKind.CRASH, f"{name}: {message}" if message else name, {"type": name})
    return {
        "object": spec.object,
        "seed": spec.seed,
        "mu": spec.mu,
        "planner": spec.planner,
        "success": False,
        "failure": failure.to_dict(),
        "failure_reason": failure.text,
    }


def evaluation_keys(spec: EpisodeSpec, wall_s: float) -> dict[str, Any]:
    """The keys the evaluation adds to each episode record."""
    return {
        "object": spec.object,
        "planner": spec.planner,
        "mu": spec.mu,
        "seed": spec.seed,
        "index": spec.index,
        "trial": spec.trial,
        "concave": spec.concave,
        "episode_wall_s": round(wall_s, 4),
    }


def run_batch(
    specs: Sequence[EpisodeSpec],
    out_path: str | Path,
    jobs: int = 1,
    progress: IO[str] | None = None,
    runner: Callable[[EpisodeSpec], dict[str, Any]] = run_spec,
) -> list[dict[str, Any]]:
    """Runs every episode, writing one JSON line per episode as it ends (in batch order).

    Args:
        specs: the episodes, e.g. `EvaluationPlan.episodes()`.
        out_path: JSON lines file; created (or truncated) first, then appended and flushed
            line by line, so an interrupted batch keeps every finished episode.
        jobs: worker processes (1 runs in this process); output order is batch order.
        progress: stream for the progress bar (stderr by default); None for sys.stderr.
        runner: spec -> record dict (`run_spec`; tests pass a fake one).

    Returns:
        The records, in batch order.
    """
    if jobs < 1:
        raise EvaluationError(f"--jobs must be at least 1, got {jobs}")
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    bar = ProgressBar(len(specs), sys.stderr if progress is None else progress)
    records: list[dict[str, Any]] = []
    with out_path.open("w", encoding="utf-8") as out:
        for record in _map_in_order(runner, specs, jobs):
            out.write(json.dumps(record, sort_keys=True) + "\n")
            out.flush()
            records.append(record)
            bar.update(record)
    bar.close()
    return records


def _map_in_order(
    fn: Callable[[EpisodeSpec], dict[str, Any]], specs: Sequence[EpisodeSpec], jobs: int
) -> Iterator[dict[str, Any]]:
    """``map(fn, specs)`` in order, in ``jobs`` spawned workers when jobs > 1.

    A SIGTERM to this process becomes a KeyboardInterrupt while the pool runs, so that the
    pool's exit terminates its workers instead of leaving them orphaned.
    """
    if jobs == 1 or len(specs) <= 1:
        yield from map(fn, specs)
        return
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        with multiprocessing.get_context("spawn").Pool(jobs) as pool:
            yield from pool.imap(fn, specs, chunksize=1)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def load_records(path: str | Path) -> list[dict[str, Any]]:
    """Reads a JSON lines results file (blank lines ignored)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as err:
        raise EvaluationError(f"cannot read results file {path}: {err.strerror}") from err
    records = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as err:
            raise EvaluationError(f"{path}:{number}: not a JSON line ({err.msg})") from err
    return records
