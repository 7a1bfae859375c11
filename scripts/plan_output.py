"""`symgrasp plan`'s output in pixels: the JSON document of ``--json`` (its schema: the
command's module docstring, `symgrasp.scripts.commands.plan`) and the text summary.
(Metres, with ``--depth``: `symgrasp.scripts.plan_rgbd_output`.)"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symgrasp.planner.fingers import ThinFingerGripper
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.pipeline import HolePlan, ObjectPlan, PlanResult
from symgrasp.planner.shapes import polygon_centroid, signed_area

POLYLINE_SPACING_PX = 2.0  # sampling of the contour polyline in the JSON document
_DIGITS = 3


def rounded(values) -> list:
    return np.round(np.asarray(values, dtype=float), _DIGITS).tolist()


def polyline(plan: ObjectPlan | HolePlan) -> np.ndarray:
    """The contour sampled every `POLYLINE_SPACING_PX` (at least 64 points), (N, 2) [px]."""
    n = max(64, int(np.ceil(plan.contour.length / POLYLINE_SPACING_PX)))
    return plan.contour.sample(n)[1]


def _contour_document(contour, polyline: np.ndarray) -> dict:
    return {
        "n_spans": contour.n_spans,
        "control_points": rounded(contour.control_points),
        "polyline": rounded(polyline),
    }


def _grasp_documents(grasps, contacts_px) -> list[dict]:
    documents = []
    for rank, (grasp, contacts) in enumerate(zip(grasps, contacts_px, strict=True)):
        documents.append(
            {
                "rank": rank,
                "kind": grasp.kind,
                "p1": rounded(contacts[0]),
                "p2": rounded(contacts[1]),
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
    outline = polyline(obj)
    area = signed_area(outline)
    return {
        "index": obj.index,
        "partly_visible": obj.partly_visible,
        "area_px": round(float(area), 1),
        "centroid_px": rounded(polygon_centroid(outline)),
        "contour": _contour_document(obj.contour, outline),
        "grasps": _grasp_documents(obj.grasps, obj.contacts_px),
        "holes": [
            {
                "contour": _contour_document(hole.contour, polyline(hole)),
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
        "gripper": gripper_document(gripper),
        "objects": [object_document(obj) for obj in result.objects],
    }


def gripper_document(gripper: ParallelJawGripper | ThinFingerGripper | None) -> dict | None:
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


def summary(result: PlanResult) -> str:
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
