"""Total-least-squares lines: the straight line nearest a set of points, measured across.

The line of points p_1 .. p_K passes through their centroid along the major axis of their
scatter matrix; with q_k = p_k - centroid, its angle is theta = atan2(2 Sxy, Sxx - Syy) / 2
(S the sums of the products of q's coordinates) and each point's residual is its distance
across the line. One definition for the corner model's arms, the corner fit's arm tangents
and the raw-boundary audit's slopes.
"""

from __future__ import annotations

import numpy as np


def tls_lines(
    p: np.ndarray, mask: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Total-least-squares lines of point sets (module doc), all at once.

    Args:
        p: W sets of K points each, (W, K, 2) [units], K >= 2.
        mask: which points of each set count, (W, K) bool, at least two per set; None:
            all of them.

    Returns:
        centroids (W, 2) [units]; unit directions (W, 2), pointing from the first point
        (that counts) towards the last; each point's distance across its set's line,
        (W, K) [units], 0 for a point that does not count.
    """
    if mask is None:
        centre = p.mean(axis=1)
        q = p - centre[:, None]
        sxx, syy = np.sum(q[..., 0] ** 2, axis=1), np.sum(q[..., 1] ** 2, axis=1)
        sxy = np.sum(q[..., 0] * q[..., 1], axis=1)
        first, last = p[:, 0], p[:, -1]
    else:
        w = mask.astype(float)
        centre = np.einsum("wk,wkd->wd", w, p) / w.sum(axis=1)[:, None]
        q = (p - centre[:, None]) * w[..., None]
        sxx, syy = np.sum(q[..., 0] ** 2, axis=1), np.sum(q[..., 1] ** 2, axis=1)
        sxy = np.sum(q[..., 0] * q[..., 1], axis=1)
        rows = np.arange(len(p))
        first = p[rows, np.argmax(mask, axis=1)]
        last = p[rows, p.shape[1] - 1 - np.argmax(mask[:, ::-1], axis=1)]
    theta = 0.5 * np.arctan2(2 * sxy, sxx - syy)
    d = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    d[np.sum(d * (last - first), axis=1) < 0] *= -1
    return centre, d, np.abs(q[..., 0] * d[:, None, 1] - q[..., 1] * d[:, None, 0])
