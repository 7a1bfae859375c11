"""Figure 4 of the paper, rendered: the bell cookie cutter seen from two views a tilt apart.

The object is `symgrasp.sim.objects.load_object` ``cookie_cutter_bell`` (70 mm across) made a thin
plate: its visual mesh scaled in z to `PLATE_THICKNESS` (0.2 mm instead of 40 mm), so that
the silhouette is the planar top outline the paper's claim is about. A 40 mm extrusion seen
tilted by 35 degrees shows a side wall up to 40 sin 35 = 23 mm (50 px) wide; a 0.2 mm plate
shows at most 0.11 mm of it (0.25 px at 0.3 m), below the silhouette's own boundary error.

Two cameras with the wrist camera's intrinsics (``fovy`` and resolution of ``wrist_cam`` in
``adept1.xml``: 40 deg, 640 x 480) are added to the object's MJCF at `VIEW_DISTANCE` from
the centre of its top outline's bounding box: ``view_top`` straight down, ``view_tilt``
tilted by ``tilt_deg`` about the horizontal axis through that centre along ``tilt_axis``.
Their `PinholeCamera`s are read from the compiled scene after ``mj_forward``
(``cam_xpos``, ``cam_xmat``, as `symgrasp.sim.render.wrist_camera` does), and checked against the
render: the exact top outline projected through each lies within ``boundary_error`` px
(median) of the rendered silhouette's sub-pixel boundary, and the two area centroids
within ``centroid_offset`` px.

In each view: `symgrasp.planner.silhouette.find_silhouettes`, `Contour.fit` with `SMOOTHING_IMAGE`,
A (`antisymmetry_set`) and S (`symmetry_set`) midpoints. The affine map view 1 -> view 2 is
the least-squares fit on the exact top outline projected into both (295 corresponding
points); its RMS residual is the perspective it leaves out. The discrepancy of a set: the
distance from each of view 1's midpoints mapped into view 2 to the nearest of view 2's,
and from each of view 2's mapped back by the inverse to the nearest of view 1's, pooled
(median and 95th percentile, px).

Measured (defaults: 0.3 m, tilt 35 deg about the x axis): cameras against the render 0.07 /
0.08 px (boundary, median), 0.02 / 0.13 px (centroids); affine residual 1.85 px; A 1.37 /
2.76 px, S 1.77 / 5.27 px (median / 95th percentile). Tilted about the axis (0.8, 0.6):
A 1.12 / 2.81, S 1.35 / 5.65 px. Farther away the perspective shrinks (residual 0.81 px at
0.45 m, 0.46 px at 0.6 m) but so does the outline (154 -> 77 px) and the separation is not
robust: at 0.45 m A 0.85 / 6.05 px against S 1.05 / 4.36 px. The silhouette is chosen as
the one whose centroid is nearest the projected outline's (at 0.45 m and beyond the arm is
in view and larger).
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf
from scipy.spatial import cKDTree

from symgrasp.planner.antisymmetry import AntiSymmetrySet, antisymmetry_set
from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.shapes import polygon_centroid, polyline_distance
from symgrasp.planner.silhouette import find_silhouettes
from symgrasp.planner.spline_fit import SMOOTHING_IMAGE
from symgrasp.planner.symmetry import SymmetrySet, symmetry_set
from symgrasp.sim import robot
from symgrasp.sim.compose import build_scene
from symgrasp.sim.frames import pose_matrix
from symgrasp.sim.names import name_to_id
from symgrasp.sim.objects import load_object
from symgrasp.sim.render import SceneRenderer
from symgrasp.sim.workspace import TABLE_HEIGHT, WORKSPACE

OBJECT = "cookie_cutter_bell"
TILT_DEG = 35.0  # tilt of view 2 from straight down [deg]
VIEW_DISTANCE = 0.3  # [m] from the outline's centre to each camera, the survey height
PLATE_THICKNESS = 2e-4  # [m] of the rendered plate (the extrusion is 40 mm)
CAMERAS = ("view_top", "view_tilt")
SEED = 0  # build_scene's pose draw; the plate is then placed at the workspace centre


@dataclass(frozen=True, eq=False)
class RenderedView:
    """One rendered view of the plate and what the planner's vision makes of it.

    Attributes:
        image: the rendered RGB image, shape (H, W, 3) uint8, row 0 at the top.
        camera: the view's pinhole model (wrist intrinsics, pose from the compiled scene).
        outline_px: the exact top outline projected into the image [px], shape (N, 2).
        boundary: the silhouette's sub-pixel boundary [px], shape (M, 2).
        contour: `Contour.fit(boundary, smoothing=SMOOTHING_IMAGE)`.
        anti, sym: A and S of ``contour``.
        boundary_error: median distance of ``boundary`` from the polygon ``outline_px`` [px].
        centroid_offset: distance between the area centroids of ``boundary`` and
            ``outline_px`` [px].
    """

    image: np.ndarray
    camera: PinholeCamera
    outline_px: np.ndarray
    boundary: np.ndarray
    contour: Contour
    anti: AntiSymmetrySet
    sym: SymmetrySet
    boundary_error: float
    centroid_offset: float


@dataclass(frozen=True, eq=False)
class AffineViews:
    """Figure 4 measured (module doc).

    Attributes:
        tilt_deg: view 2's tilt from straight down [deg].
        views: the straight-down view and the tilted one.
        affine: least-squares affine map view 1 -> view 2 [px], shape (2, 3).
        affine_residual: RMS distance of the mapped outline from view 2's [px].
        a_median, a_p95: median and 95th percentile of A's discrepancy [px].
        s_median, s_p95: the same for S [px].
    """

    tilt_deg: float
    views: tuple[RenderedView, RenderedView]
    affine: np.ndarray
    affine_residual: float
    a_median: float
    a_p95: float
    s_median: float
    s_p95: float

    def mapped(self, points: np.ndarray) -> np.ndarray:
        """View 1 pixels (N, 2) carried into view 2 by the affine map [px]."""
        return np.c_[points, np.ones(len(points))] @ self.affine.T


def affine_views(
    tilt_deg: float = TILT_DEG,
    tilt_axis: tuple[float, float] = (1.0, 0.0),
    distance: float = VIEW_DISTANCE,
) -> AffineViews:
    """Render the plate from both views and measure the discrepancies (module doc).

    Args:
        tilt_deg: view 2's tilt [deg], in [0, 80].
        tilt_axis: horizontal direction (x, y) of the tilt axis in the object frame.
        distance: from the outline's centre to each camera [m].
    """
    obj = load_object(OBJECT)
    outline = obj.outline
    pivot = np.r_[0.5 * (outline.min(axis=0) + outline.max(axis=0)), 0.5 * PLATE_THICKNESS]
    model = copy.copy(obj.mjcf_model)
    model.find("mesh", "visual").scale = [1.0, 1.0, PLATE_THICKNESS / obj.height]
    wrist = mjcf.from_path(str(robot.MODEL_PATH)).find("camera", robot.WRIST_CAMERA)
    body = model.find("body", "object")
    axis = np.r_[np.asarray(tilt_axis, dtype=float), 0.0]
    axis /= np.linalg.norm(axis)
    for name, tilt in zip(CAMERAS, (0.0, np.radians(tilt_deg)), strict=True):
        z_cam = np.cos(tilt) * np.array([0.0, 0.0, 1.0]) + np.sin(tilt) * np.cross(axis, [0, 0, 1])
        body.add(
            "camera", name=name, pos=pivot + distance * z_cam, fovy=wrist.fovy,
            resolution=wrist.resolution, xyaxes=np.r_[axis, np.cross(z_cam, axis)],
        )  # fmt: skip
    scene = build_scene([dataclasses.replace(obj, mjcf_model=model)], mu=1.0, seed=SEED)
    centre = np.array([np.mean(WORKSPACE.x_range), np.mean(WORKSPACE.y_range)])
    pos = np.r_[centre - pivot[:2], TABLE_HEIGHT + 0.5 * PLATE_THICKNESS + 1e-5]
    scene.place(0, pos, [1.0, 0.0, 0.0, 0.0])
    m, d = scene.model, scene.data
    T_world_obj = pose_matrix(
        d.xmat[scene.ids.object_bodies[0]], d.xpos[scene.ids.object_bodies[0]]
    )
    top = np.c_[outline, np.full(len(outline), 0.5 * PLATE_THICKNESS), np.ones(len(outline))]
    p_world = (top @ T_world_obj.T)[:, :3]
    renderer = SceneRenderer(scene)
    try:
        views = tuple(_view(m, d, renderer, f"{scene.names[0]}/{c}", p_world) for c in CAMERAS)
    finally:
        renderer.close()
    px1, px2 = views[0].outline_px, views[1].outline_px
    design = np.c_[px1, np.ones(len(px1))]
    affine = np.linalg.lstsq(design, px2, rcond=None)[0].T
    residual = float(np.sqrt(np.mean(np.sum((design @ affine.T - px2) ** 2, axis=1))))
    a = set_discrepancy(views[0].anti.midpoints, views[1].anti.midpoints, affine)
    s = set_discrepancy(views[0].sym.midpoints, views[1].sym.midpoints, affine)
    return AffineViews(
        float(tilt_deg), views, affine, residual,
        float(np.median(a)), float(np.percentile(a, 95)),
        float(np.median(s)), float(np.percentile(s, 95)),
    )  # fmt: skip


def _view(m, d, renderer: SceneRenderer, name: str, p_world: np.ndarray) -> RenderedView:
    cam = name_to_id(m, "camera", name)
    width, height = (int(x) for x in m.cam_resolution[cam])
    camera = PinholeCamera.from_fovy(
        width, height, float(m.cam_fovy[cam]), pose_matrix(d.cam_xmat[cam], d.cam_xpos[cam])
    )
    view = mujoco.MjvCamera()
    view.type = mujoco.mjtCamera.mjCAMERA_FIXED
    view.fixedcamid = cam
    image = renderer.scene_rgb(size=(width, height), view=view)
    outline_px = camera.project(p_world)
    centre = polygon_centroid(outline_px)  # the plate's, not the robot's, at long range
    silhouette = min(find_silhouettes(image), key=lambda s: np.linalg.norm(s.centroid - centre))
    contour = Contour.fit(silhouette.boundary, smoothing=SMOOTHING_IMAGE)
    return RenderedView(
        image=image,
        camera=camera,
        outline_px=outline_px,
        boundary=silhouette.boundary,
        contour=contour,
        anti=antisymmetry_set(contour),
        sym=symmetry_set(contour),
        boundary_error=float(np.median(polyline_distance(silhouette.boundary, outline_px))),
        centroid_offset=float(
            np.linalg.norm(polygon_centroid(silhouette.boundary) - polygon_centroid(outline_px))
        ),
    )


def set_discrepancy(
    one: tuple[np.ndarray, ...], two: tuple[np.ndarray, ...], affine: np.ndarray
) -> np.ndarray:
    """Distances [px] of view 1's midpoints mapped by ``affine`` (2, 3) to view 2's nearest,
    then of view 2's mapped back by its inverse to view 1's nearest, pooled, shape (N1 + N2,).

    Args:
        one, two: the branches of a set's midpoints in each view, each (K, 2) [px].
    """
    p1, p2 = np.vstack(one), np.vstack(two)
    inverse = np.linalg.inv(np.r_[affine, [[0.0, 0.0, 1.0]]])[:2]
    forward = cKDTree(p2).query(np.c_[p1, np.ones(len(p1))] @ affine.T)[0]
    backward = cKDTree(p1).query(np.c_[p2, np.ones(len(p2))] @ inverse.T)[0]
    return np.r_[forward, backward]
