"""Grasps confirmed by the raw boundary (`symgrasp.planner.boundary_confirm`), against
lines and polygons of known slope."""

import numpy as np
import pytest

from symgrasp.planner.boundary_confirm import MU_TOLERANCE, boundary_need, confirmed


def _ring(vertices: np.ndarray, spacing: float, noise: float, seed: int) -> np.ndarray:
    """A closed polygon sampled every ``spacing`` px, with Gaussian noise across it."""
    rng = np.random.default_rng(seed)
    out = []
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0), strict=True):
        n = max(int(np.linalg.norm(b - a) / spacing), 1)
        t = np.arange(n)[:, None] / n
        side = a + t * (b - a)
        normal = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a)
        out.append(side + rng.normal(0.0, noise, (n, 1)) * normal)
    return np.vstack(out)


@pytest.mark.parametrize("slope_deg", [0.0, 10.0, 25.0])
def test_need_on_a_sampled_line_is_its_slope(slope_deg):
    """A straight side at angle b to the closing line's normal needs tan b."""
    b = np.radians(slope_deg)
    t = np.linspace(-10, 10, 21)[:, None]
    line = t * np.array([np.sin(b), np.cos(b)])  # the side; the closing line is x
    need, se = boundary_need(line, np.zeros(2), np.array([1.0, 0.0]))
    assert need == pytest.approx(np.tan(b), abs=1e-9) and se == pytest.approx(0.0, abs=1e-9)


def test_a_trapezoid_contradicts_a_frictionless_claim_and_a_rectangle_does_not():
    """Contacts halfway up the slanted sides of an isosceles trapezoid (sides 20 degrees
    off the closing line's normal) need tan 20 = 0.36; claiming 0 is contradicted,
    claiming 0.36 is not; on a rectangle a claim of 0 stands. Noise 0.3 px, 1 px samples."""
    h, top, bottom = 60.0, 40.0, 40.0 + 2 * 60.0 * np.tan(np.radians(20.0))
    trapezoid = np.array([[-bottom / 2, 0], [bottom / 2, 0], [top / 2, h], [-top / 2, h]])
    rectangle = np.array([[-40.0, 0], [40.0, 0], [40.0, h], [-40.0, h]])
    mid = (bottom + top) / 4
    pair_t = np.array([[[-mid, h / 2], [mid, h / 2]]])
    pair_r = np.array([[[-40.0, h / 2], [40.0, h / 2]]])
    for seed in range(5):
        ring_t = _ring(trapezoid, 1.0, 0.3, seed)
        ring_r = _ring(rectangle, 1.0, 0.3, seed)
        need, _ = boundary_need(ring_t, pair_t[0, 0], np.array([1.0, 0.0]))
        assert need == pytest.approx(np.tan(np.radians(20.0)), abs=0.06)
        assert not confirmed(pair_t, np.array([0.0]), ring_t)[0]
        assert confirmed(pair_t, np.array([np.tan(np.radians(20.0))]), ring_t)[0]
        assert confirmed(pair_r, np.array([0.0]), ring_r)[0]
    assert MU_TOLERANCE == 0.1


def test_a_contact_where_the_boundary_is_missing_is_not_measured():
    ring = _ring(np.array([[0.0, 0], [80, 0], [80, 60], [0, 60]]), 1.0, 0.0, 0)
    far = np.array([[[-30.0, 30.0], [110.0, 30.0]]])  # both contacts 30 px off the boundary
    assert boundary_need(ring, far[0, 0], np.array([1.0, 0.0])) is None
    assert confirmed(far, np.array([0.0]), ring)[0]
