"""`symgrasp plan COLOR --depth DEPTH`'s output: the JSON document of ``--json`` and the
text summary, in pixels and metres.

The document is the pixel one (`symgrasp.scripts.plan_output`, schema in
`symgrasp.scripts.commands.plan`) with ``"method": "depth"``, the gripper in metres, and::

    "depth": {"path", "scale_m", "valid_fraction"},
    "intrinsics": {"fx", "fy", "cx", "cy"},
    "camera_frame": "optical",    # x right, y down, z forward (OpenCV) [m]
    "plane": {"normal", "offset_m", "residual_m", "band_m", "relief_m", "inlier_fraction"},

each object gains ``"height_m"`` (its top above the support) and every grasp (of the
outline and of the holes) keeps its pixel fields -- p1, p2 [px]; s1, s2 the contacts' arc
lengths along the pixel contour [px]; width between the contacts' pixels [px] -- and gains
``"center_m"`` (the point between the pads where they close, optical frame [m]),
``"axis"`` (unit closing direction, parallel to the support), ``"width_m"`` (the opening
at the contacts [m]), ``"approach_depth_m"`` (how far below the object's local top the
centre is [m]) and ``"top_m"`` (that top above the support [m]). ``contour.polyline`` stays
in pixels.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from symgrasp.planner.fingers import ThinFingerGripper
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.scripts.plan_output import gripper_document, object_document, rounded

if TYPE_CHECKING:
    from symgrasp.planner.rgbd import RGBDObjectPlan, RGBDPlan
    from symgrasp.planner.rgbd_metric import MetricGrasp

_DIGITS_M = 5  # metres to 10 um


def _metres(values) -> list | float:
    return np.round(np.asarray(values, dtype=float), _DIGITS_M).tolist()


def _metric_grasp(document: dict, metric: MetricGrasp) -> dict:
    document.update(
        s1=round(metric.s1_px, 3),
        s2=round(metric.s2_px, 3),
        width=round(metric.width_px, 3),
        center_m=_metres(metric.center_opt),
        axis=np.round(metric.axis_opt, 6).tolist(),
        width_m=_metres(metric.width_m),
        approach_depth_m=_metres(metric.approach_depth_m),
        top_m=_metres(metric.top_m),
    )
    return document


def rgbd_object_document(obj: RGBDObjectPlan) -> dict:
    """One object's JSON description (module docstring)."""
    document = object_document(obj.plan)
    document["height_m"] = _metres(obj.height_m)
    for grasp, metric in zip(document["grasps"], obj.metric, strict=True):
        _metric_grasp(grasp, metric)
    for hole, metrics in zip(document["holes"], obj.hole_metric, strict=True):
        for grasp, metric in zip(hole["grasps"], metrics, strict=True):
            _metric_grasp(grasp, metric)
    return document


def rgbd_document(
    plan: RGBDPlan,
    image_path: Path,
    depth_path: Path,
    depth_scale: float | None,
    valid_fraction: float,
    mu: float | None,
    gripper: ParallelJawGripper | ThinFingerGripper | None,
) -> dict:
    """The JSON document printed by ``--json`` with ``--depth`` (module docstring)."""
    k = plan.intrinsics
    p = plan.plane
    return {
        "image": {"path": str(image_path), "width": plan.width, "height": plan.height},
        "depth": {
            "path": str(depth_path),
            "scale_m": depth_scale,
            "valid_fraction": round(valid_fraction, 4),
        },
        "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
        "camera_frame": "optical",
        "method": "depth",
        "mu": mu,
        "gripper": gripper_document(gripper),
        "plane": {
            "normal": np.round(p.normal_opt, 6).tolist(),
            "offset_m": _metres(p.offset_m),
            "residual_m": _metres(p.residual_m),
            "band_m": _metres(plan.band_m),
            "relief_m": _metres(plan.relief_m),
            "inlier_fraction": round(p.inlier_fraction, 4),
        },
        "objects": [rgbd_object_document(obj) for obj in plan.objects],
    }


def rgbd_summary(plan: RGBDPlan) -> str:
    """The text summary with ``--depth``: the plane, then each object's grasps."""
    p = plan.plane
    n = rounded(p.normal_opt)
    lines = [
        f"{plan.width}x{plan.height} px, outline by depth; support plane normal {n} at "
        f"{1e3 * p.offset_m:.1f} mm from the camera, residual {1e3 * p.residual_m:.1f} mm "
        f"(optical frame: x right, y down, z forward)"
    ]
    for obj in plan.objects:
        index = obj.plan.index
        if obj.plan.partly_visible:
            lines.append(f"object {index}: partly visible (touches the border), not planned")
            continue
        count = len(obj.plan.grasps)
        lines.append(
            f"object {index}: {1e3 * obj.height_m:.0f} mm high, {count} grasp(s), best first"
        )
        lines += _lines(obj.plan.grasps, obj.metric)
        for k, (hole, metrics) in enumerate(zip(obj.plan.holes, obj.hole_metric, strict=True)):
            lines.append(f"  hole {k}: {len(hole.grasps)} expansive grasp(s), best first")
            lines += ["  " + line for line in _lines(hole.grasps, metrics)]
    return "\n".join(lines)


def _lines(grasps, metrics) -> list[str]:
    lines = []
    for rank, (g, m) in enumerate(zip(grasps, metrics, strict=True)):
        c = 1e3 * m.center_opt
        access = "accessible" if g.accessible else f"inaccessible: {g.reason}"
        lines.append(
            f"  {rank}: type {g.kind} width {1e3 * m.width_m:.1f} mm centre ({c[0]:.1f}, "
            f"{c[1]:.1f}, {c[2]:.1f}) mm axis ({m.axis_opt[0]:+.2f}, {m.axis_opt[1]:+.2f}, "
            f"{m.axis_opt[2]:+.2f}) {1e3 * m.approach_depth_m:.0f} mm below the top, "
            f"mu >= {g.mu_required:.3f}, {access}"
        )
    return lines
