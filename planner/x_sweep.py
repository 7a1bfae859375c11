"""Candidates near query points by a sweep over x: the items (points or segments) whose x
range overlaps a query's x +- radius, found by binary search over the items sorted by their
lowest x, instead of measuring every item against every query.

The candidates are a superset of the items within the radius (the caller measures them);
they come padded, one row per query, with a mask. Used where a few hundred contacts meet a
boundary of a few thousand samples (`symgrasp.planner.boundary_confirm`).
"""

from __future__ import annotations

import numpy as np


def x_candidates(
    lo: np.ndarray, hi: np.ndarray, x: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """The items whose x range [lo, hi] overlaps [x - radius, x + radius], per query.

    Args:
        lo, hi: each item's lowest and highest x, (N,) [units], lo <= hi.
        x: the queries' x, (M,) [units].
        radius: half the width of a query's window [units], >= 0.

    Returns:
        (index, mask): (M, K) int indices into the items, padded with 0, and (M, K) bool,
        True for a real candidate; K the most candidates of any query (at least 1).
    """
    if not len(lo):
        return np.zeros((len(x), 1), dtype=int), np.zeros((len(x), 1), dtype=bool)
    order = np.argsort(lo, kind="stable")
    start = lo[order]
    first = np.searchsorted(start, x - radius - float(np.max(hi - lo)), side="left")
    stop = np.searchsorted(start, x + radius, side="right")
    count = stop - first
    slot = np.arange(max(int(count.max(initial=0)), 1))
    index = order[np.minimum(first[:, None] + slot, len(lo) - 1)]
    mask = (slot < count[:, None]) & (hi[index] >= (x - radius)[:, None])
    return np.where(mask, index, 0), mask
