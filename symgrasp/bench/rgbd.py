"""Benchmark section `rgbd`: RGB-D planning in metres and colour alone on a bench.

Timing (medians of wall and of process CPU time; nothing asserted):
    rgbd plan        `plan_rgbd` of a 640 x 480 ray-cast frame (a box and a cylinder on a
                     plane tilted 20 degrees, 1 mm depth noise), the largest object
                     (target <= 50 ms), every object, and the object finder alone;
    process          `symgrasp plan COLOR --depth DEPTH --intrinsics ...` end to end
                     (target <= 0.4 s), without depth on the same colour image, and
                     on each real frame's colour photo (bytecode cached, as installed);
    real frames      `plan_rgbd` of each frame in tests/data/real (largest object).
Accuracy: on the ray-cast frame the plane's normal [deg] and offset [mm], each object's
mask IoU, the cylinder's width and grasp centre [mm]; on the real frames the plane's RMS
residual and the support's noise band [mm], the objects found, and for arc_tote_0 the IoU
of the objects' pixels with the pixels 10 mm or more nearer than the empty tote
(approximate ground truth, tests/data/real/README.md); colour alone: a board among
clutter (`symgrasp.sim.synthetic_bench`, the tests' scene) and the real totes without depth.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from symgrasp.bench.timing import median_cpu_seconds, median_seconds, process_seconds
from symgrasp.planner.depth_image import as_depth, read_depth
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.pipeline import plan_image
from symgrasp.planner.rgbd import plan_rgbd
from symgrasp.planner.rgbd_objects import find_rgbd_objects
from symgrasp.sim import synthetic as syn
from symgrasp.sim.synthetic_bench import ON_BOARD, bench_photo
from symgrasp.sim.synthetic_depth import Box, Cylinder, PlaneScene, render_rgbd

JAWS_M = ParallelJawGripper(jaw_thickness=0.015, jaw_depth=0.025, max_opening=0.1, clearance=0.003)
CYLINDER = Cylinder((-0.09, -0.02), 0.025, 0.07)
SCENE = PlaneScene(objects=(Box((0.03, 0.05), (0.08, 0.04), 0.05, 0.4), CYLINDER))
REAL = Path(__file__).resolve().parents[2] / "tests" / "data" / "real"
REAL_FRAMES = ("arc_tote_0", "arc_tote_1", "pcl_floor_bottles", "pcl_floor_laptop")
GROUND_TRUTH_NEARER_M = 0.01  # arc_tote_0: nearer than the empty tote by this much


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def _synthetic(repeats: int) -> None:
    color, depth, labels = render_rgbd(SCENE, noise_m=0.001, seed=1)
    k = SCENE.intrinsics
    jobs = {
        "largest object": lambda: plan_rgbd(color, depth, k, gripper=JAWS_M),
        "every object": lambda: plan_rgbd(color, depth, k, gripper=JAWS_M, all_objects=True),
        "objects alone": lambda: find_rgbd_objects(color, as_depth(depth), k),
    }
    print(f"640x480 RGB-D frame -> grasps in metres, medians of {repeats} [ms]")
    print(f"(1-minute load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs)")
    for name, job in jobs.items():
        wall, cpu = median_seconds(job, repeats), median_cpu_seconds(job, repeats)
        target = (
            f" = {cpu / 0.050:.2f} x the 50 ms target (CPU)" if name == "largest object" else ""
        )
        print(f"  {name:15s} wall {1e3 * wall:7.1f}  CPU {1e3 * cpu:7.1f}{target}")
    plan = plan_rgbd(color, depth, k, gripper=JAWS_M, all_objects=True)
    angle = np.degrees(np.arccos(min(1.0, float(plan.plane.normal_opt @ SCENE.normal_opt))))
    print(
        f"  plane: normal off by {angle:.3f} deg, offset off by "
        f"{1e3 * abs(plan.plane.offset_m - SCENE.offset_m):.2f} mm, residual "
        f"{1e3 * plan.plane.residual_m:.2f} mm (1 mm noise)"
    )
    for obj in plan.objects:
        mask = obj.plan.silhouette.material_mask
        ious = [_iou(mask, labels == j) for j in range(len(SCENE.objects))]
        j = int(np.argmax(ious))
        line = f"  object {obj.plan.index} = truth {j}: mask IoU {ious[j]:.4f}"
        if j == 1 and obj.metric:
            best = obj.metric[0]
            truth = (SCENE.T_cam_plane @ [*CYLINDER.centre, best.top_m / 2, 1.0])[:3]
            line += (
                f", cylinder width {1e3 * best.width_m:.2f} mm (true 50), centre off by "
                f"{1e3 * np.linalg.norm(best.center_opt - truth):.2f} mm"
            )
        print(line)


def _process(repeats: int) -> None:
    color, depth, _ = render_rgbd(SCENE, noise_m=0.001, seed=1)
    with tempfile.TemporaryDirectory() as folder:
        image, depth_png = Path(folder) / "color.png", Path(folder) / "depth.png"
        cv2.imwrite(str(image), cv2.cvtColor(color, cv2.COLOR_RGB2BGR))
        cv2.imwrite(str(depth_png), np.round(depth * 1000).astype(np.uint16))
        k = SCENE.intrinsics
        script = Path(sys.executable).with_name("symgrasp")
        command = (
            [str(script)] if script.exists() else [sys.executable, "-m", "symgrasp.scripts.cli"]
        )
        base = [*command, "plan", str(image)]
        rgbd = [*base, "--depth", str(depth_png), "--intrinsics", f"{k.fx},{k.fy},{k.cx},{k.cy}"]
        runs = [("with --depth", rgbd), ("colour alone", base)]
        if REAL.is_dir():  # real photos: the segmentation cuts their regions apart
            runs += [
                (f"on {name}.color.png", [*command, "plan", str(REAL / f"{name}.color.png")])
                for name in REAL_FRAMES
            ]
        for name, argv in runs:
            try:
                wall, cpu = process_seconds(argv, repeats)
            except subprocess.CalledProcessError as error:  # no object found: it says so
                print(f"  `symgrasp plan` {name}: exit {error.returncode}")
                continue
            print(
                f"  `symgrasp plan` {name}: {wall:.3f} s wall = {wall / 0.4:.2f} x the 0.4 s "
                f"target; CPU {cpu:.3f} s"
            )


def _real(repeats: int) -> None:
    if not REAL.is_dir():
        print(f"  real frames: {REAL} not found (a source checkout has them), skipped")
        return
    print("real frames (tests/data/real): plan of the largest object [ms], plane, objects")
    for name in REAL_FRAMES:
        meta = json.loads((REAL / f"{name}.intrinsics.json").read_text())
        color = cv2.cvtColor(cv2.imread(str(REAL / f"{name}.color.png")), cv2.COLOR_BGR2RGB)
        depth = read_depth(REAL / f"{name}.depth.png", meta["depth_scale"])
        k = (meta["fx"], meta["fy"], meta["cx"], meta["cy"])
        job = lambda c=color, d=depth, k=k: plan_rgbd(c, d, k, gripper=JAWS_M)  # noqa: E731
        wall = median_seconds(job, repeats)
        plan = plan_rgbd(color, depth, k, gripper=JAWS_M, all_objects=True)
        whole = [o for o in plan.objects if not o.plan.partly_visible]
        line = (
            f"  {name:18s} {1e3 * wall:6.0f} ms; plane residual {1e3 * plan.plane.residual_m:.1f}"
            f" mm, band {1e3 * plan.band_m:.1f} mm, relief {1e3 * plan.relief_m:.1f} mm; "
            f"{len(whole)} object(s) ({len(plan.objects) - len(whole)} partly visible)"
        )
        background = REAL / f"{name}.background.depth.png"
        if background.exists():
            iou = _tote_iou(plan, depth, background, meta)
            line += f"; objects' IoU with the empty-tote difference {iou:.3f}"
        print(line)
        try:
            colour = plan_image(color, all_objects=True)
            print(f"    colour alone: {colour.method}, {len(colour.objects)} object(s)")
        except PlannerError as err:
            print(f"    colour alone: {err}")


def _tote_iou(plan, depth: np.ndarray, background: Path, meta: dict) -> float:
    """IoU of the planned objects' pixels with those nearer than the empty view by
    `GROUND_TRUTH_NEARER_M` (both valid), within the objects' and truth's common box."""
    empty = read_depth(background, meta["depth_scale"])
    truth = np.nan_to_num(empty - depth, nan=0.0) >= GROUND_TRUTH_NEARER_M
    truth = cv2.morphologyEx(truth.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
    found = np.zeros_like(truth)
    for obj in plan.objects:
        found |= obj.plan.silhouette.material_mask
    hull = np.zeros(truth.shape, np.uint8)  # the tote: the support's extent
    points = cv2.findNonZero(found.astype(np.uint8))
    cv2.fillConvexPoly(hull, cv2.convexHull(points), 1)
    inside = hull.astype(bool)
    return _iou(found & inside, truth & inside)


def _bench_colour() -> None:
    image = bench_photo()
    wall = median_seconds(lambda: plan_image(image, all_objects=True), 3)
    result = plan_image(image, all_objects=True)
    errors = [
        min(syn.distance_to_outline(o.silhouette.boundary, t).mean() for t in ON_BOARD)
        for o in result.objects
    ]
    print(
        f"colour alone, a board among clutter: {result.method}, {len(result.objects)} object(s),"
        f" outline error {', '.join(f'{e:.2f}' for e in errors)} px, {1e3 * wall:.0f} ms"
    )


def run(quick: bool) -> None:
    repeats = 3 if quick else 9
    _synthetic(repeats)
    _process(3 if quick else 7)
    _real(1 if quick else 3)
    _bench_colour()
