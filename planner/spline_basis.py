"""The uniform cubic B-spline basis, its periodic design matrix and the smoothing penalty,
shared by the fits.

Span i of a uniform cubic B-spline, local parameter t in [0, 1), is

    r(t) = [1, t, t^2, t^3] @ BSPLINE_BASIS @ [P_i, P_{i+1}, P_{i+2}, P_{i+3}].
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.errors import PlannerError

MIN_SPANS = 4  # spans (= control points) of a closed spline at least
# Rows: coefficients of t^0 .. t^3; columns: weights of P_i .. P_{i+3}.
BSPLINE_BASIS = (
    np.array(
        [
            [1.0, 4.0, 1.0, 0.0],
            [-3.0, 0.0, 3.0, 0.0],
            [3.0, -6.0, 3.0, 0.0],
            [-1.0, 3.0, -3.0, 1.0],
        ]
    )
    / 6.0
)


def second_difference(n: int) -> np.ndarray:
    """Open second-difference operator, shape (n - 2, n)."""
    return np.eye(n - 2, n) - 2 * np.eye(n - 2, n, 1) + np.eye(n - 2, n, 2)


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
