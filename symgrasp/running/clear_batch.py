"""Evaluating table clearing over scenes: `symgrasp evaluate --task clear`.

A `ClearPlan` is scenes x planners: scene k's layout seed is `batch.trial_seed(seed, k)`,
its objects (unless given) are `clear_config.random_objects(n, layout seed)` with n drawn from
the same seed in [min, max]; every planner clears the same tables. The specs run through
`batch.run_batch` (resume, lock, crash isolation, pool or Ray), one JSON line per clear
episode (`ClearRecord.to_dict` plus the evaluation's keys). `clear_summary` reports per
planner the clearance rate (every object in the bin), the per-pick success (of the picks
whose jaws went for an object: a look or a plan that moved nothing is no pick), both with 95 %
Wilson intervals, the picks per hour of simulated time (mean over scenes with a 95 %
normal interval), the objects left and knocked off, and the pick failures by kind.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from symgrasp.controllers.failures import FailureKind
from symgrasp.reporting.report import results_provenance, summary_folder, summary_paths
from symgrasp.reporting.results_reader import read_results
from symgrasp.reporting.statistics import Z_95, wilson_interval
from symgrasp.running.batch import EvaluationError, load_records
from symgrasp.running.plan import check_episodes
from symgrasp.tasks.clear_config import MAX_OBJECTS, ClearConfig, random_objects
from symgrasp.tasks.clearing import run_clear
from symgrasp.tasks.planners import check_planner
from symgrasp.tasks.spec import crash_failure, trial_seed


@dataclass(frozen=True)
class ClearSpec:
    """One clear episode of an evaluation.

    Attributes:
        index: position in the batch (and the results file).
        scene: the scene number.
        seed: its layout seed.
        objects: the objects on its table.
        planner: the planner clearing it.
        mu: pad friction.
        touching: `ClearConfig.touching`.
    """

    index: int
    scene: int
    seed: int
    objects: tuple[str, ...]
    planner: str
    mu: float
    touching: float = 0.0

    def key(self) -> str:
        """What identifies it in a results file."""
        return (
            f"clear|{self.index}|{self.scene}|{self.seed}|{','.join(self.objects)}"
            f"|{self.planner}|{self.mu!r}|{self.touching!r}"
        )

    def keys(self, wall_s: float) -> dict[str, Any]:
        """The keys the evaluation adds to its record."""
        return {
            "task": "clear",
            "index": self.index,
            "scene": self.scene,
            "object": f"table {self.scene} ({len(self.objects)} objects)",  # progress label
            "mu": self.mu,
            "planner": self.planner,
            "episode_wall_s": round(wall_s, 4),
            "spec_key": self.key(),
        }

    def lost(self, err: BaseException, wall_s: float) -> dict[str, Any]:
        """The failed record when it raised or its worker was lost."""
        failure = crash_failure(err)
        return {
            "config": {"objects": list(self.objects), "seed": self.seed, "mu": self.mu},
            "success": False,
            "failure": failure.to_dict(),
            "picks": [],
            "in_bin": [],
            "left": list(self.objects),
            "knocked_off": [],
            "picks_per_hour": 0.0,
            **self.keys(wall_s),
        }


@dataclass(frozen=True)
class ClearPlan:
    """Scenes x planners.

    Attributes:
        scenes: number of tables.
        sizes: (fewest, most) objects on a random table.
        planners: the planners, each clearing every table.
        mu: pad friction.
        seed: base seed of the layouts (and the random tables).
        objects: the same objects on every table, or None for random tables.
        touching: `ClearConfig.touching` of every table.
    """

    scenes: int
    sizes: tuple[int, int] = (5, 8)
    planners: tuple[str, ...] = ("symmetry",)
    mu: float = 1.0
    seed: int = 0
    objects: tuple[str, ...] | None = None
    touching: float = 0.0

    def __post_init__(self) -> None:
        if self.scenes < 1:
            raise EvaluationError(f"--scenes must be at least 1, got {self.scenes}")
        check_episodes(self.scenes * len(self.planners), "a clear evaluation")
        if not (math.isfinite(self.mu) and self.mu > 0):
            raise EvaluationError(f"mu must be a positive number, got {self.mu}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise EvaluationError(f"seed must be a non-negative integer, got {self.seed}")
        if not 0.0 <= self.touching <= 1.0:
            raise EvaluationError(
                f"--touching must be a probability in [0, 1], got {self.touching}"
            )
        low, high = self.sizes
        if not 1 <= low <= high <= MAX_OBJECTS:
            raise EvaluationError(
                f"objects per table must be 1 <= LOW <= HIGH <= {MAX_OBJECTS}, got {low}:{high}"
            )
        for name in self.planners:
            check_planner(name)

    def specs(self) -> list[ClearSpec]:
        """Every clear episode, scene by scene, planners within a scene."""
        specs = []
        for scene in range(self.scenes):
            seed = trial_seed(self.seed, scene)
            objects = self.objects
            if objects is None:
                n = int(np.random.default_rng([seed, 8]).integers(self.sizes[0], self.sizes[1] + 1))
                objects = random_objects(n, seed)
            for planner in self.planners:
                specs.append(
                    ClearSpec(len(specs), scene, seed, objects, planner, self.mu, self.touching)
                )
        return specs


def load_clear_records(path: str | Path) -> list[dict[str, Any]]:
    """The records of a clear evaluation's results file.

    Raises:
        EvaluationError: unreadable, not JSON lines, or lines of another task.
    """
    records = load_records(path)
    if not records:
        raise EvaluationError(f"{path}: no clear episodes in it")
    other = next((i for i, r in enumerate(records, 1) if r.get("task") != "clear"), None)
    if other is not None:
        raise EvaluationError(
            f"{path}: record {other} is not a clear episode (summarise it with --task grasp)"
        )
    return records


def is_clear_results(path: str | Path) -> bool:
    """Whether a results file's first record is a clear episode's (the file read by the one
    reader, `symgrasp.reporting.results_reader`, quietly: the summary names its skips)."""
    records = read_results(path).records
    return bool(records) and records[0].get("task") == "clear"


def run_clear_spec(spec: ClearSpec) -> dict[str, Any]:
    """Runs one clear episode and returns its JSON line; never raises for the episode."""
    t0 = time.perf_counter()
    try:
        config = ClearConfig(
            spec.objects, seed=spec.seed, mu=spec.mu, planner=spec.planner, touching=spec.touching
        )
        record = {**run_clear(config).to_dict(), **spec.keys(time.perf_counter() - t0)}
    except Exception as err:  # an evaluation never loses results
        record = spec.lost(err, time.perf_counter() - t0)
    return record


def _mean_interval(values: list[float]) -> tuple[float, float, float]:
    """Mean and its 95 % normal interval (mean, low, high); nan for no values."""
    if not values:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(values))
    if len(values) < 2:
        return mean, math.nan, math.nan
    half = Z_95 * float(np.std(values, ddof=1)) / math.sqrt(len(values))
    return mean, mean - half, mean + half


def _pct(k: int, n: int) -> str:
    if not n:
        return "-"
    low, high = wilson_interval(k, n)
    return f"{100 * k / n:.0f}% [{100 * low:.0f}-{100 * high:.0f}] ({k}/{n})"


def planner_rows(records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per planner: tables, cleared, picks, good picks, picks/h values, left, off, kinds."""
    rows: dict[str, dict[str, Any]] = {}
    for r in records:
        row = rows.setdefault(
            r["planner"],
            {"tables": 0, "cleared": 0, "picks": 0, "good": 0, "rates": [], "objects": 0,
             "left": 0, "off": 0, "kinds": Counter(), "crashes": 0},
        )  # fmt: skip
        row["tables"] += 1
        row["cleared"] += bool(r["success"])
        row["objects"] += len(r["config"]["objects"])
        row["left"] += len(r["left"])
        row["off"] += len(r["knocked_off"])
        if r.get("failure") and r["failure"]["kind"] == FailureKind.CRASH.value:
            row["crashes"] += 1
            continue
        row["rates"].append(float(r["picks_per_hour"]))
        for p in r["picks"]:
            if not p["success"]:
                row["kinds"][p["failure"]["kind"] if p["failure"] else "none"] += 1
            if p.get("attempted", p["object"] is not None):  # the jaws went for an object
                row["picks"] += 1
                row["good"] += bool(p["success"])
    return rows


def clear_summary(records: list[dict[str, Any]]) -> str:
    """The Markdown summary of a clear evaluation (module doc)."""
    rows = planner_rows(records)
    scenes = len({r["scene"] for r in records})
    lines = [f"# Clearing tables: {scenes} scenes, {len(records)} clear episodes", ""]
    lines += [
        "| planner | tables cleared | per-pick success | picks/h (mean [95 %]) | objects left "
        "| knocked off | pick failures |",
        "|---|---|---|---|---|---|---|",
    ]
    for planner, row in rows.items():
        mean, low, high = _mean_interval(row["rates"])
        rate = "-" if math.isnan(mean) else f"{mean:.0f}"
        if not math.isnan(low):
            rate += f" [{low:.0f}-{high:.0f}]"
        kinds = ", ".join(f"{kind} x{n}" for kind, n in row["kinds"].most_common()) or "-"
        if row["crashes"]:
            kinds += f"; crashed tables x{row['crashes']}"
        lines.append(
            f"| {planner} | {_pct(row['cleared'], row['tables'])} | "
            f"{_pct(row['good'], row['picks'])} | {rate} | {row['left']}/{row['objects']} | "
            f"{row['off']}/{row['objects']} | {kinds} |"
        )
    return "\n".join(lines) + "\n"


def write_clear_summary(records: list[dict[str, Any]], out_path: str | Path) -> dict[str, Path]:
    """Writes the summary Markdown beside ``out_path`` (named with the results' line count
    and SHA-256, written under a temporary name and renamed); returns {"summary": path}."""
    path = summary_paths(out_path)["summary"]
    text = clear_summary(records)
    head, _, rest = text.partition("\n")
    text = f"{head}\n\n{results_provenance(out_path, len(records))}\n{rest}"
    with summary_folder(out_path).updating() as update:
        update.write_text(path.name, text)
    return {"summary": path}
