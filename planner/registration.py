"""Rigid registration of an exact outline onto a seen contour (2D ICP), and its motion of
grasps.

Used to carry a grasp planned on a known outline onto the contour the robot sees (the
friction experiment): a rigid motion (R, t), no reflection, with seen = R @ outline + t.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.spatial import cKDTree

from symgrasp.planner.baselines import minor_axis
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import Grasp
from symgrasp.planner.periodic import wrap_angle

ICP_ITERATIONS = 30
ICP_STARTS = 8  # initial rotations: the principal-axis alignment plus multiples of pi / 4
REGISTRATION_SAMPLES = 400


def register_outline(outline: np.ndarray, contour: Contour) -> tuple[np.ndarray, np.ndarray, float]:
    """Rigid motion (no reflection) taking an exact outline onto a seen contour.

    Starts from the centroids and the rotation aligning the principal axes, and from that
    rotation plus multiples of pi / 4 (the axis sign is ambiguous and ICP has local
    minima), refines each by point-to-point ICP against dense contour samples and keeps
    the one with the smallest residual.

    Args:
        outline: the exact outline, shape (N, 2) [m].
        contour: the seen contour [m].

    Returns:
        R, shape (2, 2), and t, shape (2,), with seen = R @ outline + t; the RMS distance
        of the moved outline to the contour [m].
    """
    exact = Contour.fit(outline)
    _, src = exact.sample(REGISTRATION_SAMPLES)
    _, dst = contour.sample(REGISTRATION_SAMPLES)
    tree = cKDTree(dst)
    c_src, a_src = minor_axis(exact)
    c_dst, a_dst = minor_axis(contour)
    base = np.arctan2(a_dst[1], a_dst[0]) - np.arctan2(a_src[1], a_src[0])
    best = None
    for theta in base + np.pi / 4 * np.arange(ICP_STARTS):
        R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        t = c_dst - R @ c_src
        for _ in range(ICP_ITERATIONS):
            moved = src @ R.T + t
            _, nearest = tree.query(moved)
            R, t = kabsch(src, dst[nearest])
        distance, _ = tree.query(src @ R.T + t)
        rms = float(np.sqrt(np.mean(distance**2)))
        if best is None or rms < best[2]:
            best = (R, t, rms)
    return best


def kabsch(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rotation and translation with dst ~ R @ src + t (2D, det R = +1)."""
    mu_src, mu_dst = src.mean(axis=0), dst.mean(axis=0)
    u, _, vt = np.linalg.svd((src - mu_src).T @ (dst - mu_dst))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    R = vt.T @ np.diag([1.0, d]) @ u.T
    return R, mu_dst - R @ mu_src


def moved_grasp(grasp: Grasp, R: np.ndarray, t: np.ndarray) -> Grasp:
    """The grasp carried by the rigid motion (R, t): contacts and closing direction."""
    turn = float(np.arctan2(R[1, 0], R[0, 0]))
    angle = wrap_angle(grasp.angle + turn)
    return replace(grasp, p1=R @ grasp.p1 + t, p2=R @ grasp.p2 + t, angle=angle)
