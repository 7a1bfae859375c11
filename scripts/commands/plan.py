"""`symgrasp plan IMAGE`: parallel-jaw grasps from a photo of objects on a table (and
expansive grasps inside their holes).

Prints the ranked grasps of the largest fully visible object (every fully visible object
with ``--all-objects``; touching objects are cut apart first, `symgrasp.planner.segmentation`), or
one JSON document with ``--json``::

    {"image": {"path", "width", "height"}, "method": "silhouette" | "snake" | "support",
     "mu": float | null,
     "gripper": {"type": "jaws", jaw_thickness, jaw_depth, max_opening, clearance}
              | {"type": "fingers", finger_radius, max_opening, clearance} | null,
     "objects": [{"index", "partly_visible", "area_px", "centroid_px": [u, v],
                  "contour": {"n_spans", "control_points": [[u, v], ...],
                              "polyline": [[u, v], ...]},
                  "grasps": [GRASP, ...],
                  "holes": [{"contour": {...as above...}, "grasps": [GRASP, ...]}, ...]},
                 ...]}

    GRASP = {"rank", "kind", "p1": [u, v], "p2": [u, v], "s1", "s2", "width",
             "mu_required", "stability", "accessible", "reason", "compressive"}

``grasps`` are the parallel-jaw grasps of the outer outline (the jaws squeeze,
"compressive": true); each hole of an object (largest first) has its own expansive grasps
("compressive": false: the closed jaws go into the hole and open onto its boundary; s1, s2
along the hole's contour, width the opening of the pads' outer faces). The overlay draws
the best accessible squeezing grasps in yellow and the best executable expansive ones
(accessible or bridging) in magenta.

``--gripper fingers`` plans for thin fingers (`symgrasp.planner.fingers`: grasps on A and S, type
2s included; each grasp's width is the gap between the fingers along their closing line);
``--grasp-mode`` lists the outer outline's grasps (external: every ``holes`` list empty),
the holes' (internal, flat pads only: every ``grasps`` list empty) or both (any, the
default).

Everything is in pixels (u, v) = (column, row), row 0 at the top; s1, s2 are arc lengths
along the pixel contour. Gripper options are in pixels; giving any of them (or ``--gripper
fingers``, or ``--all-objects``) turns the accessibility check on (the others default to
the values in their help). With ``--all-objects`` each object's grasps are also judged
among its neighbours' outlines as the clearing robot does
(`symgrasp.planner.neighbours.among_neighbours`: jaws that would pass too close to
another object are blocked).

A photo whose border is not table (a board or tray among clutter at the frame's edges) is
planned on the support surface found in it (`symgrasp.planner.support_surface`).

RGB-D: ``--depth DEPTH --intrinsics fx,fy,cx,cy|FILE [--depth-scale S]`` plans in metres
too (`symgrasp.scripts.plan_rgbd`; the document's extra fields:
`symgrasp.scripts.plan_rgbd_output`): the support plane fitted to the depth, the objects
what stands above it, and the gripper options in metres.

Exit status 2 with a one-line message for an unreadable file, an image with no object, or
when no planned object has an accessible grasp (for internal grasps: an executable one,
accessible or bridging).

Before any planning: the image must be a regular file (a FIFO is refused unopened) of at
most ``--max-pixels`` pixels (read from its header where Pillow can, so a huge file is not
decoded first), every number in range, and ``--overlay`` and ``--cspace`` writable PNG
paths; both pictures are written atomically (`symgrasp.sim.atomic`). The planning cost is
bounded on any outline (`symgrasp.planner.spline_fit`: huge boundaries resampled, pixel
staircases fitted smooth).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.fingers import ThinFingerGripper
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.pipeline import GRASP_MODES, PlanResult, plan_image
from symgrasp.scripts.options import count, non_negative, positive
from symgrasp.scripts.plan_files import (
    MAX_PIXELS,
    MAX_PIXELS_LIMIT,
    png_path,
    read_image,
    write_png,
)
from symgrasp.scripts.plan_output import plan_document, summary
from symgrasp.scripts.plan_overlay import draw_cspace, draw_overlay
from symgrasp.scripts.plan_rgbd import (
    DEFAULT_FINGER_RADIUS_M,
    DEFAULT_JAWS_M,
    add_depth_arguments,
    depth_requested,
    plan_from_depth,
)
from symgrasp.scripts.plan_rgbd_output import rgbd_document, rgbd_summary

DEFAULT_JAW_THICKNESS_PX = 8.0
DEFAULT_JAW_DEPTH_PX = 24.0
DEFAULT_CLEARANCE_PX = 3.0
# 3 mm fingers (the simulated default) seen by the wrist camera from 0.3 m: 2.2 px/mm
DEFAULT_FINGER_RADIUS_PX = 6.6


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("image", type=Path, help="photo of objects on a table (PNG, JPEG, ...)")
    parser.add_argument(
        "--mu", type=non_negative, help="friction coefficient: keep grasps in force closure"
    )
    parser.add_argument(
        "--jaw-thickness",
        type=positive,
        metavar="PX",
        help=f"pad thickness along the closing line [px; m with --depth] (default "
        f"{DEFAULT_JAW_THICKNESS_PX:g} px, {DEFAULT_JAWS_M['jaw_thickness']:g} m)",
    )
    parser.add_argument(
        "--jaw-depth",
        type=positive,
        metavar="PX",
        help=f"pad face width across the closing line [px; m with --depth] (default "
        f"{DEFAULT_JAW_DEPTH_PX:g} px, {DEFAULT_JAWS_M['jaw_depth']:g} m)",
    )
    parser.add_argument(
        "--max-opening",
        type=positive,
        metavar="PX",
        help="largest jaw opening [px; m with --depth] (default: the image's larger side, "
        f"{DEFAULT_JAWS_M['max_opening']:g} m)",
    )
    parser.add_argument(
        "--gripper",
        choices=("jaws", "fingers"),
        default="jaws",
        help="jaws: flat pads (default); fingers: thin cylindrical fingers (type 2s too)",
    )
    parser.add_argument(
        "--finger-radius",
        type=positive,
        metavar="PX",
        help=f"thin fingers' radius [px; m with --depth] (default {DEFAULT_FINGER_RADIUS_PX:g}"
        f" px, {DEFAULT_FINGER_RADIUS_M:g} m)",
    )
    parser.add_argument(
        "--grasp-mode",
        choices=GRASP_MODES,
        default="any",
        help="external: the outer outline's grasps; internal: the holes' (the jaws open "
        "inside); any: both (default)",
    )
    parser.add_argument("--snake", action="store_true", help="outline by the imploding snake")
    parser.add_argument("--all-objects", action="store_true", help="plan on every object")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument(
        "--overlay", type=Path, metavar="OUT.png", help="draw the plan on the image"
    )
    parser.add_argument(
        "--cspace", type=Path, metavar="OUT.png", help="draw A, S, grasps in C-space"
    )
    parser.add_argument(
        "--max-pixels",
        type=count(1, MAX_PIXELS_LIMIT, "--max-pixels"),
        default=MAX_PIXELS,
        metavar="N",
        help=f"refuse larger images (default {MAX_PIXELS:,}: 40 megapixels)",
    )
    add_depth_arguments(parser)


def _gripper(
    args: argparse.Namespace, width: int, height: int
) -> ParallelJawGripper | ThinFingerGripper | None:
    max_opening = float(max(width, height)) if args.max_opening is None else args.max_opening
    if args.gripper == "fingers":
        if args.jaw_thickness is not None or args.jaw_depth is not None:
            raise PlannerError("--jaw-thickness and --jaw-depth are for --gripper jaws")
        return ThinFingerGripper(
            finger_radius=DEFAULT_FINGER_RADIUS_PX
            if args.finger_radius is None
            else args.finger_radius,
            max_opening=max_opening,
            clearance=DEFAULT_CLEARANCE_PX,
        )
    given = (args.jaw_thickness, args.jaw_depth, args.max_opening)
    if all(value is None for value in given) and not args.all_objects:
        return None
    return ParallelJawGripper(
        jaw_thickness=DEFAULT_JAW_THICKNESS_PX
        if args.jaw_thickness is None
        else args.jaw_thickness,
        jaw_depth=DEFAULT_JAW_DEPTH_PX if args.jaw_depth is None else args.jaw_depth,
        max_opening=max_opening,
        clearance=DEFAULT_CLEARANCE_PX,
    )


def _check_has_grasp(result: PlanResult, mu: float | None) -> None:
    planned = [o for o in result.objects if not o.partly_visible]
    if any(g.accessible for o in planned for g in o.grasps):
        return
    if any(g.executable for o in planned for hole in o.holes for g in hole.grasps):
        return
    candidates = [g for o in planned for g in o.grasps] + [
        g for o in planned for hole in o.holes for g in hole.grasps
    ]
    if candidates:
        raise PlannerError(
            f"no grasp on the object: {len(candidates)} candidate(s), none accessible to the "
            f"gripper (best: {candidates[0].reason})"
        )
    friction = f" in force closure at mu = {mu:g}" if mu is not None else ""
    raise PlannerError(
        f"no grasp on the object: its outline (and holes) have no optimal grasp{friction}"
    )


def run(args: argparse.Namespace) -> int:
    for picture in (args.overlay, args.cspace):
        if picture is not None:
            png_path(picture)
    rgbd = depth_requested(args)
    image = read_image(args.image, args.max_pixels)
    if rgbd:
        plan, gripper, valid = plan_from_depth(args, image)
        result = plan.pixel_result()
        _check_has_grasp(result, args.mu)
        if args.json:
            document = rgbd_document(
                plan, args.image, args.depth, args.depth_scale, valid, args.mu, gripper
            )
            print(json.dumps(document))
        else:
            print(rgbd_summary(plan))
    else:
        height, width = image.shape[:2]
        gripper = _gripper(args, width, height)
        result = plan_image(
            image,
            gripper=gripper,
            mu=args.mu,
            use_snake=args.snake,
            all_objects=args.all_objects,
            grasp_mode=args.grasp_mode,
        )
        _check_has_grasp(result, args.mu)
        if args.json:
            print(json.dumps(plan_document(result, args.image, args.mu, gripper)))
        else:
            print(summary(result))
    if args.overlay:
        write_png(args.overlay, draw_overlay(image, result))
    if args.cspace:
        draw_cspace(result, args.cspace, metric=rgbd)
    return 0
