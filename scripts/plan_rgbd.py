"""`symgrasp plan COLOR --depth DEPTH`: the RGB-D options, their checks and the plan in
metres (`symgrasp.planner.rgbd.plan_rgbd`).

``--depth`` is a registered depth image: a ``.npy`` array (H, W) or (H, W, 1) in metres,
or a 16-bit PNG in millimetres unless ``--depth-scale`` [m per unit] says otherwise;
``--intrinsics`` is ``fx,fy,cx,cy`` [px] or a JSON file with those keys (both needed
together). With them the gripper options are in metres: ``--jaw-thickness``,
``--jaw-depth``, ``--max-opening`` and ``--finger-radius`` (defaults: `DEFAULT_JAWS_M`,
`DEFAULT_FINGER_RADIUS_M`; the simulated ADEPT-1's pads). As without depth, giving any of
them (or ``--gripper fingers``, or ``--all-objects``, whose check among the neighbours
needs the jaws) turns the accessibility check on. ``--snake`` outlines colour alone and
is refused with ``--depth``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.fingers import ThinFingerGripper
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.scripts.options import positive

if TYPE_CHECKING:  # the RGB-D planner loads with --depth only: plan's start-up stays lean
    from symgrasp.planner.rgbd import RGBDPlan

# the simulated ADEPT-1's pads: 15 mm thick, 25 mm faces, opening to 10 cm, 3 mm off
DEFAULT_JAWS_M = {
    "jaw_thickness": 0.015,
    "jaw_depth": 0.025,
    "max_opening": 0.1,
    "clearance": 0.003,
}
DEFAULT_FINGER_RADIUS_M = 0.003


def add_depth_arguments(parser: argparse.ArgumentParser) -> None:
    """The RGB-D options of `symgrasp plan` (module docstring)."""
    parser.add_argument(
        "--depth",
        type=Path,
        metavar="DEPTH",
        help="registered depth image: .npy [m] or 16-bit PNG [mm, or --depth-scale]; the "
        "plan is then in metres too",
    )
    parser.add_argument(
        "--intrinsics",
        metavar="fx,fy,cx,cy|FILE",
        help="the camera's intrinsics [px] (with --depth): four numbers or a JSON file "
        "with keys fx, fy, cx, cy",
    )
    parser.add_argument(
        "--depth-scale",
        type=positive,
        metavar="S",
        help="metres per unit of the depth file (default 1 for .npy, 0.001 for PNG)",
    )


def depth_requested(args: argparse.Namespace) -> bool:
    """Whether any RGB-D option was given; PlannerError when they do not go together."""
    given = [args.depth is not None, args.intrinsics is not None, args.depth_scale is not None]
    if not any(given):
        return False
    if args.depth is None:
        raise PlannerError("--intrinsics and --depth-scale go with --depth DEPTH")
    if args.intrinsics is None:
        raise PlannerError("--depth needs --intrinsics fx,fy,cx,cy (or a JSON file)")
    if args.snake:
        raise PlannerError("--snake outlines colour alone: it does not go with --depth")
    return True


def metric_gripper(args: argparse.Namespace) -> ParallelJawGripper | ThinFingerGripper | None:
    """The gripper in metres from the options (module docstring), or None."""
    jaws = dict(DEFAULT_JAWS_M)
    if args.max_opening is not None:
        jaws["max_opening"] = args.max_opening
    if args.gripper == "fingers":
        if args.jaw_thickness is not None or args.jaw_depth is not None:
            raise PlannerError("--jaw-thickness and --jaw-depth are for --gripper jaws")
        radius = DEFAULT_FINGER_RADIUS_M if args.finger_radius is None else args.finger_radius
        return ThinFingerGripper(
            finger_radius=radius, max_opening=jaws["max_opening"], clearance=jaws["clearance"]
        )
    given = (args.jaw_thickness, args.jaw_depth, args.max_opening)
    if all(value is None for value in given) and not args.all_objects:
        return None
    for key in ("jaw_thickness", "jaw_depth"):
        if getattr(args, key) is not None:
            jaws[key] = getattr(args, key)
    return ParallelJawGripper(**jaws)


def plan_from_depth(
    args: argparse.Namespace, image: np.ndarray
) -> tuple[RGBDPlan, ParallelJawGripper | ThinFingerGripper | None, float]:
    """The RGB-D plan of the options (module docstring), the gripper it used and the
    depth's share of valid pixels.

    Raises:
        PlannerError: an unreadable depth or intrinsics file, a depth that is not the
            image's size, bad gripper sizes, or anything `plan_rgbd` refuses.
    """
    from symgrasp.planner.depth_image import read_depth
    from symgrasp.planner.intrinsics import parse_intrinsics
    from symgrasp.planner.rgbd import plan_rgbd

    depth = read_depth(args.depth, args.depth_scale)
    intrinsics = parse_intrinsics(args.intrinsics)
    gripper = metric_gripper(args)
    plan = plan_rgbd(
        image,
        depth,
        intrinsics,
        gripper=gripper,
        mu=args.mu,
        all_objects=args.all_objects,
        grasp_mode=args.grasp_mode,
    )
    return plan, gripper, float(np.isfinite(depth).mean())
