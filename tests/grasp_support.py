"""Test support: the grasp geometry of finger pairs given by arc length.

The planner works in spline parameters u (`symgrasp.planner.grasp_map.frame_pair`); the paper, and
so the tests' independent checks, speak in arc length s.
"""

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasp_map import GraspGeometry, curve_frames


def grasp_geometry(contour: Contour, s1: np.ndarray, s2: np.ndarray) -> GraspGeometry:
    """`GraspGeometry` of fingers at arc lengths ``s1``, ``s2`` [units] (broadcast shapes)."""
    s1, s2 = np.broadcast_arrays(np.asarray(s1, dtype=float), np.asarray(s2, dtype=float))
    u = contour.param(np.concatenate([s1.ravel(), s2.ravel()]))
    f1 = curve_frames(contour, u[: s1.size].reshape(s1.shape))
    f2 = curve_frames(contour, u[s1.size :].reshape(s2.shape))
    return GraspGeometry.from_frames(f1, f2)
