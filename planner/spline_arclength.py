"""Arc length along a closed periodic cubic B-spline and its inverse (`Contour.arclength`,
`Contour.param` of `symgrasp.planner.bspline`).

The speed |r'(u)| is interpolated on `_ARC_CELLS` cells per span by Chebyshev polynomials
and integrated exactly: the arc length from a cell's start is a Chebyshev series too,
evaluated by Clenshaw's recurrence; its inverse is Newton's method on that series.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
_NEWTON_ITERATIONS = 5  # of `ArcLengthTable.param`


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
class ArcLengthTable:
    """The arc length of a spline per cell of 1 / `_ARC_CELLS` span (build with `of`).

    Attributes:
        n_spans: number of spans L of the spline.
        speed_cheb: Chebyshev coefficients of the speed |r'| on every cell, shape
            (D + 1, C) for C = L x `_ARC_CELLS` cells [units / span parameter].
        arc_cheb: Chebyshev coefficients of the arc length from each cell's start,
            shape (D + 2, C) [units].
        cell_start: arc length at every cell's start, then the total, shape (C + 1,)
            [units].
    """

    n_spans: int
    speed_cheb: np.ndarray
    arc_cheb: np.ndarray
    cell_start: np.ndarray

    @classmethod
    def of(cls, coefficients: np.ndarray) -> ArcLengthTable:
        """Chebyshev speed interpolants per cell and their exact integrals.

        Args:
            coefficients: per-span power-basis coefficients c0..c3, shape (L, 4, 2).
        """
        slope = _ARC_SLOPE_POWERS @ coefficients[:, 1:, :]  # (L, nodes per span, 2)
        speed = np.hypot(slope[..., 0], slope[..., 1]).reshape(-1, _ARC_DEGREE + 1)
        speed_cheb = _ARC_INTERPOLATION @ speed.T
        arc_cheb = _ARC_INTEGRATION @ speed_cheb  # (D + 2, C)
        # a cell's length is its arc length series at z = 1, where every T_k is 1
        cell_start = np.concatenate([[0.0], np.cumsum(arc_cheb.sum(axis=0))])
        for value in (speed_cheb, arc_cheb, cell_start):
            value.setflags(write=False)
        return cls(int(coefficients.shape[0]), speed_cheb, arc_cheb, cell_start)

    @property
    def length(self) -> float:
        """Total arc length [units]."""
        return float(self.cell_start[-1])

    def arclength(self, u: np.ndarray) -> np.ndarray:
        """Arc length s in [0, length) from u = 0 to parameters u (wrapped) [units]."""
        u = np.mod(np.asarray(u, dtype=float), self.n_spans)
        scaled = u.ravel() * _ARC_CELLS
        cell = np.minimum(np.floor(scaled).astype(int), self.cell_start.size - 2)
        z = 2.0 * (scaled - cell) - 1.0
        s = self.cell_start[cell] + _clenshaw(z, self.arc_cheb, cell)
        s = np.where(s >= self.length, s - self.length, np.maximum(s, 0.0))
        return s.reshape(u.shape)

    def param(self, s: np.ndarray) -> np.ndarray:
        """Parameters u in [0, L) at arc lengths s (wrapped into [0, length)).

        Inverts `arclength` exactly: the cell comes from the cumulative cell lengths, then
        Newton's method on the cell's arc length polynomial converges to ~1e-15.
        """
        s = np.mod(np.asarray(s, dtype=float), self.length)
        flat = s.ravel()
        n_cells = self.cell_start.size - 1
        cell = np.clip(np.searchsorted(self.cell_start, flat, side="right") - 1, 0, n_cells - 1)
        target = flat - self.cell_start[cell]
        cell_length = self.cell_start[cell + 1] - self.cell_start[cell]
        z = np.clip(2.0 * target / cell_length - 1.0, -1.0, 1.0)
        for _ in range(_NEWTON_ITERATIONS):
            value = _clenshaw(z, self.arc_cheb, cell) - target
            slope = _clenshaw(z, self.speed_cheb, cell) * (0.5 / _ARC_CELLS)
            z = np.clip(z - value / slope, -1.0, 1.0)
        u = (cell + 0.5 * (z + 1.0)) / _ARC_CELLS
        return np.where(u >= self.n_spans, u - self.n_spans, u).reshape(s.shape)
