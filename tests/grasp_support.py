"""Test support: the grasp geometry of finger pairs given by arc length, the checks every
returned grasp passes, and brute-force minima of the friction on exact outlines.

The planner works in spline parameters u (`symgrasp.planner.grasp_map.frame_pair`); the paper, and
so the tests' independent checks, speak in arc length s.
"""

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasp_map import GraspGeometry, curve_frames
from symgrasp.planner.gripper import ParallelJawGripper

# pads half as deep as a unit-size object: contacts of a 2a grasp may be offset across them
WIDE_PADS = ParallelJawGripper(jaw_thickness=0.1, jaw_depth=0.5, max_opening=3.0, clearance=0.05)


def grasp_geometry(contour: Contour, s1: np.ndarray, s2: np.ndarray) -> GraspGeometry:
    """`GraspGeometry` of fingers at arc lengths ``s1``, ``s2`` [units] (broadcast shapes)."""
    s1, s2 = np.broadcast_arrays(np.asarray(s1, dtype=float), np.asarray(s2, dtype=float))
    u = contour.param(np.concatenate([s1.ravel(), s2.ravel()]))
    f1 = curve_frames(contour, u[: s1.size].reshape(s1.shape))
    f2 = curve_frames(contour, u[s1.size :].reshape(s2.shape))
    return GraspGeometry.from_frames(f1, f2)


def check_every_grasp(contour: Contour, grasps: list) -> None:
    """Validity and mu_required recomputed from the contour at the returned arc lengths;
    no two grasps are the same pair of contacts (in either finger order, s wraps)."""
    points = [(g.p1, g.p2) for g in grasps]
    for i, (a1, a2) in enumerate(points):
        for b1, b2 in points[:i]:
            same = max(np.linalg.norm(a1 - b1), np.linalg.norm(a2 - b2))
            swapped = max(np.linalg.norm(a1 - b2), np.linalg.norm(a2 - b1))
            assert min(same, swapped) > 1e-6
    for g in grasps:
        geo = grasp_geometry(contour, g.s1, g.s2)
        assert geo.valid, g
        expected = max(abs(np.tan(np.arctan2(geo.sin_a1, geo.cos_a1))),
                       abs(np.tan(np.arctan2(geo.sin_a2, geo.cos_a2))))  # fmt: skip
        # the friction angle is well conditioned even for near-tangent contacts (F -> 1,
        # mu -> inf), where mu itself amplifies the s <-> u round trip's rounding
        assert np.arctan(g.mu_required) == pytest.approx(np.arctan(expected), abs=1e-8)
        if expected < 100:
            assert g.mu_required == pytest.approx(expected, rel=1e-6, abs=1e-9)
        np.testing.assert_allclose(g.p1, geo.p1, atol=1e-9)
        np.testing.assert_allclose(g.p2, geo.p2, atol=1e-9)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def exact_friction_minimum(piece1, t1, piece2, t2, on_set):
    """Least F over the pairs of a set (A or S) with contacts on two pieces of an exact
    outline, by brute force: on the grid t1 x t2 of the pieces' own parameters, the zero
    crossings of ``on_set`` along t2 (linearly interpolated, re-evaluated exactly), valid
    and compressive, F = max |sin a_i| at each (paper eq. 3-4, 10).

    Args:
        piece1, piece2: t -> (points (N, 2), derivatives (N, 2)) of the outline, with
            the derivative along the counter-clockwise direction.
        t1, t2: parameter grids, shapes (N1,), (N2,).
        on_set: (p1, T1, p2, T2) -> the set's equation, zero on the set (broadcasting).

    Returns:
        (F, p1, p2, index of the minimum in t1).
    """
    p1, d1 = piece1(t1)
    p2, d2 = piece2(t2)
    T1, T2 = _unit(d1), _unit(d2)
    c = on_set(p1[:, None], T1[:, None], p2[None], T2[None])
    i, j = np.nonzero(np.signbit(c[:, :-1]) != np.signbit(c[:, 1:]))
    w = c[i, j] / (c[i, j] - c[i, j + 1])
    q2, e2 = piece2(t2[j] + w * (t2[j + 1] - t2[j]))
    q1, e1, e2 = p1[i], T1[i], _unit(e2)
    chord = _unit(q1 - q2)
    n1, n2 = np.c_[-e1[:, 1], e1[:, 0]], np.c_[-e2[:, 1], e2[:, 0]]
    compressive = (-np.sum(n1 * chord, -1) > 0) & (np.sum(n2 * chord, -1) > 0)
    friction = np.maximum(np.abs(np.sum(e1 * chord, -1)), np.abs(np.sum(e2 * chord, -1)))
    k = int(np.argmin(np.where(compressive, friction, np.inf)))
    return friction[k], q1[k], q2[k], int(i[k])


def on_a(p1, T1, p2, T2):  # parallel tangents
    return T1[..., 0] * T2[..., 1] - T1[..., 1] * T2[..., 0]


def on_s(p1, T1, p2, T2):  # equal and opposite angles: chord along t1 + t2
    return np.sum((T1 - T2) * (p1 - p2), axis=-1)
