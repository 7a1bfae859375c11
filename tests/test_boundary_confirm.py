"""Grasps confirmed by the raw boundary (`symgrasp.planner.boundary_confirm`), against
lines and polygons of known slope."""

import dataclasses

import numpy as np
import pytest

from symgrasp.planner.boundary_confirm import (
    MAX_OFFSET_PX,
    MU_TOLERANCE,
    ON_BOUNDARY_PX,
    PRECISE_SE,
    audit,
    boundary_needs,
    confirmed_order,
)
from symgrasp.planner.grasps import Grasp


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
    (need,), (se,) = boundary_needs(line, np.zeros((1, 2)), np.array([[1.0, 0.0]]))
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
        (need,), _ = boundary_needs(ring_t, pair_t[0, :1], np.array([[1.0, 0.0]]))
        assert need == pytest.approx(np.tan(np.radians(20.0)), abs=0.06)
        offset, contradicted, _ = audit(pair_t, np.array([0.0]), ring_t)
        assert offset[0] < ON_BOUNDARY_PX
        assert contradicted[0] == pytest.approx(np.tan(np.radians(20.0)), abs=0.06)
        assert np.isnan(audit(pair_t, np.array([np.tan(np.radians(20.0))]), ring_t)[1][0])
        assert np.isnan(audit(pair_r, np.array([0.0]), ring_r)[1][0])
    assert MU_TOLERANCE == 0.1


def test_a_contact_on_too_few_samples_is_not_measured():
    """A boundary sampled every 10 px: a contact on a side has under `MIN_SAMPLES`
    samples within reach, so its slope is not measured and the grasp stands."""
    ring = _ring(np.array([[0.0, 0], [80, 0], [80, 60], [0, 60]]), 10.0, 0.0, 0)
    pair = np.array([[[0.0, 35.0], [80.0, 35.0]]])
    assert np.isnan(boundary_needs(ring, pair[0, :1], np.array([[1.0, 0.0]]))).all()
    offset, contradicted, _ = audit(pair, np.array([0.0]), ring)
    assert offset[0] == pytest.approx(0.0, abs=1e-9) and np.isnan(contradicted[0])


def test_a_contact_off_the_boundary_contradicts_and_the_offset_is_a_segment_distance():
    """The offset is the distance to the nearest segment (not sample): a contact 0.3 px
    off a side sampled every 10 px, midway between two samples, stands; one
    `MAX_OFFSET_PX` + 1 px outside the side of a rectangle drops a grasp whose slope is
    right."""
    ring = _ring(np.array([[0.0, 0], [80, 0], [80, 60], [0, 60]]), 10.0, 0.0, 0)
    sparse = np.array([[[45.0, 0.3], [45.0, 60.0]]])
    assert audit(sparse, np.array([0.0]), ring)[0][0] == pytest.approx(0.3)
    dense = _ring(np.array([[0.0, 0], [80, 0], [80, 60], [0, 60]]), 1.0, 0.0, 0)
    on = np.array([[[0.0, 30.0], [80.0, 30.0]]])
    off = np.array([[[-MAX_OFFSET_PX - 1.0, 30.0], [80.0, 30.0]]])
    assert audit(on, np.array([0.0]), dense)[0][0] == pytest.approx(0.0, abs=1e-9)
    assert audit(off, np.array([0.0]), dense)[0][0] == pytest.approx(MAX_OFFSET_PX + 1.0)


def _grasp(p1, p2, accessible: bool) -> Grasp:
    p1, p2 = np.asarray(p1, float), np.asarray(p2, float)
    return Grasp("1", 0.0, 1.0, 0.0, 0.5, p1, p2, float(np.linalg.norm(p2 - p1)), 0.0, 0.0,
                 True, 0.5, accessible, "" if accessible else "blocked")  # fmt: skip


def test_confirmed_order_ranks_confirmed_first_and_claims_what_the_boundary_needs():
    """On a trapezoid with sides 20 degrees off vertical: an accessible grasp across the
    slanted sides claiming 0, one across the top and bottom (confirmed, needs 0), a
    blocked one across the top and bottom, one 5 px off the boundary and one 1.5 px off
    it. Order: the confirmed accessible, the slanted one claiming tan 20 (it ranks after),
    the blocked one; the two off the boundary dropped; with mu 0.2 the slanted one is
    dropped too. Without the two accessible grasps on the boundary, the one 1.5 px off
    stays (a grasp a pixel or two off is better than none), the one 5 px off does not."""
    h, top = 60.0, 40.0
    bottom = top + 2 * h * np.tan(np.radians(20.0))
    trapezoid = np.array([[-bottom / 2, 0], [bottom / 2, 0], [top / 2, h], [-top / 2, h]])
    ring = _ring(trapezoid, 1.0, 0.0, 0)
    mid = (bottom + top) / 4
    grasps = (
        _grasp([-mid, h / 2], [mid, h / 2], True),
        _grasp([0.0, 0.0], [0.0, h], True),
        _grasp([5.0, 0.0], [5.0, h], False),
        _grasp([-mid - 5.0, h / 2], [mid, h / 2], True),
        _grasp([10.0, -1.5], [10.0, h], True),
    )
    contacts = np.array([[g.p1, g.p2] for g in grasps])
    ordered, index = confirmed_order(grasps, contacts, ring)
    assert ON_BOUNDARY_PX < 1.5 < MAX_OFFSET_PX
    assert list(index) == [1, 0, 2]
    assert ordered[1].mu_required == pytest.approx(np.tan(np.radians(20.0)), abs=1e-6)
    assert ordered[0] is grasps[1] and ordered[2] is grasps[2]
    assert list(confirmed_order(grasps, contacts, ring, mu=0.2)[1]) == [1, 2]
    rest = [2, 3, 4]
    assert list(confirmed_order([grasps[k] for k in rest], contacts[rest], ring)[1]) == [2, 0]


def test_a_claim_on_straight_sides_ranks_before_one_whose_slope_is_measured_imprecisely():
    """On a rectangle sampled every 1 px without noise, two accessible grasps: the first
    1 px above the bottom corners, claiming what the boundary there measures (0.54: the
    samples within reach turn the corner, so the line's slope has a standard error of
    0.18, over `PRECISE_SE`: neither confirmed precisely nor contradicted), the second
    across the middles of the sides claiming 0 (standard error 0). The second ranks
    first; both claims are kept."""
    h = 60.0
    ring = _ring(np.array([[-40.0, 0], [40.0, 0], [40.0, h], [-40.0, h]]), 1.0, 0.0, 0)
    grasps = (
        dataclasses.replace(_grasp([-40.0, 1.0], [40.0, 1.0], True), mu_required=0.54),
        _grasp([-40.0, h / 2], [40.0, h / 2], True),
    )
    contacts = np.array([[g.p1, g.p2] for g in grasps])
    offset, contradicted, se = audit(contacts, np.array([0.54, 0.0]), ring)
    assert np.isnan(contradicted).all() and offset.max() < ON_BOUNDARY_PX
    assert se[0] == pytest.approx(0.18, abs=0.01) and se[1] == pytest.approx(0.0, abs=1e-9)
    assert se[0] > PRECISE_SE
    ordered, index = confirmed_order(grasps, contacts, ring)
    assert list(index) == [1, 0] and ordered[1].mu_required == 0.54
