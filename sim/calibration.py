"""A hand-eye calibration error: the wrist camera is not where the robot believes it is.

The camera is fixed on the wrist, so its calibration error is one rigid motion E fixed in
the camera frame for the whole episode: the pose the planner believes is the true one
composed with it, ``T_world_cam_believed = T_world_cam_true @ E`` (equivalently the
believed ``T_tcp_cam`` is the true one times E). The image is rendered from the true pose;
every point the planner back-projects from it lands where the believed camera's ray meets
the plane, so a pure translation t of E moves the table points it sees by about R t (R the
camera's rotation), and a rotation of angle a by about a x the viewing distance.

`CameraError.draw` takes the error's sizes and an episode seed: the translation has norm
``translation`` in a uniformly random direction, the rotation angle ``rotation`` about a
uniformly random axis (each direction a normalised 3-D Gaussian), every draw from
``np.random.default_rng([seed, CAMERA_STREAM])``, a stream of its own (independent of the
pose seed, so an error leaves the object's pose unchanged).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from symgrasp.planner.camera import PinholeCamera
from symgrasp.sim.errors import SimError

CAMERA_STREAM = 11  # second seed word of the camera-error draws


@dataclass(frozen=True)
class CameraError:
    """A rigid error E of the wrist camera's pose, in the camera frame.

    Attributes:
        translation: the error's translation in the camera frame [m], shape (3,).
        rotation: the error's rotation vector (axis x angle) in the camera frame [rad],
            shape (3,).
    """

    translation: tuple[float, float, float]
    rotation: tuple[float, float, float]

    def __post_init__(self) -> None:
        for label, value in (("translation", self.translation), ("rotation", self.rotation)):
            arr = np.asarray(value, dtype=float)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise SimError(f"camera error {label} must be 3 finite numbers, got {value}")
            object.__setattr__(self, label, tuple(float(x) for x in arr))

    @staticmethod
    def draw(translation: float, rotation: float, seed: int) -> CameraError:
        """The error of episode ``seed``: sizes fixed, directions random.

        Args:
            translation: norm of the translation [m], >= 0.
            rotation: rotation angle [rad], in [0, pi].
            seed: the episode's seed (>= 0).

        Raises:
            SimError: a negative or non-finite size, an angle above pi, a bad seed.
        """
        if not (np.isfinite(translation) and translation >= 0):
            raise SimError(f"camera translation error must be >= 0 [m], got {translation}")
        if not (np.isfinite(rotation) and 0 <= rotation <= np.pi):
            raise SimError(f"camera rotation error must be in [0, pi] [rad], got {rotation}")
        if int(seed) != seed or seed < 0:
            raise SimError(f"seed must be a non-negative integer, got {seed}")
        rng = np.random.default_rng([int(seed), CAMERA_STREAM])
        directions = rng.standard_normal((2, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        return CameraError(tuple(translation * directions[0]), tuple(rotation * directions[1]))

    @property
    def T_cam_believed(self) -> np.ndarray:
        """E: the believed camera frame in the true one, shape (4, 4)."""
        T = np.eye(4)
        T[:3, :3] = Rotation.from_rotvec(self.rotation).as_matrix()
        T[:3, 3] = self.translation
        return T

    @property
    def size(self) -> tuple[float, float]:
        """(translation norm [m], rotation angle [rad])."""
        return float(np.linalg.norm(self.translation)), float(np.linalg.norm(self.rotation))

    def believed(self, camera: PinholeCamera) -> PinholeCamera:
        """The camera model the planner believes: the true one with its pose times E."""
        T_world_cam = camera.T_world_cam @ self.T_cam_believed
        T_world_cam[:3, :3] = _orthonormal(T_world_cam[:3, :3])
        return dataclasses.replace(camera, T_world_cam=T_world_cam)

    def to_dict(self) -> dict[str, Any]:
        """The error as JSON: translation [m] and rotation vector [rad] (camera frame)."""
        return {
            "translation": [round(x, 9) for x in self.translation],
            "rotation": [round(x, 9) for x in self.rotation],
        }


def parse_camera_error(text: str) -> tuple[float, float]:
    """A command line's ``MM,DEG`` as the error sizes (translation [m], rotation [rad]).

    Raises:
        SimError: not two numbers, a negative or non-finite one, or an angle above 180.
    """
    try:
        mm, deg = (float(x) for x in text.split(","))
    except ValueError:
        raise SimError(f"camera error must be MM,DEG (two numbers), got {text!r}") from None
    if not (np.isfinite(mm) and mm >= 0 and np.isfinite(deg) and 0 <= deg <= 180):
        raise SimError(f"camera error needs MM >= 0 and DEG in [0, 180], got {text!r}")
    return mm * 1e-3, float(np.deg2rad(deg))


def _orthonormal(R: np.ndarray) -> np.ndarray:
    """The rotation nearest R (removes the round-off of a product of rotations)."""
    u, _, vt = np.linalg.svd(R)
    return u @ vt
