"""The closed loop's geometry against analytic truth (controllers/servo_geometry.py): the
far side of an outline from the camera's nadir (a circle: exactly the points where the outward
radius points away from the nadir, in either winding), and sightings moved from the table
to a raised plane (a point at a known height seen from a moving camera: its table rays
land where they land, moved back they are the point), and when a moving point leaves a
circle (the arm's reach)."""

import numpy as np
import pytest

from symgrasp.controllers.servo_geometry import far_side, leaving_time, sightings_at


def test_far_side_of_a_circle_is_where_the_radius_points_away():
    s = np.linspace(0.0, 2 * np.pi, 360, endpoint=False)
    centre, nadir = np.array([0.55, -0.1]), np.array([0.47, -0.02])
    circle = centre + 0.03 * np.column_stack([np.cos(s), np.sin(s)])
    truth = np.sum((circle - centre) * (circle - nadir), axis=1) > 0
    assert truth.sum() > 180  # more than half is seen from outside the circle's far side
    np.testing.assert_array_equal(far_side(circle, nadir), truth)
    np.testing.assert_array_equal(far_side(circle[::-1], nadir), truth[::-1])


def test_sightings_moved_to_their_height_are_the_point():
    table_z, height = 0.5, 0.53
    point = np.array([0.6, -0.08])
    sightings = []
    for k, camera in enumerate([[0.45, -0.2, 0.8], [0.52, -0.12, 0.81], [0.6, -0.08, 0.79]]):
        camera = np.array(camera)
        ray = np.array([*point, height]) - camera
        on_table = camera + ray * (table_z - camera[2]) / ray[2]
        sightings.append((0.1 * k, camera, on_table[:2]))
    for _, xy in sightings_at(sightings, height, table_z):
        np.testing.assert_allclose(xy, point, atol=1e-12)


def test_leaving_time_of_a_circle():
    """Straight at the rim, across it (a chord: 0.3^2 + x^2 = 0.5^2, x = 0.4), outside, still."""
    assert leaving_time(np.array([0.3, 0.0]), np.array([0.1, 0.0]), 0.5) == pytest.approx(2.0)
    assert leaving_time(np.array([0.0, 0.3]), np.array([0.1, 0.0]), 0.5) == pytest.approx(4.0)
    assert leaving_time(np.array([0.0, 0.3]), np.array([-0.1, 0.0]), 0.5) == pytest.approx(4.0)
    assert leaving_time(np.array([0.6, 0.0]), np.array([-0.1, 0.0]), 0.5) == 0.0
    assert leaving_time(np.array([0.3, 0.0]), np.zeros(2), 0.5) == np.inf
