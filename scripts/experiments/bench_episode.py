"""Benchmark section `episode`: wall time of headless episodes (no video), per phase.

Runs the symmetry planner on a few objects and seeds and prints the median episode wall
time (target: at most 5 s here) with the median wall and simulated time of each phase,
plus the scene build and settle time outside the phases.
"""

from __future__ import annotations

import statistics

from controllers.sequence import PHASES
from scripts.experiments.episode import EpisodeConfig, run_episode

OBJECTS = ("box", "ellipse", "smile", "sphere", "apple")


def run(quick: bool) -> None:
    objects = OBJECTS[:2] if quick else OBJECTS
    seeds = range(1 if quick else 2)
    records = [
        run_episode(EpisodeConfig(object=name, seed=seed)) for name in objects for seed in seeds
    ]
    walls = [r.wall_time for r in records]
    successes = sum(r.success for r in records)
    print(
        f"episode wall time: median {statistics.median(walls):.2f} s over {len(records)} "
        f"episodes ({', '.join(objects)}; {successes} succeeded), "
        f"min {min(walls):.2f} s, max {max(walls):.2f} s (target <= 5 s)"
    )
    outside = [r.wall_time - sum(p["wall_s"] for p in r.phases) for r in records]
    print(f"  {'build + settle':<14} wall {statistics.median(outside):6.3f} s")
    for name in PHASES:
        logs = [p for r in records for p in r.phases if p["name"] == name]
        if logs:
            wall = statistics.median(p["wall_s"] for p in logs)
            sim = statistics.median(p["sim_s"] for p in logs)
            print(f"  {name:<14} wall {wall:6.3f} s   simulated {sim:5.2f} s")
    rtf = statistics.median(r.sim_time / r.wall_time for r in records)
    print(f"  simulated / wall time: median {rtf:.1f}")
