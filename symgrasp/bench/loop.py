"""Benchmark section `loop`: the closed loop's cost (issue 20), side by side in one run.

In this process, after one warm-up episode of each kind (imports, GL contexts): on a few
objects and seeds, each (object, seed) run in turn as the static episode (still, open
loop), the closed loop on the still object and the closed loop on a belt (`BELT`), so a
change of load touches all three alike. Printed: the median find + track time per
registered wall frame (after its render; the issue's target is 15 ms) over every frame of
the closed-loop episodes, the median episode wall and simulated time of each kind, and the
median of the per-pair wall ratios closed / static (the target: at most 2x), with the
successes of each kind.
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from symgrasp.tasks.episode import EpisodeConfig, GraspEpisode

OBJECTS = ("egg", "box", "ellipse", "smile", "sphere")
BELT = "conveyor:0.04,0.02"
WARM_SEED = 99
KINDS = {
    "static (still, open loop)": {"loop": "open"},
    "closed loop, still": {"loop": "closed"},
    f"closed loop, belt {BELT}": {"loop": "closed", "motion": BELT},
}


def _episode(name: str, seed: int, options: dict) -> tuple[float, float, bool, list[float]]:
    """(wall [s], simulated [s], success, find + track times [ms]) of one episode."""
    episode = GraspEpisode(EpisodeConfig(object=name, seed=seed, **options))
    t0 = time.perf_counter()
    record = episode.run()
    wall = time.perf_counter() - t0
    closed = episode.dynamics.closed if episode.dynamics is not None else None
    frames = [] if closed is None else list(closed.log.frame_ms)
    return wall, float(record.to_dict()["sim_time"]), bool(record.success), frames


def run(quick: bool) -> None:
    objects = OBJECTS[:2] if quick else OBJECTS
    seeds = range(1 if quick else 2)
    for options in KINDS.values():
        _episode(OBJECTS[0], WARM_SEED, options)
    runs: dict[str, list] = {kind: [] for kind in KINDS}
    frame_ms: list[float] = []
    for name in objects:
        for seed in seeds:
            for kind, options in KINDS.items():
                wall, sim, ok, frames = _episode(name, seed, options)
                runs[kind].append((wall, sim, ok))
                frame_ms += frames
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(
        f"find + track per registered frame: median {statistics.median(frame_ms):.1f} ms, "
        f"90th percentile {np.percentile(frame_ms, 90):.1f} ms over {len(frame_ms)} frames "
        "(target <= 15 ms)"
    )
    static = [wall for wall, _, _ in runs[next(iter(KINDS))]]
    print(f"{'episode':<40} {'wall [s]':>9} {'sim [s]':>8} {'closed/static':>14} {'ok':>6}")
    for kind, rows in runs.items():
        walls = [wall for wall, _, _ in rows]
        ratio = statistics.median(w / s for w, s in zip(walls, static, strict=True))
        print(
            f"{kind:<40} {statistics.median(walls):9.2f} "
            f"{statistics.median(sim for _, sim, _ in rows):8.2f} {ratio:13.2f}x "
            f"{sum(ok for _, _, ok in rows):>3}/{len(rows)}"
        )
