"""The least-squares fit of a closed periodic uniform cubic B-spline to an ordered closed
polyline (`symgrasp.planner.bspline.Contour.fit`), and its smoothing constants.

By default sharp corners stay sharp and straight sides straight
(`symgrasp.planner.corner_fit`, ``corner_angle=CORNER_ANGLE``); an outline with no corner
gets the smooth ring fit, a penalised least-squares fit on chord-length parameters.

The fit's cost is bounded on any outline: a polyline of more than `MAX_FIT_POINTS` samples
is resampled to that many, evenly along its length (the boundary of a huge image), and an
outline with more than `MAX_CORNERS` sharp samples gets the smooth ring fit: so many
"corners" are a pixel staircase (a small image scaled up without smoothing) or noise at the
fit's resolution, not a polygon, and each corner costs the corner fit about seven spans
(the planner's cost grows faster than the spans: 1,600 spans took minutes).
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.corner_fit import CORNER_ANGLE, corner_samples, fit_with_corners
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.spline_basis import MIN_SPANS, design_matrix

MIN_POINTS = 6  # distinct samples a fit needs at least
MAX_FIT_POINTS = 8192  # a longer polyline is resampled to this many samples (by length)
MAX_CORNERS = 64  # an outline with more sharp samples gets the smooth ring fit
# Smoothing of `Contour.fit`: the weight of its second-difference penalty. It is
# dimensionless (the same value serves pixels and metres) and shrinks a circle of L spans
# by about smoothing (2 pi / L)^4 of its radius. One value per kind of input:
#
# Exact or densely sampled outlines (shapes, tests, figures, the objects' own outlines): a
# near-interpolating fit; the penalty only keeps spans with few samples well posed.
SMOOTHING_DEFAULT = 1e-4
# Silhouette boundaries in pixels (`symgrasp.planner.pipeline`): damps their sub-pixel noise, which
# tilts normals and so slides grasps along flat sides, while shrinking a circle by < 1e-5
# of its radius for L >= 24.
SMOOTHING_IMAGE = 1e-2
# The world contour [m] the grasp sequence plans on (back-projected silhouette points,
# about 0.8 mm apart, sub-pixel noise about 0.01 mm on flat faces). Next to a sharp corner
# a light fit rings: a flat face between corners (the base of a bell or of the cookie
# cutter) gets ripple whose curvature at a contact has either sign and exceeds the flat
# threshold (`symgrasp.planner.grasps.FLAT_CURVATURE`: |kappa w| < 1e-2). Read as concave, the
# base makes the squeeze-stable apex-to-base grasp look unstable (index -0.9 with
# SMOOTHING_DEFAULT, kappa w = -0.2 at the base) and a wider unstable grasp is chosen.
# Measured on a 70 mm bell: this value leaves the base's middle slightly convex
# (kappa w = +0.03), so the grasp reads stable (index > 0.9) and ranks first
# (tests/test_grasps.py); 1e-2 sits on the edge (+-0.015, either way with noise) and 1.0
# bends it concave again (-0.13). It rounds corners a little and shrinks a circle of 32
# spans by 1.5e-4. Parallel flat sides (a box) do not depend on it: `symgrasp.planner.flat_stretch`
# centres their grasp and gives it index 1 at any of these values.
SMOOTHING_WORLD = 0.1


def default_n_spans(n_points: int) -> int:
    """Spans `Contour.fit` uses for ``n_points`` samples: clamp(N // 8, 8, 64), at most N."""
    return min(int(np.clip(n_points // 8, 8, 64)), n_points)


def fit_control_points(
    points: np.ndarray,
    n_spans: int | None = None,
    smoothing: float = SMOOTHING_DEFAULT,
    corner_angle: float | None = CORNER_ANGLE,
) -> np.ndarray:
    """Least-squares periodic B-spline through an ordered closed polyline.

    The samples are parameterised by chord length (u_k = L * chord_k / perimeter), so
    the fitted parameter is close to proportional to arc length. The objective is
    ``|A P - X|^2 + lam * |D2 P|^2`` with D2 the periodic second difference of the
    control points and ``lam = smoothing * N / L`` (so ``smoothing`` is independent of
    the sampling density; it shrinks a circle by about ``smoothing * (2 pi / L)^4``).

    Args:
        points: ordered samples of a closed curve, array of shape (N, 2), either
            orientation; a repeated closing point and repeated samples are dropped.
        n_spans: number of spans L >= 4; default `default_n_spans(N)`.
        smoothing: weight of the second-difference penalty (>= 0, dimensionless);
            `SMOOTHING_IMAGE` and `SMOOTHING_WORLD` for noisy boundaries.
        corner_angle: an angle [rad] (default `symgrasp.planner.corner_fit.CORNER_ANGLE`):
            the outline's corners turning by more than it, decided at the scale of its
            noise (`symgrasp.planner.corner_fit.corner_samples`), are kept sharp and the
            pieces between corners are fitted apart; with fewer than two corners the fit
            is the smooth ring. None always fits the smooth ring.

    Returns:
        The control points, array of shape (L, 2) [units of ``points``], in either
        orientation (`Contour.from_control_points` makes them counter-clockwise).

    Raises:
        PlannerError: on fewer than 6 distinct points, NaN, negative smoothing, bad
            n_spans, a degenerate piece between corners or too few points per span.
    """
    xy = np.asarray(points, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise PlannerError(f"contour points must have shape (N, 2), got {xy.shape}")
    if not np.all(np.isfinite(xy)):
        raise PlannerError("contour points contain NaN or infinity")
    if not smoothing >= 0:
        raise PlannerError(f"smoothing must be >= 0, got {smoothing}")
    if xy.shape[0] > 0:
        step = np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1)
        xy = xy[step > 1e-12 * max(float(np.ptp(xy, axis=0).max()), 1e-300)]
    if xy.shape[0] > MAX_FIT_POINTS:
        xy = resample_closed(xy, MAX_FIT_POINTS)
    n_points = xy.shape[0]
    if n_points < MIN_POINTS:
        raise PlannerError(f"a contour needs at least {MIN_POINTS} distinct points, got {n_points}")
    n_spans = default_n_spans(n_points) if n_spans is None else n_spans
    if int(n_spans) != n_spans or not MIN_SPANS <= n_spans <= n_points:
        raise PlannerError(
            f"n_spans must be an integer in [{MIN_SPANS}, {n_points}], got {n_spans}"
        )
    n_spans = int(n_spans)
    if corner_angle is not None:
        with_corners, corners = corner_samples(xy, corner_angle)
        if 2 <= len(corners) <= MAX_CORNERS:
            try:
                control = fit_with_corners(with_corners, corners, n_spans, smoothing)
            except np.linalg.LinAlgError as err:  # a degenerate piece between corners
                raise PlannerError(f"cannot fit the outline with its corners: {err}") from None
            if not np.all(np.isfinite(control)):
                raise PlannerError("cannot fit the outline: a degenerate piece between corners")
            return control
    chord = np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1)
    u = n_spans * np.concatenate([[0.0], np.cumsum(chord)[:-1]]) / chord.sum()
    design = design_matrix(u, n_spans)
    second_difference = (
        np.roll(np.eye(n_spans), -1, axis=1)
        - 2 * np.eye(n_spans)
        + np.roll(np.eye(n_spans), 1, axis=1)
    )
    weight2 = smoothing * n_points / n_spans
    # normal equations (small, banded, well conditioned: B-splines are a stable basis);
    # the centroid is taken out and put back (the basis sums to one)
    centre = xy.mean(axis=0)
    normal = design.T @ design + weight2 * (second_difference.T @ second_difference)
    eigenvalues = np.linalg.eigvalsh(normal)
    if eigenvalues[0] <= 1e-10 * eigenvalues[-1]:
        raise PlannerError(
            f"too few points per span to fit {n_spans} spans; use fewer spans or smoothing > 0"
        )
    return np.linalg.solve(normal, design.T @ (xy - centre)) + centre


def resample_closed(xy: np.ndarray, n: int) -> np.ndarray:
    """``n`` samples evenly spaced along the length of a closed polyline (N, 2), the first
    at its first point: array of shape (n, 2)."""
    closed = np.vstack([xy, xy[:1]])
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))]
    at = np.linspace(0.0, s[-1], n, endpoint=False)
    return np.column_stack([np.interp(at, s, closed[:, 0]), np.interp(at, s, closed[:, 1])])
