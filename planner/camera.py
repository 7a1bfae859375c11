"""Pinhole camera model: intrinsics K, image size and pose T_world_cam.

Conventions (image conventions are those of `planner/__init__.py`):
    Camera frame: MuJoCo's. The camera looks along its -z axis, +x is to the right of the
        image and +y is up in the image. A point in front of the camera has z_cam < 0.
    Pixels: (u, v) = (column, row), row 0 at the top. Pixel centres sit at integer
        coordinates: the array element ``image[v, u]`` (u, v integers) is centred on (u, v);
        the image covers [-0.5, W - 0.5] x [-0.5, H - 0.5]. This is OpenCV's convention, so
        ``cv2.findContours`` and ``cv2.remap`` coordinates need no offset.
    K: the usual 3x3 intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] acting on the
        optical frame (x right, y down, z forward) = diag(1, -1, -1) @ p_cam, so that
        (u, v) = (fx x_cam / -z_cam + cx, -fy y_cam / -z_cam + cy).
    MuJoCo fovy: the vertical field of view spans the full image height H (edge to edge),
        pixels are square, so fx = fy = (H / 2) / tan(fovy / 2). The optical axis passes
        through the centre of the image, which in the integer-pixel-centre convention is
        (cx, cy) = ((W - 1) / 2, (H - 1) / 2) -- OpenGL puts pixel centres at i + 0.5 on a
        viewport [0, W]; dm_control's ``Camera.matrix`` uses the same (W - 1) / 2. The
        rendered image must be flipped to row 0 = top (dm_control's ``physics.render``
        already does; raw ``mjr_readPixels`` returns the bottom row first).
    Poses: T_world_cam (4, 4) maps camera-frame points to the world: p_world = R p_cam + t.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.errors import PlannerError

# diag(1, -1, -1): MuJoCo camera frame <-> optical frame (x right, y down, z forward).
_CAM_TO_OPTICAL = np.array([1.0, -1.0, -1.0])


def _as_points(points: np.ndarray, dim: int, name: str) -> np.ndarray:
    arr = np.asarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise PlannerError(f"{name} must have shape (N, {dim}), got {arr.shape}")
    return arr


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = (0.0, 1.0, 0.0)) -> np.ndarray:
    """Pose of a camera at ``eye`` looking at ``target`` (MuJoCo camera frame).

    Args:
        eye: camera centre in the world [m], shape (3,).
        target: point on the optical axis [m], shape (3,).
        up: world direction that appears up in the image, shape (3,); must not be
            parallel to the viewing direction.

    Returns:
        T_world_cam, shape (4, 4).
    """
    eye = np.asarray(eye, dtype=float)
    z_cam = eye - np.asarray(target, dtype=float)  # the camera looks along -z
    norm = np.linalg.norm(z_cam)
    if norm == 0.0:
        raise PlannerError("look_at: eye and target coincide")
    z_cam /= norm
    x_cam = np.cross(np.asarray(up, dtype=float), z_cam)
    if np.linalg.norm(x_cam) < 1e-12:
        raise PlannerError("look_at: up is parallel to the viewing direction")
    x_cam /= np.linalg.norm(x_cam)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x_cam, np.cross(z_cam, x_cam), z_cam])
    T[:3, 3] = eye
    return T


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """An ideal pinhole camera (no distortion).

    Attributes:
        width: image width W [px].
        height: image height H [px].
        K: intrinsic matrix, shape (3, 3), see the module docstring.
        T_world_cam: camera pose in the world, shape (4, 4), rotation part orthonormal.
    """

    width: int
    height: int
    K: np.ndarray
    T_world_cam: np.ndarray

    def __post_init__(self) -> None:
        if int(self.width) != self.width or int(self.height) != self.height:
            raise PlannerError(f"image size must be integers, got {self.width}x{self.height}")
        if self.width <= 0 or self.height <= 0:
            raise PlannerError(f"image size must be positive, got {self.width}x{self.height}")
        K = np.array(self.K, dtype=float)
        T = np.array(self.T_world_cam, dtype=float)
        if K.shape != (3, 3) or not np.allclose(K[2], [0.0, 0.0, 1.0]) or K[1, 0] != 0.0:
            raise PlannerError(f"K must be an upper-triangular (3, 3) intrinsic matrix, got {K}")
        if K[0, 0] <= 0.0 or K[1, 1] <= 0.0:
            raise PlannerError(f"focal lengths must be positive, got fx={K[0, 0]}, fy={K[1, 1]}")
        if T.shape != (4, 4) or not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]):
            raise PlannerError(f"T_world_cam must be a (4, 4) homogeneous transform, got {T}")
        R = T[:3, :3]
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0.0:
            raise PlannerError("T_world_cam rotation must be orthonormal and right-handed")
        K.setflags(write=False)
        T.setflags(write=False)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "T_world_cam", T)

    @classmethod
    def from_fovy(
        cls, width: int, height: int, fovy_deg: float, T_world_cam: np.ndarray
    ) -> PinholeCamera:
        """Camera with MuJoCo's ``fovy``: vertical field of view, square pixels, centred.

        Args:
            width: image width [px].
            height: image height [px].
            fovy_deg: full vertical field of view [deg], in (0, 180).
            T_world_cam: camera pose, shape (4, 4).
        """
        if not 0.0 < fovy_deg < 180.0:
            raise PlannerError(f"fovy must be in (0, 180) degrees, got {fovy_deg}")
        f = 0.5 * height / np.tan(0.5 * np.deg2rad(fovy_deg))
        K = np.array([[f, 0.0, 0.5 * (width - 1)], [0.0, f, 0.5 * (height - 1)], [0, 0, 1.0]])
        return cls(width, height, K, T_world_cam)

    @property
    def R_world_cam(self) -> np.ndarray:
        """Rotation camera -> world, shape (3, 3)."""
        return self.T_world_cam[:3, :3]

    @property
    def position(self) -> np.ndarray:
        """Camera centre in the world [m], shape (3,)."""
        return self.T_world_cam[:3, 3]

    @property
    def focal(self) -> tuple[float, float]:
        """Focal lengths (fx, fy) [px]."""
        return float(self.K[0, 0]), float(self.K[1, 1])

    def world_to_cam(self, p_world: np.ndarray) -> np.ndarray:
        """World points (N, 3) [m] -> camera-frame points (N, 3) [m]."""
        p_world = _as_points(p_world, 3, "p_world")
        return (p_world - self.position) @ self.R_world_cam

    def depth(self, p_world: np.ndarray) -> np.ndarray:
        """Depth along the optical axis, -z_cam [m], of world points (N, 3); shape (N,)."""
        return -self.world_to_cam(p_world)[:, 2]

    def project(self, p_world: np.ndarray) -> np.ndarray:
        """Project world points (N, 3) [m] to pixels (N, 2) (u, v).

        Raises:
            PlannerError: if a point is not in front of the camera (depth <= 0).
        """
        p_opt = self.world_to_cam(p_world) * _CAM_TO_OPTICAL
        if np.any(p_opt[:, 2] <= 0.0):
            raise PlannerError("cannot project a point that is not in front of the camera")
        uvw = p_opt @ self.K.T
        return uvw[:, :2] / uvw[:, 2:3]

    def backproject(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rays through pixels.

        Args:
            uv: pixel coordinates (u, v), shape (N, 2).

        Returns:
            (origins, directions): world ray origins (the camera centre) [m], shape (N, 3),
            and unit world directions, shape (N, 3), pointing away from the camera.
        """
        uv = _as_points(uv, 2, "uv")
        uv1 = np.column_stack([uv, np.ones(len(uv))])
        d_opt = np.linalg.solve(self.K, uv1.T).T
        d_world = (d_opt * _CAM_TO_OPTICAL) @ self.R_world_cam.T
        d_world /= np.linalg.norm(d_world, axis=1, keepdims=True)
        return np.broadcast_to(self.position, d_world.shape).copy(), d_world

    def intersect_plane(self, uv: np.ndarray, z: float) -> np.ndarray:
        """Intersect the rays through pixels with the horizontal plane z_world = z.

        Args:
            uv: pixel coordinates, shape (N, 2).
            z: plane height in the world [m].

        Returns:
            World points on the plane [m], shape (N, 3).

        Raises:
            PlannerError: if a ray is parallel to the plane or meets it behind the camera.
        """
        origins, dirs = self.backproject(uv)
        dz = dirs[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = (z - origins[:, 2]) / dz
        if np.any(np.abs(dz) < 1e-12) or np.any(~(lam > 0.0)):
            raise PlannerError(f"a pixel ray does not meet the plane z = {z} m in front of it")
        points = origins + lam[:, None] * dirs
        points[:, 2] = z
        return points
