"""Closed periodic uniform cubic B-spline contours (the planner's curve representation).

A `Contour` has L control points P_0 .. P_{L-1} and L spans. The parameter u lives in
[0, L) and wraps periodically; span i is u in [i, i + 1) with local parameter t = u - i,
and uses the control points P_i, P_{i+1}, P_{i+2}, P_{i+3} (indices mod L):

    r(u) = [1, t, t^2, t^3] @ BSPLINE_BASIS @ [P_i, P_{i+1}, P_{i+2}, P_{i+3}].

Every contour is counter-clockwise (signed area > 0) in the frame of its control points,
so the inward normal is n = (-t2, t1) and the signed curvature is > 0 where convex.
Arc length s lies in [0, length); `arclength(u)` and `param(s)` convert between them.

Corners: `Contour.fit` keeps sharp corners sharp and straight sides straight by default
(`symgrasp.planner.corner_fit`, ``corner_angle=CORNER_ANGLE``); an outline with no corner gets the
smooth ring fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from symgrasp.planner.corner_fit import CORNER_ANGLE, corner_samples, fit_with_corners
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.spline_basis import BSPLINE_BASIS

MIN_POINTS = 6
MIN_SPANS = 4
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

# Gauss-Legendre rule on [0, 1] (exact for the degree-5 area integrand).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
# the integrand is a degree-5 polynomial per span: 12 nodes are exact
_GL_POWERS = np.stack([_GL_X**0, _GL_X, _GL_X**2, _GL_X**3], axis=-1)  # (Q, 4)
_GL_DPOWERS = np.stack([0 * _GL_X, _GL_X**0, 2 * _GL_X, 3 * _GL_X**2], axis=-1)
# Arc length: the speed |r'| is interpolated on _ARC_CELLS cells per span by Chebyshev
# polynomials of degree _ARC_DEGREE and integrated exactly (~1e-12 relative error).
_ARC_CELLS = 32
_ARC_DEGREE = 5
_ARC_NODES = np.cos(np.pi * (np.arange(_ARC_DEGREE + 1) + 0.5) / (_ARC_DEGREE + 1))
# values at the nodes -> Chebyshev coefficients
_ARC_INTERPOLATION = np.linalg.inv(np.polynomial.chebyshev.chebvander(_ARC_NODES, _ARC_DEGREE))
# Chebyshev coefficients of a cell's speed -> of its arc length from the cell start (the
# integral over z in [-1, 1] scaled to the cell: du = dz / (2 cells per span))
_ARC_INTEGRATION = np.polynomial.chebyshev.chebint(
    np.eye(_ARC_DEGREE + 1), lbnd=-1.0, scl=0.5 / _ARC_CELLS
)  # (D + 2, D + 1)
# local parameters of every cell's nodes within a span, cell after cell: (cells x (D + 1),)
_ARC_NODE_T = ((np.arange(_ARC_CELLS)[:, None] + 0.5 * (_ARC_NODES + 1.0)) / _ARC_CELLS).ravel()
# r' = c1 + 2 c2 t + 3 c3 t^2 at those nodes: weights of (c1, c2, c3), (cells x (D + 1), 3)
_ARC_SLOPE_POWERS = np.stack([np.ones_like(_ARC_NODE_T), 2 * _ARC_NODE_T, 3 * _ARC_NODE_T**2], -1)
_NEWTON_ITERATIONS = 5
_ROOT_EDGE = 1e-9  # inflection roots this close to a span's end are its boundary


def default_n_spans(n_points: int) -> int:
    """Spans `Contour.fit` uses for ``n_points`` samples: clamp(N // 8, 8, 64), at most N."""
    return min(int(np.clip(n_points // 8, 8, 64)), n_points)


def design_matrix(u: np.ndarray, n_spans: int) -> np.ndarray:
    """B-spline basis weights of every control point at parameters ``u``.

    Args:
        u: parameters, array of shape (N,), wrapped into [0, n_spans).
        n_spans: number of spans (= number of control points) L.

    Returns:
        Array of shape (N, L): ``design_matrix(u, L) @ control_points`` is r(u).

    Raises:
        PlannerError: if n_spans < 4.
    """
    if n_spans < MIN_SPANS:
        raise PlannerError(f"a contour needs at least {MIN_SPANS} spans, got {n_spans}")
    u = np.mod(np.asarray(u, dtype=float), n_spans)
    span = np.minimum(np.floor(u).astype(int), n_spans - 1)
    t = u - span
    weights = np.stack([t**0, t, t**2, t**3], axis=-1) @ BSPLINE_BASIS  # (N, 4)
    matrix = np.zeros((u.size, n_spans))
    rows = np.arange(u.size)
    for k in range(4):  # the four columns of a row are distinct because L >= 4
        matrix[rows, (span + k) % n_spans] = weights[:, k]
    return matrix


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


def _clenshaw(z: np.ndarray, coefficients: np.ndarray, cell: np.ndarray) -> np.ndarray:
    """Chebyshev series of each point's cell at z in [-1, 1].

    Args:
        z: evaluation points, shape (P,).
        coefficients: Chebyshev coefficients, shape (K, C) for C cells.
        cell: the cell of every point, shape (P,).
    """
    b1 = np.zeros_like(z)
    b2 = np.zeros_like(z)
    two_z = 2.0 * z
    for k in range(coefficients.shape[0] - 1, 0, -1):
        b1, b2 = coefficients[k, cell] + two_z * b1 - b2, b1
    return coefficients[0, cell] + z * b1 - b2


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
    _speed_cheb: np.ndarray = field(init=False, repr=False)
    _arc_cheb: np.ndarray = field(init=False, repr=False)
    _cell_start: np.ndarray = field(init=False, repr=False)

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
        self._build_arclength_table()

    def _build_arclength_table(self) -> None:
        """Chebyshev speed interpolants per cell and their exact integrals."""
        slope = _ARC_SLOPE_POWERS @ self._coefficients[:, 1:, :]  # (L, nodes per span, 2)
        speed = np.hypot(slope[..., 0], slope[..., 1]).reshape(-1, _ARC_DEGREE + 1)
        speed_cheb = _ARC_INTERPOLATION @ speed.T
        arc_cheb = _ARC_INTEGRATION @ speed_cheb  # (D + 2, C)
        # a cell's length is its arc length series at z = 1, where every T_k is 1
        cell_start = np.concatenate([[0.0], np.cumsum(arc_cheb.sum(axis=0))])
        for name, value in (
            ("_speed_cheb", speed_cheb),
            ("_arc_cheb", arc_cheb),
            ("_cell_start", cell_start),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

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
                every sample where the polyline turns by more than it is kept as a sharp
                corner and the pieces between corners are fitted apart
                (`symgrasp.planner.corner_fit`); with fewer than two such samples the fit is the
                smooth ring. None always fits the smooth ring.

        Returns:
            The counter-clockwise contour.

        Raises:
            PlannerError: on fewer than 6 distinct points, NaN, zero area, bad n_spans.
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
        n_points = xy.shape[0]
        if n_points < MIN_POINTS:
            raise PlannerError(
                f"a contour needs at least {MIN_POINTS} distinct points, got {n_points}"
            )
        n_spans = default_n_spans(n_points) if n_spans is None else n_spans
        if int(n_spans) != n_spans or not MIN_SPANS <= n_spans <= n_points:
            raise PlannerError(
                f"n_spans must be an integer in [{MIN_SPANS}, {n_points}], got {n_spans}"
            )
        n_spans = int(n_spans)
        if corner_angle is not None:
            with_corners, corners = corner_samples(xy, corner_angle)
            if len(corners) >= 2:
                try:
                    control = fit_with_corners(with_corners, corners, n_spans, smoothing)
                except np.linalg.LinAlgError as err:  # a degenerate piece between corners
                    raise PlannerError(f"cannot fit the outline with its corners: {err}") from None
                if not np.all(np.isfinite(control)):
                    raise PlannerError("cannot fit the outline: a degenerate piece between corners")
                return cls.from_control_points(control)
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
        cps = np.linalg.solve(normal, design.T @ (xy - centre)) + centre
        return cls.from_control_points(cps)

    # ------------------------------------------------------------------ properties
    @property
    def n_spans(self) -> int:
        """Number of spans L (= number of control points)."""
        return int(self.control_points.shape[0])

    @property
    def length(self) -> float:
        """Total arc length [units]."""
        return float(self._cell_start[-1])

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
        u = np.mod(np.asarray(u, dtype=float), self.n_spans)
        scaled = u.ravel() * _ARC_CELLS
        cell = np.minimum(np.floor(scaled).astype(int), self._cell_start.size - 2)
        z = 2.0 * (scaled - cell) - 1.0
        s = self._cell_start[cell] + _clenshaw(z, self._arc_cheb, cell)
        s = np.where(s >= self.length, s - self.length, np.maximum(s, 0.0))
        return s.reshape(u.shape)

    def param(self, s: np.ndarray) -> np.ndarray:
        """Parameters u in [0, L) at arc lengths s (wrapped into [0, length)).

        Inverts `arclength` exactly: the cell comes from the cumulative cell lengths, then
        Newton's method on the cell's arc length polynomial converges to ~1e-15.
        """
        s = np.mod(np.asarray(s, dtype=float), self.length)
        flat = s.ravel()
        n_cells = self._cell_start.size - 1
        cell = np.clip(np.searchsorted(self._cell_start, flat, side="right") - 1, 0, n_cells - 1)
        target = flat - self._cell_start[cell]
        cell_length = self._cell_start[cell + 1] - self._cell_start[cell]
        z = np.clip(2.0 * target / cell_length - 1.0, -1.0, 1.0)
        for _ in range(_NEWTON_ITERATIONS):
            value = _clenshaw(z, self._arc_cheb, cell) - target
            slope = _clenshaw(z, self._speed_cheb, cell) * (0.5 / _ARC_CELLS)
            z = np.clip(z - value / slope, -1.0, 1.0)
        u = (cell + 0.5 * (z + 1.0)) / _ARC_CELLS
        return np.where(u >= self.n_spans, u - self.n_spans, u).reshape(s.shape)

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
        """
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
        return intervals, signs.astype(int)
