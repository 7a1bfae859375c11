"""Joining the arcs of the anti-symmetry set into ordered branches
(`symgrasp.planner.antisymmetry`, paper section 7.1, step 4).

The arcs of neighbouring boxes meet at shared junction points on the torus [0, L)^2;
`chain_arcs` pairs up their ends (within `_JOIN_TOLERANCE`) and walks the chains, and
`branch_rows` lists every branch's points in order, each junction once.
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.periodic import periodic_gap

_JOIN_TOLERANCE = 1e-8  # [span parameter] arc ends closer than this are the same point


def chain_arcs(ends: np.ndarray, n_spans: int) -> list[tuple[list[int], bool]]:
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
        # few ends: all pairs on the torus [0, L)^2 (scipy.spatial costs 0.25 s to import),
        # their distance computed where the first coordinates are within the tolerance
        first = periodic_gap(ends[rest][:, None, 0], ends[rest][None, :, 0], n_spans)
        i, j = np.nonzero(first <= _JOIN_TOLERANCE)
        distance = np.full(first.shape, np.inf)
        second = periodic_gap(ends[rest][i, 1], ends[rest][j, 1], n_spans)
        distance[i, j] = np.hypot(first[i, j], second)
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


def branch_rows(
    chains: list[tuple[list[int], bool]], first: np.ndarray, last: np.ndarray
) -> list[np.ndarray]:
    """Row indices of every branch: its arcs in order, shared junction points once.

    Args:
        chains: from `chain_arcs`.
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
