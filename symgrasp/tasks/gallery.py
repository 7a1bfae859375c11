"""The failure gallery's pictures of one failed episode, and the close view of the object.

A failed episode's record keeps two small JPEG thumbnails (`THUMB_WIDTH` px wide),
base64 in its JSON line (`FailureGallery.to_dict`), so they travel with the record through
worker pipes, Ray and resumed results files, and nothing is lost when episodes run in other
processes or on other machines:

- ``wrist``: the first wrist image the planner saw (the inspection view,
  ``SequenceState.view_image``, already rendered when the robot looked: only downsampled
  here) with the planned grasp drawn on it (`draw_grasp`: the contacts, the jaw line
  between them and a pad bar across the closing direction at each), projected through the
  camera model the planner was given (the believed pose under a camera error). Without an
  inspection view it is the last image the robot took, without a grasp.
- ``frame``: one image of the object from the close view (`object_view`), rendered only
  for a failed episode at the moment it failed: at the end of the hold when a success
  criterion fails there, else at the end of the phase that failed.

Successful records carry no gallery. One failed record grows by about 15 to 25 kB (two
240 x 180 JPEGs at quality `JPEG_QUALITY`, base64).
"""

from __future__ import annotations

import base64
from dataclasses import dataclass
from typing import Any

import cv2
import mujoco
import numpy as np

from symgrasp.controllers.state import WorldGrasp
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.sim.overlay import GraspPixels, draw_grasp
from symgrasp.sim.render import SceneRenderer, wrist_resolution

THUMB_WIDTH = 240  # width of a gallery thumbnail [px]
JPEG_QUALITY = 85
# The close view of the object: from in front of the table (+x, slightly to -y), the arm
# behind the object, about 0.35 m of the table across the picture at 640 px.
VIEW_DISTANCE = 0.55  # [m]
VIEW_AZIMUTH = 150.0  # [deg]: the view looks along (cos, sin) of it in the table plane
VIEW_ELEVATION = -28.0  # [deg]
VIEW_RISE = 0.06  # the view looks at this height above the object's centre [m]
CLOSING_PROBE = 0.01  # length along the closing direction projected to find it [m]


def object_view(target_world: np.ndarray) -> mujoco.MjvCamera:
    """A free camera looking at a point from `VIEW_DISTANCE`, `VIEW_AZIMUTH`, `VIEW_ELEVATION`.

    Args:
        target_world: the point looked at [m], shape (3,) (the object's position).
    """
    view = mujoco.MjvCamera()
    view.type = mujoco.mjtCamera.mjCAMERA_FREE
    view.lookat[:] = np.asarray(target_world, dtype=float) + np.array([0.0, 0.0, VIEW_RISE])
    view.distance = VIEW_DISTANCE
    view.azimuth = VIEW_AZIMUTH
    view.elevation = VIEW_ELEVATION
    return view


def grasp_pixels(camera: PinholeCamera, grasp: WorldGrasp) -> GraspPixels | None:
    """A world grasp in the pixels of a camera's image, or None if behind it.

    The closing direction is the image direction of a `CLOSING_PROBE` step from the grasp
    centre along the world closing yaw.
    """
    yaw = np.array([np.cos(grasp.closing), np.sin(grasp.closing), 0.0])
    points = np.stack(
        [grasp.p1_world, grasp.p2_world, grasp.centre, grasp.centre + CLOSING_PROBE * yaw]
    )
    try:
        px = camera.project(points)
    except PlannerError:
        return None
    closing = px[3] - px[2]
    norm = float(np.hypot(*closing))
    label = f"{grasp.kind}  mu_req {grasp.mu_required:.2f}"
    return GraspPixels(
        tuple(px[0]),
        tuple(px[1]),
        label,
        None if norm == 0 else (float(closing[0] / norm), float(closing[1] / norm)),
    )


def thumbnail(image_rgb: np.ndarray, width: int = THUMB_WIDTH) -> np.ndarray:
    """An image downsampled (area average) to ``width`` px, aspect kept, (h, width, 3)."""
    h, w = image_rgb.shape[:2]
    height = max(1, round(h * width / w))
    return cv2.resize(
        np.ascontiguousarray(image_rgb, dtype=np.uint8),
        (width, height),
        interpolation=cv2.INTER_AREA,
    )


def wrist_thumbnail(
    image_rgb: np.ndarray, pixels: GraspPixels | None, width: int = THUMB_WIDTH
) -> np.ndarray:
    """A wrist image downsampled to ``width`` px with the grasp (its pixels) drawn on it."""
    small = thumbnail(image_rgb, width)
    if pixels is not None:
        scale = np.array([small.shape[1] / image_rgb.shape[1], small.shape[0] / image_rgb.shape[0]])
        draw_grasp(small, pixels, scale)
    return small


def failure_frame(renderer: SceneRenderer, target_world: np.ndarray) -> np.ndarray:
    """The object's close view now, as a thumbnail, (180, 240, 3) uint8 for 4:3.

    Rendered at the wrist camera's resolution, whose GL context the episode already has
    (no new context), then downsampled.
    """
    size = wrist_resolution(renderer.scene.model)
    return thumbnail(renderer.scene_rgb(size, object_view(target_world)))


def encode_jpeg(image_rgb: np.ndarray) -> bytes:
    """JPEG bytes of an RGB image (quality `JPEG_QUALITY`)."""
    bgr = cv2.cvtColor(np.ascontiguousarray(image_rgb, dtype=np.uint8), cv2.COLOR_RGB2BGR)
    ok, data = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 image
        raise ValueError("cannot encode a JPEG")
    return data.tobytes()


def decode_jpeg(data: bytes) -> np.ndarray:
    """The RGB image of JPEG bytes, (H, W, 3) uint8, or ValueError if they are not one."""
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError("not a JPEG image")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


@dataclass(frozen=True)
class FailureGallery:
    """The pictures of one failed episode (JPEG bytes).

    Attributes:
        wrist: the wrist thumbnail with the planned grasp, or None if no image was taken.
        wrist_source: ``"inspection"`` (the view the planner saw) or ``"last look"``.
        frame: the close view of the object when the episode failed.
        frame_phase: the phase at whose end the frame was rendered.
    """

    wrist: bytes | None
    wrist_source: str
    frame: bytes
    frame_phase: str

    def to_dict(self) -> dict[str, Any]:
        """JSON form: the images base64 (``"format": "jpeg"``) and what they show."""

        def b64(data: bytes | None) -> str | None:
            return None if data is None else base64.b64encode(data).decode("ascii")

        return {
            "format": "jpeg",
            "wrist": b64(self.wrist),
            "wrist_source": self.wrist_source,
            "frame": b64(self.frame),
            "frame_phase": self.frame_phase,
        }


def gallery_images(record: dict[str, Any]) -> dict[str, bytes]:
    """The JPEG bytes of a record's gallery by name (``wrist``, ``frame``), those present.

    Raises:
        ValueError: a gallery image is not base64.
    """
    gallery = record.get("gallery") or {}
    if not isinstance(gallery, dict):
        raise ValueError("the gallery is not a JSON object")
    out = {}
    for name in ("wrist", "frame"):
        text = gallery.get(name)
        if text is None:
            continue
        if not isinstance(text, str):
            raise ValueError(f"gallery image {name!r} is not base64 text")
        out[name] = base64.b64decode(text.encode("ascii"), validate=True)
    return out
