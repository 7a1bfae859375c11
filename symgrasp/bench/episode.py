"""Benchmark section `episode`: wall time of headless episodes (no video), where it goes.

In this process, after one warm-up episode (imports, GL context: a warm worker): the
symmetry planner on a few objects and seeds, each object's seeds run after one episode of
it at `WARM_SEED` (`_first_of`: its scene compiled and its render context made, as an
evaluation's worker runs an object's trials one after another), the median episode wall
and CPU time of these warm episodes (target at most 0.25 s) with the median wall and
simulated time of each phase and the scene build and settle time outside the phases, and
the median of the first episodes apart; the same episodes' breakdown beside the floor;
two workers against one (`throughput`); then a profile of a few more warm episodes
(`PROFILED`: the inclusive time of the functions the time goes to, per episode);
then the hard suite (``symgrasp evaluate --suite hard`` on `HARD_OBJECTS` at 0.3 kg)
beside the default suite on the same objects, both in one warm worker (its first episode
dropped); then the cold load time of a mesh file (`symgrasp.sim.objects.load_object`: rest poses,
CoACD into an empty cache, MJCF) and of its rest-pose search alone, by face count (noisy
icospheres of 5k to 327k faces).
"""

from __future__ import annotations

import contextlib
import cProfile
import json
import os
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from symgrasp.controllers.sequence import PHASES
from symgrasp.tasks.episode import EpisodeConfig, run_episode

OBJECTS = ("box", "ellipse", "smile", "sphere", "apple")
THROUGHPUT_OBJECTS = (
    "box", "ellipse", "smile", "sphere", "apple", "egg", "star", "capsule", "kidney", "pear"
)  # fmt: skip
HARD_OBJECTS = "box,ellipse,smile,sphere,apple,novel:2"
WARM_SEED = 99  # the warm-up episode's seed
# (file suffix, function) -> what it stands for; inclusive times (mj_step is also inside
# settling and the phases)
PROFILED = {
    ("sim/compose.py", "build_scene"): "scene build (MJCF, compile)",
    ("sim/scene.py", "settle"): "settling before the robot moves",
    ("sim/render.py", "_render"): "rendering the wrist images",
    ("planner/silhouette.py", "find_silhouettes"): "silhouettes",
    ("controllers/ik.py", "path"): "IK paths (closed form)",
    ("~", "<built-in method mujoco._functions.mj_step>"): "physics (mj_step)",
    ("symgrasp/tasks/episode.py", "monitor"): "monitors (every step)",
}


def run(quick: bool) -> None:
    objects = OBJECTS[:2] if quick else OBJECTS
    seeds = range(1 if quick else 2)
    run_episode(EpisodeConfig(object=OBJECTS[0], seed=WARM_SEED))  # warm: imports, GL context
    records, cpus, firsts = [], [], []
    for name in objects:
        if name != OBJECTS[0]:
            firsts.append(_first_of(name))
        for seed in seeds:
            c0 = time.process_time()
            records.append(run_episode(EpisodeConfig(object=name, seed=seed)))
            cpus.append(time.process_time() - c0)
    walls = [r.wall_time for r in records]
    successes = sum(r.success for r in records)
    print(
        f"episode wall time, warm process and scene: median {statistics.median(walls):.2f} s "
        f"over {len(records)} episodes ({', '.join(objects)}; {successes} succeeded), "
        f"min {min(walls):.2f} s, max {max(walls):.2f} s; CPU time median "
        f"{statistics.median(cpus):.2f} s (target <= 0.25 s)"
    )
    print(
        f"  the first episode of an object (its scene compiled, its render context made; "
        f"not in the median above): median {statistics.median(firsts):.2f} s over "
        f"{len(firsts)} ({', '.join(objects[1:])})"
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
    breakdown(objects, seeds)
    throughput(quick)
    profile(objects[:2])
    hard_suite(quick)
    mesh_loads(quick)


def _first_of(name: str) -> float:
    """Wall time [s] of an episode of `name` at `WARM_SEED`, run before the object's timed
    episodes as an evaluation's worker runs an object's trials one after another (the
    scene cache keeps the last `symgrasp.sim.scene_cache.CACHED_SCENES`): its scene
    compiled, its render context made unless cached."""
    return run_episode(EpisodeConfig(object=name, seed=WARM_SEED)).wall_time


def breakdown(objects: tuple[str, ...], seeds: range) -> None:
    """Prints each phase's median wall time beside its floor: its simulated time at the
    physics' own real-time factor (the settled scene stepped alone, `_physics_rtf`),
    plus its wrist images at the cost of one image alone, plus the planner's own time
    (`plan`); and what the episode's own stepping (the control loop's physics with the
    arm moving and the pads in contact, monitors included) took in that phase. Each
    object's first episode (`_first_of`) runs before its seeds and is not counted."""
    counts: list[dict[str, list[float]]] = []
    records = []
    with _counting(counts):
        for name in objects:
            counts.append({})
            _first_of(name)
            counts.pop()
            for seed in seeds:
                counts.append({})
                records.append(run_episode(EpisodeConfig(object=name, seed=seed)))
    rtf, image_s = _physics_rtf(), _image_seconds()
    print(
        f"  the floor: physics alone {rtf:.0f} x real time, one wrist image "
        f"{1e3 * image_s:.1f} ms (medians, this machine now)"
    )
    columns = ("wall", "floor", "sim/rtf", "images", "planner", "stepped")
    print(f"  {'phase':<14}" + "".join(f"{c:>9}" for c in columns))
    rows = [("build + settle", None)] + [(name, name) for name in PHASES]
    totals = np.zeros(len(columns))
    for label, name in rows:
        values = []
        for record, count in zip(records, counts, strict=True):
            if name is None:
                sim = record.settle_time
                wall = record.wall_time - sum(p["wall_s"] for p in record.phases)
            else:
                logs = [p for p in record.phases if p["name"] == name]
                if not logs:
                    continue
                sim, wall = logs[0]["sim_s"], logs[0]["wall_s"]
            images = len(count.get(name, [])) * image_s
            plan = sum(count.get("planner", [])) if name == "plan" else 0.0
            stepped = sum(count.get(f"step {name}", []))
            values.append((wall, sim / rtf + images + plan, sim / rtf, images, plan, stepped))
        if values:
            med = np.median(np.array(values), axis=0)
            totals += med
            print(f"  {label:<14}" + "".join(f"{v:9.3f}" for v in med))
    print(f"  {'sum':<14}" + "".join(f"{v:9.3f}" for v in totals))


@contextlib.contextmanager
def _counting(counts: list[dict[str, list[float]]]):
    """Counts the wrist images of each phase, the planner's time and each phase's
    stepping (`Rig.step`) into ``counts[-1]``."""
    from symgrasp.controllers import sequence
    from symgrasp.controllers.rig import Rig
    from symgrasp.sim.render import SceneRenderer
    from symgrasp.tasks.episode import GraspEpisode

    phase = [""]
    run_phase, wrist_rgb, plan = sequence.run_phase, SceneRenderer.wrist_rgb, GraspEpisode.plan
    step = Rig.step

    def counted_phase(rig, state, name, method, limit):
        phase[0] = name
        return run_phase(rig, state, name, method, limit)

    def counted_rgb(self, *args, **kwargs):
        counts[-1].setdefault(phase[0], []).append(1.0)
        return wrist_rgb(self, *args, **kwargs)

    def timed_step(self):
        t0 = time.perf_counter()
        try:
            step(self)
        finally:
            counts[-1].setdefault(f"step {phase[0]}", []).append(time.perf_counter() - t0)

    def timed_plan(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return plan(self, *args, **kwargs)
        finally:
            counts[-1].setdefault("planner", []).append(time.perf_counter() - t0)

    sequence.run_phase, SceneRenderer.wrist_rgb, GraspEpisode.plan = (
        counted_phase,
        counted_rgb,
        timed_plan,
    )
    Rig.step = timed_step
    try:
        yield
    finally:
        sequence.run_phase, SceneRenderer.wrist_rgb, GraspEpisode.plan = (
            run_phase,
            wrist_rgb,
            plan,
        )
        Rig.step = step


def _physics_rtf() -> float:
    """Simulated over wall time of the settled box scene stepped alone (2 s, home)."""
    from symgrasp.sim.objects import load_object
    from symgrasp.sim.scene_cache import episode_scene, scene_key

    scene = episode_scene(load_object("box"), scene_key("box"), 1.0, 0)
    scene.settle(2.0)
    steps = round(2.0 / scene.model.opt.timestep)
    t0 = time.perf_counter()
    scene.step(steps)
    return 2.0 / (time.perf_counter() - t0)


def _image_seconds() -> float:
    """Median wall time of one planner's wrist image of the box scene [s]."""
    from symgrasp.bench.timing import median_seconds
    from symgrasp.sim.objects import load_object
    from symgrasp.sim.render import PLANNER_SAMPLES, SceneRenderer
    from symgrasp.sim.scene_cache import episode_scene, scene_key

    scene = episode_scene(load_object("box"), scene_key("box"), 1.0, 0)
    renderer = SceneRenderer(scene, samples=PLANNER_SAMPLES)
    try:
        return median_seconds(renderer.wrist_rgb, repeats=9)
    finally:
        renderer.close()


def throughput(quick: bool, rounds: int = 3) -> None:
    """Prints 1 against 2 warm workers on `THROUGHPUT_OBJECTS` x 2 trials (20 episodes)
    beside the machine's own two-process ceiling (`symgrasp.bench.scale`), measured right
    before each list: `rounds` rounds in turn (the other sessions' load swings within
    minutes), then the medians and the ratio as a share of its ceiling."""
    from symgrasp.bench.scale import _machine_parallelism, _pool, _specs

    objects = THROUGHPUT_OBJECTS[:3] if quick else THROUGHPUT_OBJECTS
    specs = _specs(objects, 2, seed=0)
    ratios, ceilings = [], []
    for k in range(1 if quick else rounds):
        ceiling = _machine_parallelism()
        one = _pool(specs, 1)[2]
        two = _pool(specs, 2)[2]
        ratios.append(one / two)
        ceilings.append(ceiling)
        print(
            f"  {len(specs)} episodes, round {k + 1}: 1 worker {one:.1f} s, 2 workers "
            f"{two:.1f} s: {one / two:.2f}x beside the machine's two-process ceiling "
            f"{ceiling:.2f}x (load {os.getloadavg()[0]:.1f})"
        )
    share = [r / c for r, c in zip(ratios, ceilings, strict=True)]
    print(
        f"  2 workers / 1: median {statistics.median(ratios):.2f}x (target >= 1.85), the "
        f"ceiling's median {statistics.median(ceilings):.2f}x; ratio / ceiling median "
        f"{statistics.median(share):.2f}"
    )


def profile(objects: tuple[str, ...]) -> None:
    """Prints where the wall time of warm episodes goes (`PROFILED`, per episode)."""
    profiler = cProfile.Profile()
    elapsed = 0.0
    for name in objects:
        _first_of(name)
        t0 = time.perf_counter()
        profiler.enable()
        run_episode(EpisodeConfig(object=name, seed=1))
        profiler.disable()
        elapsed += time.perf_counter() - t0
    per_episode = elapsed / len(objects)
    stats = pstats.Stats(profiler).stats  # (file, line, function) -> (.., .., .., cumulative, ..)
    print(f"  profile of {len(objects)} warm episodes: {per_episode:.2f} s each (profiled)")
    for (suffix, function), label in PROFILED.items():
        spent = sum(
            value[3]
            for (path, _, name), value in stats.items()
            if name == function and path.endswith(suffix)
        ) / len(objects)
        print(f"    {label:<34} {spent:6.3f} s  {100 * spent / per_episode:4.0f} %")


def hard_suite(quick: bool) -> None:
    """Prints the median episode wall time of the hard suite beside the default suite's on
    the same objects (``symgrasp evaluate`` in one worker, its cold first episode
    dropped)."""
    objects = "box,smile,novel:1" if quick else HARD_OBJECTS
    script = Path(sys.executable).with_name("symgrasp")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "symgrasp.scripts.cli"]
    medians = {}
    with tempfile.TemporaryDirectory() as scratch:
        for suite in ("default", "hard"):
            out = Path(scratch) / f"{suite}.jsonl"
            args = ["evaluate", "--suite", suite, "--objects", objects, "--trials", "1"]
            args += ["--mass", "0.3", "--out", str(out)]
            subprocess.run([*command, *args], check=True, capture_output=True)
            lines = out.read_text().splitlines()[1:]
            records = [json.loads(line) for line in lines]
            medians[suite] = statistics.median(r["episode_wall_s"] for r in records)
            ok = sum(r["success"] for r in records)
            print(
                f"{suite} suite ({objects}, 0.3 kg): median episode wall time "
                f"{medians[suite]:.2f} s over {len(records)} warm episodes ({ok} succeeded)"
            )
    print(f"hard / default: {medians['hard'] / medians['default']:.2f}x")


def mesh_loads(quick: bool) -> None:
    """Prints the cold load time of noisy icosphere mesh files by face count."""
    import numpy as np
    import trimesh

    from symgrasp.sim import rest_poses
    from symgrasp.sim.objects import load_object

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
