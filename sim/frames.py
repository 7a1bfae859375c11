"""Frames of a MuJoCo state: pose matrices, rotations from quaternions, lowest points.

One frame convention for poses: ``T_world_x`` is a (4, 4) homogeneous matrix mapping
coordinates in frame x to world coordinates; its rotation block holds x's axes as columns
(MuJoCo's ``xmat``, ``site_xmat``, ``cam_xmat``, row-major (9,) or (3, 3)). Quaternions
are (w, x, y, z), MuJoCo's order.
"""

from __future__ import annotations

import mujoco
import numpy as np


def pose_matrix(xmat: np.ndarray, xpos: np.ndarray) -> np.ndarray:
    """Homogeneous pose of a frame from MuJoCo's orientation and position of it.

    Args:
        xmat: rotation, frame to world, shape (9,) or (3, 3) (e.g. ``data.site_xmat[i]``).
        xpos: origin of the frame in the world, shape (3,) [m].

    Returns:
        ``T_world_frame``, shape (4, 4), a new array.
    """
    T = np.eye(4)
    T[:3, :3] = np.asarray(xmat).reshape(3, 3)
    T[:3, 3] = xpos
    return T


def quat_axis_angle(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    """Quaternion (w, x, y, z), shape (4,), of a rotation by `angle` [rad] about `axis`."""
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.asarray(axis, dtype=float), angle)
    return q


def rotation_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion (w, x, y, z), shape (3, 3), frame to world."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    return R.reshape(3, 3)


def lowest_offset(vertices: np.ndarray, R: np.ndarray) -> float:
    """World z of the lowest of `vertices` relative to their frame's origin [m].

    Args:
        vertices: points in the body frame, shape (V, 3) [m].
        R: the body's orientation, body to world, shape (3, 3).
    """
    return float(np.min(vertices @ R[2]))


def lowest_point(data: mujoco.MjData, body: int, vertices: np.ndarray) -> float:
    """World z of the lowest of `vertices` (body frame, shape (V, 3)) on `body` [m].

    As of the last ``mj_kinematics`` (or ``mj_forward``, ``mj_step``) of `data`.
    """
    R = data.xmat[body].reshape(3, 3)
    return float(data.xpos[body, 2] + lowest_offset(vertices, R))
