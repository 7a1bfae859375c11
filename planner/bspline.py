"""Closed periodic uniform cubic B-spline contours (the planner's curve representation).

A `Contour` has L control points P_0 .. P_{L-1} and L spans. The parameter u lives in
[0, L) and wraps periodically; span i is u in [i, i + 1) with local parameter t = u - i,
and uses the control points P_i, P_{i+1}, P_{i+2}, P_{i+3} (indices mod L):

    r(u) = [1, t, t^2, t^3] @ BSPLINE_BASIS @ [P_i, P_{i+1}, P_{i+2}, P_{i+3}].

Every contour is counter-clockwise (signed area > 0) in the frame of its control points,
so the inward normal is n = (-t2, t1) and the signed curvature is > 0 where convex.
Arc length s lies in [0, length); `arclength(u)` and `param(s)` convert between them.

Corners: `Contour.fit` (`symgrasp.planner.spline_fit`) keeps sharp corners sharp and
straight sides straight by default (`symgrasp.planner.corner_fit`,
``corner_angle=CORNER_ANGLE``); an outline with no corner gets the smooth ring fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from symgrasp.planner.corner_fit import CORNER_ANGLE
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.spline_arclength import ArcLengthTable
from symgrasp.planner.spline_basis import BSPLINE_BASIS, MIN_SPANS
from symgrasp.planner.spline_fit import SMOOTHING_DEFAULT, fit_control_points

# Gauss-Legendre rule on [0, 1] (exact for the degree-5 area integrand).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
# the integrand is a degree-5 polynomial per span: 12 nodes are exact
_GL_POWERS = np.stack([_GL_X**0, _GL_X, _GL_X**2, _GL_X**3], axis=-1)  # (Q, 4)
_GL_DPOWERS = np.stack([0 * _GL_X, _GL_X**0, 2 * _GL_X, 3 * _GL_X**2], axis=-1)
_ROOT_EDGE = 1e-9  # inflection roots this close to a span's end are its boundary


def _power_coefficients(control_points: np.ndarray) -> np.ndarray:
    """Per-span power-basis coefficients, array of shape (L, 4, 2)."""
    n = control_points.shape[0]
    index = (np.arange(n)[:, None] + np.arange(4)[None, :]) % n  # (L, 4)
    return BSPLINE_BASIS @ control_points[index]


def _signed_area(coefficients: np.ndarray) -> float:
    """Exact signed area 0.5 * integral of (x y' - y x') du of the spline [units^2]."""
    r = _GL_POWERS @ coefficients  # (L, Q, 2)
    dr = _GL_DPOWERS @ coefficients
    integrand = r[..., 0] * dr[..., 1] - r[..., 1] * dr[..., 0]
    return float(0.5 * np.sum(integrand @ _GL_W))


@dataclass(frozen=True, eq=False)
class Contour:
    """A closed, counter-clockwise, periodic uniform cubic B-spline.

    Build one with `Contour.fit` (from an ordered closed polyline) or
    `Contour.from_control_points`; both normalise the orientation to counter-clockwise.

    Attributes:
        control_points: control points P_0 .. P_{L-1}, array of shape (L, 2) [units].
    """

    control_points: np.ndarray
    _coefficients: np.ndarray = field(init=False, repr=False)
    _derivative_tables: tuple[np.ndarray, ...] = field(init=False, repr=False)
    _arc: ArcLengthTable = field(init=False, repr=False)

    def __post_init__(self) -> None:
        cps = np.array(self.control_points, dtype=float)
        if cps.ndim != 2 or cps.shape[1] != 2:
            raise PlannerError(f"control points must have shape (L, 2), got {cps.shape}")
        if cps.shape[0] < MIN_SPANS:
            raise PlannerError(f"a contour needs at least {MIN_SPANS} spans, got {cps.shape[0]}")
        if not np.all(np.isfinite(cps)):
            raise PlannerError("control points contain NaN or infinity")
        cps.setflags(write=False)
        coefficients = _power_coefficients(cps)
        coefficients.setflags(write=False)
        object.__setattr__(self, "control_points", cps)
        object.__setattr__(self, "_coefficients", coefficients)
        # d^k r / du^k = sum_j table_k[j] t^j, stored (terms, 2, L) for fast gathers
        powers = coefficients.transpose(1, 2, 0)
        tables = []
        for order in range(4):
            factor = np.array([math.perm(j + order, order) for j in range(4 - order)])
            tables.append(np.ascontiguousarray(factor[:, None, None] * powers[order:]))
        object.__setattr__(self, "_derivative_tables", tuple(tables))
        scale = float(np.ptp(cps, axis=0).max())
        area = _signed_area(coefficients)
        if not scale > 0 or abs(area) <= 1e-9 * scale**2:
            raise PlannerError(f"degenerate contour: zero enclosed area (area {area:.3g})")
        if area < 0:
            raise PlannerError("control points run clockwise; use Contour.from_control_points")
        t_check = np.linspace(0.0, 1.0, 9)
        slope = self.derivative(np.arange(self.n_spans)[:, None] + t_check)
        speed = np.hypot(slope[..., 0], slope[..., 1])
        if speed.min() <= 1e-9 * scale:
            raise PlannerError("degenerate contour: the spline has a stationary point (cusp)")
        object.__setattr__(self, "_arc", ArcLengthTable.of(coefficients))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_control_points(cls, control_points: np.ndarray) -> Contour:
        """Contour through the given control points, reordered to run counter-clockwise.

        Args:
            control_points: array of shape (L, 2), L >= 4 [units].
        """
        cps = np.asarray(control_points, dtype=float)
        valid = cps.ndim == 2 and cps.shape[1:] == (2,) and cps.shape[0] >= MIN_SPANS
        if valid and np.all(np.isfinite(cps)) and _signed_area(_power_coefficients(cps)) < 0:
            cps = cps[::-1]
        return cls(cps)

    @classmethod
    def fit(
        cls,
        points: np.ndarray,
        n_spans: int | None = None,
        smoothing: float = SMOOTHING_DEFAULT,
        corner_angle: float | None = CORNER_ANGLE,
    ) -> Contour:
        """Least-squares periodic B-spline through an ordered closed polyline.

        The fit and its arguments: `symgrasp.planner.spline_fit.fit_control_points`
        (``smoothing``: `SMOOTHING_DEFAULT`, or `SMOOTHING_IMAGE` and `SMOOTHING_WORLD` of
        that module for noisy boundaries; ``corner_angle``: None always fits the smooth
        ring).

        Args:
            points: ordered samples of a closed curve, array of shape (N, 2), either
                orientation.
            n_spans: number of spans L >= 4; default `default_n_spans(N)`.
            smoothing: weight of the second-difference penalty (>= 0, dimensionless).
            corner_angle: turn [rad] above which a corner is kept sharp (decided at the
                scale of the outline's noise, `symgrasp.planner.corner_fit.corner_samples`).

        Returns:
            The counter-clockwise contour.

        Raises:
            PlannerError: on fewer than 6 distinct points, NaN, zero area, bad n_spans.
        """
        return cls.from_control_points(fit_control_points(points, n_spans, smoothing, corner_angle))

    # ------------------------------------------------------------------ properties
    @property
    def n_spans(self) -> int:
        """Number of spans L (= number of control points)."""
        return int(self.control_points.shape[0])

    @property
    def length(self) -> float:
        """Total arc length [units]."""
        return self._arc.length

    def power_coefficients(self) -> np.ndarray:
        """Power-basis coefficients c0..c3 of every span, array of shape (L, 4, 2).

        On span i, r(t) = c0 + c1 t + c2 t^2 + c3 t^3 with t = u - i in [0, 1].
        """
        return self._coefficients

    # ------------------------------------------------------------------ evaluation
    def _locate(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Span index and local parameter t in [0, 1) of parameters u (any shape)."""
        u = np.mod(np.asarray(u, dtype=float), self.n_spans)
        span = np.minimum(u.astype(int), self.n_spans - 1)  # u >= 0: truncation is floor
        return span, u - span

    def position(self, u: np.ndarray) -> np.ndarray:
        """Points r(u), array of shape u.shape + (2,) [units]."""
        return self.derivative(u, order=0)

    def derivative(self, u: np.ndarray, order: int = 1) -> np.ndarray:
        """d^k r / du^k at parameters u (order 0..3), array of shape u.shape + (2,)."""
        if order not in (0, 1, 2, 3):
            raise PlannerError(f"derivative order must be 0, 1, 2 or 3, got {order}")
        span, t = self._locate(u)
        table = self._derivative_tables[order]  # (terms, 2, L)
        out = np.empty((*t.shape, 2))
        for axis in range(2):
            value = table[-1, axis][span]
            for term in table[-2::-1, axis]:
                value = value * t + term[span]
            out[..., axis] = value
        return out

    def tangent(self, u: np.ndarray) -> np.ndarray:
        """Unit tangent t = dr/ds, array of shape u.shape + (2,)."""
        d = self.derivative(u)
        return d / np.hypot(d[..., 0], d[..., 1])[..., None]

    def normal(self, u: np.ndarray) -> np.ndarray:
        """Inward unit normal n = (-t2, t1), array of shape u.shape + (2,)."""
        t = self.tangent(u)
        return np.stack([-t[..., 1], t[..., 0]], axis=-1)

    def curvature(self, u: np.ndarray) -> np.ndarray:
        """Signed curvature kappa = (r' x r'') / |r'|^3, > 0 where convex [1/units]."""
        d1 = self.derivative(u, 1)
        d2 = self.derivative(u, 2)
        cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
        return cross / np.hypot(d1[..., 0], d1[..., 1]) ** 3

    # ------------------------------------------------------------------ arc length
    def arclength(self, u: np.ndarray) -> np.ndarray:
        """Arc length s in [0, length) from u = 0 to parameters u (wrapped) [units]."""
        return self._arc.arclength(u)

    def param(self, s: np.ndarray) -> np.ndarray:
        """Parameters u in [0, L) at arc lengths s (wrapped into [0, length)).

        Inverts `arclength` exactly (`symgrasp.planner.spline_arclength`), to ~1e-15.
        """
        return self._arc.param(s)

    def sample(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` parameters equally spaced in arc length from s = 0, and their points.

        Returns:
            u: array of shape (n,); points: array of shape (n, 2) [units].
        """
        if int(n) != n or n < 1:
            raise PlannerError(f"number of samples must be a positive integer, got {n}")
        u = self.param(self.length * np.arange(int(n)) / int(n))
        return u, self.position(u)

    # ------------------------------------------------------------------ inflections
    def _inflection_roots(self) -> np.ndarray:
        """Per span, the sign-changing roots t in (0, 1) of r' x r'' = q0 + q1 t + q2 t^2.

        Returns:
            Array of shape (L, 2), each row sorted ascending, NaN where there is no root.
        """
        c = self._coefficients

        def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]

        q0 = 2 * cross(c[:, 1], c[:, 2])
        q1 = 6 * cross(c[:, 1], c[:, 3])
        q2 = 6 * cross(c[:, 2], c[:, 3])
        scale = np.abs(q0) + np.abs(q1) + np.abs(q2)
        disc = q1 * q1 - 4 * q0 * q2
        root = np.sqrt(np.where(disc > 0, disc, np.nan))
        with np.errstate(divide="ignore", invalid="ignore"):
            big = -0.5 * (q1 + np.where(q1 >= 0, root, -root))  # no cancellation
            quadratic = np.abs(q2) > 1e-13 * scale
            roots = np.stack(
                [
                    np.where(quadratic, big / q2, -q0 / q1),
                    np.where(quadratic, q0 / big, np.nan),
                ],
                axis=1,
            )
        # roots at a span's end are its boundary; a straight span (collinear control
        # points: r' x r'' is round-off) has none
        roots[~((roots > _ROOT_EDGE) & (roots < 1.0 - _ROOT_EDGE))] = np.nan
        size = np.linalg.norm(c[:, 1:], axis=2).sum(axis=1) ** 2
        roots[scale <= 1e-12 * size] = np.nan
        return np.sort(roots, axis=1)

    def inflections(self) -> np.ndarray:
        """Parameters u of the curvature sign changes inside spans, sorted, shape (K,)."""
        u = np.arange(self.n_spans)[:, None] + self._inflection_roots()
        return u[np.isfinite(u)]

    def subspans(self) -> tuple[np.ndarray, np.ndarray]:
        """Each span split at its inflections into sub-spans of constant curvature sign.

        Returns:
            intervals: u-intervals [u_start, u_end] in span order, array of shape (M, 2),
                L <= M <= 3 L; u_end <= span index + 1.
            signs: curvature sign on each sub-span (+1, -1, or 0 for a straight span),
                array of shape (M,) of int.
            (Read-only arrays, computed once per contour.)
        """
        return self._subspans

    @cached_property
    def _subspans(self) -> tuple[np.ndarray, np.ndarray]:
        n = self.n_spans
        edges = np.sort(np.c_[np.zeros(n), self._inflection_roots(), np.ones(n)], axis=1)
        edges = np.arange(n)[:, None] + edges  # (L, 4), NaN last
        intervals = np.stack([edges[:, :-1], edges[:, 1:]], axis=-1).reshape(-1, 2)
        intervals = intervals[np.isfinite(intervals).all(axis=1)]
        intervals = intervals[intervals[:, 1] > intervals[:, 0]]
        mid = intervals.mean(axis=1)
        d1 = self.derivative(mid, 1)
        d2 = self.derivative(mid, 2)
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        # against the span's own size, not |r''|: on a straight span r'' is round-off
        owner = np.minimum(intervals[:, 0].astype(int), n - 1)
        size = np.linalg.norm(self._coefficients[owner, 1:], axis=2).sum(axis=1)
        scale = np.linalg.norm(d1, axis=1) * size
        signs = np.where(np.abs(cross) <= 1e-12 * np.maximum(scale, 1e-300), 0, np.sign(cross))
        signs = signs.astype(int)
        intervals.setflags(write=False)
        signs.setflags(write=False)
        return intervals, signs
