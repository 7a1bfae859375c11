"""Evaluation batches: the plan of episodes, running them, one JSON line per episode.

An evaluation is the product objects x trials x mu values x planners. Episode ``i`` of a
batch is fully determined by its `EpisodeSpec`; the pose seed depends only on the base
seed and the trial index, so every planner and every mu sees the same poses (a paired
comparison). Each finished episode becomes one JSON line (the episode record plus the
evaluation keys ``index``, ``trial`` and ``concave``), written and flushed as it ends, in
episode order whatever the number of worker processes. An episode that raises, kills its
worker process or exceeds the wall-time limit is recorded as a failure of kind ``crash``
and the batch goes on. Rerun on the same results file, a batch resumes: the episodes
already there are skipped (`run_batch`).
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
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
from scripts.experiments.planners import PLANNERS, check_planner
from scripts.experiments.progress import ProgressBar
from scripts.experiments.record import VISUAL_MODES, adversity_seed
from scripts.experiments.results_file import ResultsFile
from scripts.experiments.workers import WorkerPool
from sim import novel
from sim.errors import SimError
from sim.objects import list_objects, load_object
from sim.robot import FINGER_RADIUS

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
        planner: one of `PLANNERS`, or a plug-in ``module:attr``.
        concave: whether the object's outline has concavities.
        mass: the object's mass [kg], or None for the catalogue's density.
        grip_force: the pads' squeeze force limit [N], or None for the model's.
        camera_error: (translation [m], rotation [rad]) of the wrist camera's hand-eye
            error (directions drawn from the seed), or None.
        visual: ``"default"`` or ``"random"`` (`EpisodeConfig.visual`).
        gripper, finger_radius, grasp_mode: the gripper ``"jaws"`` or ``"fingers"``, the
            fingers' radius [m] and ``"external"``, ``"internal"`` or ``"any"``
            (`EpisodeConfig`).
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
    camera_error: tuple[float, float] | None = None
    visual: str = "default"
    gripper: str = "jaws"
    finger_radius: float = FINGER_RADIUS
    grasp_mode: str = "external"

    def key(self) -> str:
        """What identifies it in a results file (`spec_key`)."""
        return spec_key(self)

    def lost(self, err: BaseException, wall_s: float) -> dict[str, Any]:
        """The record of this episode when it raised or its worker was lost."""
        return {**crash_record(self, err), **evaluation_keys(self, wall_s)}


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
        camera_errors: hand-eye error sizes (translation [m], rotation [rad]), None for
            none; each trial's directions come from its seed (shared by its planners).
        visual: ``"default"`` or ``"random"`` (each trial's look from its seed).
        gripper, finger_radius, grasp_mode: every episode's gripper, finger radius [m] and
            grasp mode (`EpisodeConfig`; checked as it checks them).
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
    camera_errors: tuple[tuple[float, float] | None, ...] = (None,)
    visual: str = "default"
    gripper: str = "jaws"
    finger_radius: float = FINGER_RADIUS
    grasp_mode: str = "external"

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
        unknown = [p for p in self.planners if p not in PLANNERS and ":" not in p]
        if not self.planners or unknown:
            raise EvaluationError(
                f"unknown planner(s) {unknown}; choose from {', '.join(PLANNERS)}"
            )
        for planner in self.planners:
            check_planner(planner)  # a plug-in (module:attr) resolves here, before any episode
        bad_errors = [e for e in self.camera_errors if e is not None and not _camera_error_ok(e)]
        if not self.camera_errors or bad_errors:
            raise EvaluationError(
                f"every camera error needs a translation >= 0 and a rotation in [0, 180] "
                f"degrees, got {bad_errors}"
            )
        if self.visual not in VISUAL_MODES:
            raise EvaluationError(
                f"visual must be one of {', '.join(VISUAL_MODES)}, got {self.visual!r}"
            )
        try:
            EpisodeConfig(object=self.objects[0], **self._gripper_fields())
        except SimError as err:
            raise EvaluationError(str(err)) from None

    def _gripper_fields(self) -> dict[str, Any]:
        return {
            "gripper": self.gripper,
            "finger_radius": self.finger_radius,
            "grasp_mode": self.grasp_mode,
        }

    def trial_mus(self, trial: int, object_name: str) -> tuple[float, ...]:
        """The mu values of one object's trial: `mus`, or one draw from `mu_range` (from
        the trial's pose seed and the object, `record.adversity_seed`: every planner, mass
        and force of that object and trial sees the same mu)."""
        if self.mu_range is None:
            return self.mus
        words = [adversity_seed(trial_seed(self.seed, trial), object_name), MU_STREAM]
        rng = np.random.default_rng(words)
        return (round(float(rng.uniform(*self.mu_range)), 4),)

    def episodes(self) -> list[EpisodeSpec]:
        """All episodes in batch order: object, trial, mass, grip force, camera error, mu,
        planner."""
        specs: list[EpisodeSpec] = []
        for (name, concave), trial in itertools.product(
            zip(self.objects, self.concave, strict=True), range(self.trials)
        ):
            seed = trial_seed(self.seed, trial)
            for mass, force, error, mu, planner in itertools.product(
                self.masses,
                self.grip_forces,
                self.camera_errors,
                self.trial_mus(trial, name),
                self.planners,
            ):
                specs.append(
                    EpisodeSpec(
                        len(specs),
                        name,
                        trial,
                        seed,
                        mu,
                        planner,
                        concave,
                        mass,
                        force,
                        camera_error=error,
                        visual=self.visual,
                        **self._gripper_fields(),
                    )
                )
        return specs


def _camera_error_ok(error: tuple[float, float]) -> bool:
    """Whether a camera error is (translation >= 0 [m], rotation in [0, pi] [rad])."""
    translation, rotation = error
    return math.isfinite(translation) and translation >= 0 and 0 <= rotation <= math.pi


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
            camera_error=spec.camera_error,
            visual=spec.visual,
            gripper=spec.gripper,
            finger_radius=spec.finger_radius,
            grasp_mode=spec.grasp_mode,
        )
        record = run_episode(config).to_dict()
    except Exception as err:  # an evaluation never loses results
        record = crash_record(spec, err)
    record.update(evaluation_keys(spec, time.perf_counter() - t0))
    return record


def crash_failure(err: BaseException) -> Failure:
    """The ``crash`` failure of an exception: its type and the first line of its message."""
    message = str(err).strip().splitlines()[0] if str(err).strip() else ""
    name = type(err).__name__
    return Failure(FailureKind.CRASH, f"{name}: {message}" if message else name, {"type": name})


def crash_record(spec: EpisodeSpec, err: BaseException) -> dict[str, Any]:
    """The failed record of an episode that raised ``err``."""
    failure = crash_failure(err)
    return {
        "object": spec.object,
        "seed": spec.seed,
        "mu": spec.mu,
        "planner": spec.planner,
        "gripper": spec.gripper,
        "grasp_mode": spec.grasp_mode,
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
        "spec_key": spec_key(spec),
    }


def spec_key(spec: EpisodeSpec) -> str:
    """What identifies an episode in a results file (the ``spec_key`` of its line)."""
    return (
        (
            f"{spec.index}|{spec.object}|{spec.trial}|{spec.seed}|{spec.mu!r}|{spec.planner}"
            f"|{spec.mass!r}|{spec.grip_force!r}"
        )
        + _adversity_key(spec)
        + _gripper_key(spec)
    )


def _adversity_key(spec: EpisodeSpec) -> str:
    """The camera error and look in `spec_key` (nothing when both are the defaults, so a
    results file from before these options keeps its keys)."""
    if spec.camera_error is None and spec.visual == "default":
        return ""
    return f"|{spec.camera_error!r}|{spec.visual}"


def _gripper_key(spec: EpisodeSpec) -> str:
    """The gripper and grasp mode in `spec_key` (nothing for the jaws squeezing from outside,
    so a results file from before these options keeps its keys)."""
    key = "" if spec.gripper == "jaws" else f"|fingers {spec.finger_radius!r}"
    return key + ("" if spec.grasp_mode == "external" else f"|{spec.grasp_mode}")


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

    The results file is locked for the run (`scripts.experiments.results_file`): a second
    batch on it raises at once. Its lines are kept (a resume): an episode whose index and
    `spec_key` already have a line is skipped, the others are appended in batch order; a
    truncated last line from a killed run is dropped and that episode runs again. An
    episode whose worker dies or exceeds ``timeout`` is a ``crash`` record (`crash_record`
    of a `scripts.experiments.workers.WorkerDied` or ``EpisodeTimeout``) and the batch goes
    on.

    Args:
        specs: the episodes, e.g. `EvaluationPlan.episodes()`: anything with an ``index``,
            a ``key()`` naming it in the results file and ``lost(err, wall_s)`` giving
            its record when it raised or its worker was lost (`EpisodeSpec`, the clear
            task's `scripts.experiments.clear_batch.ClearSpec`).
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
            `scripts.experiments.ray_backend`; needs ``pip install 'symgrasp[ray]'``).
        address: the Ray cluster to join (``ray.init(address=...)``); None starts a local
            Ray runtime.

    Returns:
        Every record of the plan, the earlier ones included, in batch order.
    """
    if jobs < 1:
        raise EvaluationError(f"--jobs must be at least 1, got {jobs}")
    if timeout is not None and not timeout > 0:
        raise EvaluationError(f"--timeout must be positive, got {timeout}")
    if backend not in ("pool", "ray"):
        raise EvaluationError(f"unknown backend {backend!r}; choose pool or ray")
    if backend == "ray":
        from scripts.experiments.ray_backend import import_ray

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
            from scripts.experiments.ray_backend import ray_map

            yield from ray_map(fn, specs, jobs, timeout, address)
        else:
            with WorkerPool(fn, min(jobs, len(specs)), timeout) as pool:
                yield from pool.imap(specs)
    finally:
        if previous in (signal.SIG_DFL, None):
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def load_records(path: str | Path) -> list[dict[str, Any]]:
    """Reads a JSON lines results file (blank lines ignored)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise EvaluationError(f"cannot read results file {path}: {err.strerror}") from err
    lines = text.splitlines()
    records = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as err:
            cut = number == len(lines) and not text.endswith("\n")
            why = "a truncated last line (an interrupted run; rerun it to resume)" if cut else ""
            raise EvaluationError(f"{path}:{number}: not a JSON line ({why or err.msg})") from err
    return records
