"""Image -> outline -> B-spline -> ranked parallel-jaw grasps (the planner end to end).

Outline: `symgrasp.planner.silhouette.find_silhouettes` (default), or the imploding snake
(`symgrasp.planner.snake.implode`, ``use_snake=True``), which starts at the image periphery and
assumes a single object in view (around several it fails, "off the edges"), or, with
``all_objects``, starts around each silhouette's bounding box.

Objects: ordered as the silhouettes are (area, largest first); touching objects are cut
apart by `symgrasp.planner.segmentation` (inside `find_silhouettes`, optionally helped by depth).
With ``all_objects`` every object is returned and every fully visible one is planned on;
otherwise only the largest fully visible object is. An object touching the image border
is partly visible: it is reported (``partly_visible``) with no grasps, never planned on.
When the border is not table (a board or tray on a bench, clutter at the frame's edges:
no silhouette is found, or every one touches the border), the objects are those lying on
the support surface found inside the image (`symgrasp.planner.support_surface`; method
"support"); when there is none either, the error says so. With ``all_objects`` and jaws,
each object's grasps are judged among the other objects' outlines as the clearing robot
judges them (`among_neighbours_plans`).

Units. Without a camera the plan is in pixels: the contour is the pixel contour, the
gripper (if any) is in pixels, and grasps are in pixels. Given a camera and the height
of the object's planar contour (``plane_height``, world z [m], e.g. from
`symgrasp.planner.parallax`), the plan is metric: the pixel contour is sampled densely,
back-projected onto the plane z = plane_height, re-fitted as a `Contour` in world (x, y)
metres with the same number of spans, and the grasps are found on that contour with the
gripper in metres. This is exact under perspective (a tilted camera distorts angles, so
planning in pixels and mapping the contacts would not be). Either way every grasp's
contacts are also given in pixels (projected back through the camera when metric), so
`ObjectPlan.contacts_px` always lines up with the image.

Holes: each hole of a planned object's silhouette (`Silhouette.holes`) is fitted as its
own contour and planned on by `symgrasp.planner.holes.find_hole_grasps`: expansive grasps, the jaws
opening inside it (``ObjectPlan.holes``, one `HolePlan` per hole, largest first). They are
a separate list: ``ObjectPlan.grasps`` stays the compressive parallel-jaw plan of the
outer outline. The snake path has no holes.

Gripper and grasp mode: flat pads (`ParallelJawGripper`, or None: no accessibility check)
get the grasps on A (`symgrasp.planner.grasps.find_grasps`); thin fingers (`ThinFingerGripper`) the
grasps on A and S, type 2s included (`symgrasp.planner.fingers.find_finger_grasps`). ``grasp_mode``
(`GRASP_MODES`) says which lists are planned: "external" the outer outline's only (no hole
plans), "internal" the holes' only (``grasps`` empty), "any" both. Holes are planned for
flat pads only (the hole planner models two pads back to back).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from symgrasp.planner.boundary_confirm import confirmed_order
from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.fingers import ThinFingerGripper, find_finger_grasps
from symgrasp.planner.grasps import Grasp, find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.holes import find_hole_grasps
from symgrasp.planner.neighbours import Neighbour, among_neighbours_ordered
from symgrasp.planner.silhouette import Silhouette, as_rgb, find_silhouettes
from symgrasp.planner.snake import implode
from symgrasp.planner.spline_fit import SMOOTHING_IMAGE

BORDER_MARGIN_PX = 2.0  # a snake this close to the image edge is cut by it
SNAKE_BOX_MARGIN = 0.15  # snake start box: silhouette box grown by this fraction ...
SNAKE_BOX_PAD_PX = 8.0  # ... plus this many pixels
GRASP_MODES = ("external", "internal", "any")  # outer outline, holes, both
NEIGHBOUR_POINTS = 200  # outline points of a neighbour (`among_neighbours_plans`)


@dataclass(frozen=True, eq=False)
class HolePlan:
    """The expansive plan inside one hole of an object.

    Attributes:
        contour: the hole's boundary as its own counter-clockwise B-spline in pixels (u, v)
            (the hole as a region, `symgrasp.planner.holes`).
        grasps: ranked expansive grasps (``compressive`` False), in pixels, or in world
            metres when the plan is metric.
        contacts_px: each grasp's contacts (p1, p2) in pixels, shape (K, 2, 2).
        contour_world: the hole in world (x, y) [m] on the plane (metric plans only).
        contacts_world: each grasp's contacts in the world [m], shape (K, 2, 3), or None.
    """

    contour: Contour
    grasps: tuple[Grasp, ...]
    contacts_px: np.ndarray
    contour_world: Contour | None
    contacts_world: np.ndarray | None


@dataclass(frozen=True, eq=False)
class ObjectPlan:
    """The plan for one object.

    Attributes:
        index: position of the object in the silhouette order (0 = largest).
        silhouette: its silhouette (None on the snake path from the periphery).
        contour: the outline as a B-spline in pixels (u, v).
        partly_visible: True if cut by the image border (then ``grasps`` is empty).
        grasps: ranked grasps, in pixels, or in world metres when the plan is metric.
        contacts_px: each grasp's contacts (p1, p2) in pixels, shape (K, 2, 2).
        contour_world: the outline in world (x, y) [m] on the plane (metric plans only).
        contacts_world: each grasp's contacts in the world [m], shape (K, 2, 3), or None.
        holes: the expansive plans inside the object's holes, largest hole first (empty
            when it has none, is partly visible, or was outlined by the snake).
    """

    index: int
    silhouette: Silhouette | None
    contour: Contour
    partly_visible: bool
    grasps: tuple[Grasp, ...]
    contacts_px: np.ndarray
    contour_world: Contour | None
    contacts_world: np.ndarray | None
    holes: tuple[HolePlan, ...] = ()


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Plans for the objects in one image.

    Attributes:
        width, height: image size [px].
        method: "silhouette" or "snake".
        metric: True when grasps are in world metres (camera and plane height given).
        plane_height: the plane's world z [m] (metric plans), else None.
        objects: per object, in silhouette order.
    """

    width: int
    height: int
    method: str
    metric: bool
    plane_height: float | None
    objects: tuple[ObjectPlan, ...]


def _snake_contour(image: np.ndarray, box) -> Contour:
    result = implode(image, box=box)
    if result.converged:
        return result.contour
    if "nothing to lock onto" in result.reason:
        raise PlannerError(f"no object found in the image: the snake {result.reason}")
    raise PlannerError(f"the snake found no single outline: {result.reason}")


def _touches_border(contour: Contour, width: int, height: int) -> bool:
    _, points = contour.sample(256)
    lo, hi = points.min(axis=0), points.max(axis=0)
    return bool(
        np.any(lo < BORDER_MARGIN_PX)
        or hi[0] > width - 1 - BORDER_MARGIN_PX
        or hi[1] > height - 1 - BORDER_MARGIN_PX
    )


def _cut_by_border(image: np.ndarray, contour: Contour) -> bool:
    """Whether a snake's outline is of an object the image border cuts: a silhouette that
    touches the border overlaps the outline's box. (The snake implodes from the border, so
    where the object runs off the image it stops short of it and folds, within the margin
    `_touches_border` looks at or not.)"""
    try:
        silhouettes = find_silhouettes(image)
    except PlannerError:  # no silhouette: the snake's outline is all there is
        return False
    _, points = contour.sample(256)
    lo, hi = points.min(axis=0), points.max(axis=0)
    for sil in silhouettes:
        if sil.touches_border:
            s_lo, s_hi = sil.boundary.min(axis=0), sil.boundary.max(axis=0)
            if np.all(s_lo <= hi) and np.all(lo <= s_hi):
                return True
    return False


def _outlines(image, use_snake: bool, all_objects: bool, depth=None):
    """(index, silhouette or None, pixel contour, partly visible) of the chosen objects.

    Raises:
        PlannerError: no object, or every object is cut by the image border.
    """
    height, width = image.shape[:2]
    if use_snake and not all_objects:
        contour = _snake_contour(image, None)
        partly = _touches_border(contour, width, height) or _cut_by_border(image, contour)
        chosen = [(0, None, contour, partly)]
    else:
        chosen = []
        silhouettes, on_support = _silhouettes_or_support(image, depth)
        visible = [k for k, sil in enumerate(silhouettes) if not sil.touches_border]
        for index in range(len(silhouettes)) if all_objects else visible[:1]:
            sil = silhouettes[index]
            if use_snake and not sil.touches_border:
                lo, hi = sil.boundary.min(axis=0), sil.boundary.max(axis=0)
                grow = SNAKE_BOX_MARGIN * (hi - lo) + SNAKE_BOX_PAD_PX
                contour = _snake_contour(image, (*(lo - grow), *(hi + grow)))
            else:
                contour = Contour.fit(sil.boundary, smoothing=SMOOTHING_IMAGE)
            chosen.append((index, sil, contour, sil.touches_border))
        if on_support:
            return chosen, True
    if all(partly for *_, partly in chosen):
        raise PlannerError(
            "every object in the image touches the image border: only partly visible, "
            "nothing to plan on"
        )
    return chosen, False


def _silhouettes_or_support(image, depth) -> tuple[list[Silhouette], bool]:
    """(silhouettes, on a support): the silhouettes against the table the image border
    shows; or, when none is found or every one touches the border (clutter at the
    frame's edges), the objects on the support surface found inside the image
    (`symgrasp.planner.support_surface`).

    Raises:
        PlannerError: neither finds a fully visible object (one line: both reasons).
    """
    try:
        silhouettes = find_silhouettes(image, depth=depth)
    except PlannerError as err:
        silhouettes, first = [], err
    if any(not sil.touches_border for sil in silhouettes):
        return silhouettes, False
    from symgrasp.planner.support_surface import find_support_silhouettes  # rarely needed

    try:
        return find_support_silhouettes(image), True
    except PlannerError as err:
        if not silhouettes:
            raise PlannerError(f"{first}; and {err}") from None
        raise PlannerError(
            "every object in the image touches the image border (only partly visible, "
            f"nothing to plan on), and {err}"
        ) from None


def _plan_one(contour_px, camera, plane_height, gripper, mu, find=find_grasps, boundary_px=None):
    """(grasps, contacts_px, contour_world, contacts_world) for one pixel contour, the
    grasps from ``find(contour, gripper=, mu=)`` as the raw ``boundary_px`` (the samples
    the contour was fitted to, (N, 2), or None) has them
    (`symgrasp.planner.boundary_confirm.confirmed_order`); the arrays read-only."""
    plan = _plan_arrays(contour_px, camera, plane_height, gripper, mu, find)
    if boundary_px is not None and len(plan[0]):
        grasps, keep = confirmed_order(plan[0], plan[1], boundary_px, mu)
        plan = (grasps, plan[1][keep], plan[2], None if plan[3] is None else plan[3][keep])
    for arr in plan[1::2]:
        if arr is not None:
            arr.setflags(write=False)
    return plan


def _plan_arrays(contour_px, camera, plane_height, gripper, mu, find):
    if camera is None:
        grasps = tuple(find(contour_px, gripper=gripper, mu=mu))
        contacts = np.array([[g.p1, g.p2] for g in grasps]).reshape(-1, 2, 2)
        return grasps, contacts, None, None
    _, points_px = contour_px.sample(max(256, 16 * contour_px.n_spans))
    points_world = camera.intersect_plane(points_px, plane_height)
    contour_world = Contour.fit(points_world[:, :2], n_spans=contour_px.n_spans)
    grasps = tuple(find(contour_world, gripper=gripper, mu=mu))
    xy = np.array([[g.p1, g.p2] for g in grasps]).reshape(-1, 2)
    contacts_world = np.column_stack([xy, np.full(len(xy), plane_height)])
    contacts_px = (
        camera.project(contacts_world).reshape(-1, 2, 2) if len(xy) else np.zeros((0, 2, 2))
    )
    return grasps, contacts_px, contour_world, contacts_world.reshape(-1, 2, 3)


def among_neighbours_plans(
    plans: list[ObjectPlan],
    gripper: ParallelJawGripper,
    camera: PinholeCamera | None = None,
    plane_height: float | None = None,
) -> list[ObjectPlan]:
    """Each planned object's grasps judged among the other objects' outlines (in pixels,
    or on the plane z = plane_height in world (x, y) for a metric plan) as the clearing
    robot judges them (`symgrasp.planner.neighbours.among_neighbours`), its arrays kept
    in step with the re-ranked grasps."""
    outlines = []
    for o in plans:
        if camera is None:
            outlines.append(o.contour.sample(NEIGHBOUR_POINTS)[1])
        elif o.contour_world is not None:
            outlines.append(o.contour_world.sample(NEIGHBOUR_POINTS)[1])
        else:  # partly visible: its outline on the plane all the same
            try:
                points = camera.intersect_plane(o.contour.sample(NEIGHBOUR_POINTS)[1], plane_height)
                outlines.append(points[:, :2])
            except PlannerError:
                outlines.append(None)
    judged = []
    for k, obj in enumerate(plans):
        others = [
            Neighbour(f"object {o.index}", outlines[j])
            for j, o in enumerate(plans)
            if j != k and outlines[j] is not None
        ]
        if not obj.grasps or not others:
            judged.append(obj)
            continue
        grasps, order = among_neighbours_ordered(obj.grasps, gripper, others)
        arrays = [a if a is None else a[order] for a in (obj.contacts_px, obj.contacts_world)]
        for a in arrays:
            if a is not None:
                a.setflags(write=False)
        judged.append(
            dataclasses.replace(
                obj, grasps=tuple(grasps), contacts_px=arrays[0], contacts_world=arrays[1]
            )
        )
    return judged


def plan_image(
    image: np.ndarray,
    camera: PinholeCamera | None = None,
    gripper: ParallelJawGripper | ThinFingerGripper | None = None,
    mu: float | None = None,
    use_snake: bool = False,
    all_objects: bool = False,
    plane_height: float | None = None,
    depth: np.ndarray | None = None,
    grasp_mode: str = "any",
) -> PlanResult:
    """Plan parallel-jaw grasps from a camera image of objects on a table, and expansive
    grasps inside their holes.

    Args:
        image: RGB (H, W, 3) or grey (H, W) uint8 image, row 0 at the top.
        camera: the camera that took it; with ``plane_height`` the plan is metric.
        gripper: jaws or thin fingers in the plan's units (pixels, or metres for a metric
            plan); None: jaws without the accessibility check.
        mu: friction coefficient; only grasps in force closure at mu are kept.
        use_snake: outline by the imploding snake instead of the silhouette boundary.
        all_objects: plan on every fully visible object, not only the largest.
        plane_height: world z of the object's planar contour [m] (needs ``camera``).
        depth: the view's depth along the optical axis [m], (H, W), or None: one more cue
            for cutting touching objects apart (`symgrasp.planner.segmentation`).
        grasp_mode: one of `GRASP_MODES`: the outer outline's grasps, the holes', or both.

    Returns:
        The plan (objects with no grasp keep an empty ``grasps``).

    Raises:
        PlannerError: bad image, camera/plane mismatch, no object, only partly visible
            objects, an unknown grasp mode, or internal grasps asked of thin fingers.
    """
    if grasp_mode not in GRASP_MODES:
        raise PlannerError(
            f"grasp mode must be one of {', '.join(GRASP_MODES)}, got {grasp_mode!r}"
        )
    fingers = isinstance(gripper, ThinFingerGripper)
    if fingers and grasp_mode == "internal":
        raise PlannerError("internal grasps are planned for flat pads only, not thin fingers")
    find_outer = find_finger_grasps if fingers else find_grasps
    height, width = as_rgb(image).shape[:2]
    if (camera is None) != (plane_height is None):
        raise PlannerError("a world-coordinate plan needs both a camera and a plane_height")
    if camera is not None and (camera.width, camera.height) != (width, height):
        raise PlannerError(
            f"camera is {camera.width}x{camera.height} px but the image is {width}x{height}"
        )
    plans = []
    chosen, on_support = _outlines(image, use_snake, all_objects, depth)
    for index, sil, contour, partly in chosen:
        holes = ()
        if partly or grasp_mode == "internal":
            plan = ((), np.zeros((0, 2, 2)), None, None)
        else:
            raw = None if sil is None or use_snake else sil.boundary
            plan = _plan_one(contour, camera, plane_height, gripper, mu, find_outer, raw)
        plan_holes = grasp_mode != "external" and not fingers and sil is not None
        if not partly and plan_holes and not use_snake:
            holes = tuple(
                HolePlan(
                    hole_px,
                    *_plan_one(hole_px, camera, plane_height, gripper, mu, find_hole_grasps),
                )
                for hole_px in (
                    Contour.fit(points, smoothing=SMOOTHING_IMAGE) for points in sil.holes
                )
            )
        plans.append(ObjectPlan(index, sil, contour, partly, *plan, holes=holes))
    if all_objects and isinstance(gripper, ParallelJawGripper) and len(plans) > 1:
        plans = among_neighbours_plans(plans, gripper, camera, plane_height)
    return PlanResult(
        width=width,
        height=height,
        method="snake" if use_snake else "support" if on_support else "silhouette",
        metric=camera is not None,
        plane_height=None if plane_height is None else float(plane_height),
        objects=tuple(plans),
    )
