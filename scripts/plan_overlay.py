"""`symgrasp plan`'s pictures: the overlay of the plan on the image (``--overlay``) and A,
S and the grasps in C-space (``--cspace``), both PNG, written atomically."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from symgrasp.planner.antisymmetry import antisymmetry_set
from symgrasp.planner.pipeline import PlanResult
from symgrasp.planner.symmetry import symmetry_set
from symgrasp.scripts.plan_files import png_path
from symgrasp.scripts.plan_output import polyline
from symgrasp.sim.atomic import staged

OVERLAY_GRASPS = 3  # best accessible grasps drawn per object (and per hole)
COMPRESSIVE_RGB = (255, 210, 0)  # overlay colour of the squeezing grasps (yellow)
EXPANSIVE_RGB = (230, 0, 230)  # overlay colour of the expansive grasps in holes (magenta)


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
        outline = polyline(obj)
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
            cv2.polylines(out, [_cv_points(polyline(hole))], True, (40, 220, 40), 1, aa, shift)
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


def draw_cspace(result: PlanResult, path: Path, metric: bool = False) -> None:
    """A and S in C-space with the grasps, one panel per planned object (PNG); of the
    pixel contours, or with ``metric`` of the metric ones the grasps were planned on."""
    from matplotlib.figure import Figure

    from symgrasp.scripts.commands.figures import draw_cspace_axes

    planned = [o for o in result.objects if not o.partly_visible]
    fig = Figure(figsize=(7.6 * len(planned), 6.4), layout="constrained")
    for k, obj in enumerate(planned):
        ax = fig.add_subplot(1, len(planned), k + 1)
        contour = obj.contour_world if metric else obj.contour
        anti, sym = antisymmetry_set(contour), symmetry_set(contour)
        units = "metres, on the support" if metric else "pixels"
        draw_cspace_axes(ax, f"object {obj.index} ({units})", contour, anti, sym, obj.grasps)
    with staged(png_path(path)) as tmp:
        fig.savefig(tmp, dpi=110)
