"""Tracking (planner/tracking.py): the constant-velocity filter predicts a constant-velocity
target exactly; the outline tracker recovers a known rigid motion from a whole and from a
partial view. (The depth heights of the closed loop are the RGB-D path's:
tests/test_vision_rgbd.py.)"""

import numpy as np
import pytest

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.tracking import ConstantVelocityFilter, OutlineTracker, Pose2D


def test_filter_predicts_a_constant_velocity_target_exactly():
    x0, v = np.array([0.1, -0.5, 0.3]), np.array([0.02, 0.04, -0.01])
    f = ConstantVelocityFilter(window=0.3)
    times = 1.0 + np.arange(20) / 30.0
    for t in times:
        f.update(t, x0 + v * t)
    assert len(f) == 10  # the last 0.3 s: 9 intervals of 1/30 s
    for t in (times[-1], times[-1] + 0.5, 7.0):
        np.testing.assert_allclose(f.predict(t), x0 + v * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(f.velocity(), v, atol=1e-11)
    np.testing.assert_allclose(f.residual(), 0.0, atol=1e-12)  # a steady motion


def test_filter_residual_of_a_push_is_its_departure_from_a_line():
    """A target that stops at t = 0.15 s: its positions depart from their least-squares
    line by the largest residual computed directly."""
    f = ConstantVelocityFilter(window=0.3, dim=1)
    times = np.arange(10) / 30.0
    x = np.minimum(times, 0.15) * 0.2
    for t, xt in zip(times, x, strict=True):
        f.update(t, [xt])
    slope, intercept = np.polyfit(times, x, 1)
    expected = np.max(np.abs(x - (slope * times + intercept)))
    assert expected > 1e-3 and f.residual()[0] == pytest.approx(expected, rel=1e-9)


def test_filter_queried_between_updates_fits_what_it_holds():
    """Queried after every update (its fit kept until the next), the filter predicts what
    a new filter given the same measurements does."""
    rng = np.random.default_rng(3)
    f, seen = ConstantVelocityFilter(window=0.2, dim=2), []
    for t in np.arange(15) / 30.0:
        x = rng.normal(size=2)
        f.update(t, x)
        seen.append((t, x))
        fresh = ConstantVelocityFilter(window=0.2, dim=2)
        for ts, xs in seen:
            fresh.update(ts, xs)
        np.testing.assert_array_equal(f.predict(t + 0.1), fresh.predict(t + 0.1))
    f.reset(1.0, np.ones(2))
    np.testing.assert_array_equal(f.velocity(), np.zeros(2))


def test_filter_averages_noise_and_restarts():
    rng = np.random.default_rng(0)
    f = ConstantVelocityFilter(window=1.0, dim=1)
    for t in np.arange(31) / 30.0:
        f.update(t, [0.05 * t + rng.normal(0, 1e-4)])
    assert f.velocity()[0] == pytest.approx(0.05, abs=2e-3)
    f.reset(2.0, [1.0])
    assert len(f) == 1 and f.predict(5.0)[0] == 1.0  # one sample: no velocity
    with pytest.raises(PlannerError):
        ConstantVelocityFilter(0.3).predict(0.0)


def _ellipse(n=300):
    s = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([0.5 + 0.03 * np.cos(s), 0.1 + 0.018 * np.sin(s)])


@pytest.mark.parametrize("part", [1.0, 0.5])
def test_tracker_recovers_a_rigid_motion(part):
    """An ellipse moved by 8 mm and 0.1 rad: recovered within 1e-6 from a guess 3 mm and
    0.03 rad off, from the whole outline and from its half (a view cut by the border)."""
    ref = _ellipse()
    # rotate about the outline's centroid, then translate by 8 mm
    c = ref.mean(axis=0)
    truth = Pose2D(0.1, c + np.array([0.006, -0.0053]) - Pose2D(0.1, np.zeros(2)).apply(c))
    seen = truth.apply(ref)[: int(part * len(ref))]
    guess = Pose2D(truth.theta - 0.03, truth.t + np.array([0.003, 0.0]))
    result = OutlineTracker(ref).track(seen, guess)
    assert result.pose.theta == pytest.approx(truth.theta, abs=1e-6)
    np.testing.assert_allclose(result.pose.t, truth.t, atol=1e-6)
    assert result.rms < 1e-6


def test_tracker_needs_enough_points():
    with pytest.raises(PlannerError, match="need 12"):
        OutlineTracker(_ellipse()).track(_ellipse()[:5], Pose2D(0.0, np.zeros(2)))
