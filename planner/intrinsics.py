"""A depth camera's intrinsics (fx, fy, cx, cy) and its optical frame.

Frame: the optical frame of OpenCV and of every RGB-D driver: x to the right of the image,
y down, z forward along the optical axis (depth is z). Pixels follow the image convention
of `symgrasp.planner` (pixel centres at integer (u, v), row 0 at the top), so a point
``p_opt`` = (x, y, z) projects to (u, v) = (fx x / z + cx, fy y / z + cy). (The simulated
cameras of `symgrasp.planner.camera` use MuJoCo's frame, z backwards; their K is the same
matrix acting on this optical frame.)

Given on a command line either as four numbers ``fx,fy,cx,cy`` or as the path of a JSON
file holding an object with those four keys (other keys, e.g. width and height, ignored).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symgrasp.planner.errors import PlannerError

KEYS = ("fx", "fy", "cx", "cy")


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics, no distortion (a registered depth image is undistorted).

    Attributes:
        fx, fy: focal lengths [px], > 0.
        cx, cy: principal point (u, v) [px].
    """

    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        for key in KEYS:
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise PlannerError(f"intrinsics {key} must be a number, got {value!r}")
            if not np.isfinite(value):
                raise PlannerError(f"intrinsics {key} must be finite, got {value}")
            object.__setattr__(self, key, float(value))
        if self.fx <= 0 or self.fy <= 0:
            raise PlannerError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")

    @property
    def K(self) -> np.ndarray:
        """The intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], shape (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def rays(self, uv: np.ndarray) -> np.ndarray:
        """Rays through pixels (N, 2): optical-frame directions (N, 3) with z = 1 (a point
        at depth z along the ray is z times the ray)."""
        uv = np.asarray(uv, dtype=float).reshape(-1, 2)
        return np.column_stack(
            [(uv[:, 0] - self.cx) / self.fx, (uv[:, 1] - self.cy) / self.fy, np.ones(len(uv))]
        )

    def backproject(self, depth: np.ndarray) -> np.ndarray:
        """Optical-frame points of every pixel of a depth image (H, W) [m]: p_opt, shape
        (H, W, 3) [m] (NaN where the depth is NaN)."""
        height, width = depth.shape
        u = (np.arange(width, dtype=np.float32) - np.float32(self.cx)) / np.float32(self.fx)
        v = (np.arange(height, dtype=np.float32) - np.float32(self.cy)) / np.float32(self.fy)
        z = depth.astype(np.float32, copy=False)
        return np.stack([z * u[None, :], z * v[:, None], z], axis=-1)

    def project(self, p_opt: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) of optical-frame points (N, 3) [m] in front of the camera.

        Raises:
            PlannerError: a point is not in front of the camera (z <= 0).
        """
        p = np.asarray(p_opt, dtype=float).reshape(-1, 3)
        if np.any(~(p[:, 2] > 0)):
            raise PlannerError("cannot project a point that is not in front of the camera")
        return np.column_stack(
            [self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy]
        )


def _from_mapping(data: object, where: str) -> Intrinsics:
    if not isinstance(data, dict):
        raise PlannerError(f"{where}: expected a JSON object with keys {', '.join(KEYS)}")
    missing = [key for key in KEYS if key not in data]
    if missing:
        raise PlannerError(f"{where}: missing key(s) {', '.join(missing)}")
    return Intrinsics(*(data[key] for key in KEYS))


def parse_intrinsics(spec: str) -> Intrinsics:
    """Intrinsics from ``"fx,fy,cx,cy"`` (four numbers [px]) or the path of a JSON file
    with the keys fx, fy, cx, cy.

    Raises:
        PlannerError: neither form, a missing or unreadable file, bad JSON, missing keys,
            non-numbers or non-positive focal lengths (one line naming the cause).
    """
    parts = spec.split(",")
    if len(parts) == 4:
        try:
            values = [float(p) for p in parts]
        except ValueError:
            values = None
        if values is not None:
            return Intrinsics(*values)
    path = Path(spec)
    if not path.is_file():
        raise PlannerError(
            f"intrinsics {spec!r}: neither fx,fy,cx,cy (four numbers) nor a JSON file"
        )
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise PlannerError(f"intrinsics file {spec!r}: not JSON ({err})") from None
    return _from_mapping(data, f"intrinsics file {spec!r}")
