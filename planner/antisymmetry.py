"""The anti-symmetry set A of a contour by the paper's fast algorithm (section 7.1).

A = {(s1, s2): n(s1) . t(s2) = 0, s1 != s2}: pairs of contour points with parallel or
antiparallel tangents (n(s1) . t(s2) = t(s1) x t(s2)). For a cubic B-spline the condition
r'(u1) x r'(u2) = 0 is, for fixed u1, a quadratic in the local parameter of u2's span: the
paper's equation (12).

Algorithm (cost O(N + L^2) for N samples and L spans):
  1. Pieces (`symgrasp.planner.antisymmetry_pieces`): the sub-spans of constant curvature
     sign (`Contour.subspans`), each bisected further while its tangent turns by more than
     `MAX_PIECE_TURN` (< pi / 2). On a piece the tangent angle is monotonic, so the
     tangent directions (mod pi) of two pieces are two arcs of length < pi / 2 on a circle
     of length pi, which meet in at most one interval: every box (pair of pieces) holds at
     most one arc of A, monotonic in both coordinates (its C-space tangent is
     (kappa(s2), kappa(s1)), appendix B).
  2. Fast null test: a box is empty unless the direction arcs of its pieces overlap,
     decided from the tangents at the four piece ends only.
  3. In a non-empty box (`symgrasp.planner.antisymmetry_arcs`) the arc's two ends are found
     exactly (where a piece end has a parallel tangent on the other piece); then at every
     global sample k L / N of the arc's longer coordinate the other coordinate is solved
     from the quadratic (12), so neighbouring points are at most about L / N apart in that
     coordinate.
  4. The arcs are joined across box boundaries into ordered branches
     (`symgrasp.planner.antisymmetry_branches`).

Storage (for the grasp search): A is symmetric about s1 = s2 (exchange of fingers), and
both orderings are stored: `branches_s` holds full branches, so a point (s1, s2) appears
and so does (s2, s1), either on the same branch (e.g. the single closed branch of a convex
curve, s2 = sigma(s1), which is its own mirror) or on a mirror branch. A 1-D search for
minima along a branch therefore finds each grasp twice, once per finger order. Branches
are polylines on the torus [0, length)^2: coordinates are wrapped, so a branch that runs
across s = 0 jumps by `length` between neighbouring points. Branches that reach the
diagonal (at inflections, where A touches s1 = s2) stop `DIAGONAL_GAP` short of it
(`symgrasp.planner.antisymmetry_arcs`).

Exactly straight pieces (the straight sides of a corner fit, `symgrasp.planner.corner_fit`)
are handled in closed form, never by solving (12) on them
(`symgrasp.planner.antisymmetry_pieces`): two parallel (or antiparallel) ones make a 2-D
patch of A (`AntiSymmetrySet.box_patch`), not traced as arcs; a straight piece against a
curved one gives one traced segment, or an edge of a patch where the curved piece joins a
straight side (`AntiSymmetrySet.box_patch_edge`), not traced either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.antisymmetry_arcs import box_arcs
from symgrasp.planner.antisymmetry_branches import branch_rows, chain_arcs
from symgrasp.planner.antisymmetry_pieces import Pieces
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError


@dataclass(frozen=True, eq=False)
class AntiSymmetrySet:
    """The anti-symmetry set of a contour in C-space and in the image.

    Attributes:
        branches_s: ordered branches, each an array of shape (K, 2) of (s1, s2) [units].
        branches_u: the same points as spline parameters (u1, u2), each (K, 2).
        midpoints: image-space midpoints (r(s1) + r(s2)) / 2 per branch, each (K, 2).
        closed: per branch, True when it is a closed loop (last point joins the first).
        pieces_u: the pieces (sub-spans, split where they turn a lot), u-intervals in
            curve order, array of shape (M, 2).
        pieces_s: the same in arc length [units], array of shape (M, 2).
        piece_signs: curvature sign of each piece, array of shape (M,).
        box_empty: (M, M) bool, True where the fast null test proved a box empty
            (figure 12); diagonal boxes are True (they hold only s1 = s2).
        box_has_arc: (M, M) bool, True where a box holds an arc of A.
        box_patch: (M, M) bool, True where both pieces are exactly straight and parallel
            (or antiparallel): the whole box is in A, a 2-D patch not traced as arcs
            (`symgrasp.planner.antisymmetry_pieces`); diagonal boxes are False.
        box_patch_edge: (M, M) bool, True where a straight and a curved piece meet in an
            edge of a patch (`symgrasp.planner.antisymmetry_pieces`): A points,
            not traced.
        length: the contour length [units].
    """

    branches_s: tuple[np.ndarray, ...]
    branches_u: tuple[np.ndarray, ...]
    midpoints: tuple[np.ndarray, ...]
    closed: tuple[bool, ...]
    pieces_u: np.ndarray
    pieces_s: np.ndarray
    piece_signs: np.ndarray
    box_empty: np.ndarray
    box_has_arc: np.ndarray
    box_patch: np.ndarray
    box_patch_edge: np.ndarray
    length: float

    def points_s(self) -> np.ndarray:
        """All branch points (s1, s2) stacked, array of shape (P, 2) [units]."""
        if not self.branches_s:
            return np.zeros((0, 2))
        return np.concatenate(self.branches_s)


def antisymmetry_set(contour: Contour, n_samples: int = 1024) -> AntiSymmetrySet:
    """The anti-symmetry set of ``contour`` by the fast algorithm (paper section 7.1).

    Args:
        contour: the closed counter-clockwise contour.
        n_samples: N, number of parameter samples u = k L / N over the whole contour;
            every arc of A gets a point at each sample of its longer coordinate.

    Returns:
        The set, both finger orderings included (see the module docstring).

    Raises:
        PlannerError: if ``n_samples`` is not an integer >= 16.
    """
    if int(n_samples) != n_samples or n_samples < 16:
        raise PlannerError(f"n_samples must be an integer >= 16, got {n_samples}")
    n_spans = contour.n_spans
    pieces = Pieces.of(contour)
    box_empty = pieces.box_empty()
    box_patch = ~box_empty & pieces.straight[:, None] & pieces.straight[None, :]
    ii, jj = np.nonzero(np.triu(~box_empty & ~box_patch, 1))  # boxes (j, i) are the mirrors
    box_patch_edge = np.zeros_like(box_empty)
    if pieces.straight.any():
        edge = pieces.patch_edges(ii, jj)
        box_patch_edge[ii[edge], jj[edge]] = True
        box_patch_edge |= box_patch_edge.T
        ii, jj = ii[~edge], jj[~edge]
    rows, starts, box = box_arcs(contour, pieces, ii, jj, int(n_samples))
    box_has_arc = np.zeros_like(box_empty)
    box_has_arc[ii[box], jj[box]] = True
    box_has_arc |= box_has_arc.T
    table = np.concatenate([rows, rows[:, [1, 0, 3, 2, 4, 5]]])  # and the mirror boxes
    n_points = len(rows)
    arc_last = np.r_[starts[1:], n_points] - 1 if len(starts) else starts
    first = np.r_[starts, starts + n_points]  # arcs, then their mirrors
    last = np.r_[arc_last, arc_last + n_points]
    ends = np.stack([table[first, :2], table[last, :2]], axis=1).reshape(-1, 2)
    chains = chain_arcs(ends, n_spans) if len(first) else []
    branches = [table[index] for index in branch_rows(chains, first, last)]
    for array in (
        *branches,
        pieces.u,
        pieces.signs,
        box_empty,
        box_has_arc,
        box_patch,
        box_patch_edge,
    ):
        array.setflags(write=False)
    closed = [bool(is_closed) for _, is_closed in chains]
    starts_s = contour.arclength(pieces.u[:, 0])
    return AntiSymmetrySet(
        branches_s=tuple(b[:, 2:4] for b in branches),
        branches_u=tuple(b[:, 0:2] for b in branches),
        midpoints=tuple(b[:, 4:6] for b in branches),
        closed=tuple(closed),
        pieces_u=pieces.u,
        pieces_s=np.c_[starts_s, np.r_[starts_s[1:], contour.length]],
        piece_signs=pieces.signs,
        box_empty=box_empty,
        box_has_arc=box_has_arc,
        box_patch=box_patch,
        box_patch_edge=box_patch_edge,
        length=contour.length,
    )


def cusps(contour: Contour, aset: AntiSymmetrySet) -> tuple[np.ndarray, np.ndarray]:
    """Cusps of the image-space anti-symmetry set (appendix B), each counted once.

    Along A the C-space tangent is (kappa(s2), kappa(s1)) (appendix B), so the midpoint
    moves with velocity (kappa(s2) + sigma kappa(s1)) t(s1) / 2, sigma = t(s1) . t(s2) =
    +-1. For antiparallel tangents (every pair of a convex curve) this is the paper's
    (kappa(s2) - kappa(s1)) t(s1): a cusp where the curvatures are equal; for parallel
    tangents (only on non-convex curves) the cusp is where kappa(s1) = -kappa(s2). Cusps
    are the sign changes of that factor along a branch. Because A holds both orderings
    and a cusp at (s1, s2) is also one at (s2, s1), only crossings with s1 < s2 are kept.
    Crossings are located by linear interpolation between branch points; branches stop
    short of the diagonal, so the trivial zeros at s1 = s2 never count.

    Args:
        contour: the contour ``aset`` was computed from.
        aset: its anti-symmetry set.

    Returns:
        s: (s1, s2) of each cusp with s1 < s2, array of shape (K, 2) [units].
        points: the image-space cusp points (midpoints), array of shape (K, 2) [units].
    """
    n_spans, found = contour.n_spans, []
    for branch, is_closed in zip(aset.branches_u, aset.closed, strict=True):
        u = np.vstack([branch, branch[:1]]) if is_closed else branch
        sigma = np.sign(np.sum(contour.tangent(u[:, 0]) * contour.tangent(u[:, 1]), axis=1))
        delta = contour.curvature(u[:, 1]) + sigma * contour.curvature(u[:, 0])
        k = np.flatnonzero(np.signbit(delta[:-1]) != np.signbit(delta[1:]))
        fraction = delta[k] / (delta[k] - delta[k + 1])
        step = u[k + 1] - u[k]
        step -= n_spans * np.round(step / n_spans)  # neighbours on the torus
        found.append(np.mod(u[k] + fraction[:, None] * step, n_spans))
    u = np.concatenate(found) if found else np.zeros((0, 2))
    s = contour.arclength(u)
    keep = s[:, 0] < s[:, 1]
    u, s = u[keep], s[keep]
    return s, 0.5 * (contour.position(u[:, 0]) + contour.position(u[:, 1]))
