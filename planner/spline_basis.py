"""The uniform cubic B-spline basis and the smoothing penalty, shared by the fits.

Span i of a uniform cubic B-spline, local parameter t in [0, 1), is

    r(t) = [1, t, t^2, t^3] @ BSPLINE_BASIS @ [P_i, P_{i+1}, P_{i+2}, P_{i+3}].
"""

from __future__ import annotations

import numpy as np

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
