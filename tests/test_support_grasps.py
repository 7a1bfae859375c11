"""Pad grasps through a point, against the ellipse's support points in closed form."""

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.support_grasps import support_grasps

A, B = 0.04, 0.025  # semi-axes [m]


def _ellipse() -> Contour:
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    return Contour.fit(np.column_stack([A * np.cos(t), B * np.sin(t)]), smoothing=0.0)


def test_grasps_through_the_centre_of_an_ellipse_rest_on_its_support_points():
    gripper = ParallelJawGripper(0.01, 0.025, 0.12, 0.005)
    grasps = support_grasps(_ellipse(), np.zeros(2), gripper, 0.3)
    assert grasps
    for g in grasps:
        c = np.array([np.cos(g.angle), np.sin(g.angle)])
        assert g.mu_required < 0.3
        # the pads rest where the outline is outermost along -c and +c in their strips
        chord = g.p2 - g.p1
        assert g.width == pytest.approx(chord @ c)
        assert g.mu_required == pytest.approx(abs(chord[0] * c[1] - chord[1] * c[0]) / (chord @ c))

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    through = [g for g in grasps if abs(cross(g.p2 - g.p1, -g.p1)) / g.width < 1e-4]
    # a closing line along an axis: contacts at the axis' ends, no in-plane friction
    widths = sorted(round(g.width, 4) for g in through if g.mu_required < 1e-3)
    assert widths[0] == pytest.approx(2 * B, abs=2e-4)
    assert widths[-1] == pytest.approx(2 * A, abs=2e-4)


def test_support_points_are_the_outermost_in_the_strip():
    gripper = ParallelJawGripper(0.01, 0.025, 0.12, 0.005)
    contour = _ellipse()
    _, outline = contour.sample(4096)
    for g in support_grasps(contour, np.array([0.003, -0.002]), gripper, 0.5):
        c = np.array([np.cos(g.angle), np.sin(g.angle)])
        # no point of the ellipse is further out than its analytic support point, and the
        # pads' contacts are the outermost points of the outline in their strips
        support = np.array([A**2 * c[0], B**2 * c[1]]) / np.hypot(A * c[0], B * c[1])
        assert g.p2 @ c <= support @ c + 1e-6 and g.p1 @ c >= -(support @ c) - 1e-6
        across = np.array([-c[1], c[0]])
        for p, sign in ((g.p1, -1.0), (g.p2, 1.0)):
            near = (np.abs((outline - p) @ across) < 1e-3) & (sign * (outline @ c) > 0)
            assert sign * (p @ c) >= np.max(sign * (outline[near] @ c)) - 1e-4
