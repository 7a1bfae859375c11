"""Video frames composed from rendered images: the scene view, the wrist inset, the grasp.

Pure image code (NumPy + OpenCV): `compose_frame` puts the wrist camera image as an inset
in the top-right corner of the scene camera image, draws the planned grasp on the inset
(the jaw line between the two contacts and a short pad bar at each contact) and a caption
strip along the bottom. Pixels follow the image convention of `planner/__init__.py`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

INSET_FRACTION = 0.35  # wrist inset width / frame width
INSET_MARGIN_PX = 8
PAD_HALF_LENGTH_PX = 6  # half length of the pad bar drawn at each contact [px]
GRASP_RGB = (255, 64, 32)
CONTACT_RGB = (255, 230, 0)
CAPTION_HEIGHT_PX = 28


@dataclass(frozen=True)
class GraspPixels:
    """A planned parallel-jaw grasp drawn in wrist-image pixels.

    Attributes:
        p1_px: first contact (u, v) [px], shape (2,).
        p2_px: second contact (u, v) [px], shape (2,).
        label: short text drawn beside the grasp (e.g. the grasp kind and mu_required).
    """

    p1_px: tuple[float, float]
    p2_px: tuple[float, float]
    label: str = ""


def compose_frame(
    scene_rgb: np.ndarray,
    wrist_rgb: np.ndarray | None,
    grasp: GraspPixels | None,
    caption: str,
) -> np.ndarray:
    """One video frame: scene view, wrist inset with the planned grasp, caption strip.

    Args:
        scene_rgb: scene camera image, uint8 of shape (H, W, 3); sets the frame size.
        wrist_rgb: wrist camera image, uint8 of shape (h, w, 3), or None for no inset.
        grasp: the planned grasp in wrist-image pixels, or None before planning.
        caption: one line of text drawn along the bottom.

    Returns:
        The frame, uint8 of shape (H, W, 3).
    """
    frame = np.ascontiguousarray(scene_rgb, dtype=np.uint8).copy()
    height, width = frame.shape[:2]
    if wrist_rgb is not None:
        wrist_h, wrist_w = wrist_rgb.shape[:2]
        inset_w = max(2, round(width * INSET_FRACTION))
        inset_h = max(2, round(inset_w * wrist_h / wrist_w))
        inset_h = min(inset_h, height - 2 * INSET_MARGIN_PX)
        small = cv2.resize(
            np.ascontiguousarray(wrist_rgb, dtype=np.uint8),
            (inset_w, inset_h),
            interpolation=cv2.INTER_AREA,
        )
        if grasp is not None:
            scale = np.array([inset_w / wrist_w, inset_h / wrist_h])
            draw_grasp(small, grasp, scale)
        x0 = width - inset_w - INSET_MARGIN_PX
        y0 = INSET_MARGIN_PX
        frame[y0 : y0 + inset_h, x0 : x0 + inset_w] = small
        cv2.rectangle(frame, (x0 - 1, y0 - 1), (x0 + inset_w, y0 + inset_h), (255, 255, 255), 1)
    y_strip = max(0, height - CAPTION_HEIGHT_PX)
    frame[y_strip:] = (frame[y_strip:].astype(np.uint16) * 2 // 5).astype(np.uint8)
    cv2.putText(
        frame,
        caption,
        (8, height - 9),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.5,
        (255, 255, 255),
        1,
        cv2.LINE_AA,
    )
    return frame


def draw_grasp(image_rgb: np.ndarray, grasp: GraspPixels, scale: np.ndarray | None = None) -> None:
    """Draws the jaw line, a pad bar at each contact and the label, in place.

    Args:
        image_rgb: uint8 image of shape (h, w, 3), modified in place.
        grasp: contacts in the pixels of the image the grasp was planned on.
        scale: (sx, sy) from those pixels to ``image_rgb``'s pixels, shape (2,);
            None for the same size.
    """
    scale = np.ones(2) if scale is None else np.asarray(scale, dtype=float)
    p1 = np.asarray(grasp.p1_px, dtype=float) * scale
    p2 = np.asarray(grasp.p2_px, dtype=float) * scale
    if not (np.all(np.isfinite(p1)) and np.all(np.isfinite(p2))):
        return
    axis = p2 - p1
    length = float(np.hypot(*axis))
    across = np.array([-axis[1], axis[0]]) / length if length > 0 else np.array([0.0, 1.0])
    thickness = max(1, image_rgb.shape[1] // 400)
    cv2.line(image_rgb, _pt(p1), _pt(p2), GRASP_RGB, thickness, cv2.LINE_AA)
    for p in (p1, p2):
        bar = PAD_HALF_LENGTH_PX * thickness * across
        cv2.line(image_rgb, _pt(p - bar), _pt(p + bar), GRASP_RGB, 2 * thickness, cv2.LINE_AA)
        cv2.circle(image_rgb, _pt(p), 2 * thickness, CONTACT_RGB, -1, cv2.LINE_AA)
    if grasp.label:
        anchor = _pt(np.minimum(p1, p2) + np.array([0.0, -10.0 * thickness]))
        cv2.putText(
            image_rgb,
            grasp.label,
            anchor,
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4 * thickness,
            GRASP_RGB,
            thickness,
            cv2.LINE_AA,
        )


def _pt(p: np.ndarray) -> tuple[int, int]:
    return round(float(p[0])), round(float(p[1]))
