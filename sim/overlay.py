"""Video frames composed from rendered images: the scene view, the wrist panel, the grasp.

Pure image code (NumPy + OpenCV). `compose_frame` lays a frame out (`FrameLayout`): the
scene view on the left, the wrist camera image whole (scaled to fit, never cropped) in a
panel on the right with lines of text under it (what it shows, the planned grasp), and a
caption strip along the bottom (one line per caption, e.g. the episode's conditions, then
its phase or outcome). `draw_grasp` draws a planned grasp: the jaw line between the two
contacts, a pad bar across the closing direction at each contact, and a label. Pixels
follow the image convention of `planner/__init__.py`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

PANEL_FRACTION = 0.4  # wrist panel width / frame width
PAD_HALF_LENGTH_PX = 6  # half length of the pad bar drawn at each contact, per thickness [px]
GRASP_RGB = (255, 64, 32)
CONTACT_RGB = (255, 230, 0)
BACKGROUND_RGB = (24, 24, 28)
TEXT_RGB = (255, 255, 255)
CAPTION_LINE_PX = 22  # height of one caption line at 960 px frame width [px]


@dataclass(frozen=True)
class GraspPixels:
    """A planned parallel-jaw grasp drawn in image pixels.

    Attributes:
        p1_px: first contact (u, v) [px].
        p2_px: second contact (u, v) [px].
        label: short text drawn beside the grasp (e.g. the grasp kind and mu_required).
        closing_px: unit image direction (du, dv) in which the jaws close, or None for the
            chord p1 -> p2 (the pad bars are drawn across it).
    """

    p1_px: tuple[float, float]
    p2_px: tuple[float, float]
    label: str = ""
    closing_px: tuple[float, float] | None = None


@dataclass(frozen=True)
class FrameLayout:
    """Where each part of a video frame goes (pixels of the frame, (x, y) from top left).

    Attributes:
        size: (width, height) of the frame [px].
        scene_size: (width, height) of the scene view at (0, 0) [px].
        panel_x: left edge of the wrist panel [px]; the panel is ``size[0] - panel_x`` wide.
        caption_y: top of the caption strip [px].
        line_px: height of one caption line [px].
        font_scale: OpenCV font scale of the text.
    """

    size: tuple[int, int]
    scene_size: tuple[int, int]
    panel_x: int
    caption_y: int
    line_px: int
    font_scale: float

    @classmethod
    def of(cls, size: tuple[int, int], caption_lines: int = 2) -> FrameLayout:
        """The layout of a ``size`` (width, height) frame with that many caption lines."""
        width, height = int(size[0]), int(size[1])
        k = max(0.5, width / 960)
        line_px = max(12, round(CAPTION_LINE_PX * k))
        caption_y = max(2, height - caption_lines * line_px - round(6 * k))
        panel_w = max(2, round(width * PANEL_FRACTION))
        return cls(
            size=(width, height),
            scene_size=(width - panel_w, caption_y),
            panel_x=width - panel_w,
            caption_y=caption_y,
            line_px=line_px,
            font_scale=0.5 * k,
        )


def compose_frame(
    layout: FrameLayout,
    scene_rgb: np.ndarray,
    wrist_rgb: np.ndarray | None,
    grasp: GraspPixels | None,
    captions: Sequence[str],
    panel_lines: Sequence[str] = (),
) -> np.ndarray:
    """One video frame: scene view, the wrist image whole with the grasp, caption lines.

    Args:
        layout: where the parts go (`FrameLayout.of`).
        scene_rgb: scene view, uint8 (h, w, 3); resized to ``layout.scene_size`` if not
            rendered at it.
        wrist_rgb: wrist camera image, uint8 (h, w, 3), or None for an empty panel.
        grasp: the grasp in ``wrist_rgb``'s pixels, or None.
        captions: lines of text along the bottom, first at the top.
        panel_lines: lines of text under the wrist image (what it shows, the grasp).

    Returns:
        The frame, uint8 of shape (height, width, 3).
    """
    width, height = layout.size
    frame = np.empty((height, width, 3), np.uint8)
    frame[:] = BACKGROUND_RGB
    scene_w, scene_h = layout.scene_size
    scene = np.ascontiguousarray(scene_rgb, dtype=np.uint8)
    if scene.shape[:2] != (scene_h, scene_w):
        scene = cv2.resize(scene, (scene_w, scene_h), interpolation=cv2.INTER_AREA)
    frame[:scene_h, :scene_w] = scene
    panel_w = width - layout.panel_x
    text_y = 0
    if wrist_rgb is not None:
        wrist_h, wrist_w = wrist_rgb.shape[:2]
        scale = min(panel_w / wrist_w, (layout.caption_y - layout.line_px) / wrist_h)
        inset_w, inset_h = max(1, round(wrist_w * scale)), max(1, round(wrist_h * scale))
        small = cv2.resize(
            np.ascontiguousarray(wrist_rgb, dtype=np.uint8),
            (inset_w, inset_h),
            interpolation=cv2.INTER_AREA,
        )
        if grasp is not None:
            draw_grasp(small, grasp, np.array([inset_w / wrist_w, inset_h / wrist_h]))
        x0 = layout.panel_x + (panel_w - inset_w) // 2
        frame[:inset_h, x0 : x0 + inset_w] = small
        text_y = inset_h
    for i, line in enumerate(panel_lines):
        y = text_y + (i + 1) * layout.line_px - 6
        if y < layout.caption_y:
            _text(frame, line, (layout.panel_x + 6, y), layout)
    for i, line in enumerate(captions):
        y = layout.caption_y + (i + 1) * layout.line_px - 4
        _text(frame, line, (8, y), layout)
    return frame


def _text(frame: np.ndarray, text: str, origin: tuple[int, int], layout: FrameLayout) -> None:
    cv2.putText(
        frame,
        text,
        origin,
        cv2.FONT_HERSHEY_SIMPLEX,
        layout.font_scale,
        TEXT_RGB,
        1,
        cv2.LINE_AA,
    )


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
    axis = p2 - p1 if grasp.closing_px is None else np.asarray(grasp.closing_px) * scale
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
