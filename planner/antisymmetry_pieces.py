"""The pieces of a contour on which the anti-symmetry set is traced, and the closed forms
for exactly straight ones (`symgrasp.planner.antisymmetry`, paper section 7.1, step 1).

A piece is a sub-span of constant curvature sign (`Contour.subspans`), bisected further
while its tangent turns by more than `MAX_PIECE_TURN` (< pi / 2): on a piece the tangent
angle is monotonic, so a direction is parallel to the tangent at most once, and the
quadratic (12) of the paper, direction x r'(t) = 0, has at most one root on it
(`Pieces.solve`). The fast null test (`Pieces.box_empty`) decides from the tangents at the
four piece ends whether the direction arcs (mod pi) of two pieces overlap.

Exactly straight pieces (spans of curvature exactly 0, collinear control points: the
straight sides of a corner fit, `symgrasp.planner.corner_fit`) have one tangent direction
d, and (12) vanishes identically on them for a direction parallel to d. They are handled in
closed form, never by solving (12) on them:
  - two straight pieces: not parallel, the box is empty (the null test says so: their
    direction arcs are two distinct points); parallel or antiparallel, every pair of their
    points is in A, a 2-D patch (`AntiSymmetrySet.box_patch`), which is not traced as
    arcs: its content for grasping is the interval of double normals across two facing
    sides, represented by its middle line
    (`symgrasp.planner.flat_stretch.straight_side_pairs`);
  - a straight piece against a curved one: A is the segment {u_straight in the piece,
    u_curved = the one point of the curved piece whose tangent is parallel to d}, traced
    like any arc (sampled along the straight coordinate, the other solved on the curved
    piece). When that point is the curved piece's end where it joins a straight piece
    (a corner's span meeting its side, whose tangent it shares), the segment is an edge
    of that side's patch with the first: not traced either
    (`AntiSymmetrySet.box_patch_edge`).
Fitted contours of noisy outlines are never exactly straight; their near-straight
stretches give dense bundles of arcs instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.periodic import wrap_angle

MAX_PIECE_TURN = 1.2  # [rad] largest tangent turn of one piece (< pi / 2)
_ROOT_SLACK = 1e-9  # [local parameter] roots this far outside a piece still count


def split_pieces(contour: Contour) -> tuple[np.ndarray, np.ndarray]:
    """Sub-spans split evenly until each turns by at most MAX_PIECE_TURN: (M, 2), (M,)."""
    intervals, signs = contour.subspans()
    probe = np.linspace(0.0, 1.0, 17)
    while True:
        u = intervals[:, :1] + (intervals[:, 1:] - intervals[:, :1]) * probe
        slope = contour.derivative(u)
        angle = np.arctan2(slope[..., 1], slope[..., 0])
        turn = np.abs(wrap_angle(np.diff(angle, axis=1))).sum(axis=1)  # monotonic angle
        parts = np.where(turn > MAX_PIECE_TURN, np.ceil(turn / (0.8 * MAX_PIECE_TURN)), 1)
        parts = parts.astype(int)
        if np.all(parts == 1):
            return intervals, signs
        if parts.sum() > 64 * contour.n_spans:
            raise PlannerError("contour tangent turns too fast (a near-cusp): cannot split it")
        owner = np.repeat(np.arange(len(intervals)), parts)
        part = np.arange(parts.sum()) - np.repeat(np.cumsum(parts) - parts, parts)
        width = (intervals[:, 1] - intervals[:, 0])[owner] / parts[owner]
        start = intervals[owner, 0] + part * width
        end = np.where(part == parts[owner] - 1, intervals[owner, 1], start + width)
        intervals, signs = np.c_[start, end], signs[owner]


def _root_in(
    q0: np.ndarray, q1: np.ndarray, q2: np.ndarray, t_lo: np.ndarray, t_hi: np.ndarray
) -> np.ndarray:
    """The root of q0 + q1 t + q2 t^2 in [t_lo, t_hi] (clipped into it), else NaN.

    On a piece at most one root lies in the interval (module doc).
    """
    scale = np.abs(q0) + np.abs(q1) + np.abs(q2)
    disc = q1 * q1 - 4.0 * q0 * q2
    disc = np.where(disc > -1e-12 * scale**2, np.maximum(disc, 0.0), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        big = -0.5 * (q1 + np.copysign(np.sqrt(disc), q1))  # stable: no cancellation
        linear = np.abs(q2) <= 1e-13 * scale
        r1 = np.where(linear, -q0 / q1, big / q2)
        r2 = q0 / big
    lo, hi = t_lo - _ROOT_SLACK, t_hi + _ROOT_SLACK
    t = np.where((r1 >= lo) & (r1 <= hi), r1, np.where((r2 >= lo) & (r2 <= hi), r2, np.nan))
    return np.clip(t, t_lo, t_hi)


def _null_test(angle_lo: np.ndarray, width: np.ndarray) -> np.ndarray:
    """(M, M) bool: True where the direction arcs (mod pi) of two pieces cannot meet."""
    slack = 1e-9
    gap_ab = np.mod(angle_lo[None, :] - angle_lo[:, None], np.pi)  # from a's start to b's
    gap_ba = np.mod(angle_lo[:, None] - angle_lo[None, :], np.pi)
    meet = (gap_ab <= width[:, None] + slack) | (gap_ba <= width[None, :] + slack)
    return ~meet


@dataclass(frozen=True, eq=False)
class Pieces:
    """The M pieces of a contour with their span data (build with `Pieces.of`).

    Attributes:
        u: u-intervals in curve order, array of shape (M, 2) [span parameter].
        signs: curvature sign of each piece (+1, -1, 0 when straight), shape (M,).
        straight: curvature exactly 0 (one tangent direction), bool, shape (M,).
        span: the span index of each piece, shape (M,).
        t_lo: local parameter of each piece's start within its span, shape (M,).
        t_hi: local parameter of each piece's end within its span, shape (M,).
        slope_terms: r'(t) = sum_j slope_terms[j] t^j on the piece, shape (3, 2, M)
            [units / span parameter].
        d_lo: r' at each piece's start, shape (M, 2) [units / span parameter].
        d_hi: r' at each piece's end (from the piece's own span), shape (M, 2).
    """

    u: np.ndarray
    signs: np.ndarray
    straight: np.ndarray
    span: np.ndarray
    t_lo: np.ndarray
    t_hi: np.ndarray
    slope_terms: np.ndarray
    d_lo: np.ndarray
    d_hi: np.ndarray

    @classmethod
    def of(cls, contour: Contour) -> Pieces:
        """The pieces of ``contour`` (`split_pieces`) with their span data."""
        u, signs = split_pieces(contour)
        span = np.minimum(np.floor(u[:, 0]).astype(int), contour.n_spans - 1)
        t_lo, t_hi = u[:, 0] - span, u[:, 1] - span
        c = contour.power_coefficients()[span]  # (M, 4, 2)
        terms = np.ascontiguousarray(
            (np.array([1.0, 2.0, 3.0])[:, None] * c[:, 1:]).transpose(1, 2, 0)
        )

        def slope(t: np.ndarray) -> np.ndarray:
            return (terms[0] + t * (terms[1] + t * terms[2])).T

        return cls(u, signs, signs == 0, span, t_lo, t_hi, terms, slope(t_lo), slope(t_hi))

    def solve(self, index: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """u on piece ``index`` with r'(u) parallel to ``direction`` (P, 2), else NaN.

        Solves direction x r'(t) = 0, the paper's quadratic (12) in t; vectorised. On a
        straight piece there is no isolated solution (none, or the whole piece when
        ``direction`` is parallel to it; module doc): NaN.
        """
        dx, dy = direction[:, 0], direction[:, 1]
        q = [dx * term[1][index] - dy * term[0][index] for term in self.slope_terms]
        root = self.span[index] + _root_in(*q, self.t_lo[index], self.t_hi[index])
        return np.where(self.straight[index], np.nan, root)

    def patch_edges(self, ii: np.ndarray, jj: np.ndarray) -> np.ndarray:
        """(K,) bool: True where box (ii[k], jj[k]) of a straight and a curved piece holds
        an edge of a patch (module doc): the curved piece joins a straight piece at an end
        with a tangent parallel to the straight one (then that end is its one point of A:
        its tangent turns monotonically by < pi / 2). Decided from the end tangents: the
        root of (12) there is a double one (the curvature is 0 at the junction), found
        only to ~1e-7."""
        is_straight = self.straight[ii]
        straight, curved = np.where(is_straight, ii, jj), np.where(is_straight, jj, ii)
        m = len(self.u)

        def parallel(end: np.ndarray) -> np.ndarray:
            d = self.d_lo[straight]
            cross = end[:, 0] * d[:, 1] - end[:, 1] * d[:, 0]
            return np.abs(cross) <= 1e-9 * np.hypot(*end.T) * np.hypot(*d.T)

        at_end = self.straight[(curved + 1) % m] & parallel(self.d_hi[curved])
        at_start = self.straight[curved - 1] & parallel(self.d_lo[curved])
        return (is_straight != self.straight[jj]) & (at_end | at_start)

    def box_empty(self) -> np.ndarray:
        """The fast null test for every box, (M, M) bool (diagonal boxes True)."""
        a_lo = np.arctan2(self.d_lo[:, 1], self.d_lo[:, 0])
        turn = wrap_angle(np.arctan2(self.d_hi[:, 1], self.d_hi[:, 0]) - a_lo)
        start = np.mod(np.where(turn >= 0, a_lo, a_lo + turn), np.pi)
        empty = _null_test(start, np.abs(turn))
        np.fill_diagonal(empty, True)
        return empty
