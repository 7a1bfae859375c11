"""Grasps confirmed by the raw boundary (`symgrasp.planner.boundary_confirm`), against
lines and polygons of known slope, and small objects traced at full resolution."""

import numpy as np
import pytest

from symgrasp.planner.boundary_confirm import MU_TOLERANCE, boundary_need, confirmed
from symgrasp.planner.silhouette import SMALL_EXTENT_PX, find_silhouettes
from symgrasp.sim import synthetic as syn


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


def test_a_small_square_is_traced_at_full_resolution():
    """A 60 px square (under `SMALL_EXTENT_PX`) on a 640 x 480 image: its boundary has a
    sample about every pixel (half resolution: every 2 to 3) and its corners are kept
    within 1.5 px (the half-resolution opening rounds them by 3 px or more)."""
    assert SMALL_EXTENT_PX > 60
    a = 0.3
    vertices = np.array([300.0, 200.0]) + 30.0 * np.sqrt(2) * np.column_stack(
        [
            np.cos(a + np.pi / 4 + np.arange(4) * np.pi / 2),
            np.sin(a + np.pi / 4 + np.arange(4) * np.pi / 2),
        ]
    )
    ends = zip(vertices, np.roll(vertices, -1, axis=0), strict=True)
    dense = np.vstack(
        [p + np.linspace(0, 1, 200, endpoint=False)[:, None] * (q - p) for p, q in ends]
    )
    (sil,) = find_silhouettes(syn.render([dense], [(30, 30, 200)], syn.SceneStyle(noise_sigma=3)))
    step = np.linalg.norm(np.diff(sil.boundary, axis=0), axis=1)
    assert np.median(step) < 1.5
    for v in vertices:
        assert np.linalg.norm(sil.boundary - v, axis=1).min() < 1.5
