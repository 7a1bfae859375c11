"""Benchmark section `vision`: 640 x 480 image -> ranked grasps, and parallax heights.

Timing (medians of wall time, side by side in one run; for the two paths also of process
CPU time, which a loaded machine inflates less):
    silhouette path  `plan_image(image, gripper)`: silhouette, fit, grasps (target
                     <= 10 ms), with its stages alone, and the silhouette without
                     the segmentation of touching objects (its cost on one object);
    snake path       `plan_image(image, gripper, use_snake=True)` (target <= 100 ms),
                     with the snake alone;
    parallax         `height_from_parallax` from two and from three views.
Accuracy on the same synthetic scenes (known outlines, `scripts/synthetic.py`): mean and
max distance of each outline to the truth [px], and the error of the parallax height of
planar contours seen from 0.3 m after 2 cm motions, from rendered and extracted views [mm].
"""

from __future__ import annotations

import os

import numpy as np

from symgrasp.bench.timing import median_cpu_seconds, median_seconds
from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera, look_at
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.parallax import height_from_parallax
from symgrasp.planner.pipeline import plan_image
from symgrasp.planner.silhouette import SilhouetteConfig, find_silhouettes
from symgrasp.planner.snake import implode
from symgrasp.planner.spline_fit import SMOOTHING_IMAGE
from symgrasp.sim import synthetic as syn

GRIPPER_PX = ParallelJawGripper(jaw_thickness=8, jaw_depth=24, max_opening=400, clearance=3)
STYLES = {
    "clean": syn.SceneStyle(),
    "noise 10": syn.SceneStyle(noise_sigma=10.0),
    "shadow+light+texture": syn.SceneStyle(
        gradient=0.4, texture=10.0, shadow=0.35, blur_sigma=1.2, noise_sigma=8.0
    ),
}
EYE = np.array([0.0, 0.0, 0.3])
UNSPLIT = SilhouetteConfig(segmentation=None)  # touching objects not cut apart
MOTIONS = [(0.0, 0.0, 0.0), (0.02, 0.0, 0.0), (0.0, 0.02, 0.0)]


def _scene(style_name: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    outline = syn.random_blob(rng)
    colour = (200.0, 60.0, 40.0) if seed % 2 else (40.0, 90.0, 210.0)
    return syn.render([outline], [colour], STYLES[style_name], seed=seed), outline


def _timing(repeats: int) -> None:
    image, _ = _scene("shadow+light+texture", 3)
    sil = find_silhouettes(image)[0]
    contour = Contour.fit(sil.boundary, smoothing=SMOOTHING_IMAGE)
    jobs = {
        "silhouette": lambda: find_silhouettes(image),
        "no segmentation": lambda: find_silhouettes(image, UNSPLIT),
        "fit": lambda: Contour.fit(sil.boundary, smoothing=SMOOTHING_IMAGE),
        "grasps": lambda: find_grasps(contour, GRIPPER_PX),
        "silhouette path": lambda: plan_image(image, gripper=GRIPPER_PX),
        "snake": lambda: implode(image),
        "snake path": lambda: plan_image(image, gripper=GRIPPER_PX, use_snake=True),
    }
    times = {name: median_seconds(job, repeats) for name, job in jobs.items()}
    print(f"640x480 image -> ranked parallel-jaw grasps, median wall time of {repeats} [ms]")
    print(f"(1-minute load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs)")
    print("".join(f"{name:>17s}" for name in times))
    print("".join(f"{1e3 * t:17.2f}" for t in times.values()))
    print(
        f"  segmentation (touching objects cut apart) on one object: "
        f"{times['silhouette'] / times['no segmentation']:.2f} x the silhouette without it"
    )
    for name, target in (("silhouette path", 0.010), ("snake path", 0.100)):
        cpu = median_cpu_seconds(jobs[name], repeats)
        print(
            f"  {name}: {1e3 * times[name]:.1f} ms wall = {times[name] / target:.2f} x target; "
            f"CPU time {1e3 * cpu:.1f} ms = {cpu / target:.2f} x target"
        )


def _accuracy(seeds: range) -> None:
    print(f"outline accuracy over {len(seeds)} random blobs per style [px]: mean (max)")
    print(f"{'style':24s}{'silhouette':>18s}{'snake':>18s}")
    for name in STYLES:
        sil_err, snake_err = [], []
        for seed in seeds:
            image, outline = _scene(name, seed)
            sil = find_silhouettes(image)[0]
            sil_err.append(syn.distance_to_outline(sil.boundary, outline))
            result = implode(image)
            if result.converged:
                snake_err.append(syn.distance_to_outline(result.contour.sample(400)[1], outline))
        cells = [
            f"{np.mean([e.mean() for e in errs]):9.3f} ({max(e.max() for e in errs):5.2f})"
            if errs
            else f"{'failed':>17s}"
            for errs in (sil_err, snake_err)
        ]
        failed = len(seeds) - len(snake_err)
        note = f"  snake failed {failed}/{len(seeds)}" if failed else ""
        print(f"{name:24s}" + "".join(f"{c:>18s}" for c in cells) + note)


def _blob_3d(height: float, n: int) -> np.ndarray:
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 0.045 * (1 + 0.15 * np.cos(3 * th + 0.4) + 0.05 * np.cos(2 * th))
    return np.column_stack(
        [0.01 + r * np.cos(th), -0.015 + 0.8 * r * np.sin(th), np.full(n, height)]
    )


def _parallax(repeats: int, heights: tuple[float, ...]) -> None:
    cameras = [
        PinholeCamera.from_fovy(640, 480, 60.0, look_at(EYE + m, EYE + m - [0, 0, 0.3]))
        for m in MOTIONS
    ]
    errors, timed = [], None
    for k, height in enumerate(heights):
        curves = []
        for view, cam in enumerate(cameras):
            image = syn.render(
                [cam.project(_blob_3d(height, 3000))],
                [(200, 60, 40)],
                syn.SceneStyle(noise_sigma=6.0, blur_sigma=1.0),
                seed=10 * k + view,
            )
            contour = Contour.fit(find_silhouettes(image)[0].boundary, smoothing=SMOOTHING_IMAGE)
            curves.append(contour.sample(200 if view == 0 else 800)[1])
        errors.append(1e3 * (height_from_parallax(curves, cameras).height - height))
        timed = curves
    two = median_seconds(lambda: height_from_parallax(timed[:2], cameras[:2]), repeats)
    three = median_seconds(lambda: height_from_parallax(timed, cameras), repeats)
    print(
        f"parallax height (200 contour points, 800-point views), median of {repeats}: "
        f"two views {1e3 * two:.2f} ms, three views {1e3 * three:.2f} ms"
    )
    print(
        f"  height error of planar contours at {', '.join(f'{h:g}' for h in heights)} m, "
        f"camera 0.3 m up, 2 cm motions, from rendered views (noise 6): "
        + ", ".join(f"{e:+.2f}" for e in errors)
        + f" mm (max |error| {max(abs(e) for e in errors):.2f} mm, target <= 2 mm)"
    )


def run(quick: bool) -> None:
    _timing(5 if quick else 21)
    _accuracy(range(2) if quick else range(6))
    _parallax(5 if quick else 21, (0.03,) if quick else (0.0, 0.03, 0.08))
