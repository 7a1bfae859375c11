"""Grasp-success evaluation: batches of episodes, JSON lines, Wilson intervals, summaries.

An evaluation is the product objects x trials x mu values x planners. Episode ``i`` of a
batch is fully determined by its `EpisodeSpec`; the pose seed depends only on the base
seed and the trial index, so every planner and every mu sees the same poses (a paired
comparison). Each finished episode becomes one JSON line (the episode record plus the
evaluation keys ``index``, ``trial`` and ``concave``), written and flushed as it ends, in
episode order whatever the number of worker processes. An episode that raises is recorded
as a failure with reason ``"crash: <one line>"`` and the batch goes on.

The summary is computed from the lines alone, so it can be recomputed from a results file.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import signal
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from sim.errors import SimError

Z_95 = 1.959963984540054  # two-sided 95 % standard normal quantile
PLANNERS = ("symmetry", "brute", "pca", "random")


class EvaluationError(SimError):
    """Bad evaluation settings or an unreadable results file."""


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion.

    Args:
        successes: number of successes, 0 <= successes <= n.
        n: number of trials; n = 0 gives the uninformative interval (0, 1).
        z: standard normal quantile (1.96 for 95 %).

    Returns:
        (low, high), both in [0, 1].
    """
    if n < 0 or not 0 <= successes <= n:
        raise EvaluationError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def resolve_objects(text: str) -> list[tuple[str, bool]]:
    """Objects of an ``--objects`` argument with their concavity flags.

    Args:
        text: ``"all"`` (every built-in object) or comma-separated names and mesh paths.

    Returns:
        (name or path, concave) pairs in the given order.

    Raises:
        SimError: for an unknown name or an unreadable mesh (from `sim.objects`).
    """
    from sim.objects import list_objects, load_object

    names = list_objects() if text.strip() == "all" else [x.strip() for x in text.split(",")]
    names = [name for name in names if name]
    if not names:
        raise EvaluationError("--objects names no object")
    return [(name, bool(load_object(name).concave)) for name in names]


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
    """

    index: int
    object: str
    trial: int
    seed: int
    mu: float
    planner: str
    concave: bool


@dataclass(frozen=True)
class EvaluationPlan:
    """The batch: objects x trials x mu values x planners.

    Attributes:
        objects: object names or mesh paths.
        concave: for each object, whether it has concavities.
        trials: poses per object.
        mus: friction coefficients.
        planners: planner names from `PLANNERS`.
        seed: base seed.
    """

    objects: tuple[str, ...]
    concave: tuple[bool, ...]
    trials: int
    mus: tuple[float, ...]
    planners: tuple[str, ...]
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.objects:
            raise EvaluationError("no objects to evaluate")
        if len(self.concave) != len(self.objects):
            raise EvaluationError("need one concavity flag per object")
        if self.trials < 1:
            raise EvaluationError(f"--trials must be at least 1, got {self.trials}")
        if not self.mus or any(not (mu > 0 and math.isfinite(mu)) for mu in self.mus):
            raise EvaluationError(f"every mu must be positive and finite, got {list(self.mus)}")
        unknown = [p for p in self.planners if p not in PLANNERS]
        if not self.planners or unknown:
            raise EvaluationError(
                f"unknown planner(s) {unknown}; choose from {', '.join(PLANNERS)}"
            )

    def episodes(self) -> list[EpisodeSpec]:
        """All episodes in batch order: object, then trial, then mu, then planner."""
        specs = []
        for name, concave in zip(self.objects, self.concave, strict=True):
            for trial in range(self.trials):
                seed = trial_seed(self.seed, trial)
                for mu in self.mus:
                    for planner in self.planners:
                        specs.append(
                            EpisodeSpec(len(specs), name, trial, seed, mu, planner, concave)
                        )
        return specs


def run_spec(spec: EpisodeSpec) -> dict[str, Any]:
    """Runs one episode and returns its JSON line as a dict; never raises for the episode.

    A `SymgraspError` or any other exception inside the episode becomes a failed record
    with reason ``"crash: <ExceptionType: first line of the message>"``.
    """
    from scripts.experiments.episode import EpisodeConfig, run_episode

    t0 = time.perf_counter()
    try:
        config = EpisodeConfig(object=spec.object, seed=spec.seed, mu=spec.mu, planner=spec.planner)
        record = run_episode(config).to_dict()
    except Exception as err:  # an evaluation never loses results
        record = crash_record(spec, err)
    record.update(evaluation_keys(spec, time.perf_counter() - t0))
    return record


def crash_record(spec: EpisodeSpec, err: BaseException) -> dict[str, Any]:
    """The failed record of an episode that raised ``err``."""
    message = str(err).strip().splitlines()[0] if str(err).strip() else ""
    reason = (
        f"crash: {type(err).__name__}: {message}" if message else f"crash: {type(err).__name__}"
    )
    return {
        "object": spec.object,
        "seed": spec.seed,
        "mu": spec.mu,
        "planner": spec.planner,
        "success": False,
        "failure_reason": reason,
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


class ProgressBar:
    """A one-line text progress bar: done/total, success count, the last episode, ETA.

    Args:
        total: number of episodes.
        stream: where to draw it (a terminal gets ``\\r`` redraws, a file gets lines).
    """

    WIDTH = 24

    def __init__(self, total: int, stream: IO[str]) -> None:
        self.total = total
        self.stream = stream
        self.done = 0
        self.successes = 0
        self.t0 = time.perf_counter()
        self._tty = bool(getattr(stream, "isatty", lambda: False)())

    def update(self, record: dict[str, Any]) -> None:
        """Counts one finished episode and redraws."""
        self.done += 1
        self.successes += bool(record.get("success"))
        elapsed = time.perf_counter() - self.t0
        eta = elapsed / self.done * (self.total - self.done)
        filled = self.WIDTH * self.done // max(1, self.total)
        status = "ok" if record.get("success") else f"FAIL ({record.get('failure_reason', '')})"
        line = (
            f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {self.done}/{self.total} "
            f"ok {self.successes}  eta {eta:5.0f} s | {record.get('object')} "
            f"{record.get('planner')} mu={float(record.get('mu', math.nan)):.3g}: {status}"
        )
        if self._tty:
            self.stream.write("\r\x1b[2K" + line[:160])
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Ends the bar's line."""
        if self._tty:
            self.stream.write("\n")
            self.stream.flush()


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


@dataclass(frozen=True)
class SuccessRate:
    """Success count of one group of episodes with its 95 % Wilson interval.

    Attributes:
        group: the group's label, e.g. ("smile", "symmetry").
        n: episodes.
        successes: successful episodes.
        low: Wilson interval lower bound.
        high: Wilson interval upper bound.
    """

    group: tuple[str, ...]
    n: int
    successes: int
    low: float
    high: float

    @property
    def rate(self) -> float:
        """successes / n (nan for an empty group)."""
        return self.successes / self.n if self.n else math.nan

    def cell(self) -> str:
        """Text such as ``"90% [60-98] (9/10)"``."""
        if not self.n:
            return "-"
        return (
            f"{100 * self.rate:.0f}% [{100 * self.low:.0f}-{100 * self.high:.0f}] "
            f"({self.successes}/{self.n})"
        )


def success_rates(
    records: Iterable[dict[str, Any]], key: Callable[[dict[str, Any]], tuple[str, ...]]
) -> dict[tuple[str, ...], SuccessRate]:
    """Success rates of the records grouped by ``key(record)``, groups in first-seen order."""
    counts: dict[tuple[str, ...], list[int]] = {}
    for record in records:
        n_k = counts.setdefault(key(record), [0, 0])
        n_k[0] += 1
        n_k[1] += bool(record["success"])
    return {
        group: SuccessRate(group, n, k, *wilson_interval(k, n)) for group, (n, k) in counts.items()
    }


def summary_text(records: Sequence[dict[str, Any]]) -> str:
    """The evaluation summary as Markdown tables.

    Sections: per planner overall, on concave objects and on convex ones (rows planner,
    columns mu and all mu pooled); per object (rows object, columns planner, all mu
    pooled); the failure reasons per planner with their counts; and per object and planner
    the failures with their reasons.
    """
    if not records:
        raise EvaluationError("no episodes to summarise")
    planners = _unique(r["planner"] for r in records)
    mus = sorted(_unique(float(r["mu"]) for r in records))
    objects = _unique(r["object"] for r in records)
    lines = [f"# Grasp-success evaluation: {len(records)} episodes", ""]
    lines.append("Success rate with 95% Wilson interval (successes/episodes).")
    for title, subset in (
        ("All objects", records),
        ("Concave objects", [r for r in records if r.get("concave")]),
        ("Convex objects", [r for r in records if not r.get("concave")]),
    ):
        if not subset:
            continue
        n_obj = len(_unique(r["object"] for r in subset))
        lines += ["", f"## {title} ({n_obj} object{'' if n_obj == 1 else 's'})", ""]
        header = ["planner", *[f"mu={mu:g}" for mu in mus]] + (["all mu"] if len(mus) > 1 else [])
        by_mu = success_rates(subset, lambda r: (r["planner"], f"{float(r['mu']):g}"))
        pooled = success_rates(subset, lambda r: (r["planner"],))
        rows = []
        for planner in planners:
            row = [planner] + [_cell(by_mu, (planner, f"{mu:g}")) for mu in mus]
            if len(mus) > 1:
                row.append(_cell(pooled, (planner,)))
            rows.append(row)
        lines += markdown_table(header, rows)
    per_object = success_rates(records, lambda r: (r["object"], r["planner"]))
    concave = {r["object"]: bool(r.get("concave")) for r in records}
    lines += ["", "## Per object (all mu pooled; * = concave)", ""]
    rows = [
        [f"{name}{' *' if concave[name] else ''}"]
        + [_cell(per_object, (name, planner)) for planner in planners]
        for name in objects
    ]
    lines += markdown_table(["object", *planners], rows)
    lines += ["", "## Failure reasons", ""]
    failures = success_rates(
        [r for r in records if not r["success"]],
        lambda r: (r["planner"], reason_class(r.get("failure_reason"))),
    )
    rows = [[g[0], g[1], str(rate.n)] for g, rate in sorted(failures.items())]
    lines += markdown_table(["planner", "reason", "episodes"], rows) if rows else ["none"]
    lines += ["", "## Failures per object", ""]
    by_object: dict[tuple[str, str], dict[str, int]] = {}
    for r in records:
        if not r["success"]:
            reasons = by_object.setdefault((r["object"], r["planner"]), {})
            reason = reason_class(r.get("failure_reason"))
            reasons[reason] = reasons.get(reason, 0) + 1
    rows = []
    for (name, planner), reasons in by_object.items():
        counted = sorted(reasons.items(), key=lambda kv: -kv[1])
        text = "; ".join(f"{reason} x{n}" for reason, n in counted)
        rows.append([name, planner, str(sum(reasons.values())), text])
    header = ["object", "planner", "failures", "reasons"]
    lines += markdown_table(header, rows) if rows else ["none"]
    return "\n".join(lines) + "\n"


def summary_paths(out_path: str | Path) -> dict[str, Path]:
    """Where the summary and plots of a results file go: beside it, same stem."""
    out_path = Path(out_path)
    stem = out_path.with_suffix("")
    return {
        "summary": stem.with_name(stem.name + ".summary.md"),
        "mu_plot": stem.with_name(stem.name + ".success_vs_mu.png"),
        "object_plot": stem.with_name(stem.name + ".per_object.png"),
    }


def write_summary(records: Sequence[dict[str, Any]], out_path: str | Path) -> dict[str, Path]:
    """Writes the summary Markdown and both plots beside ``out_path``; returns their paths."""
    paths = summary_paths(out_path)
    paths["summary"].write_text(summary_text(records), encoding="utf-8")
    plot_success_vs_mu(records, paths["mu_plot"])
    plot_per_object(records, paths["object_plot"])
    return paths


def plot_success_vs_mu(records: Sequence[dict[str, Any]], path: str | Path) -> None:
    """Success rate against mu, one line per planner with Wilson error bars (PNG)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    for planner in _unique(r["planner"] for r in records):
        rates = success_rates(
            [r for r in records if r["planner"] == planner], lambda r: (f"{float(r['mu'])!r}",)
        )
        items = sorted(rates.items(), key=lambda item: float(item[0][0]))
        mu = np.array([float(g[0]) for g, _ in items])
        rate = np.array([s.rate for _, s in items])
        err = error_bars([s for _, s in items])
        ax.errorbar(mu, rate, yerr=err, marker="o", capsize=3, label=planner)
    ax.set_xlabel("simulated friction coefficient mu")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("Grasp success against mu (95% Wilson intervals)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_per_object(records: Sequence[dict[str, Any]], path: str | Path) -> None:
    """Success rate per object, grouped bars per planner (all mu pooled, PNG)."""
    plt = pyplot()
    objects = _unique(r["object"] for r in records)
    planners = _unique(r["planner"] for r in records)
    rates = success_rates(records, lambda r: (r["object"], r["planner"]))
    concave = {r["object"]: bool(r.get("concave")) for r in records}
    width_in = max(6.4, 0.13 * len(objects) * len(planners) + 1.5)
    fig, ax = plt.subplots(figsize=(width_in, 4.4))
    width = 0.8 / len(planners)
    x = np.arange(len(objects))
    for j, planner in enumerate(planners):
        values = [rates[(o, planner)].rate if (o, planner) in rates else 0.0 for o in objects]
        ax.bar(x + (j - (len(planners) - 1) / 2) * width, values, width, label=planner)
    ax.set_xticks(x, [f"{o}{'*' if concave[o] else ''}" for o in objects], rotation=60, ha="right")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.15)
    ax.legend(ncols=len(planners), fontsize="small", loc="upper center")
    ax.set_title("Success per object, all mu pooled (* = concave)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def error_bars(rates: Sequence[SuccessRate]) -> np.ndarray:
    """Matplotlib ``yerr`` of success rates: distances to the Wilson bounds, shape (2, K)."""
    low = [r.rate - r.low for r in rates]
    high = [r.high - r.rate for r in rates]
    return np.clip(np.array([low, high]), 0.0, None)  # rounding can leave -1e-17


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def reason_class(reason: object) -> str:
    """A failure reason without its numbers (e.g. ``"slip 7.2 mm"`` -> ``"slip"``)."""
    text = str(reason or "unknown")
    if text.startswith("crash:"):
        return text[:80]
    return text.split(":")[0].strip()[:60]


def _cell(rates: dict[tuple[str, ...], SuccessRate], group: tuple[str, ...]) -> str:
    return rates[group].cell() if group in rates else "-"


def _unique(values: Iterable[Any]) -> list[Any]:
    return list(dict.fromkeys(values))


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(str(c)) for c in column) for column in zip(header, *rows, strict=True)]

    def fmt(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return [fmt(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *map(fmt, rows)]
