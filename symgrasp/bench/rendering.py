"""Benchmark section `rendering`: what the wrist images cost and what the vision loses
without multisampling (MSAA) or at lower resolutions.

For each setting (samples x resolution), on the built-in objects posed under the wrist
camera at the inspection height (the arm placed kinematically, no dynamics):
- the median wall time of one wrist image (interleaved rounds, the settings side by side);
- the outline error: distance of the planner's silhouette boundary
  (`find_silhouettes`) to the object's true outline, the boundary of its segmentation
  rendered at 1280 x 960 without MSAA (the model's largest buffer: half a 640-pixel),
  in pixels of the 640 x 480 image (0.45 mm on the table): mean and 95th percentile,
  medians over the objects; objects whose silhouette is lost are counted;
- the parallax height error of the extrusions (their top face, known from the mesh and
  the pose): three views 2 cm apart as the episode takes them, `height_from_parallax`,
  the median and largest |error| [mm];
then the default suite's episodes on `SUITE_OBJECTS` x `SUITE_SEEDS`, paired, with the
planner's images rendered at 4 samples and at `PLANNER_SAMPLES` (successes, and the
largest change of the contour height and of the planned width between the two).
"""

from __future__ import annotations

import statistics
import time

import cv2
import mujoco
import numpy as np

from symgrasp.controllers.scara import ScaraKinematics
from symgrasp.controllers.wrist import Wrist
from symgrasp.planner import shapes
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.parallax import height_from_parallax
from symgrasp.planner.silhouette import find_silhouettes
from symgrasp.sim import render
from symgrasp.sim.compose import build_scene
from symgrasp.sim.objects import list_objects, load_object
from symgrasp.sim.render import SceneRenderer, wrist_camera
from symgrasp.sim.workspace import TABLE_HEIGHT, WORKSPACE
from symgrasp.tasks import episode
from symgrasp.tasks.episode import EpisodeConfig, run_episode

SETTINGS = ((4, (640, 480)), (2, (640, 480)), (0, (640, 480)), (4, (320, 240)), (0, (320, 240)))
TRUTH_SIZE = (1280, 960)  # [px]: the segmentation the outlines are measured against
PARALLAX_STEP = 0.02  # [m], as controllers/looking.py
SUITE_OBJECTS = ("box", "ellipse", "smile", "egg", "star", "u_shape", "sphere", "apple")
SUITE_SEEDS = (0, 1)


def run(quick: bool) -> None:
    names = list_objects()[:6] if quick else list_objects()
    rows = {setting: _Row() for setting in SETTINGS}
    for name in names:
        view = _View(name)
        truth = view.truth_outline()
        for setting in SETTINGS:
            rows[setting].measure(view, setting, truth, name in shapes.OUTLINE_NAMES)
        view.close()
    print(f"wrist images of {len(names)} built-in objects at the inspection height")
    print(f"{'samples':>8}{'size':>10}{'ms/image':>10}{'outline mean':>14}{'p95 [px]':>10}"
          f"{'lost':>6}{'height |err| med/max [mm]':>28}")  # fmt: skip
    for (samples, size), row in rows.items():
        print(
            f"{samples:8d}{size[0]:6d}x{size[1]:<3d}{1e3 * statistics.median(row.seconds):10.1f}"
            f"{statistics.median(row.mean):14.2f}{statistics.median(row.p95):10.2f}"
            f"{row.lost:6d}{1e3 * np.median(row.height):14.2f} / {1e3 * np.max(row.height):.2f}"
        )
    suite(SUITE_OBJECTS[:3] if quick else SUITE_OBJECTS)


class _Row:
    def __init__(self) -> None:
        self.seconds: list[float] = []
        self.mean: list[float] = []
        self.p95: list[float] = []
        self.height: list[float] = []
        self.lost = 0

    def measure(self, view: _View, setting, truth: np.ndarray, extrusion: bool) -> None:
        samples, size = setting
        rgb = view.image(samples, size, view.xy)  # warm: its MjrContext made
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            view.image(samples, size, view.xy)
            times.append(time.perf_counter() - t0)
        self.seconds.append(statistics.median(times))
        boundary = view.boundary(rgb)
        if boundary is None:
            self.lost += 1
            return
        k = TRUTH_SIZE[0] / size[0]  # pixel centres at integers in both images
        d = _distances(k * (boundary + 0.5) - 0.5, truth) * 640.0 / TRUTH_SIZE[0]
        self.mean.append(float(np.mean(d)))
        self.p95.append(float(np.percentile(d, 95)))
        if extrusion:
            self.height.append(view.height_error(samples, size, boundary))


class _View:
    """One object posed under the wrist camera, the arm placed kinematically."""

    def __init__(self, name: str):
        obj = load_object(name)
        self.scene = scene = build_scene([obj], mu=1.0, seed=0)
        self.kin = ScaraKinematics.from_model(scene.model)
        self.wrist = Wrist.from_model(scene.model)
        self.xy = np.array([0.5 * (WORKSPACE.x_min + WORKSPACE.x_max),
                            0.5 * (WORKSPACE.y_min + WORKSPACE.y_max)])  # fmt: skip
        quat = obj.rest_quats[0]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, quat)
        z = obj.vertices @ R.reshape(3, 3)[2]
        scene.place(0, np.array([*self.xy, TABLE_HEIGHT - z.min()]), quat)
        self.top = TABLE_HEIGHT + float(np.ptp(z))  # the top face of an extrusion [m]
        self.cam = scene.ids.wrist_cam
        self.own_size = tuple(int(x) for x in scene.model.cam_resolution[self.cam])
        self.renderers: dict[int, SceneRenderer] = {}

    def _look(self, cam_xy: np.ndarray) -> None:
        p = self.wrist.camera_over(self.kin, cam_xy, 0.0)
        q = self.kin.inverse(p, 0.0, np.zeros(4))
        self.scene.data.qpos[self.scene.ids.arm_qpos] = q
        mujoco.mj_forward(self.scene.model, self.scene.data)

    def image(self, samples: int, size: tuple[int, int], cam_xy: np.ndarray) -> np.ndarray:
        self._look(cam_xy)
        if samples not in self.renderers:
            self.renderers[samples] = SceneRenderer(self.scene, samples=samples)
        self.scene.model.cam_resolution[self.cam] = size
        try:
            return self.renderers[samples].wrist_rgb()
        finally:
            self.scene.model.cam_resolution[self.cam] = self.own_size

    def close(self) -> None:
        for renderer in self.renderers.values():
            renderer.close()

    def camera(self, size: tuple[int, int], cam_xy: np.ndarray):
        self._look(cam_xy)
        self.scene.model.cam_resolution[self.cam] = size
        try:
            return wrist_camera(self.scene)
        finally:
            self.scene.model.cam_resolution[self.cam] = self.own_size

    def truth_outline(self) -> np.ndarray:
        """The segmentation's outer boundary at `TRUTH_SIZE`, pixel centres, (N, 2)."""
        self._look(self.xy)
        self.scene.model.cam_resolution[self.cam] = TRUTH_SIZE
        renderer = SceneRenderer(self.scene, samples=0)
        try:
            mask = (renderer.wrist_segmentation() == 0).astype(np.uint8)
        finally:
            renderer.close()
            self.scene.model.cam_resolution[self.cam] = self.own_size
        chains, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        chain = max(chains, key=len)[:, 0, :].astype(float)
        return chain

    def boundary(self, rgb: np.ndarray) -> np.ndarray | None:
        """The silhouette nearest the image centre, or None when there is none whole."""
        try:
            sils = [s for s in find_silhouettes(rgb) if not s.touches_border]
        except PlannerError:
            return None
        if not sils:
            return None
        centre = np.array(rgb.shape[1::-1]) / 2
        return min(sils, key=lambda s: float(np.linalg.norm(s.centroid - centre))).boundary

    def height_error(self, samples: int, size: tuple[int, int], boundary0: np.ndarray) -> float:
        curves, cameras = [boundary0], [self.camera(size, self.xy)]
        for step in ((PARALLAX_STEP, 0.0), (0.0, PARALLAX_STEP)):
            xy = self.xy + np.array(step)
            boundary = self.boundary(self.image(samples, size, xy))
            if boundary is None:
                return np.inf
            curves.append(boundary)
            cameras.append(self.camera(size, xy))
        try:
            return abs(height_from_parallax(curves, cameras).height - self.top)
        except PlannerError:
            return np.inf


def _distances(points: np.ndarray, chain: np.ndarray) -> np.ndarray:
    """Distance of each point (M, 2) to the closed polyline `chain` (N, 2) [its units]."""
    a, b = chain, np.roll(chain, -1, axis=0)
    ab = b - a
    best = np.full(len(points), np.inf)
    for start in range(0, len(points), 256):
        p = points[start : start + 256, None, :]
        t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0, 1)
        d = np.linalg.norm(p - (a + t[..., None] * ab), axis=2).min(axis=1)
        best[start : start + 256] = d
    return best


def suite(objects: tuple[str, ...]) -> None:
    """Prints the paired default-suite episodes at 4 samples and at `PLANNER_SAMPLES`."""
    configs = [EpisodeConfig(object=o, seed=s) for o in objects for s in SUITE_SEEDS]
    run_episode(configs[0])  # warm
    records = {}
    for samples in (4, render.PLANNER_SAMPLES):
        episode.PLANNER_SAMPLES = samples
        try:
            records[samples] = [run_episode(c) for c in configs]
        finally:
            episode.PLANNER_SAMPLES = render.PLANNER_SAMPLES
    a, b = records[4], records[render.PLANNER_SAMPLES]
    dh = [abs(x.contour_height - y.contour_height) for x, y in zip(a, b, strict=True)
          if x.contour_height is not None and y.contour_height is not None]  # fmt: skip
    dw = [abs(x.grasp.width - y.grasp.width) for x, y in zip(a, b, strict=True)
          if x.grasp is not None and y.grasp is not None]  # fmt: skip
    walls = {k: statistics.median(r.wall_time for r in v) for k, v in records.items()}
    print(
        f"default suite, {len(configs)} episodes ({', '.join(objects)} x seeds "
        f"{SUITE_SEEDS}): 4 samples {sum(r.success for r in a)} succeeded (median "
        f"{walls[4]:.2f} s), {render.PLANNER_SAMPLES} samples {sum(r.success for r in b)} "
        f"(median {walls[render.PLANNER_SAMPLES]:.2f} s); contour height changed by at most "
        f"{1e3 * max(dh, default=0):.2f} mm, planned width by {1e3 * max(dw, default=0):.2f} mm"
    )
