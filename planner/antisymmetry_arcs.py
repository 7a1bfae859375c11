"""Tracing the anti-symmetry set in the boxes that hold an arc of it
(`symgrasp.planner.antisymmetry`, paper section 7.1, step 3).

A box is a pair of pieces (`symgrasp.planner.antisymmetry_pieces.Pieces`); one that holds
an arc holds exactly one, monotonic in both coordinates. Its two ends are found exactly
(where a piece end has a parallel tangent on the other piece); then at every global
sample k L / N of the arc's longer coordinate the other coordinate is solved from the
paper's quadratic (12), so neighbouring points are at most about L / N apart in that
coordinate. Points closer than `DIAGONAL_GAP` to the diagonal s1 = s2 are dropped.
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.antisymmetry_pieces import Pieces
from symgrasp.planner.bspline import Contour
from symgrasp.planner.periodic import periodic_gap

DIAGONAL_GAP = 1e-7  # [span parameter] points this close to s1 = s2 are dropped


def box_arcs(
    contour: Contour, pieces: Pieces, ii: np.ndarray, jj: np.ndarray, n_samples: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arcs of A in the boxes (ii[k], jj[k]) that hold one.

    Each arc gets its two exact ends and a point at every grid sample u = k L / N of its
    longer coordinate (the other coordinate solved from the quadratic (12)).

    Args:
        contour: the contour the pieces were split from.
        pieces: its pieces.
        ii, jj: piece indices of the boxes to trace, shape (K,) each.
        n_samples: N, the global samples u = k L / N.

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
