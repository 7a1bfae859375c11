"""Benchmark section `episode`: wall time of headless episodes (no video), per phase.

Runs the symmetry planner on a few objects and seeds and prints the median episode wall
time (target: at most 5 s here) with the median wall and simulated time of each phase,
plus the scene build and settle time outside the phases; then the cold load time of a
mesh file (`sim.objects.load_object`: rest poses, CoACD into an empty cache, MJCF) and of
its rest-pose search alone, by face count (noisy icospheres of 5k to 327k faces).
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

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
    mesh_loads(quick)


def mesh_loads(quick: bool) -> None:
    """Prints the cold load time of noisy icosphere mesh files by face count."""
    import numpy as np
    import trimesh

    from sim import rest_poses
    from sim.objects import load_object

    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as scratch:
        previous = os.environ.get("SYMGRASP_CACHE")
        os.environ["SYMGRASP_CACHE"] = str(Path(scratch) / "cache")  # cold CoACD
        try:
            for subdivisions in (4, 5) if quick else (4, 5, 6, 7):
                mesh = trimesh.creation.icosphere(subdivisions, 0.03)
                noise = 1 + 0.002 * rng.standard_normal(len(mesh.vertices))
                mesh = trimesh.Trimesh(mesh.vertices * noise[:, None], mesh.faces)
                path = Path(scratch) / f"sphere{subdivisions}.stl"
                mesh.export(path)
                t0 = time.perf_counter()
                rest_poses.stable_quats(mesh.vertices - mesh.center_mass)
                t1 = time.perf_counter()
                load_object(path)
                t2 = time.perf_counter()
                print(
                    f"mesh load: {len(mesh.faces):7d} faces: load_object {t2 - t1:6.2f} s "
                    f"(rest-pose search alone {t1 - t0:5.2f} s)"
                )
        finally:
            if previous is None:
                os.environ.pop("SYMGRASP_CACHE", None)
            else:
                os.environ["SYMGRASP_CACHE"] = previous
