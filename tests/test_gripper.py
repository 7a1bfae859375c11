"""Parallel-jaw gripper: validation, scaling, and accessibility on hand-checked geometry."""

import numpy as np
import pytest

from symgrasp.planner import shapes
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.gripper import ParallelJawGripper

GRIPPER = ParallelJawGripper(jaw_thickness=0.1, jaw_depth=0.3, max_opening=3.0, clearance=0.05)


def _outline(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    step = np.linalg.norm(np.diff(points, axis=0, append=points[:1]), axis=1)
    return points, np.r_[0.0, np.cumsum(step)[:-1]]


def _check(gripper, points, p1, p2):
    outline, s = _outline(points)
    p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
    (result,) = gripper.access(outline, s, p1, p2, (p2 - p1) / np.linalg.norm(p2 - p1))
    return result.accessible, result.reason


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"jaw_thickness": 0.0}, "jaw_thickness"),
        ({"jaw_depth": -1.0}, "jaw_depth"),
        ({"max_opening": float("nan")}, "max_opening"),
        ({"clearance": -0.1}, "clearance"),
        ({"clearance": 2.0}, "no opening"),
    ],
)
def test_bad_dimensions_raise_a_clear_error(kwargs, match):
    base = {"jaw_thickness": 0.1, "jaw_depth": 0.3, "max_opening": 3.0, "clearance": 0.05}
    with pytest.raises(PlannerError, match=match):
        ParallelJawGripper(**(base | kwargs))


def test_scaled_multiplies_every_length():
    big = GRIPPER.scaled(500.0)
    assert (big.jaw_thickness, big.jaw_depth, big.max_opening, big.clearance) == (
        pytest.approx(50.0),
        pytest.approx(150.0),
        pytest.approx(1500.0),
        pytest.approx(25.0),
    )
    with pytest.raises(PlannerError, match="scale factor"):
        GRIPPER.scaled(0.0)


def test_ellipse_axis_grasps_are_accessible_unless_too_wide():
    points = shapes.ellipse(720, 1.0, 0.6)
    assert _check(GRIPPER, points, (0, -0.6), (0, 0.6)) == (True, "")
    assert _check(GRIPPER, points, (-1, 0), (1, 0)) == (True, "")
    narrow = ParallelJawGripper(0.1, 0.3, max_opening=1.5, clearance=0.05)
    ok, reason = _check(narrow, points, (-1, 0), (1, 0))
    assert not ok and reason == "too wide: needs 2.1 > max opening 1.5"


def test_smile_axis_grasp_bridges_the_mouth():
    """The top contact (0, b) sits in the concave mouth: y = b sin t + k cos^2 t rises on both
    sides, to y(0.15) = 0.35 sqrt(1 - 0.15^2) + 0.8 0.15^2 = 0.3640 at the pad's edges, so
    jaw 2 rests on the mouth at x = +-0.15, 0.014 short of its contact (it bridges it); the
    convex bottom jaw rests on its own contact."""
    points = shapes.smile(720)
    p1, p2 = np.array([0.0, -0.35]), np.array([0.0, 0.35])
    outline, s = _outline(points)
    (access,) = GRIPPER.access(outline, s, p1, p2, np.array([0.0, 1.0]))
    assert not access.accessible and access.reason.startswith("bridging:")
    bottom, top = access.pad_contacts
    np.testing.assert_allclose(bottom, [p1], atol=1e-12)
    spacing = np.linalg.norm(np.diff(outline, axis=0), axis=1).max()
    assert np.allclose(np.sort(top[:, 0]), [-0.15, 0.15], atol=spacing)
    edge_y = 0.35 * np.sqrt(1 - 0.15**2) + 0.8 * 0.15**2
    assert np.allclose(top[:, 1], edge_y, atol=0.2 * spacing)  # the mouth's slope is < 0.2


def test_a_step_on_one_side_of_the_contact_blocks_the_jaw():
    """A box whose top steps up by 0.02 at x = 0.1: pads 0.3 deep centred on x = 0 meet the
    step (x in [0.1, 0.15]) before the contact (0, 0.3), on one side only: no bridge."""
    top = [(1.0, 0.32), (0.1, 0.32), (0.1, 0.3), (-1.0, 0.3)]
    corners = np.array([(-1.0, -0.3), (1.0, -0.3), *top])
    side = np.linspace(0, 1, 60, endpoint=False)[:, None]
    points = np.vstack(
        [c + side * (n - c) for c, n in zip(corners, np.roll(corners, -1, 0), strict=True)]
    )
    ok, reason = _check(GRIPPER, points, (0.0, -0.3), (0.0, 0.3))
    assert not ok
    assert reason.startswith("blocked: jaw 2 meets the contour at s=")
    assert reason.endswith("before its contact")


def test_contact_tolerance_is_an_absolute_length_in_the_gripper():
    """Default 2% of the pad depth; scaled with the gripper; a concave side whose sagitta
    over the pad is below the tolerance is the contact itself, above it a bridge.

    A disc of radius 1 with a circular dent of radius R = 2 at the top, its bottom at
    (0, 0.9): across the pad
    (half depth 0.15) the dent rises by R - sqrt(R^2 - 0.15^2) = 0.00563 at the edges."""
    assert GRIPPER.contact_tolerance == pytest.approx(0.02 * 0.3)
    assert GRIPPER.scaled(500.0).contact_tolerance == pytest.approx(3.0)
    with pytest.raises(PlannerError, match="contact_tolerance"):
        ParallelJawGripper(0.1, 0.3, 3.0, 0.05, contact_tolerance=0.0)
    # the dent's circle x^2 + (y - 2.9)^2 = 4 meets the unit circle at y = 0.9328
    y_meet = (2.9**2 + 1 - 4) / (2 * 2.9)
    theta = np.arctan2(y_meet, np.sqrt(1 - y_meet**2))
    t = np.linspace(np.pi - theta, 2 * np.pi + theta, 1500)
    x = np.linspace(np.cos(theta), -np.cos(theta), 400)[1:-1]
    points = np.vstack(
        [np.column_stack([np.cos(t), np.sin(t)]), np.column_stack([x, 2.9 - np.sqrt(4 - x**2)])]
    )
    sagitta = 2.0 - np.sqrt(4.0 - 0.15**2)
    p1, p2 = (0.0, -1.0), (0.0, 0.9)
    loose = ParallelJawGripper(0.1, 0.3, 3.0, 0.05, contact_tolerance=2 * sagitta)
    tight = ParallelJawGripper(0.1, 0.3, 3.0, 0.05, contact_tolerance=0.5 * sagitta)
    outline, s = _outline(points)
    closing = np.array([0.0, 1.0])
    (as_contact,) = loose.access(outline, s, np.array(p1), np.array(p2), closing)
    (bridged,) = tight.access(outline, s, np.array(p1), np.array(p2), closing)
    assert as_contact.accessible and as_contact.pad_contacts is None
    assert not bridged.accessible and bridged.pad_contacts is not None
    depth = bridged.pad_contacts[1][:, 1] - 0.9
    assert np.allclose(depth, sagitta, rtol=0.05)


def test_expansive_and_off_pad_grasps_are_refused():
    points = shapes.ellipse(720, 1.0, 0.6)
    outline, s = _outline(points)
    p1, p2 = np.array([0.0, -0.6]), np.array([0.0, 0.6])
    (verdict,) = GRIPPER.access(outline, s, p1, p2, np.array([0.0, -1.0]))
    assert not verdict.accessible and verdict.reason.startswith("expansive")
    # contacts 0.4 apart across the closing direction do not fit on 0.3-deep pads
    (verdict,) = GRIPPER.access(outline, s, np.array([-0.2, -0.6]), np.array([0.2, 0.6]),
                                np.array([0.0, 1.0]))  # fmt: skip
    assert not verdict.accessible and verdict.reason.startswith("off the pads: contacts 0.4 apart")


def test_waist_of_a_peanut_is_blocked_and_its_lobes_are_not():
    """Peanut r = 1 + 0.6 cos 2t: its waist (0, +-0.4) is concave (y = 0.4 + 6.25 x^2), so
    pads across the waist meet the lobes first; across the lobes the contacts are convex."""
    t = np.linspace(0, 2 * np.pi, 1440, endpoint=False)
    r = 1 + 0.6 * np.cos(2 * t)
    points = np.column_stack([r * np.cos(t), r * np.sin(t)])
    waist = 0.4
    deep = ParallelJawGripper(0.1, jaw_depth=1.0, max_opening=3.5, clearance=0.05)
    ok, reason = _check(deep, points, (0, -waist), (0, waist))
    assert not ok and reason.startswith("blocked: the open jaw 1 overlaps the contour")
    # across the lobes (x axis) the contacts are convex extremes: accessible
    assert _check(deep, points, (-1.6, 0), (1.6, 0)) == (True, "")


def test_flat_contact_touches_along_a_segment_and_other_contacts_are_reported():
    """A rectangle grasped across its long sides: the pad face lies on the flat side (a
    contact segment through the contact point), which is fine. An L grasped across its
    short arm: pads that reach the long arm's wall overlap it when open."""
    side = np.linspace(0, 1, 50, endpoint=False)[:, None]
    corners = np.array([[-0.5, -0.2], [0.5, -0.2], [0.5, 0.2], [-0.5, 0.2]])
    rect = np.vstack(
        [c + side * (n - c) for c, n in zip(corners, np.roll(corners, -1, 0), strict=True)]
    )
    gripper = ParallelJawGripper(0.1, jaw_depth=0.5, max_opening=1.0, clearance=0.05)
    assert _check(gripper, rect, (0.0, -0.2), (0.0, 0.2)) == (True, "")
    # an L: the contact on the short arm's top is lower than the long arm's top
    ell = np.array([[0, 0], [1.2, 0], [1.2, 0.3], [0.3, 0.3], [0.3, 1.0], [0, 1.0]], float)
    ell = np.vstack([c + side * (n - c) for c, n in zip(ell, np.roll(ell, -1, 0), strict=True)])
    ok, reason = _check(gripper, ell, (0.6, 0.0), (0.6, 0.3))
    assert ok, reason  # pads 0.5 deep centred at x = 0.6 stop at x = 0.35, short of the wall
    deeper = ParallelJawGripper(0.1, jaw_depth=1.0, max_opening=1.0, clearance=0.05)
    ok, reason = _check(deeper, ell, (0.6, 0.0), (0.6, 0.3))
    assert not ok and reason.startswith("blocked: the open jaw 2 overlaps")


def test_too_wide_is_the_opening_beyond_the_maximum():
    g = ParallelJawGripper(0.015, 0.025, 0.1, 0.01)
    assert g.opening(0.05) == pytest.approx(0.07)
    assert not g.too_wide(0.08) and g.too_wide(0.0801)
