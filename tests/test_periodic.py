"""symgrasp.planner.periodic: angle wrapping and shortest differences on a circle, by hand."""

import numpy as np
import pytest

from symgrasp.planner.periodic import periodic_difference, periodic_gap, wrap_angle


def test_wrap_angle_range_and_types():
    assert wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2)
    assert wrap_angle(-3 * np.pi / 2) == pytest.approx(np.pi / 2)
    assert wrap_angle(np.pi) == pytest.approx(-np.pi)  # [-pi, pi): pi maps to -pi
    assert isinstance(wrap_angle(1.0), float)
    rng = np.random.default_rng(0)
    angle = rng.uniform(-50, 50, 1000)
    wrapped = wrap_angle(angle)
    assert wrapped.shape == angle.shape
    assert np.all((wrapped >= -np.pi) & (wrapped < np.pi))
    turns = (angle - wrapped) / (2 * np.pi)  # a whole number of turns removed
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)


def test_periodic_difference_is_the_shortest_way_round():
    assert periodic_difference(0.5, 9.5, 10.0) == pytest.approx(1.0)
    assert periodic_difference(9.5, 0.5, 10.0) == pytest.approx(-1.0)
    assert periodic_difference(3.0, 1.0, 10.0) == pytest.approx(2.0)
    assert periodic_difference(6.0, 0.0, 10.0) == pytest.approx(-4.0)
    assert isinstance(periodic_difference(1.0, 2.0, 3.0), float)
    rng = np.random.default_rng(1)
    a, b = rng.uniform(0, 7, (2, 500))
    d = periodic_difference(a, b, 7.0)
    assert np.all((d >= -3.5) & (d < 3.5))
    np.testing.assert_allclose(np.mod(b + d - a + 3.5, 7.0), 3.5, atol=1e-12)  # b + d = a
    brute = np.min(np.abs(a - b + 7.0 * np.arange(-2, 3)[:, None]), axis=0)
    np.testing.assert_allclose(periodic_gap(a, b, 7.0), brute, atol=1e-12)
