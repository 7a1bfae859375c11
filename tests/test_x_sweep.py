"""The sweep over x (`symgrasp.planner.x_sweep`) against every item measured against every
query, and the polygon distance it speeds up against the distance without it."""

import numpy as np

from symgrasp.planner.shapes import polyline_distance
from symgrasp.planner.x_sweep import x_candidates


def test_candidates_are_exactly_the_items_whose_x_range_overlaps_the_window():
    rng = np.random.default_rng(0)
    for n, m in ((0, 5), (1, 3), (40, 30), (300, 50)):
        lo = rng.uniform(0, 100, n)
        hi = lo + rng.exponential(2.0, n) * (rng.random(n) < 0.7)  # points and segments
        x, radius = rng.uniform(-10, 110, m), rng.uniform(0, 6)
        index, mask = x_candidates(lo, hi, x, radius)
        assert index.shape == mask.shape and index.shape[0] == m
        for q in range(m):
            found = sorted(index[q][mask[q]].tolist())
            truth = np.flatnonzero((lo <= x[q] + radius) & (hi >= x[q] - radius)).tolist()
            assert found == truth


def test_distance_within_reach_equals_the_distance_to_every_side():
    """A noisy ellipse of 781 samples and a long straight side (a segment longer than the
    reach, both ends far from the point beside its middle), points near and far."""
    rng = np.random.default_rng(1)
    t = np.linspace(0, 2 * np.pi, 781, endpoint=False)
    polygon = np.c_[200 + 150 * np.cos(t), 200 + 100 * np.sin(t)] + rng.normal(0, 1, (781, 2))
    polygon = np.vstack([polygon[:600], [[100.0, 100.0], [300.0, 101.0]], polygon[600:]])
    points = np.vstack(
        [polygon[rng.integers(0, len(polygon), 200)] + rng.normal(0, 2, (200, 2)),
         [[200.0, 102.0], [200.0, 200.0], [500.0, 500.0]]]
    )  # fmt: skip
    assert np.array_equal(
        polyline_distance(points, polygon, 6.0), polyline_distance(points, polygon)
    )
