"""Sloped contacts: the friction cone in closed form against a cone check, and the flank
of a cone seen in a relief against its analytic slope."""

import numpy as np
import pytest

from symgrasp.planner.quality3d import (
    flank_elevation,
    grip_per_weight_3d,
    slope_factor,
    sloped_grip_per_weight,
    squeeze_out_grip_per_weight,
)
from symgrasp.planner.relief import Relief


def _in_cone(grips: np.ndarray, elevation: float, mu: float, weight: float = 1.0) -> np.ndarray:
    """Whether the left pad's force on the object, (grip, weight / 2) in (x, z), lies in
    the cone of half-angle atan(mu) about the inward normal (cos e, -sin e), for each grip:
    vectors, no angles."""
    f = np.column_stack([grips, np.full(len(grips), weight / 2)])
    inward = np.array([np.cos(elevation), -np.sin(elevation)])
    return f @ inward >= np.cos(np.arctan(mu)) * np.linalg.norm(f, axis=1)


GRIPS = np.linspace(1e-4, 20.0, 400_001)  # steps of 5e-5


@pytest.mark.parametrize("elevation_deg", [-30.0, -10.0, 0.0, 5.0, 12.0, 16.0])
@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_sloped_grip_is_the_least_grip_in_the_cone(elevation_deg, mu):
    e = np.deg2rad(elevation_deg)
    held = _in_cone(GRIPS, e, mu)
    expected = sloped_grip_per_weight(e, mu)
    if np.isinf(expected) or expected > GRIPS[-1]:
        assert not held.any()
        return
    assert GRIPS[np.argmax(held)] == pytest.approx(expected, abs=1e-4)


def test_vertical_face_needs_one_over_two_mu():
    assert sloped_grip_per_weight(0.0, 0.3) == pytest.approx(1 / 0.6)
    assert slope_factor(0.0, 0.3) == pytest.approx(1.0)
    assert slope_factor(np.deg2rad(10), 0.3) > 1.0 > slope_factor(np.deg2rad(-10), 0.3)
    assert np.isinf(sloped_grip_per_weight(np.arctan(0.3) + 1e-6, 0.3))


@pytest.mark.parametrize("elevation_deg", [-25.0, -40.0])
def test_face_turned_down_beyond_the_cone_squeezes_out_above_a_grip(elevation_deg):
    e, mu = np.deg2rad(elevation_deg), 0.3
    limit = squeeze_out_grip_per_weight(e, mu)
    grips = np.linspace(1e-3, 3 * limit, 30_001)
    held = _in_cone(grips, e, mu)
    assert grips[held].max() == pytest.approx(limit, rel=1e-3)
    assert np.isinf(squeeze_out_grip_per_weight(np.deg2rad(-10), mu))


def _cone_relief(radius: float, height: float, table: float, step: float = 2e-4) -> Relief:
    x, y = np.meshgrid(np.arange(-radius, radius, step), np.arange(-radius, radius, step))
    r = np.hypot(x, y)
    keep = r <= radius
    z = table + height * (1 - r[keep] / radius)
    points = np.column_stack([x[keep], y[keep], z])
    return Relief(points, np.full(len(points), step**2), table)


@pytest.mark.parametrize("height", [0.01, 0.03, 0.06])
def test_flank_of_a_cone_has_its_analytic_elevation(height):
    table, radius = 0.5, 0.03
    relief = _cone_relief(radius, height, table)
    contact = np.array([radius, 0.0])
    e = flank_elevation(relief, contact, np.array([-1.0, 0.0]), table + 0.0015)
    assert e == pytest.approx(np.arctan(radius / height), abs=np.deg2rad(1.0))


def test_contact_inside_the_band_is_a_vertical_face():
    relief = _cone_relief(0.03, 0.03, 0.5)
    # the band's bottom below the rim: the pad meets the extremal contour itself
    assert flank_elevation(relief, np.array([0.03, 0.0]), np.array([-1.0, 0.0]), 0.49) == 0.0


def _least_grip_3d(d, tan_a, tan_b, mu, a_t, weight=1.0):
    """Least squeeze F with the worse pad's load in the elliptic soft-finger cone: in-plane
    F tan a, vertical F tan b + W / 2, torsion W d / 2; by bisection on the inequality."""
    from scipy.optimize import brentq

    def margin(f):
        sliding2 = (f * tan_a) ** 2 + (f * tan_b + weight / 2) ** 2
        return f**2 - sliding2 / mu**2 - (weight * d / 2) ** 2 / (mu * a_t) ** 2

    return brentq(margin, 1e-9, 1e6)


@pytest.mark.parametrize("tan_b", [0.0, 0.05, 0.15])
@pytest.mark.parametrize("d", [0.0, 0.004])
def test_contacts_at_two_heights_need_the_cone_grip(tan_b, d):
    mu, a_t, tan_a = 0.3, 0.005, 0.1
    expected = _least_grip_3d(d, tan_a, tan_b, mu, a_t)
    assert grip_per_weight_3d(d, tan_a, tan_b, mu, a_t) == pytest.approx(expected, rel=1e-9)


def test_level_contacts_are_the_outline_quality():
    from symgrasp.planner.quality import grasp_quality

    q = grasp_quality(
        np.array([0.0, -0.03]), np.array([0.0, 0.03]), 0.1, (0.0, 0.0),
        np.array([0.004, 0.0]), 0.005, 0.3,
    )  # fmt: skip
    assert grip_per_weight_3d(0.004, 0.1, 0.0, 0.3, 0.005) == pytest.approx(q.grip_per_weight)
    assert np.isinf(grip_per_weight_3d(0.0, 0.2, 0.25, 0.3, 0.005))
