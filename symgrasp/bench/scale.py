"""Benchmark section `scale`: evaluation throughput, warm episodes, start-up.

Measured side by side in one run (the machine is shared: ratios, not absolute times, are
what carries over):
- episodes per second on one episode list (`OBJECTS` x `TRIALS` poses, planner symmetry,
  mu 1) through the local pool with 1 and with 2 warm worker processes, and their ratio
  (target >= 1.85 on 2 cores), beside the same ratio for pure CPU work (what the shared
  machine lends two processes at that moment); then the same list as Ray tasks on a local
  Ray runtime of 2 CPUs. Each worker first runs one warm-up episode (spawn, imports, GL
  context), timed apart as the start-up; the list's records must be the same on every
  backend but for their wall times (checked and printed);
- the median episode wall time in a warm worker, from the 1-worker run (target <= 0.3 s);
- ``symgrasp plan IMAGE`` on a 640 x 480 image, as a whole process (target <= 0.4 s),
  beside a bare ``python -c pass``.
"""

from __future__ import annotations

import logging
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import cv2

from symgrasp.bench.timing import process_seconds
from symgrasp.running.plan import EvaluationPlan, resolve_objects
from symgrasp.running.workers import WorkerPool
from symgrasp.sim import synthetic
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.spec import EpisodeSpec, run_spec, scene_affinity

OBJECTS = ("box", "ellipse", "sphere", "capsule", "egg")
TRIALS = 2
WARM_SEED = 99  # base seed of the warm-up episodes (not in the timed list)


def run(quick: bool) -> None:
    load = os.getloadavg()[0]
    print(f"(1-minute load average {load:.1f} on {os.cpu_count()} CPUs)")
    specs = _specs(OBJECTS[:3] if quick else OBJECTS, TRIALS, seed=0)
    runs = {f"pool x{jobs}": _pool(specs, jobs) for jobs in (1, 2)}
    ray_run = _ray(specs, 2)
    if ray_run is not None:
        runs["ray x2"] = ray_run
    print(
        f"throughput on {len(specs)} episodes (symmetry, mu 1; {', '.join(specs_objects(specs))})"
    )
    print(f"{'backend':10s}{'start-up [s]':>14s}{'list [s]':>10s}{'episodes/s':>12s}{'ok':>5s}")
    for name, (records, startup, elapsed) in runs.items():
        ok = sum(bool(r.get("success")) for r in records)
        print(f"{name:10s}{startup:14.2f}{elapsed:10.2f}{len(specs) / elapsed:12.2f}{ok:5d}")
    one, two = runs["pool x1"][2], runs["pool x2"][2]
    machine = _machine_parallelism()
    print(
        f"2 workers / 1 worker: {one / two:.2f}x (target >= 1.85 on 2 cores); the machine "
        f"as loaded now runs 2 processes of pure CPU work {machine:.2f}x as fast as 1"
    )
    if "ray x2" in runs:
        print(f"ray x2 / pool x2: {two / runs['ray x2'][2]:.2f}x")
    reference = [_without_wall_times(r) for r in runs["pool x1"][0]]
    same = {
        name: [_without_wall_times(r) for r in rec] == reference
        for name, (rec, _, _) in runs.items()
    }
    print(
        "records identical to pool x1 but for wall times: "
        + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in same.items())
    )
    walls = [r["episode_wall_s"] for r in runs["pool x1"][0]]
    print(
        f"episode wall time in a warm worker: median {statistics.median(walls):.2f} s "
        f"(min {min(walls):.2f}, max {max(walls):.2f}; target <= 0.3 s; where it goes: "
        "bench --only episode)"
    )
    plan_startup(repeats=3 if quick else 7)


def specs_objects(specs: list[EpisodeSpec]) -> list[str]:
    return list(dict.fromkeys(s.object for s in specs))


def _specs(objects: tuple[str, ...], trials: int, seed: int) -> list[EpisodeSpec]:
    resolved = resolve_objects(",".join(objects))
    plan = EvaluationPlan(
        objects=tuple(name for name, _ in resolved),
        concave=tuple(concave for _, concave in resolved),
        trials=trials,
        mus=(1.0,),
        planners=("symmetry",),
        seed=seed,
    )
    return plan.episodes()


def _warm_specs(jobs: int) -> list[EpisodeSpec]:
    return _specs(OBJECTS[:1], jobs, seed=WARM_SEED)


def _pool(specs: list[EpisodeSpec], jobs: int) -> tuple[list[dict], float, float]:
    """The list's records through `WorkerPool`, the start-up [s] (spawn to every worker's
    warm-up episode done) and the list's wall time [s]."""
    t0 = time.perf_counter()
    with WorkerPool(run_spec, jobs, affinity=scene_affinity) as pool:
        _records(pool.imap(_warm_specs(jobs)))
        t1 = time.perf_counter()
        records = _records(pool.imap(specs))
        t2 = time.perf_counter()
    return records, t1 - t0, t2 - t1


def _ray(specs: list[EpisodeSpec], cpus: int) -> tuple[list[dict], float, float] | None:
    """As `_pool`, as Ray tasks on a local runtime (None without Ray)."""
    from symgrasp.running.ray_backend import import_ray, ray_map

    try:
        ray = import_ray()
    except EvaluationError as err:
        print(f"ray: skipped ({err})")
        return None
    t0 = time.perf_counter()
    ray.init(
        num_cpus=cpus, include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING
    )
    try:
        _records(ray_map(run_spec, _warm_specs(cpus), cpus, None, None))
        t1 = time.perf_counter()
        records = _records(ray_map(run_spec, specs, cpus, None, None))
        t2 = time.perf_counter()
    finally:
        ray.shutdown()
    return records, t1 - t0, t2 - t1


def _spin(n: int) -> float:
    """A fixed amount of pure-Python CPU work (n loop iterations); returns a checksum."""
    total = 0.0
    for k in range(n):
        total += k * 1e-9
    return total


def _machine_parallelism(chunks: int = 6, n: int = 3_000_000) -> float:
    """How many times faster 2 warm worker processes do ``chunks`` pieces of pure CPU work
    than 1, now: what the shared machine lends the pool (2.0 on 2 idle cores)."""
    elapsed = {}
    for jobs in (1, 2):
        with WorkerPool(_spin, jobs) as pool:
            list(pool.imap([1000] * jobs))  # spawned and warm
            t0 = time.perf_counter()
            list(pool.imap([n] * chunks))
            elapsed[jobs] = time.perf_counter() - t0
    return elapsed[1] / elapsed[2]


def _records(results: Any) -> list[dict]:
    """The records of a map over episodes; a lost episode is an error here (a benchmark
    of lost episodes measures nothing)."""
    records = list(results)
    lost = [r for r in records if isinstance(r, BaseException)]
    if lost:
        raise RuntimeError(f"bench: {len(lost)} episodes lost: {lost[0]}")
    return records


def _without_wall_times(record: dict) -> dict:
    record = {k: v for k, v in record.items() if k not in ("wall_time", "episode_wall_s")}
    record["phases"] = [{k: v for k, v in p.items() if k != "wall_s"} for p in record["phases"]]
    return record


def plan_startup(repeats: int) -> None:
    """Prints the process wall time of ``symgrasp plan`` on a 640 x 480 image."""
    outline = synthetic.ellipse_outline((320.0, 240.0), (120.0, 75.0), 0.3)
    style = synthetic.SceneStyle(noise_sigma=5.0, gradient=0.2)
    image = synthetic.render([outline], [(40, 90, 210)], style, seed=7)
    script = Path(sys.executable).with_name("symgrasp")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "symgrasp.scripts.cli"]
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "ellipse.png"
        cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        bare, _ = process_seconds([sys.executable, "-c", "pass"], repeats)
        plan, plan_cpu = process_seconds([*command, "plan", str(path)], repeats)
    print(
        f"symgrasp plan on a 640x480 image: {plan:.2f} s process wall time ({plan_cpu:.2f} s "
        f"CPU), median of {repeats} (python -c pass: {bare:.2f} s; target <= 0.4 s)"
    )
