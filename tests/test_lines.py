"""Total-least-squares lines (`symgrasp.planner.lines`) against the singular value
decomposition and against points placed at known distances from a known line."""

import numpy as np
import pytest

from symgrasp.planner.lines import tls_lines


def test_lines_through_points_at_known_distances():
    """Points at +-e across a line at angle a, in pairs symmetric about it (so the line
    is exactly theirs): the direction is the line's, first to last, and every residual
    is e; a reversed set reverses the direction."""
    e = 0.3
    for angle in (0.0, 0.4, 1.5, 2.8, -2.0):
        t = np.array([-5.0, -5.0, -1.0, -1.0, 1.0, 1.0, 5.0, 5.0])
        side = np.array([1, -1, -1, 1, 1, -1, -1, 1]) * e
        d = np.array([np.cos(angle), np.sin(angle)])
        n = np.array([-d[1], d[0]])
        p = 3.0 + t[:, None] * d + side[:, None] * n
        centre, direction, residual = tls_lines(np.stack([p, p[::-1]]))
        assert centre[0] == pytest.approx([3.0, 3.0])
        assert direction[0] == pytest.approx(d, abs=1e-12)
        assert direction[1] == pytest.approx(-d, abs=1e-12)
        assert residual == pytest.approx(np.full((2, 8), e), abs=1e-12)


def test_lines_of_scattered_points_agree_with_the_svd():
    """Random clouds: the direction is the first right singular vector of the centred
    points (up to sign), the residuals their projections on the second."""
    rng = np.random.default_rng(1)
    p = rng.normal(size=(50, 12, 2)) * [3.0, 0.7] @ np.array([[0.6, 0.8], [-0.8, 0.6]])
    _, direction, residual = tls_lines(p)
    for k in range(len(p)):
        q = p[k] - p[k].mean(axis=0)
        vt = np.linalg.svd(q, full_matrices=False)[2]
        assert abs(direction[k] @ vt[0]) == pytest.approx(1.0, abs=1e-9)
        assert residual[k] == pytest.approx(np.abs(q @ vt[1]), abs=1e-9)
        assert direction[k] @ (p[k, -1] - p[k, 0]) >= 0


def test_a_masked_set_is_the_line_of_the_points_it_keeps():
    """With a mask, each set's line is the unmasked line of the points the mask keeps
    (centroid, direction first kept to last kept, residuals), 0 across for the others."""
    rng = np.random.default_rng(2)
    p = rng.normal(size=(30, 15, 2)) * [4.0, 0.5]
    mask = rng.random((30, 15)) < 0.5
    mask[:, [3, 9]] = True
    centre, direction, residual = tls_lines(p, mask)
    for k in range(len(p)):
        c, d, r = tls_lines(p[k][mask[k]][None])
        assert centre[k] == pytest.approx(c[0], abs=1e-12)
        assert direction[k] == pytest.approx(d[0], abs=1e-12)
        assert residual[k][mask[k]] == pytest.approx(r[0], abs=1e-12)
        assert np.all(residual[k][~mask[k]] == 0.0)
