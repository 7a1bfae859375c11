"""RGB-D planning in metres: a colour image, its registered depth and the camera's
intrinsics -> the support plane, the objects on it and their grasps, in pixels and in
the camera's optical frame.

Steps: the support plane and the objects standing on it (`symgrasp.planner.rgbd_objects`:
RANSAC, seeded; touching objects cut apart; outlines refined in the colour image where it
has an edge); each object's pixel outline as a B-spline (as `symgrasp.planner.pipeline`
fits a silhouette) and its metric outline on the support (`symgrasp.planner.rgbd_metric`:
each outline point at its own height, dropped onto the plane); grasps planned on the
metric outline with the gripper in metres (jaws: `symgrasp.planner.grasps`, thin fingers:
`symgrasp.planner.fingers`; expansive ones in holes: `symgrasp.planner.holes`); with
``all_objects``, each object's squeezing grasps judged among its neighbours -- the other
objects and the obstacles beyond the support (a tray's walls) -- as the clearing robot
does (`symgrasp.planner.neighbours.among_neighbours`, jaws only).

Every grasp keeps its pixel measures (contacts, arc lengths along the pixel contour,
width between the contacts' pixels) and gains metric ones (`MetricGrasp`): its centre
and unit closing axis in the optical frame, its width and approach depth [m].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from symgrasp.planner.boundary_confirm import confirmed_order
from symgrasp.planner.bspline import Contour
from symgrasp.planner.depth_image import as_depth
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.fingers import ThinFingerGripper, find_finger_grasps
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.holes import find_hole_grasps
from symgrasp.planner.intrinsics import Intrinsics, parse_intrinsics
from symgrasp.planner.neighbours import Neighbour, among_neighbours_ordered
from symgrasp.planner.pipeline import GRASP_MODES, HolePlan, ObjectPlan, PlanResult
from symgrasp.planner.rgbd_metric import (
    MetricGrasp,
    contacts_in_plane,
    edge_points,
    metric_fields,
    plane_to_pixels,
    tidy_outline,
)
from symgrasp.planner.rgbd_objects import RGBDConfig, RGBDObjects, find_rgbd_objects
from symgrasp.planner.silhouette import Silhouette, as_rgb
from symgrasp.planner.spline_fit import SMOOTHING_IMAGE, SMOOTHING_WORLD
from symgrasp.planner.support_plane import SupportPlane

NEIGHBOUR_POINTS = 200  # outline points of a neighbour or obstacle (at most)
SPAN_M = 0.008  # a metric outline's B-spline spans are about this long [m] ...
MIN_SPANS = 8  # ... and at least this many (never more than its pixel outline's)
MIN_STEP_M = 0.002  # outline points closer than this on the plane are one [m]
OBJECT_POINTS = 3000  # an object's points kept for its footprint and local tops
DEFAULT_CONFIG = RGBDConfig()


@dataclass(frozen=True, eq=False)
class RGBDObjectPlan:
    """One object's RGB-D plan.

    Attributes:
        plan: the plan as `symgrasp.planner.pipeline` gives it: ``contour`` the pixel
            outline; ``grasps`` planned on ``contour_world``, the metric outline in the
            support's plane frame (x, y [m], `SupportPlane.T_cam_plane`); ``contacts_px``
            their contacts' pixels; ``contacts_world`` the contacts in the plane frame
            (x, y and the height of the outline there) (K, 2, 3) [m]; holes likewise.
        metric: per grasp of ``plan.grasps``, its place in the optical frame.
        hole_metric: per hole, per grasp of that hole, the same.
        height_m: the object's top above the support [m].
    """

    plan: ObjectPlan
    metric: tuple[MetricGrasp, ...]
    hole_metric: tuple[tuple[MetricGrasp, ...], ...]
    height_m: float


@dataclass(frozen=True, eq=False)
class RGBDPlan:
    """Plans for the objects of one RGB-D frame.

    Attributes:
        width, height: image size [px].
        intrinsics: the camera's.
        plane: the fitted support plane (optical frame).
        band_m: the support's noise band [m] (heights within it are support).
        relief_m: the support's largest deviation from its plane [m].
        objects: the objects in silhouette order (largest first); partly visible ones
            (cut by the image border) have no grasps.
        obstacles: regions above the plane beyond the support's extent (not planned on;
            found with ``all_objects`` only, where they are neighbours).
    """

    width: int
    height: int
    intrinsics: Intrinsics
    plane: SupportPlane
    band_m: float
    relief_m: float
    objects: tuple[RGBDObjectPlan, ...]
    obstacles: tuple[Silhouette, ...]

    def pixel_result(self) -> PlanResult:
        """The objects' plans as one `PlanResult` (method "depth"), e.g. to draw."""
        return PlanResult(
            width=self.width,
            height=self.height,
            method="depth",
            metric=True,
            plane_height=None,
            objects=tuple(o.plan for o in self.objects),
        )


@dataclass(frozen=True, eq=False)
class _Outline:
    """An outline in pixels and on the plane (plane-frame points (N, 3), height as z)."""

    contour_px: Contour
    samples_px: np.ndarray
    q_plane: np.ndarray
    raw_px: np.ndarray  # the boundary samples the pixel contour was fitted to (N, 2) [px]


def _outline(points_px, scene: RGBDObjects, intrinsics, fallback, footprint, inward=1.0):
    # the pixel outline is drawn and measured, not planned on: the smooth ring will do
    contour = Contour.fit(points_px, smoothing=SMOOTHING_IMAGE, corner_angle=None)
    _, samples = contour.sample(max(256, 16 * contour.n_spans))
    q = edge_points(
        samples,
        scene.points_opt,
        scene.heights,
        intrinsics,
        scene.plane,
        fallback,
        inward,
        footprint,
    )
    spacing = float(np.median(np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1)))
    return _Outline(contour, samples, tidy_outline(q, max(0.5 * spacing, MIN_STEP_M)), points_px)


def _neighbour_outline(sil: Silhouette, scene: RGBDObjects, intrinsics, fallback):
    """A silhouette's outline on the plane (M, 2) [m], or None when it is off the plane."""
    points = sil.boundary[:: max(1, len(sil.boundary) // NEIGHBOUR_POINTS)]
    if len(points) < 3:
        return None
    footprint = _object_points(sil, scene)[:, :2]
    try:
        q = edge_points(
            points,
            scene.points_opt,
            scene.heights,
            intrinsics,
            scene.plane,
            fallback,
            footprint=footprint,
        )
    except PlannerError:
        return None
    return q[:, :2]


def _object_points(sil: Silhouette, scene: RGBDObjects) -> np.ndarray:
    """The object's valid pixels' points in the plane frame (M, 3) [m], z its height; at
    most `OBJECT_POINTS` of them (every k-th)."""
    u0, v0, u1, v1 = sil.box
    inside = sil.box_mask & np.isfinite(scene.heights[v0:v1, u0:u1])
    p = scene.points_opt[v0:v1, u0:u1][inside]
    h = scene.heights[v0:v1, u0:u1][inside]
    step = max(1, len(p) // OBJECT_POINTS)
    q = scene.plane.to_plane(p[::step])
    q[:, 2] = h[::step]
    return q


def _plan(outline: _Outline, find, gripper, mu, neighbours, intrinsics, scene, q_obj, top):
    """(grasps, contacts_px, contour_world, contacts_world, metric) on one outline."""
    q = outline.q_plane[:, :2]
    length = float(np.linalg.norm(np.diff(q, axis=0, append=q[:1]), axis=1).sum())
    n_spans = int(np.clip(round(length / SPAN_M), MIN_SPANS, outline.contour_px.n_spans))
    n_spans = max(4, min(n_spans, len(q) // 4))
    # noisy metres: the smooth ring (no sharp corners kept: the depth's noise is not one)
    contour_m = Contour.fit(q, n_spans=n_spans, smoothing=SMOOTHING_WORLD, corner_angle=None)
    # a width within the depth's noise band is a ripple of the outline, not a grasp
    grasps = tuple(g for g in find(contour_m, gripper=gripper, mu=mu) if g.width > scene.band_m)
    if neighbours and isinstance(gripper, ParallelJawGripper) and grasps:
        judged, _ = among_neighbours_ordered(grasps, gripper, neighbours)
        grasps = tuple(judged)
    contacts, _ = contacts_in_plane(grasps, outline.q_plane)
    contacts_px = (
        plane_to_pixels(contacts.reshape(-1, 3), intrinsics, scene.plane).reshape(-1, 2, 2)
        if len(grasps)
        else np.zeros((0, 2, 2))
    )
    if len(grasps):  # as the raw boundary has them (`boundary_confirm`)
        grasps, keep = confirmed_order(grasps, contacts_px, outline.raw_px, mu)
        contacts, contacts_px = contacts[keep], contacts_px[keep]
    half_band = 0.5 * gripper.jaw_depth if isinstance(gripper, ParallelJawGripper) else 0.0
    metric = metric_fields(
        grasps,
        contacts_px,
        scene.plane,
        q_obj,
        top,
        half_band,
        outline.samples_px,
        outline.contour_px.length,
    )
    for array in (contacts_px, contacts):
        array.setflags(write=False)
    return grasps, contacts_px, contour_m, contacts, metric


def _as_intrinsics(intrinsics) -> Intrinsics:
    if isinstance(intrinsics, Intrinsics):
        return intrinsics
    if isinstance(intrinsics, str):
        return parse_intrinsics(intrinsics)
    values = list(intrinsics)
    if len(values) != 4:
        raise PlannerError(f"intrinsics are (fx, fy, cx, cy): four numbers, got {len(values)}")
    return Intrinsics(*values)


def plan_rgbd(
    color: np.ndarray,
    depth: np.ndarray,
    intrinsics: Intrinsics | str | Sequence[float],
    gripper: ParallelJawGripper | ThinFingerGripper | None = None,
    mu: float | None = None,
    all_objects: bool = False,
    grasp_mode: str = "any",
    config: RGBDConfig = DEFAULT_CONFIG,
) -> RGBDPlan:
    """Plan grasps from an RGB-D frame, in pixels and metres (module docstring).

    Args:
        color: RGB (H, W, 3) or grey (H, W) uint8 image, row 0 at the top.
        depth: registered depth along the optical axis [m], (H, W) or (H, W, 1), any real
            dtype; zeros, NaN, infinities and holes are invalid and left out.
        intrinsics: `Intrinsics`, (fx, fy, cx, cy) [px], or "fx,fy,cx,cy" or a JSON file's
            path (`symgrasp.planner.intrinsics.parse_intrinsics`).
        gripper: jaws or thin fingers in metres; None: jaws without the accessibility
            check (and no neighbours' check).
        mu: friction coefficient; only grasps in force closure at mu are kept.
        all_objects: plan on every fully visible object (and judge each one's grasps
            among its neighbours), not only the largest.
        grasp_mode: one of `GRASP_MODES`: the outer outline's grasps, the holes', or both.
        config: the object finder's tuning (its ``seed`` seeds the plane's RANSAC).

    Raises:
        PlannerError: bad inputs, no plane, no object, only partly visible objects, an
            unknown grasp mode, or internal grasps asked of thin fingers.
    """
    if grasp_mode not in GRASP_MODES:
        raise PlannerError(
            f"grasp mode must be one of {', '.join(GRASP_MODES)}, got {grasp_mode!r}"
        )
    fingers = isinstance(gripper, ThinFingerGripper)
    if fingers and grasp_mode == "internal":
        raise PlannerError("internal grasps are planned for flat pads only, not thin fingers")
    image = as_rgb(color)
    height, width = image.shape[:2]
    depth_m = as_depth(depth, (height, width))
    camera = _as_intrinsics(intrinsics)
    scene = find_rgbd_objects(image, depth_m, camera, config, obstacles=all_objects)
    visible = [k for k, sil in enumerate(scene.silhouettes) if not sil.touches_border]
    if not visible:
        raise PlannerError(
            "every object in the RGB-D frame touches the image border: only partly visible, "
            "nothing to plan on"
        )
    chosen = range(len(scene.silhouettes)) if all_objects else visible[:1]
    neighbours_of = _neighbours(scene, camera) if all_objects else {}
    find_outer = find_finger_grasps if fingers else find_grasps
    objects = []
    for index in chosen:
        sil, top = scene.silhouettes[index], scene.tops[index]
        q_obj = _object_points(sil, scene)
        outline = _outline(sil.boundary, scene, camera, top, q_obj[:, :2])
        empty = ((), np.zeros((0, 2, 2)), None, None, ())
        if sil.touches_border or grasp_mode == "internal":
            outer = empty
        else:
            others = [n for k, n in neighbours_of.items() if k != ("object", index)]
            outer = _plan(outline, find_outer, gripper, mu, others, camera, scene, q_obj, top)
        holes, hole_metric = [], []
        if not sil.touches_border and grasp_mode != "external" and not fingers:
            for points in sil.holes:
                hole = _outline(points, scene, camera, top, q_obj[:, :2], inward=-1.0)
                *plan, metric = _plan(
                    hole, find_hole_grasps, gripper, mu, [], camera, scene, q_obj, top
                )
                holes.append(HolePlan(hole.contour_px, *plan))
                hole_metric.append(metric)
        *plan, metric = outer
        objects.append(
            RGBDObjectPlan(
                plan=ObjectPlan(
                    index, sil, outline.contour_px, sil.touches_border, *plan, holes=tuple(holes)
                ),
                metric=metric,
                hole_metric=tuple(hole_metric),
                height_m=float(top),
            )
        )
    return RGBDPlan(
        width=width,
        height=height,
        intrinsics=camera,
        plane=scene.plane,
        band_m=scene.band_m,
        relief_m=scene.relief_m,
        objects=tuple(objects),
        obstacles=scene.obstacles,
    )


@dataclass(frozen=True, eq=False)
class DepthOutline:
    """One object's outline measured in an RGB-D frame, each point at its own height.

    Attributes:
        silhouette: the object's silhouette in the colour image [px].
        points_opt: the outline's points in the optical frame (x right, y down, z along
            the optical axis) [m], (N, 3): where the outline's footprint on the support
            lies, raised along the support's normal to the outline's height there (the
            extremal contour, as parallax measures it).
        plane: the fitted support plane (optical frame).
        height_m: the object's top above the support [m].
    """

    silhouette: Silhouette
    points_opt: np.ndarray
    plane: SupportPlane
    height_m: float


def depth_outline(
    color: np.ndarray,
    depth: np.ndarray,
    intrinsics: Intrinsics | str | Sequence[float],
    near_px: Sequence[float] | None = None,
    config: RGBDConfig = DEFAULT_CONFIG,
) -> DepthOutline:
    """The outline of one fully visible object of an RGB-D frame, in metres, through the
    same steps as `plan_rgbd` (the support plane, the objects on it, each outline point at
    its own height), without planning on it: the wrist camera's depth path of an episode
    (`symgrasp.controllers.looking`) plans in the world on these points.

    Args:
        color, depth, intrinsics, config: as `plan_rgbd`.
        near_px: (u, v) [px]: the object whose silhouette's centroid is nearest; None: the
            largest.

    Raises:
        PlannerError: bad inputs, no plane, no object, or only partly visible objects.
    """
    image = as_rgb(color)
    depth_m = as_depth(depth, image.shape[:2])
    camera = _as_intrinsics(intrinsics)
    scene = find_rgbd_objects(image, depth_m, camera, config)
    visible = [k for k, sil in enumerate(scene.silhouettes) if not sil.touches_border]
    if not visible:
        raise PlannerError(
            "every object in the RGB-D frame touches the image border: only partly visible"
        )
    if near_px is not None:
        target = np.asarray(near_px, dtype=float)
        visible.sort(key=lambda k: float(np.linalg.norm(scene.silhouettes[k].centroid - target)))
    sil, top = scene.silhouettes[visible[0]], scene.tops[visible[0]]
    q_obj = _object_points(sil, scene)
    outline = _outline(sil.boundary, scene, camera, top, q_obj[:, :2])
    points = scene.plane.to_cam(outline.q_plane)
    points.setflags(write=False)
    return DepthOutline(sil, points, scene.plane, float(top))


def _neighbours(scene: RGBDObjects, camera: Intrinsics) -> dict[tuple[str, int], Neighbour]:
    """Every object's and obstacle's outline on the plane as a `Neighbour`."""
    out = {}
    named = [("object", k, s) for k, s in enumerate(scene.silhouettes)]
    named += [("obstacle", k, s) for k, s in enumerate(scene.obstacles)]
    for kind, k, sil in named:
        outline = _neighbour_outline(sil, scene, camera, scene.band_m)
        if outline is not None:
            out[(kind, k)] = Neighbour(f"{kind} {k}", outline)
    return out
