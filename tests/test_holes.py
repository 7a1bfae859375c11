"""Expansive grasps inside holes (symgrasp.planner.holes) against exact circles and ellipses."""

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.holes import find_hole_grasps
from symgrasp.planner.shapes import ellipse, ring_inner

HOLE_RADIUS = 0.6  # symgrasp.planner.shapes.ring_inner


def _ring_hole() -> Contour:
    return Contour.fit(ring_inner(256))  # the clockwise hole, fitted as its own CCW contour


def test_ring_hole_grasps_are_its_diameters():
    grasps = find_hole_grasps(_ring_hole())
    assert len(grasps) >= 8
    assert {g.kind for g in grasps} == {"1"}
    assert not any(g.compressive for g in grasps)  # expansive: the jaws push outwards
    for g in grasps:
        # a diameter: both contacts on the circle, opposite each other (measured 2.4e-6)
        assert g.width == pytest.approx(2 * HOLE_RADIUS, abs=1e-4)
        np.testing.assert_allclose(np.linalg.norm([g.p1, g.p2], axis=1), HOLE_RADIUS, atol=1e-4)
        np.testing.assert_allclose(g.p1 + g.p2, 0.0, atol=1e-4)
        assert g.mu_required < 1e-4
        assert abs(g.stability) < 0.01  # a circle's diameters are neutral
        # the opening line is the diameter itself
        direction = (g.p2 - g.p1) / np.linalg.norm(g.p2 - g.p1)
        assert abs(direction @ [np.cos(g.angle), np.sin(g.angle)]) == pytest.approx(1.0, abs=1e-6)
    # diameters in many directions, not copies of one
    angles = np.unique(np.round(np.mod([g.angle for g in grasps], np.pi), 2))
    assert len(angles) >= 8


def test_the_same_contour_as_an_outline_is_compressive():
    # the disc the hole outlines, squeezed from outside: compressive, the same diameters
    grasps = find_grasps(_ring_hole())
    assert grasps and all(g.compressive for g in grasps if g.kind == "1")


def test_elliptic_hole_is_held_stably_along_its_major_axis():
    a, b = 1.0, 0.6
    grasps = find_hole_grasps(Contour.fit(ellipse(256, a, b)[::-1]))
    assert [g.kind for g in grasps] == ["1", "1"]
    major, minor = grasps  # ranked by stability: opening jaws settle at the widest
    assert major.width == pytest.approx(2 * a, rel=1e-3)
    assert minor.width == pytest.approx(2 * b, rel=1e-3)
    # index (2/pi) arctan(e w''/w), w''/w = rho1/w + rho2/w - 1 with rho = b^2/a, a^2/b
    assert major.stability == pytest.approx(2 / np.pi * np.arctan(1 - b**2 / a**2), abs=0.01)
    assert minor.stability == pytest.approx(2 / np.pi * np.arctan(1 - a**2 / b**2), abs=0.01)


def _gripper(thickness=0.1, depth=0.05, max_opening=2.0):
    return ParallelJawGripper(
        jaw_thickness=thickness, jaw_depth=depth, max_opening=max_opening, clearance=0.02
    )


def test_access_narrow_pads_rest_on_the_contacts():
    # sagitta depth^2 / (8 R) = 5.2e-4 < contact tolerance 0.02 depth = 1e-3
    grasps = find_hole_grasps(_ring_hole(), _gripper(depth=0.05))
    assert grasps and all(g.accessible and g.pad_contacts is None for g in grasps)


def test_access_wide_flat_pads_bridge_the_round_hole():
    depth = 0.2  # sagitta 8.3e-3 > tolerance 4e-3: the pad rests on its two edges
    grasps = find_hole_grasps(_ring_hole(), _gripper(depth=depth))
    assert grasps and all(g.bridging and not g.accessible and g.executable for g in grasps)
    spacing = 2 * np.pi * HOLE_RADIUS / 720  # the accessibility samples
    for g in grasps:
        for ends, contact in zip(g.pad_contacts, (g.p1, g.p2), strict=True):
            assert ends.shape == (2, 2)
            np.testing.assert_allclose(np.linalg.norm(ends, axis=1), HOLE_RADIUS, atol=1e-3)
            assert np.linalg.norm(ends[1] - ends[0]) == pytest.approx(depth, abs=2 * spacing)
            # the edges' midpoint lies on the contact's radius, at the chord's distance
            chord_mid = contact * np.sqrt(HOLE_RADIUS**2 - (depth / 2) ** 2) / HOLE_RADIUS
            np.testing.assert_allclose(ends.mean(axis=0), chord_mid, atol=2 * spacing)


def test_access_closed_jaws_too_thick_and_opening_too_small():
    # closed jaws 2 (0.6 + 0.02) = 1.24 > the 1.2 hole
    grasps = find_hole_grasps(_ring_hole(), _gripper(thickness=0.6))
    assert grasps and all("hole too narrow" in g.reason for g in grasps)
    # inner faces open to 1.2 - 2 x 0.1 = 1.0 > 0.5
    grasps = find_hole_grasps(_ring_hole(), _gripper(max_opening=0.5))
    assert grasps and all(g.reason.startswith("too wide") for g in grasps)


def test_friction_filter_and_bad_mu():
    assert find_hole_grasps(_ring_hole(), mu=0.0) == []
    with pytest.raises(PlannerError, match="friction coefficient"):
        find_hole_grasps(_ring_hole(), mu=-1.0)
