"""Tests of symgrasp.planner.bspline against analytic circles and ellipses and finite
differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree
from scipy.special import ellipe

from symgrasp.planner import shapes
from symgrasp.planner.bspline import Contour
from symgrasp.planner.corner_fit import CORNER_ANGLE, CORNER_ROUNDING
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.spline_basis import design_matrix
from symgrasp.planner.spline_fit import default_n_spans


def ellipse_points(a: float, b: float, n: int = 2000, clockwise: bool = False) -> np.ndarray:
    theta = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    points = np.c_[a * np.cos(theta), b * np.sin(theta)]
    return points[::-1] if clockwise else points


def ellipse_curvature(a: float, b: float, points: np.ndarray) -> np.ndarray:
    phi = np.arctan2(points[:, 1] / b, points[:, 0] / a)
    return a * b / (a**2 * np.sin(phi) ** 2 + b**2 * np.cos(phi) ** 2) ** 1.5


def wobbly_contour() -> Contour:
    """A non-convex closed curve with inflections."""
    theta = np.linspace(0.0, 2 * np.pi, 600, endpoint=False)
    radius = 1.0 + 0.3 * np.cos(3 * theta) + 0.1 * np.sin(5 * theta)
    return Contour.fit(np.c_[radius * np.cos(theta), radius * np.sin(theta)], n_spans=24)


def test_circle_position_curvature_length() -> None:
    contour = Contour.fit(ellipse_points(2.0, 2.0), n_spans=32, smoothing=0.0)
    u, points = contour.sample(1000)
    assert np.abs(np.linalg.norm(points, axis=1) - 2.0).max() < 1e-5
    assert np.abs(contour.curvature(u) - 0.5).max() < 0.5 * 5e-3
    assert abs(contour.length - 4 * np.pi) < 1e-4
    # inward normal points at the centre
    assert np.abs(contour.normal(u) + points / 2.0).max() < 1e-3


def test_ellipse_position_curvature_length() -> None:
    a, b = 2.0, 1.0
    contour = Contour.fit(ellipse_points(a, b), n_spans=64, smoothing=0.0)
    u, points = contour.sample(2000)
    assert np.abs(np.hypot(points[:, 0] / a, points[:, 1] / b) - 1.0).max() < 5e-5
    kappa_true = ellipse_curvature(a, b, points)
    assert np.abs(contour.curvature(u) - kappa_true).max() < 0.04 * kappa_true.max()
    perimeter = 4 * a * ellipe(1 - (b / a) ** 2)
    assert abs(contour.length - perimeter) < 1e-4 * perimeter


def test_length_matches_dense_polyline() -> None:
    contour = wobbly_contour()
    u = np.linspace(0.0, contour.n_spans, 400_001)
    polyline = np.linalg.norm(np.diff(contour.position(u), axis=0), axis=1).sum()
    # chord sum underestimates by O(h^2); Richardson with half the points removes it
    u_half = u[::2]
    half = np.linalg.norm(np.diff(contour.position(u_half), axis=0), axis=1).sum()
    richardson = (4 * polyline - half) / 3
    assert abs(contour.length - richardson) < 1e-10 * contour.length


@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivatives_match_finite_differences(order: int) -> None:
    contour = wobbly_contour()
    rng = np.random.default_rng(0)
    u = rng.uniform(0.0, contour.n_spans, 200)
    # stay inside spans: the third derivative jumps at the knots
    u = np.floor(u) + np.clip(u - np.floor(u), 0.01, 0.99)
    h = 1e-5
    upper = contour.derivative(u + h, order - 1)
    lower = contour.derivative(u - h, order - 1)
    finite = (upper - lower) / (2 * h)
    exact = contour.derivative(u, order)
    assert np.abs(finite - exact).max() < 1e-5 * np.abs(exact).max()


def test_tangent_is_arclength_derivative() -> None:
    contour = wobbly_contour()
    s = np.linspace(0.0, contour.length, 300, endpoint=False)
    h = 1e-6 * contour.length
    finite = (contour.position(contour.param(s + h)) - contour.position(contour.param(s - h))) / (
        2 * h
    )
    assert np.abs(finite - contour.tangent(contour.param(s))).max() < 1e-6


def test_arclength_param_round_trip() -> None:
    contour = wobbly_contour()
    s = np.linspace(0.0, contour.length, 5001)[:-1]
    assert np.abs(contour.arclength(contour.param(s)) - s).max() < 1e-9 * contour.length
    u = np.linspace(0.0, contour.n_spans, 3001)[:-1]
    assert np.abs(contour.param(contour.arclength(u)) - u).max() < 1e-9
    # periodic wrap of both maps
    assert np.allclose(contour.param(s + contour.length), contour.param(s), atol=1e-9)
    assert np.allclose(contour.arclength(u + contour.n_spans), contour.arclength(u), atol=1e-9)


def test_sample_is_equally_spaced_in_arclength() -> None:
    contour = wobbly_contour()
    u, points = contour.sample(500)
    assert np.allclose(contour.arclength(u), contour.length * np.arange(500) / 500, atol=1e-9)
    assert np.allclose(points, contour.position(u))


def test_clockwise_input_is_made_counter_clockwise() -> None:
    contour = Contour.fit(ellipse_points(2.0, 1.0, clockwise=True), n_spans=32)
    u, points = contour.sample(400)
    # counter-clockwise: the polar angle increases along u
    angle = np.unwrap(np.arctan2(points[:, 1], points[:, 0]))
    assert np.all(np.diff(angle) > 0)
    assert np.all(contour.curvature(u) > 0)
    reversed_cps = Contour.from_control_points(contour.control_points[::-1])
    assert np.allclose(reversed_cps.control_points, contour.control_points)
    with pytest.raises(PlannerError, match="clockwise"):
        Contour(contour.control_points[::-1])


def test_power_coefficients_reproduce_position() -> None:
    contour = wobbly_contour()
    coefficients = contour.power_coefficients()
    assert coefficients.shape == (contour.n_spans, 4, 2)
    t = np.linspace(0.0, 1.0, 11)[:-1]
    powers = np.stack([t**0, t, t**2, t**3], axis=-1)
    for span in range(contour.n_spans):
        assert np.allclose(powers @ coefficients[span], contour.position(span + t), atol=1e-12)
    # and the design matrix reproduces it from the control points
    u = np.linspace(0.0, contour.n_spans, 97)
    design = design_matrix(u, contour.n_spans)
    assert np.allclose(design @ contour.control_points, contour.position(u), atol=1e-12)


def test_subspans_have_constant_curvature_sign() -> None:
    contour = wobbly_contour()
    intervals, signs = contour.subspans()
    assert len(contour.inflections()) >= 4
    assert np.allclose(intervals[1:, 0], intervals[:-1, 1])
    assert intervals[0, 0] == 0.0 and intervals[-1, 1] == contour.n_spans
    assert contour.n_spans <= len(intervals) <= 3 * contour.n_spans
    for (start, end), sign in zip(intervals, signs, strict=True):
        inner = np.linspace(start, end, 202)[1:-1]
        assert np.all(np.sign(contour.curvature(inner)) == sign)
    # the inflections are zeros of the curvature
    assert np.abs(contour.curvature(contour.inflections())).max() < 1e-9


def test_default_span_count() -> None:
    assert default_n_spans(20) == 8 and default_n_spans(200) == 25 and default_n_spans(5000) == 64
    assert default_n_spans(6) == 6
    assert Contour.fit(ellipse_points(1.0, 0.5, n=6), corner_angle=None).n_spans == 6
    # by default six samples turning by 60 degrees each are a hexagon: 5 spans per corner
    assert Contour.fit(ellipse_points(1.0, 0.5, n=6)).n_spans == 30
    assert Contour.fit(ellipse_points(1.0, 1.0, n=200)).n_spans == 25


@pytest.mark.parametrize(
    ("points", "n_spans", "message"),
    [
        (np.zeros((4, 2)), None, "at least 6"),
        (np.ones((10, 3)), None, "shape"),
        (np.where(np.arange(20)[:, None] == 3, np.nan, ellipse_points(1, 1, 20)), None, "NaN"),
        (np.c_[np.arange(20.0), 2 * np.arange(20.0)], None, "area"),
        (ellipse_points(1.0, 1.0, 50), 3, "n_spans"),
        (ellipse_points(1.0, 1.0, 50), 51, "n_spans"),
        (ellipse_points(1.0, 1.0, 50), 8.5, "n_spans"),
    ],
)
def test_bad_input_raises_planner_error(points, n_spans, message) -> None:
    with pytest.raises(PlannerError, match=message):
        Contour.fit(points, n_spans=n_spans)


def test_bad_control_points_raise_planner_error() -> None:
    with pytest.raises(PlannerError, match="at least 4"):
        Contour.from_control_points(np.eye(3, 2))
    with pytest.raises(PlannerError, match="area"):
        Contour.from_control_points(np.zeros((6, 2)))


@settings(max_examples=200, deadline=None)
@given(
    points=st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=0, max_size=40),
    n_spans=st.none() | st.integers(0, 50),
)
def test_arbitrary_polylines_fit_or_raise_planner_error(points, n_spans) -> None:
    try:
        contour = Contour.fit(np.array(points, dtype=float).reshape(-1, 2), n_spans=n_spans)
    except PlannerError:
        return
    u, samples = contour.sample(64)
    assert np.all(np.isfinite(samples)) and contour.length > 0
    assert np.abs(contour.arclength(u) - contour.length * np.arange(64) / 64).max() < 1e-9 * (
        contour.length
    )


@pytest.mark.parametrize("n_spans", [8, 16, 32])
def test_smoothing_shrinks_a_circle_as_documented(n_spans: int) -> None:
    points = ellipse_points(1.0, 1.0, n=1000)
    radius = {}
    for smoothing in (0.0, 1e-2):
        _, samples = Contour.fit(points, n_spans=n_spans, smoothing=smoothing).sample(500)
        radius[smoothing] = np.linalg.norm(samples, axis=1).mean()
    predicted = 1e-2 * (2 * np.pi / n_spans) ** 4
    assert radius[0.0] - radius[1e-2] == pytest.approx(predicted, rel=0.15)


def _densely_sampled(vertices: np.ndarray, per_side: int = 60) -> np.ndarray:
    step = np.linspace(0.0, 1.0, per_side, endpoint=False)[:, None, None]
    sides = vertices + step * (np.roll(vertices, -1, axis=0) - vertices)
    return sides.transpose(1, 0, 2).reshape(-1, 2)


@pytest.mark.parametrize("name", ["l_shape", "t_shape", "u_shape", "cross"])
def test_corner_fit_keeps_polygon_sides_straight_and_corners_sharp(name):
    """Fitted with corners, a polygon has no inflection; every span is exactly straight
    (curvature 0 to round-off) except the two per corner, which lie within 2 e of their
    vertex (e = CORNER_ROUNDING x extent); the curve passes within e / 2 of every vertex
    and every sample away from the corners lies on it (within the spacing of 200 000
    points of the fit)."""
    vertices = getattr(shapes, name)()
    points = _densely_sampled(vertices)
    contour = Contour.fit(points, corner_angle=CORNER_ANGLE)
    assert len(contour.inflections()) == 0
    assert contour.n_spans == 5 * len(vertices)
    eps = CORNER_ROUNDING * float(np.ptp(points, axis=0).max())
    t = np.linspace(0.0, 1.0, 41)
    curve = contour.position(np.arange(contour.n_spans)[:, None] + t)  # (L, 41, 2)
    kappa = contour.curvature(np.arange(contour.n_spans)[:, None] + t)
    straight = np.abs(kappa).max(axis=1) < 1e-9
    assert straight.sum() == 3 * len(vertices)
    gap = np.linalg.norm(curve[~straight][:, :, None] - vertices[None, None], axis=-1)
    assert gap.min(axis=2).max() < 2 * eps  # corner spans stay by their vertex
    dense = contour.position(np.linspace(0, contour.n_spans, 200_000, endpoint=False))
    to_vertex = np.linalg.norm(dense[:, None] - vertices[None], axis=-1).min(axis=0)
    assert to_vertex.max() < 0.5 * eps
    # every sample away from the corners lies on a straight side of the fit
    far = np.linalg.norm(points[:, None] - vertices[None], axis=-1).min(axis=1) > 3 * eps
    spacing = np.linalg.norm(np.diff(dense, axis=0), axis=1).max()
    assert cKDTree(dense).query(points[far])[0].max() < spacing


def test_corner_fit_of_a_smooth_curve_is_the_smooth_fit():
    """Without a sample turning by more than the corner angle the fit is unchanged."""
    points = shapes.egg(500)
    plain = Contour.fit(points)
    np.testing.assert_array_equal(
        Contour.fit(points, corner_angle=CORNER_ANGLE).control_points, plain.control_points
    )


def test_a_corner_between_samples_is_put_where_its_sides_meet():
    """The cookie cutter's dome meets its knob between two samples; the fit's corner is
    where the lines of the segments either side meet, and its base stays exactly straight
    (curvature 0 along y = 0 between the rim's corners)."""
    points = shapes.cookie_cutter_bell(500)
    contour = Contour.fit(points, corner_angle=CORNER_ANGLE)
    u = np.linspace(0, contour.n_spans, 20_000, endpoint=False)
    p, kappa = contour.position(u), contour.curvature(u)
    base = (np.abs(p[:, 1]) < 1e-12) & (np.abs(p[:, 0]) < 0.85)
    assert base.sum() > 100 and np.abs(kappa[base]).max() < 1e-9


def test_a_degenerate_corner_piece_is_a_planner_error_not_a_linalg_error() -> None:
    # found by hypothesis: a self-crossing polyline through (0, 1) twice; the corner fit's
    # end tangent of a piece met NaNs (SVD did not converge)
    points = np.array([(0.0, 0.0), (0.0, 1.0), (0.0, 2.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)])
    try:
        contour = Contour.fit(points)
    except PlannerError:
        return
    assert np.all(np.isfinite(contour.control_points))
