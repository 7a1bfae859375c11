"""The anti-symmetry set A of a contour by the paper's fast algorithm (section 7.1).

A = {(s1, s2): n(s1) . t(s2) = 0, s1 != s2}: pairs of contour points with parallel or
antiparallel tangents (n(s1) . t(s2) = t(s1) x t(s2)). For a cubic B-spline the condition
r'(u1) x r'(u2) = 0 is, for fixed u1, a quadratic in the local parameter of u2's span: the
paper's equation (12).

Algorithm (cost O(N + L^2) for N samples and L spans):
  1. Pieces: the sub-spans of constant curvature sign (`Contour.subspans`), each bisected
     further while its tangent turns by more than `MAX_PIECE_TURN` (< pi / 2). On a piece
     the tangent angle is monotonic, so the tangent directions (mod pi) of two pieces are
     two arcs of length < pi / 2 on a circle of length pi, which meet in at most one
     interval: every box (pair of pieces) holds at most one arc of A, monotonic in both
     coordinates (its C-space tangent is (kappa(s2), kappa(s1)), appendix B).
  2. Fast null test: a box is empty unless the direction arcs of its pieces overlap,
     decided from the tangents at the four piece ends only.
  3. In a non-empty box the arc's two ends are found exactly (where a piece end has a
     parallel tangent on the other piece); then at every global sample k L / N of the
     arc's longer coordinate the other coordinate is solved from the quadratic (12), so
     neighbouring points are at most about L / N apart in that coordinate.
  4. The arcs are joined across box boundaries into ordered branches.

Storage (for the grasp search): A is symmetric about s1 = s2 (exchange of fingers), and
both orderings are stored: `branches_s` holds full branches, so a point (s1, s2) appears
and so does (s2, s1), either on the same branch (e.g. the single closed branch of a convex
curve, s2 = sigma(s1), which is its own mirror) or on a mirror branch. A 1-D search for
minima along a branch therefore finds each grasp twice, once per finger order. Branches
are polylines on the torus [0, length)^2: coordinates are wrapped, so a branch that runs
across s = 0 jumps by `length` between neighbouring points. Branches that reach the
diagonal (at inflections, where A touches s1 = s2) stop `DIAGONAL_GAP` short of it.

Exactly straight pieces (spans of curvature exactly 0, collinear control points: the
straight sides of a corner fit, `symgrasp.planner.corner_fit`) have one tangent direction d, and
(12) vanishes identically on them for a direction parallel to d. They are handled in
closed form, never by solving (12) on them:
  - two straight pieces: not parallel, the box is empty (the null test says so: their
    direction arcs are two distinct points); parallel or antiparallel, every pair of their
    points is in A, a 2-D patch (`box_patch`), which is not traced as arcs: its content for
    grasping is the interval of double normals across two facing sides, represented by its
    middle line (`symgrasp.planner.flat_stretch.straight_side_pairs`);
  - a straight piece against a curved one: A is the segment {u_straight in the piece,
    u_curved = the one point of the curved piece whose tangent is parallel to d}, traced
    like any arc (sampled along the straight coordinate, the other solved on the curved
    piece). When that point is the curved piece's end where it joins a straight piece
    (a corner's span meeting its side, whose tangent it shares), the segment is an edge
    of that side's patch with the first: not traced either (`box_patch_edge`).
Fitted contours of noisy outlines are never exactly straight; their near-straight
stretches give dense bundles of arcs instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.periodic import periodic_gap, wrap_angle

MAX_PIECE_TURN = 1.2  # [rad] largest tangent turn of one piece (< pi / 2)
DIAGONAL_GAP = 1e-7  # [span parameter] points this close to s1 = s2 are dropped
_JOIN_TOLERANCE = 1e-8  # [span parameter] arc ends closer than this are the same point
_ROOT_SLACK = 1e-9  # [local parameter] roots this far outside a piece still count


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
            (module doc); diagonal boxes are False.
        box_patch_edge: (M, M) bool, True where a straight and a curved piece meet in an
            edge of a patch (module doc): A points, not traced.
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


def _pieces(contour: Contour) -> tuple[np.ndarray, np.ndarray]:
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

    On a piece at most one root lies in the interval (module docstring, step 1).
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
class _Pieces:
    """Pieces of the contour with their span data (internal)."""

    u: np.ndarray  # (M, 2) u-intervals
    signs: np.ndarray  # (M,)
    straight: np.ndarray  # (M,) bool: curvature exactly 0 (one tangent direction)
    span: np.ndarray  # (M,) span index
    t_lo: np.ndarray  # (M,) local parameter of the start
    t_hi: np.ndarray  # (M,) local parameter of the end
    slope_terms: np.ndarray  # (3, 2, M): r'(t) = sum_j slope_terms[j] t^j on the piece
    d_lo: np.ndarray  # (M, 2) r' at the start
    d_hi: np.ndarray  # (M, 2) r' at the end (from the piece's own span)

    @classmethod
    def of(cls, contour: Contour) -> _Pieces:
        u, signs = _pieces(contour)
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


def _box_arcs(
    contour: Contour, pieces: _Pieces, ii: np.ndarray, jj: np.ndarray, n_samples: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arcs of A in the boxes (ii[k], jj[k]) that hold one.

    Each arc gets its two exact ends and a point at every grid sample u = k L / N of its
    longer coordinate (the other coordinate solved from the quadratic (12)).

    Returns:
        rows: (u1, u2, s1, s2, midpoint x, midpoint y) of all arcs, arc after arc, each
            arc in order along it, array of shape (P, 6).
        starts: index of each arc's first row, shape (A,).
        box: the box k = 0 .. len(ii) - 1 of each arc, shape (A,).
    """
    n_spans = contour.n_spans
    # candidate arc ends: a piece end of one piece parallel to a point on the other piece
    ends_u1 = np.stack(
        [
            pieces.u[ii, 0],
            pieces.u[ii, 1],
            pieces.solve(ii, pieces.d_lo[jj]),
            pieces.solve(ii, pieces.d_hi[jj]),
        ],
        axis=1,
    )
    ends_u2 = np.stack(
        [
            pieces.solve(jj, pieces.d_lo[ii]),
            pieces.solve(jj, pieces.d_hi[ii]),
            pieces.u[jj, 0],
            pieces.u[jj, 1],
        ],
        axis=1,
    )
    valid = np.isfinite(ends_u1) & np.isfinite(ends_u2)
    u1_lo = np.min(np.where(valid, ends_u1, np.inf), axis=1)
    u1_hi = np.max(np.where(valid, ends_u1, -np.inf), axis=1)
    u2_lo = np.min(np.where(valid, ends_u2, np.inf), axis=1)
    u2_hi = np.max(np.where(valid, ends_u2, -np.inf), axis=1)
    has_arc = (valid.sum(axis=1) >= 2) & ((u1_hi - u1_lo) + (u2_hi - u2_lo) > DIAGONAL_GAP)
    box = np.nonzero(has_arc)[0]
    n_box = len(box)
    # work in (sampled, other) coordinates: sample the arc's longer coordinate
    flip = ((u1_hi - u1_lo) < (u2_hi - u2_lo))[box]
    ends_sampled = np.where(flip[:, None], ends_u2[box], ends_u1[box])
    ends_other = np.where(flip[:, None], ends_u1[box], ends_u2[box])
    other_piece = np.where(flip, ii[box], jj[box])
    ok_end = valid[box]
    take = np.arange(n_box)
    lo_end = np.argmin(np.where(ok_end, ends_sampled, np.inf), axis=1)
    hi_end = np.argmax(np.where(ok_end, ends_sampled, -np.inf), axis=1)
    end_sampled = np.r_[ends_sampled[take, lo_end], ends_sampled[take, hi_end]]
    end_other = np.r_[ends_other[take, lo_end], ends_other[take, hi_end]]
    # grid samples strictly between the ends (knots are on the grid when L divides N);
    # 0 <= ends <= L, so 1 <= k <= N - 1
    step = n_spans / n_samples
    first = np.floor(end_sampled[:n_box] / step).astype(int) + 1
    beyond = np.minimum(np.ceil(end_sampled[n_box:] / step).astype(int), n_samples)
    count = np.maximum(beyond - first, 0)
    size = count + 2  # rows of every arc: low end, grid samples, high end
    starts = np.cumsum(size) - size
    within = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    k = np.repeat(first, count) + within
    grid_row = np.repeat(starts + 1, count) + within
    end_row = np.r_[starts, starts + size - 1]

    grid = np.arange(n_samples) * step
    sampled = np.empty(size.sum())
    other = np.empty_like(sampled)
    sampled[grid_row] = grid[k]
    other[grid_row] = pieces.solve(np.repeat(other_piece, count), contour.derivative(grid)[k])
    sampled[end_row], other[end_row] = end_sampled, end_other
    sampled = np.where(sampled >= n_spans, sampled - n_spans, sampled)
    other = np.where(other >= n_spans, other - n_spans, other)
    keep = np.isfinite(other) & (periodic_gap(sampled, other, n_spans) > DIAGONAL_GAP)
    arc = np.repeat(take, size)
    repeat = np.abs(np.diff(sampled)) + np.abs(np.diff(other)) < 1e-12
    keep[1:] &= ~(repeat & (arc[1:] == arc[:-1]))
    grid_index = np.full(len(keep), -1)  # grid sample of each row, -1 at the ends
    grid_index[grid_row] = k
    arc, sampled, other, grid_index = arc[keep], sampled[keep], other[keep], grid_index[keep]

    # arc length and position, in one evaluation: the grid (looked up by the grid
    # samples), the arc ends of the sampled coordinate, the other coordinate
    on_grid = grid_index >= 0
    n_grid, n_ends = len(grid), len(sampled) - np.count_nonzero(on_grid)
    query = np.concatenate([grid, sampled[~on_grid], other])
    s_query, p_query = contour.arclength(query), contour.position(query)
    s_sampled = np.empty_like(sampled)
    p_sampled = np.empty((len(sampled), 2))
    s_sampled[on_grid] = s_query[grid_index[on_grid]]
    p_sampled[on_grid] = p_query[grid_index[on_grid]]
    s_sampled[~on_grid] = s_query[n_grid : n_grid + n_ends]
    p_sampled[~on_grid] = p_query[n_grid : n_grid + n_ends]
    s_other, p_other = s_query[n_grid + n_ends :], p_query[n_grid + n_ends :]
    flip_row = flip[arc]
    rows = np.empty((len(arc), 6))
    rows[:, 0] = np.where(flip_row, other, sampled)
    rows[:, 1] = np.where(flip_row, sampled, other)
    rows[:, 2] = np.where(flip_row, s_other, s_sampled)
    rows[:, 3] = np.where(flip_row, s_sampled, s_other)
    rows[:, 4:] = 0.5 * (p_sampled + p_other)
    arc_start = np.flatnonzero(np.r_[True, arc[1:] != arc[:-1]]) if len(arc) else arc
    return rows, arc_start, box[arc[arc_start]]


def _chains(ends: np.ndarray, n_spans: int) -> list[tuple[list[int], bool]]:
    """Chain arcs whose ends coincide on the torus [0, L)^2.

    Two ends are joined when they round to the same point on a `_JOIN_TOLERANCE` grid, or
    else when each is the other's nearest end within `_JOIN_TOLERANCE`.

    Args:
        ends: (u1, u2) of the first and last point of every arc: rows 2 a and 2 a + 1
            belong to arc a, array of shape (2 A, 2), in [0, L).
        n_spans: the period L.

    Returns:
        Per branch, the signed arc sequence (a + 1 walks arc a forwards, -(a + 1)
        backwards) and whether the branch closes on itself.
    """
    n_ends = len(ends)
    arc_of_end = np.arange(n_ends) // 2
    # a junction is computed from both of its boxes and agrees to ~1e-13: ends with equal
    # rounded coordinates pair up; the rest (rare rounding splits, several ends at one
    # point) go to a nearest-neighbour search
    canonical = np.where(ends >= n_spans - _JOIN_TOLERANCE, ends - n_spans, ends)
    key = np.round(canonical / _JOIN_TOLERANCE).astype(np.int64)
    order = np.lexsort((key[:, 1], key[:, 0]))
    same = np.all(key[order[1:]] == key[order[:-1]], axis=1)
    group_start = np.r_[True, ~same]
    group = np.cumsum(group_start) - 1
    group_size = np.bincount(group)[group]
    partner = np.full(n_ends, -1)
    pair_first = order[(group_size == 2) & group_start]
    pair_second = order[np.flatnonzero((group_size == 2) & group_start) + 1]
    distinct = arc_of_end[pair_first] != arc_of_end[pair_second]
    partner[pair_first[distinct]] = pair_second[distinct]
    partner[pair_second[distinct]] = pair_first[distinct]
    rest = np.flatnonzero(partner < 0)
    if len(rest) > 1:
        # few ends: all pairs on the torus [0, L)^2 (scipy.spatial costs 0.25 s to import)
        gap = periodic_gap(ends[rest][:, None, :], ends[rest][None, :, :], n_spans)
        distance = np.hypot(gap[..., 0], gap[..., 1])
        np.fill_diagonal(distance, np.inf)
        nearest = distance.argmin(axis=1)
        near = distance[np.arange(len(rest)), nearest] <= _JOIN_TOLERANCE
        near &= arc_of_end[rest[nearest]] != arc_of_end[rest]
        candidate = np.where(near, nearest, -1)
        mutual = near & (candidate[np.maximum(candidate, 0)] == np.arange(len(rest)))
        partner[rest[mutual]] = rest[nearest[mutual]]
    partner = partner.tolist()
    used = [False] * (n_ends // 2)
    chains = []
    open_ends = [e for e in range(n_ends) if partner[e] < 0]
    for start in [*open_ends, *range(0, n_ends, 2)]:
        if used[start // 2]:
            continue
        sequence, end = [], start
        while True:
            used[end // 2] = True
            sequence.append(end // 2 + 1 if end % 2 == 0 else -(end // 2 + 1))
            end = partner[end ^ 1]
            if end < 0 or used[end // 2]:
                break
        chains.append((sequence, end == start))
    return chains


def _branch_rows(
    chains: list[tuple[list[int], bool]], first: np.ndarray, last: np.ndarray
) -> list[np.ndarray]:
    """Row indices of every branch: its arcs in order, shared junction points once.

    Args:
        chains: from `_chains`.
        first, last: index of the first and last row of every arc, shape (A,).
    """
    steps = np.array([step for sequence, _ in chains for step in sequence], dtype=int)
    if steps.size == 0:
        return []
    arc, forward = np.abs(steps) - 1, steps > 0
    chain_length = np.array([len(sequence) for sequence, _ in chains])
    opens_chain = np.zeros(len(steps), dtype=bool)
    opens_chain[np.cumsum(chain_length) - chain_length] = True
    size = last[arc] - first[arc] + 1
    step_of_row = np.repeat(np.arange(len(steps)), size)
    offset = np.arange(size.sum()) - np.repeat(np.cumsum(size) - size, size)
    rows = np.where(
        forward[step_of_row], first[arc][step_of_row] + offset, last[arc][step_of_row] - offset
    )
    keep = (offset > 0) | opens_chain[step_of_row]  # a junction point starts every next arc
    closes = np.array([closed and len(sequence) > 1 for sequence, closed in chains])
    chain_end = np.cumsum(size) - 1  # last row of every step
    drop_last = chain_end[np.cumsum(chain_length) - 1][closes]
    keep[drop_last] = False
    chain_of_row = np.repeat(np.repeat(np.arange(len(chains)), chain_length), size)[keep]
    rows = rows[keep]
    return np.split(rows, np.flatnonzero(np.diff(chain_of_row)) + 1)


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
    pieces = _Pieces.of(contour)
    box_empty = pieces.box_empty()
    box_patch = ~box_empty & pieces.straight[:, None] & pieces.straight[None, :]
    ii, jj = np.nonzero(np.triu(~box_empty & ~box_patch, 1))  # boxes (j, i) are the mirrors
    box_patch_edge = np.zeros_like(box_empty)
    if pieces.straight.any():
        edge = pieces.patch_edges(ii, jj)
        box_patch_edge[ii[edge], jj[edge]] = True
        box_patch_edge |= box_patch_edge.T
        ii, jj = ii[~edge], jj[~edge]
    rows, starts, box = _box_arcs(contour, pieces, ii, jj, int(n_samples))
    box_has_arc = np.zeros_like(box_empty)
    box_has_arc[ii[box], jj[box]] = True
    box_has_arc |= box_has_arc.T
    table = np.concatenate([rows, rows[:, [1, 0, 3, 2, 4, 5]]])  # and the mirror boxes
    n_points = len(rows)
    arc_last = np.r_[starts[1:], n_points] - 1 if len(starts) else starts
    first = np.r_[starts, starts + n_points]  # arcs, then their mirrors
    last = np.r_[arc_last, arc_last + n_points]
    ends = np.stack([table[first, :2], table[last, :2]], axis=1).reshape(-1, 2)
    chains = _chains(ends, n_spans) if len(first) else []
    branches = [table[index] for index in _branch_rows(chains, first, last)]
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
