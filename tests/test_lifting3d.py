"""The 3-D lifting rank on an ellipse whose perceived heights and centre of mass are known."""

from dataclasses import replace

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.lifting3d import (
    PadBand,
    Seen3D,
    grasp_quality_3d,
    looks_extruded,
    rank_seen,
    rest_pairs,
)
from symgrasp.planner.quality3d import grip_per_weight_3d
from symgrasp.planner.relief import Relief
from symgrasp.planner.support_grasps import support_grasps

A, B, TABLE = 0.04, 0.025, 0.5
GRIPPER = ParallelJawGripper(0.01, 0.025, 0.12, 0.005)
BAND = PadBand(0.04, 0.004, 0.0015)


def _seen(height_of_x, com_x=0.0):
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    xy = np.column_stack([A * np.cos(t), B * np.sin(t)])
    points = np.column_stack([xy, TABLE + height_of_x(xy[:, 0])])
    # a relief: a flat slab 10 mm tall, with a heavier (taller) patch around com_x
    x, y = np.meshgrid(np.linspace(-A, A, 81), np.linspace(-B, B, 51))
    inside = (x / A) ** 2 + (y / B) ** 2 < 1
    z = TABLE + 0.01 + 0.02 * (np.abs(x - com_x) < 0.005)
    top = np.column_stack([x[inside], y[inside], z[inside]])
    relief = Relief(top, np.full(len(top), 1e-6), TABLE)
    return Contour.fit(xy, smoothing=0.0), Seen3D(points, relief, BAND)


def test_tan_b_is_the_height_difference_over_the_width():
    contour, seen = _seen(lambda x: 0.01 + 0.1 * (x + A))  # the side at +x 8 mm higher
    grasps = support_grasps(contour, np.zeros(2), GRIPPER, 0.3)
    along_x = min(grasps, key=lambda g: abs(np.sin(g.angle)))
    q = grasp_quality_3d(along_x, contour, seen, np.zeros(2), GRIPPER, 0.3, 0.0)
    dz = 0.1 * abs(along_x.p2[0] - along_x.p1[0])
    assert q.tan_b == pytest.approx(dz / along_x.width, rel=0.02)
    expected = grip_per_weight_3d(0.0, along_x.mu_required, q.tan_b, 0.3, GRIPPER.torsion_length)
    assert q.grip_per_weight == pytest.approx(expected, rel=0.05)


def test_rank_prefers_level_contacts_through_the_perceived_centre_of_mass():
    contour, seen = _seen(lambda x: 0.01 + 0.1 * (x + A), com_x=0.015)
    centre = seen.relief.centre_of_mass()[:2]
    # the slab's centroid pulled towards the taller strip: x = 15 mm x its share of volume
    share = 0.02 * 0.01 * 2 * B * np.sqrt(1 - (0.015 / A) ** 2) / seen.relief.volume()
    assert centre[0] == pytest.approx(0.015 * share, abs=5e-4)
    grasps = support_grasps(contour, centre, GRIPPER, 0.3)
    best = rank_seen(contour, grasps, GRIPPER, 0.3, seen)[0]
    # across x: contacts nearly level in height (along x they are 8 mm apart), near the
    # ends of the minor axis, the nearest the support points come to the centre of mass
    assert abs(np.cos(best.angle)) < 0.2
    q = grasp_quality_3d(best, contour, seen, centre, GRIPPER, 0.3, 0.0)
    assert q.tan_b < 0.03  # along x: 0.1
    assert abs(best.midpoint[0]) < 1.5e-3


def test_a_flat_top_looks_extruded_a_dome_does_not():
    _, seen = _seen(lambda x: 0.01 + 0.0 * x)
    rng = np.random.default_rng(0)
    x, y = seen.relief.points[:, 0], seen.relief.points[:, 1]
    noisy = np.column_stack([x, y, TABLE + 0.01 + rng.normal(0, 0.001, len(x))])
    flat = Seen3D(seen.points, Relief(noisy, seen.relief.areas, TABLE), BAND)
    dome_z = TABLE + 0.03 * np.sqrt(np.clip(1 - (x / A) ** 2 - (y / B) ** 2, 0, 1))
    dome = Seen3D(
        seen.points, Relief(np.column_stack([x, y, dome_z]), seen.relief.areas, TABLE), BAND
    )
    assert looks_extruded(flat) and not looks_extruded(dome)
    assert looks_extruded(Seen3D(seen.points, None, BAND))  # one contour height, no relief


def test_a_bridging_grasp_is_rated_on_the_worse_end_of_its_bridge():
    contour, seen = _seen(lambda x: 0.01 + 0.0 * x)
    grasps = support_grasps(contour, np.zeros(2), GRIPPER, 0.3)
    across = min(grasps, key=lambda g: abs(np.cos(g.angle)))  # along y, through the centre
    ends = (np.array([[-0.01, across.p1[1]], [0.004, across.p1[1]]]), across.p2[None, :])
    bridged = replace(across, pad_contacts=ends)
    assert len(rest_pairs(bridged)) == 2 and len(rest_pairs(across)) == 1
    q = grasp_quality_3d(bridged, contour, seen, np.zeros(2), GRIPPER, 0.3, 0.0)
    # the worse end is the one 10 mm off the axis: the centre's distance from the line
    # through it and p2, and that chord's lean across the closing line (y)
    p1, p2 = ends[0][0], across.p2
    chord = p2 - p1
    arm = abs(p1[0] * p2[1] - p1[1] * p2[0]) / np.hypot(*chord)
    tan_a = abs(chord[0]) / abs(chord[1])
    expected = grip_per_weight_3d(arm, tan_a, 0.0, 0.3, GRIPPER.torsion_length)
    assert q.grip_per_weight == pytest.approx(expected, rel=1e-6)
    plain = grasp_quality_3d(across, contour, seen, np.zeros(2), GRIPPER, 0.3, 0.0)
    assert q.grip_per_weight > plain.grip_per_weight
