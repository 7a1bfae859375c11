"""Outlines with corners, fitted by default with the corner-keeping fit
(symgrasp.planner.corner_fit):
exact against the polygons' own geometry, against the smooth ring fit on smooth curves, and
the corners' normal cones checked at every corner contact."""

import numpy as np
import pytest

from symgrasp.planner import shapes
from symgrasp.planner.bspline import Contour
from symgrasp.planner.corner_fit import CORNER_ANGLE, CORNER_ROUNDING, corner_samples
from symgrasp.planner.grasps import find_grasps


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z component of the cross product of 2-D vectors (..., 2)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _sampled(vertices: np.ndarray, per_side: int = 60) -> np.ndarray:
    step = np.linspace(0.0, 1.0, per_side, endpoint=False)[:, None, None]
    sides = vertices + step * (np.roll(vertices, -1, axis=0) - vertices)
    return sides.transpose(1, 0, 2).reshape(-1, 2)


def _random_polygon(seed: int) -> np.ndarray:
    """A star-shaped polygon of 5 to 9 vertices (non-convex in general), CCW, every vertex
    turning by 40 to 150 degrees (a vertex turning by less than `CORNER_ANGLE` is not a
    corner to the fit: it is fitted smoothly, and rings)."""
    rng = np.random.default_rng(seed)
    while True:
        k = int(rng.integers(5, 10))
        theta = np.sort(rng.uniform(0, 2 * np.pi, k))
        radius = rng.uniform(0.5, 1.0, k)
        v = np.c_[radius * np.cos(theta), radius * np.sin(theta)]
        d_in, d_out = v - np.roll(v, 1, 0), np.roll(v, -1, 0) - v
        turn = np.abs(np.arctan2(_cross(d_in, d_out), np.sum(d_in * d_out, axis=1)))
        if np.all((turn > np.radians(40)) & (turn < np.radians(150))):
            return v


@pytest.mark.parametrize("name", ["egg", "ellipse", "kidney", "smile", "star", "gear"])
def test_a_smooth_curve_finds_no_corner_and_gives_the_ring_fit_exactly(name):
    """No corner on a smooth outline: the default fit is the smooth ring fit, bit for bit,
    and so are its grasps."""
    points = getattr(shapes, name)(500)
    assert len(corner_samples(points, CORNER_ANGLE)[1]) == 0
    default, ring = Contour.fit(points), Contour.fit(points, corner_angle=None)
    np.testing.assert_array_equal(default.control_points, ring.control_points)
    a = find_grasps(default, include_symmetric=True)
    b = find_grasps(ring, include_symmetric=True)
    assert [(g.kind, g.s1, g.s2, g.mu_required) for g in a] == [
        (g.kind, g.s1, g.s2, g.mu_required) for g in b
    ]


@pytest.mark.parametrize("seed", range(8))
def test_a_polygons_corners_make_no_inflection(seed):
    """Random polygons: the ring fit rings (inflections along straight sides), the default
    fit has none, every span is exactly straight or one of the two per corner, and the
    curvature has the sign of its corner (convex corner > 0, reflex < 0) on corner spans."""
    vertices = _random_polygon(seed)
    points = _sampled(vertices)
    contour = Contour.fit(points)
    assert len(contour.inflections()) == 0
    assert len(Contour.fit(points, corner_angle=None).inflections()) > 0
    assert contour.n_spans == 5 * len(vertices)
    _, signs = contour.subspans()
    turn = _cross(vertices - np.roll(vertices, 1, 0), np.roll(vertices, -1, 0) - vertices)
    assert (signs == 0).sum() == 3 * len(vertices)
    assert sorted(signs[signs != 0]) == sorted(np.repeat(np.sign(turn), 2).astype(int))


def test_a_square_has_two_grasp_intervals_and_nothing_spurious():
    """A unit square (240 samples): the ring fit gives 16 type 1 grasps (ripple along the
    sides); the default fit gives the two intervals of double normals across opposite sides,
    each as its middle grasp (width 1, mu 0, index 1), and the two diagonals held in the
    corners' normal cones (width sqrt 2, unstable: a maximum of width), nothing else, and
    no type 2 grasp."""
    square = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], dtype=float)
    points = _sampled(square)
    ring = [g for g in find_grasps(Contour.fit(points, corner_angle=None)) if g.kind == "1"]
    assert len(ring) > 4
    grasps = find_grasps(Contour.fit(points), include_symmetric=True)
    assert [g.kind for g in grasps] == ["1"] * 4
    intervals, diagonals = grasps[:2], grasps[2:]
    middles = {
        tuple(sorted([tuple(np.round(g.p1, 9)), tuple(np.round(g.p2, 9))])) for g in intervals
    }
    assert middles == {((0.0, 0.5), (1.0, 0.5)), ((0.5, 0.0), (0.5, 1.0))}
    assert all(g.stability == 1.0 and g.mu_required < 1e-12 for g in intervals)
    for g in diagonals:
        assert g.width == pytest.approx(np.sqrt(2), abs=1e-3) and g.stability < 0


@pytest.mark.parametrize("name", ["l_shape", "t_shape", "u_shape", "cross"])
def test_corner_contacts_close_inside_the_corners_normal_cone(name):
    """Every type 1 grasp of a polygon touches either a side (closing along its normal) or
    a corner (within 2 e of the vertex), and at a corner the closing line lies in the
    vertex's normal cone: between the inward normals of its two sides (the corner's
    contact needs no friction for any direction of the cone). No gripper: every double
    normal, accessible or not."""
    vertices = getattr(shapes, name)()
    contour = Contour.fit(_sampled(vertices))
    eps = CORNER_ROUNDING * float(np.ptp(vertices, axis=0).max())
    edges = np.roll(vertices, -1, 0) - vertices
    inward = np.c_[-edges[:, 1], edges[:, 0]] / np.linalg.norm(edges, axis=1)[:, None]
    grasps = [g for g in find_grasps(contour) if g.kind == "1"]
    assert len(grasps) >= 4
    corner_contacts = 0
    for g in grasps:
        closing = np.array([np.cos(g.angle), np.sin(g.angle)])  # p1's side towards p2
        for point, push in ((g.p1, closing), (g.p2, -closing)):
            gap = np.linalg.norm(vertices - point, axis=1)
            if gap.min() < 2 * eps:  # a corner: push inside the cone of its two normals
                k = int(np.argmin(gap))
                n_in, n_out = inward[k - 1], inward[k]
                corner_contacts += 1
                # convex or reflex, the corner's rounding sweeps the normal through the
                # cone between n_in and n_out (at a reflex corner backwards: a pocket for
                # a thin finger; a flat pad cannot reach it, which access decides)
                cone = np.arccos(np.clip(n_in @ n_out, -1, 1))
                inside = np.arccos(np.clip(push @ n_in, -1, 1)) + np.arccos(
                    np.clip(push @ n_out, -1, 1)
                )
                assert inside == pytest.approx(cone, abs=1e-6)
            else:  # on a side: along its inward normal
                assert max(abs(_cross(push, n)) for n in inward if abs(push @ n) > 0.99) < 1e-6
    assert corner_contacts > 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noise_on_straight_sides_makes_no_corner(seed):
    """A parallelogram sampled every 0.02 to 0.027 with noise 0.002 (a tenth of the
    spacing): exactly its four corners are found, each within 0.01 of its vertex."""
    vertices = np.array([(-0.6, -0.5), (1.0, -0.5), (0.6, 0.5), (-1.0, 0.5)])
    points = _sampled(vertices, 80) + np.random.default_rng(seed).normal(0, 0.002, (320, 2))
    xy, corners = corner_samples(points, CORNER_ANGLE)
    assert len(corners) == 4
    gap = np.linalg.norm(xy[corners][:, None] - vertices[None], axis=-1).min(axis=0)
    assert gap.max() < 0.01


def test_cookie_cutter_with_corners():
    """The bell cookie cutter (500 samples): its 4 corners (the rim's two lips, the knob's
    two junctions with the dome) kept, the fit's inflections fall from 30 (ring) to 12, and
    its type 1 grasps are 12 exact double normals: 2 on the mirror axis between smooth
    points, 10 with a contact in a corner's normal cone (figures of README)."""
    points = shapes.cookie_cutter_bell(500)
    contour = Contour.fit(points)
    assert len(corner_samples(points, CORNER_ANGLE)[1]) == 4
    assert len(contour.inflections()) == 12
    assert len(Contour.fit(points, corner_angle=None).inflections()) == 30
    grasps = find_grasps(contour, include_symmetric=True)
    type1 = [g for g in grasps if g.kind == "1"]
    assert len(type1) == 12
    assert sum(g.kind == "2a" for g in grasps) == 4 and sum(g.kind == "2s" for g in grasps) == 1
    xy, corners = corner_samples(points, CORNER_ANGLE)
    eps = CORNER_ROUNDING * float(np.ptp(points, axis=0).max())
    at_corner = [
        min(np.linalg.norm(xy[corners] - p, axis=1).min() for p in (g.p1, g.p2)) < 2 * eps
        for g in type1
    ]
    assert sum(at_corner) == 10


@pytest.mark.parametrize("noise", [0.0, 0.004])
def test_corner_hypotheses_at_chosen_samples_are_those_at_every_sample(noise):
    """`hypotheses(at=...)` (what `straight_corners` tests at only) gives exactly the
    values of the hypotheses at every sample, picked at those samples."""
    from symgrasp.planner.corner_model import MAX_HALF_GAP, arms_of, hypotheses

    xy = _sampled(shapes.l_shape(), 40)
    xy = xy + np.random.default_rng(3).normal(scale=noise, size=xy.shape)
    at = np.random.default_rng(4).choice(len(xy), 37, replace=False)
    arms = arms_of(xy)
    for q in range(MAX_HALF_GAP + 1):
        every, some = hypotheses(xy, q, arms=arms), hypotheses(xy, q, arms=arms, at=at)
        for name in every._fields[:-1]:
            np.testing.assert_array_equal(getattr(some, name), getattr(every, name)[at])
        assert some.size == every.size
