"""Benchmark section `sim`: physics speed, wrist-camera frame rate, scene build times.

- Physics real-time factor of the full scene (robot, table, one object and the arm moving
  under deterministic sinusoidal targets, no rendering): simulated time / wall time
  (target >= 50); also per second of process CPU time, which a loaded machine inflates
  less.
- Wrist camera RGB frames per second at its 640 x 480 resolution (EGL, reused renderer).
- Scene build time for a non-convex mesh file (a ring written to a temporary STL): with
  an empty decomposition cache (CoACD runs) and again with the cache filled, side by side.
  A temporary ``SYMGRASP_CACHE`` keeps the user's cache untouched.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

import symgrasp.sim  # noqa: F401  (sets MUJOCO_GL before mujoco loads)
from symgrasp.bench.timing import median_cpu_seconds, median_seconds
from symgrasp.sim.compose import build_scene
from symgrasp.sim.objects import load_object
from symgrasp.sim.render import SceneRenderer, wrist_resolution

PHYSICS_SECONDS = 2.0  # simulated time per real-time-factor sample [s]
RTF_TARGET = 50.0


def run(quick: bool) -> None:
    repeats = 3 if quick else 7
    load = os.getloadavg()[0]
    print(f"(1-minute load average {load:.1f} on {os.cpu_count()} CPUs: times scale with it)")
    _physics(repeats)
    _camera(repeats=5 if quick else 21)
    _build()


def _physics(repeats: int) -> None:
    print(f"physics, {PHYSICS_SECONDS:.0f} s simulated per sample, medians of {repeats}")
    for name in ("box", "egg", "u_shape"):
        scene = build_scene([load_object(name)], mu=0.5, seed=0)
        scene.settle()
        home = scene.home_ctrl
        wave = np.array([0.3, -0.3, 0.05, 0.5, -0.02])
        steps = round(PHYSICS_SECONDS / scene.model.opt.timestep)

        def simulate(scene=scene, home=home, wave=wave, steps=steps) -> None:
            for i in range(steps):
                scene.data.ctrl[:] = home + wave * np.sin(2 * np.pi * 0.5 * i * 2e-3)
                scene.step()

        t = median_seconds(simulate, repeats, warmup=0)
        t_cpu = median_cpu_seconds(simulate, repeats, warmup=0)
        print(
            f"  {name:10s} real-time factor {PHYSICS_SECONDS / t:7.1f}"
            f" (per CPU second {PHYSICS_SECONDS / t_cpu:7.1f})"
            f"   ({scene.model.ngeom} geoms; target >= {RTF_TARGET:.0f})"
        )


def _camera(repeats: int) -> None:
    scene = build_scene([load_object("egg")], mu=0.5, seed=0)
    renderer = SceneRenderer(scene)
    t_first = time.perf_counter()
    renderer.wrist_rgb()  # creates the GL context
    t_first = time.perf_counter() - t_first
    t_rgb = median_seconds(renderer.wrist_rgb, repeats)
    t_depth = median_seconds(renderer.wrist_depth, repeats)
    t_scene = median_seconds(renderer.scene_rgb, max(3, repeats // 3))
    width, height = wrist_resolution(scene.model)
    print(f"wrist camera {width}x{height}, medians of {repeats}")
    print(f"  RGB {1 / t_rgb:7.1f} frames/s   depth {1 / t_depth:7.1f} frames/s")
    print(f"  first frame (GL context) {t_first:.2f} s; scene camera 1280x720 {1 / t_scene:.1f} /s")
    renderer.close()


def _build() -> None:
    ring = trimesh.creation.annulus(r_min=0.02, r_max=0.04, height=0.03, sections=48)
    old = os.environ.get("SYMGRASP_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["SYMGRASP_CACHE"] = str(Path(tmp) / "cache")
        path = Path(tmp) / "ring.stl"
        ring.export(path)

        def build() -> float:
            t0 = time.perf_counter()
            build_scene([load_object(path)], mu=0.5, seed=0)
            return time.perf_counter() - t0

        try:
            cold = build()
            warm = float(np.median([build() for _ in range(3)]))
        finally:
            if old is None:
                os.environ.pop("SYMGRASP_CACHE")
            else:
                os.environ["SYMGRASP_CACHE"] = old
    print("scene build with a non-convex mesh file (ring, CoACD)")
    print(f"  empty cache {cold:7.2f} s   cached {warm:7.3f} s   ratio {cold / warm:6.1f}x")
