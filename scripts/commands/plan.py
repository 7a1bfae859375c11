"""`symgrasp plan IMAGE`: parallel-jaw grasps from a photo of objects on a table (and
expansive grasps inside their holes).

Prints the ranked grasps of the largest fully visible object (every fully visible object
with ``--all-objects``; touching objects are cut apart first, `symgrasp.planner.segmentation`), or
one JSON document with ``--json``::

    {"image": {"path", "width", "height"}, "method": "silhouette" | "snake",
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
fingers``) turns the accessibility check on (the others default to the values in their
help). Exit status 2 with a one-line message for an unreadable file, an image with no
object, or when no planned object has an accessible grasp (for internal grasps: an
executable one, accessible or bridging).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from symgrasp.planner.antisymmetry import antisymmetry_set
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.fingers import ThinFingerGripper
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.pipeline import GRASP_MODES, HolePlan, ObjectPlan, PlanResult, plan_image
from symgrasp.planner.shapes import polygon_centroid, signed_area
from symgrasp.planner.symmetry import symmetry_set

DEFAULT_JAW_THICKNESS_PX = 8.0
DEFAULT_JAW_DEPTH_PX = 24.0
DEFAULT_CLEARANCE_PX = 3.0
# 3 mm fingers (the simulated default) seen by the wrist camera from 0.3 m: 2.2 px/mm
DEFAULT_FINGER_RADIUS_PX = 6.6
OVERLAY_GRASPS = 3  # best accessible grasps drawn per object (and per hole)
COMPRESSIVE_RGB = (255, 210, 0)  # overlay colour of the squeezing grasps (yellow)
EXPANSIVE_RGB = (230, 0, 230)  # overlay colour of the expansive grasps in holes (magenta)
POLYLINE_SPACING_PX = 2.0  # sampling of the contour polyline in the JSON document
_DIGITS = 3


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("image", type=Path, help="photo of objects on a table (PNG, JPEG, ...)")
    parser.add_argument(
        "--mu", type=float, help="friction coefficient: keep grasps in force closure"
    )
    parser.add_argument(
        "--jaw-thickness",
        type=float,
        metavar="PX",
        help=f"pad thickness along the closing line [px] (default {DEFAULT_JAW_THICKNESS_PX:g})",
    )
    parser.add_argument(
        "--jaw-depth",
        type=float,
        metavar="PX",
        help=f"pad face width across the closing line [px] (default {DEFAULT_JAW_DEPTH_PX:g})",
    )
    parser.add_argument(
        "--max-opening",
        type=float,
        metavar="PX",
        help="largest jaw opening [px] (default: the image's larger side)",
    )
    parser.add_argument(
        "--gripper",
        choices=("jaws", "fingers"),
        default="jaws",
        help="jaws: flat pads (default); fingers: thin cylindrical fingers (type 2s too)",
    )
    parser.add_argument(
        "--finger-radius",
        type=float,
        metavar="PX",
        default=DEFAULT_FINGER_RADIUS_PX,
        help=f"thin fingers' radius [px] (default {DEFAULT_FINGER_RADIUS_PX:g})",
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


def read_image(path: Path) -> np.ndarray:
    """RGB uint8 image (H, W, 3) from a file; PlannerError naming the cause otherwise."""
    if not path.is_file():
        raise PlannerError(f"cannot read image {str(path)!r}: no such file")
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise PlannerError(f"cannot read image {str(path)!r}: not an image file OpenCV can decode")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _gripper(
    args: argparse.Namespace, width: int, height: int
) -> ParallelJawGripper | ThinFingerGripper | None:
    max_opening = float(max(width, height)) if args.max_opening is None else args.max_opening
    if args.gripper == "fingers":
        if args.jaw_thickness is not None or args.jaw_depth is not None:
            raise PlannerError("--jaw-thickness and --jaw-depth are for --gripper jaws")
        return ThinFingerGripper(
            finger_radius=args.finger_radius,
            max_opening=max_opening,
            clearance=DEFAULT_CLEARANCE_PX,
        )
    given = (args.jaw_thickness, args.jaw_depth, args.max_opening)
    if all(value is None for value in given):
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


def _round(values) -> list:
    return np.round(np.asarray(values, dtype=float), _DIGITS).tolist()


def _polyline(plan: ObjectPlan | HolePlan) -> np.ndarray:
    n = max(64, int(np.ceil(plan.contour.length / POLYLINE_SPACING_PX)))
    return plan.contour.sample(n)[1]


def _contour_document(contour, polyline: np.ndarray) -> dict:
    return {
        "n_spans": contour.n_spans,
        "control_points": _round(contour.control_points),
        "polyline": _round(polyline),
    }


def _grasp_documents(grasps, contacts_px) -> list[dict]:
    documents = []
    for rank, (grasp, contacts) in enumerate(zip(grasps, contacts_px, strict=True)):
        documents.append(
            {
                "rank": rank,
                "kind": grasp.kind,
                "p1": _round(contacts[0]),
                "p2": _round(contacts[1]),
                "s1": round(float(grasp.s1), _DIGITS),
                "s2": round(float(grasp.s2), _DIGITS),
                "width": round(float(grasp.width), _DIGITS),
                "mu_required": round(float(grasp.mu_required), 6),
                "stability": None if grasp.stability is None else round(grasp.stability, 6),
                "accessible": bool(grasp.accessible),
                "reason": grasp.reason,
                "compressive": bool(grasp.compressive),
            }
        )
    return documents


def object_document(obj: ObjectPlan) -> dict:
    """The JSON-able description of one object's plan (pixels)."""
    polyline = _polyline(obj)
    area = signed_area(polyline)
    return {
        "index": obj.index,
        "partly_visible": obj.partly_visible,
        "area_px": round(float(area), 1),
        "centroid_px": _round(polygon_centroid(polyline)),
        "contour": _contour_document(obj.contour, polyline),
        "grasps": _grasp_documents(obj.grasps, obj.contacts_px),
        "holes": [
            {
                "contour": _contour_document(hole.contour, _polyline(hole)),
                "grasps": _grasp_documents(hole.grasps, hole.contacts_px),
            }
            for hole in obj.holes
        ],
    }


def plan_document(
    result: PlanResult,
    path: Path,
    mu: float | None,
    gripper: ParallelJawGripper | ThinFingerGripper | None,
) -> dict:
    """The JSON document printed by ``--json`` (module docstring)."""
    return {
        "image": {"path": str(path), "width": result.width, "height": result.height},
        "method": result.method,
        "mu": mu,
        "gripper": _gripper_document(gripper),
        "objects": [object_document(obj) for obj in result.objects],
    }


def _gripper_document(gripper: ParallelJawGripper | ThinFingerGripper | None) -> dict | None:
    if gripper is None:
        return None
    if isinstance(gripper, ThinFingerGripper):
        return {
            "type": "fingers",
            "finger_radius": gripper.finger_radius,
            "max_opening": gripper.max_opening,
            "clearance": gripper.clearance,
        }
    return {
        "type": "jaws",
        "jaw_thickness": gripper.jaw_thickness,
        "jaw_depth": gripper.jaw_depth,
        "max_opening": gripper.max_opening,
        "clearance": gripper.clearance,
    }


def _summary(result: PlanResult) -> str:
    lines = [f"{result.width}x{result.height} px, outline by {result.method}"]
    for obj in result.objects:
        if obj.partly_visible:
            lines.append(f"object {obj.index}: partly visible (touches the border), not planned")
            continue
        lines.append(f"object {obj.index}: {len(obj.grasps)} grasp(s), best first")
        lines += _grasp_lines(obj.grasps, obj.contacts_px)
        for k, hole in enumerate(obj.holes):
            lines.append(
                f"  hole {k}: {len(hole.grasps)} expansive grasp(s) (jaws open inside), best first"
            )
            lines += ["  " + line for line in _grasp_lines(hole.grasps, hole.contacts_px)]
    return "\n".join(lines)


def _grasp_lines(grasps, contacts_px) -> list[str]:
    lines = []
    for rank, (g, (p1, p2)) in enumerate(zip(grasps, contacts_px, strict=True)):
        stability = "" if g.stability is None else f" stability {g.stability:+.3f}"
        access = "accessible" if g.accessible else f"inaccessible: {g.reason}"
        lines.append(
            f"  {rank}: type {g.kind} p1 ({p1[0]:.1f}, {p1[1]:.1f}) p2 ({p2[0]:.1f}, "
            f"{p2[1]:.1f}) width {g.width:.1f} mu >= {g.mu_required:.3f}{stability}, {access}"
        )
    return lines


def _cv_points(points: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(points) * 16).astype(np.int32).reshape(-1, 1, 2)


def draw_overlay(image_rgb: np.ndarray, result: PlanResult) -> np.ndarray:
    """The image with each outline, its A (blue, thick) and S (red) chord midpoints, the
    best accessible grasps (yellow, the best one thicker), and each hole's outline (green)
    with its best executable expansive grasps (`EXPANSIVE_RGB`, magenta); RGB uint8
    (H, W, 3)."""
    out = image_rgb.copy()
    aa, shift = cv2.LINE_AA, 4
    for obj in result.objects:
        outline = _polyline(obj)
        if obj.partly_visible:
            cv2.polylines(out, [_cv_points(outline)], True, (160, 160, 160), 1, aa, shift)
            continue
        for mid in symmetry_set(obj.contour).midpoints:
            cv2.polylines(out, [_cv_points(mid)], False, (230, 40, 40), 1, aa, shift)
        for mid in antisymmetry_set(obj.contour).midpoints:
            cv2.polylines(out, [_cv_points(mid)], False, (30, 60, 230), 2, aa, shift)
        cv2.polylines(out, [_cv_points(outline)], True, (40, 220, 40), 1, aa, shift)
        best = [c for g, c in zip(obj.grasps, obj.contacts_px, strict=True) if g.accessible]
        _draw_grasps(out, best[:OVERLAY_GRASPS], COMPRESSIVE_RGB)
        for hole in obj.holes:
            cv2.polylines(out, [_cv_points(_polyline(hole))], True, (40, 220, 40), 1, aa, shift)
            best = [c for g, c in zip(hole.grasps, hole.contacts_px, strict=True) if g.executable]
            _draw_grasps(out, best[:OVERLAY_GRASPS], EXPANSIVE_RGB)
    return out


def _draw_grasps(out: np.ndarray, contacts_list, rgb) -> None:
    aa, shift = cv2.LINE_AA, 4
    for rank, contacts in enumerate(contacts_list):
        thickness = 3 if rank == 0 else 1
        cv2.polylines(out, [_cv_points(contacts)], False, rgb, thickness, aa, shift)
        for p in contacts:
            cv2.circle(out, tuple(_cv_points(p)[0, 0]), 4 * 16, rgb, thickness, aa, shift)


def _png_path(path: Path) -> Path:
    if path.suffix.lower() != ".png":
        raise PlannerError(f"pictures are written as PNG: {str(path)!r} does not end in .png")
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _write_png(path: Path, image_rgb: np.ndarray) -> None:
    _png_path(path)
    if not cv2.imwrite(str(path), cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR)):
        raise PlannerError(f"cannot write {str(path)!r}")


def draw_cspace(result: PlanResult, path: Path) -> None:
    """A and S in C-space with the grasps, one panel per planned object (PNG)."""
    from matplotlib.figure import Figure

    from symgrasp.scripts.commands.figures import draw_cspace_axes

    planned = [o for o in result.objects if not o.partly_visible]
    fig = Figure(figsize=(7.6 * len(planned), 6.4), layout="constrained")
    for k, obj in enumerate(planned):
        ax = fig.add_subplot(1, len(planned), k + 1)
        anti, sym = antisymmetry_set(obj.contour), symmetry_set(obj.contour)
        draw_cspace_axes(ax, f"object {obj.index} (pixels)", obj.contour, anti, sym, obj.grasps)
    fig.savefig(_png_path(path), dpi=110)


def run(args: argparse.Namespace) -> int:
    image = read_image(args.image)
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
        print(_summary(result))
    if args.overlay:
        _write_png(args.overlay, draw_overlay(image, result))
    if args.cspace:
        draw_cspace(result, args.cspace)
    return 0
