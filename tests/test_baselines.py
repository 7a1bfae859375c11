"""Baseline planners against analytic shapes: moments, line crossings, the two baselines."""

from __future__ import annotations

import numpy as np
import pytest

from symgrasp.planner.baselines import (
    area_moments,
    line_crossings,
    minor_axis,
    pca_contacts,
    pca_grasp,
    random_antipodal_grasp,
    sample_antipodal_contacts,
)
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.shapes import ellipse, get_outline


def _rotation(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def _polygon_contour(name: str) -> Contour:
    """A B-spline hugging a polygonal outline (edges densely sampled, no smoothing)."""
    vertices = get_outline(name).points
    edges = zip(vertices, np.roll(vertices, -1, axis=0), strict=True)
    dense = np.vstack([np.linspace(p, q, 60, endpoint=False) for p, q in edges])
    return Contour.fit(dense, n_spans=64, smoothing=0.0)


def _ellipse_contour(a: float, b: float, theta: float, centre) -> Contour:
    return Contour.fit(ellipse(512, a, b) @ _rotation(theta).T + np.asarray(centre))


@pytest.mark.parametrize(("a", "b", "theta"), [(1.0, 0.5, 0.3), (0.04, 0.025, -1.1)])
def test_area_moments_of_an_ellipse(a, b, theta):
    centre = np.array([2.0 * a, -1.5 * a])
    contour = _ellipse_contour(a, b, theta, centre)
    area, centroid, moment = area_moments(contour)
    assert area == pytest.approx(np.pi * a * b, rel=1e-5)
    np.testing.assert_allclose(centroid, centre, atol=1e-6 * a)
    # Principal moments pi a b^3 / 4 (about the major axis) and pi a^3 b / 4, rotated.
    R = _rotation(theta)
    expected = R @ np.diag([np.pi * a**3 * b / 4, np.pi * a * b**3 / 4]) @ R.T
    np.testing.assert_allclose(moment, expected, rtol=0, atol=1e-4 * expected.max())


def test_moments_of_a_polygon_match_the_shoelace_formulas():
    # L shape: compare with the exact polygon formulas on its vertices (a fine fit).
    vertices = get_outline("l_shape").points
    contour = _polygon_contour("l_shape")
    area, centroid, _ = area_moments(contour)
    x, y = vertices.T
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area_ref = cross.sum() / 2
    centroid_ref = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6 * area_ref)
    assert area == pytest.approx(area_ref, rel=5e-3)
    np.testing.assert_allclose(centroid, centroid_ref, atol=5e-3)


def test_line_crossings_of_an_ellipse_are_the_analytic_ones():
    a, b = 1.0, 0.6
    contour = _ellipse_contour(a, b, 0.0, (0.0, 0.0))
    rng = np.random.default_rng(3)
    for _ in range(20):
        point = rng.uniform(-0.4, 0.4, 2)
        phi = rng.uniform(0, np.pi)
        d = np.array([np.cos(phi), np.sin(phi)])
        # (px + l dx)^2 / a^2 + (py + l dy)^2 / b^2 = 1: a quadratic in l.
        qa = d[0] ** 2 / a**2 + d[1] ** 2 / b**2
        qb = 2 * (point[0] * d[0] / a**2 + point[1] * d[1] / b**2)
        qc = point[0] ** 2 / a**2 + point[1] ** 2 / b**2 - 1
        roots = np.sort(np.roots([qa, qb, qc]).real)
        u, lam = line_crossings(contour, point, 3.0 * d)
        # The fitted spline is within ~1e-6 of the ellipse.
        np.testing.assert_allclose(lam, roots, atol=1e-5)
        np.testing.assert_allclose(contour.position(u), point + lam[:, None] * d, atol=1e-9)


def test_line_crossings_of_a_concave_shape_and_a_miss():
    # The U: a horizontal line through both arms crosses the outline four times.
    contour = _polygon_contour("u_shape")
    u, lam = line_crossings(contour, np.array([0.0, 1.0]), np.array([1.0, 0.0]))
    np.testing.assert_allclose(lam, [-0.8, -0.35, 0.35, 0.8], atol=5e-3)
    u, _ = line_crossings(contour, np.array([0.0, 2.0]), np.array([1.0, 0.0]))
    assert u.size == 0


@pytest.mark.parametrize("theta", [0.0, 0.7, 2.0])
def test_pca_contacts_of_an_ellipse_are_the_minor_axis_ends(theta):
    a, b = 1.0, 0.55
    centre = np.array([0.3, -0.2])
    contour = _ellipse_contour(a, b, theta, centre)
    centroid, axis = minor_axis(contour)
    np.testing.assert_allclose(centroid, centre, atol=1e-6)
    minor = _rotation(theta) @ np.array([0.0, 1.0])
    assert abs(axis @ minor) == pytest.approx(1.0, abs=1e-9)
    p = contour.position(np.array(pca_contacts(contour)))
    ends = np.array([centre - b * minor, centre + b * minor])
    if np.linalg.norm(p[0] - ends[0]) > np.linalg.norm(p[0] - ends[1]):
        ends = ends[::-1]
    np.testing.assert_allclose(p, ends, atol=2e-6)


def test_pca_contacts_of_the_smile_go_through_its_centroid_outside_the_object():
    # The smile's centroid lies in its mouth; the minor axis is vertical, the contacts are
    # the outermost crossings on the mirror axis: (0, -b) and (0, b) of the paper's smile.
    contour = Contour.fit(get_outline("smile").points)
    p = contour.position(np.array(pca_contacts(contour)))
    np.testing.assert_allclose(np.sort(p[:, 1]), [-0.35, 0.35], atol=2e-3)
    np.testing.assert_allclose(p[:, 0], 0.0, atol=2e-3)


@pytest.mark.parametrize("mu", [0.1, 0.5])
def test_antipodal_samples_on_a_circle_are_chords_inside_the_cone(mu):
    r = 0.03
    contour = Contour.fit(ellipse(512, r, r))
    pairs = sample_antipodal_contacts(contour, mu, np.random.default_rng(0), 200)
    # On a circle every sampled chord is accepted: its angle to the normal is the sampled
    # cone angle, the same at both ends (an isosceles triangle with the centre).
    assert len(pairs) == 200
    p1, p2 = contour.position(pairs[:, 0]), contour.position(pairs[:, 1])
    chord = p2 - p1
    half_angle = np.arcsin(np.clip(np.linalg.norm(p1 + p2, axis=1) / 2 / r, 0, 1))
    assert np.all(np.tan(half_angle) < mu + 1e-6)
    # Chord length 2 r cos(angle to the normal).
    np.testing.assert_allclose(np.linalg.norm(chord, axis=1), 2 * r * np.cos(half_angle), atol=1e-7)
    # The angles spread over the cone: samples near the diameter and near the cone edge.
    assert np.tan(half_angle).min() < 0.1 * mu and np.tan(half_angle).max() > 0.8 * mu


def test_antipodal_samples_are_seeded_and_respect_the_cone_on_a_concave_shape():
    contour = Contour.fit(get_outline("kidney").points)
    a = sample_antipodal_contacts(contour, 0.4, np.random.default_rng(5), 150)
    b = sample_antipodal_contacts(contour, 0.4, np.random.default_rng(5), 150)
    np.testing.assert_array_equal(a, b)
    assert 0 < len(a) < 150
    # Recompute the friction angles independently from tangents.
    p1, p2 = contour.position(a[:, 0]), contour.position(a[:, 1])
    r_hat = (p1 - p2) / np.linalg.norm(p1 - p2, axis=1, keepdims=True)
    for u, chord in ((a[:, 0], r_hat), (a[:, 1], -r_hat)):
        t = contour.tangent(u)
        n = np.column_stack([-t[:, 1], t[:, 0]])
        cos_a = -np.sum(n * chord, axis=1)
        sin_a = np.sum(t * chord, axis=1)
        assert np.all(cos_a > 0)
        assert np.all(np.abs(sin_a / cos_a) < 0.4)


def test_pca_grasp_is_the_accessible_minor_axis_grasp_of_an_ellipse():
    a, b = 0.04, 0.025
    contour = _ellipse_contour(a, b, 0.4, (0.5, 0.1))
    gripper = ParallelJawGripper(
        jaw_thickness=0.01, jaw_depth=0.02, max_opening=0.1, clearance=0.01
    )
    grasp = pca_grasp(contour, gripper)
    assert grasp.kind == "pca" and grasp.accessible and grasp.reason == ""
    assert grasp.width == pytest.approx(2 * b, abs=1e-6)
    assert grasp.mu_required == pytest.approx(0.0, abs=1e-5)
    assert grasp.s1 < grasp.s2 and grasp.compressive and grasp.stability is None
    # Too narrow a gripper: the same grasp, marked inaccessible with the gripper's reason.
    narrow = ParallelJawGripper(
        jaw_thickness=0.01, jaw_depth=0.02, max_opening=0.05, clearance=0.005
    )
    blocked = pca_grasp(contour, narrow)
    assert not blocked.accessible and blocked.reason.startswith("too wide")


def test_pca_grasp_of_the_smile_bridges_the_floor_of_its_mouth():
    # The smile (cos t, b sin t + k cos^2 t) has its minor-axis grasp on the mirror axis,
    # (0, -b)-(0, b); the top contact lies on the floor of the mouth, which curves up on
    # both sides: y = b + (k - b / 2) x^2 + O(x^4). A flat pad of depth d coming down rests
    # on the two ends of that valley, x = +-d/2 (a bridging grasp), when it fits in the
    # mouth; a pad 1.2 wide, open at y = b + clearance, overlaps the rising corners.
    b, k = 0.35, 0.8
    contour = Contour.fit(get_outline("smile").points)
    d = 0.2
    narrow = ParallelJawGripper(jaw_thickness=0.1, jaw_depth=d, max_opening=2.2, clearance=0.05)
    grasp = pca_grasp(contour, narrow)
    assert not grasp.accessible and grasp.bridging and grasp.executable
    top = max(grasp.pad_contacts, key=lambda points: points[:, 1].max())
    np.testing.assert_allclose(np.sort(np.abs(top[:, 0])), [d / 2, d / 2], atol=0.01)
    np.testing.assert_allclose(top[:, 1], b + (k - b / 2) * (d / 2) ** 2, atol=1e-3)
    wide = ParallelJawGripper(jaw_thickness=0.1, jaw_depth=1.2, max_opening=2.2, clearance=0.05)
    blocked = pca_grasp(contour, wide)
    assert not blocked.accessible and blocked.reason.startswith("blocked")


def test_random_antipodal_grasp_is_seeded_within_the_cone_and_accessible():
    r = 0.03
    contour = Contour.fit(ellipse(512, r, r))
    gripper = ParallelJawGripper(
        jaw_thickness=0.01, jaw_depth=0.02, max_opening=0.1, clearance=0.01
    )
    grasps = [
        random_antipodal_grasp(contour, gripper, 0.3, np.random.default_rng(seed))
        for seed in range(5)
    ]
    again = random_antipodal_grasp(contour, gripper, 0.3, np.random.default_rng(0))
    assert again.s1 == grasps[0].s1 and again.s2 == grasps[0].s2
    assert len({round(g.angle, 6) for g in grasps}) == 5  # different seeds, different lines
    for g in grasps:
        assert g.kind == "random" and g.accessible and g.mu_required < 0.3
        # Accessible on a circle means a flat jaw meets the circle only at its contact: the
        # chord's end lies within the contact tolerance of the face's tangent point,
        # r (1 - cos a) <= tol, so width = 2 r cos a >= 2 (r - tol): a near-diameter.
        assert 2 * (r - gripper.contact_tolerance) <= g.width <= 2 * r + 1e-9
        assert not g.bridging


def test_random_antipodal_grasp_without_any_passing_sample_is_none():
    # An ellipse's only chords with opposed normals are its two axes: 3 random lines at
    # mu = 1e-9 (a cone of 1e-9 rad) almost surely find none. (Not a polygon: the corner fit
    # keeps its sides exactly straight, and every line across two parallel sides passes.)
    contour = _ellipse_contour(1.0, 0.6, 0.3, (0.0, 0.0))
    assert random_antipodal_grasp(contour, None, 1e-9, np.random.default_rng(0), 3) is None
    with pytest.raises(PlannerError, match="mu"):
        random_antipodal_grasp(contour, None, 0.0, np.random.default_rng(0))
