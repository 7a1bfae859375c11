"""A contour fit that keeps sharp corners sharp and straight sides straight.

`planner.bspline.Contour.fit(..., corner_angle=...)` uses it: where the sampled outline
turns by more than the angle at one sample, the fit keeps the corner sharp and the sides
straight. Each corner V gets five fixed control points V - 2e d_in, V - e d_in, V, V + e
d_out, V + 2e d_out (d_in, d_out the unit tangents of the pieces meeting there, e =
`CORNER_ROUNDING` x the outline's extent): the two spans holding both tangents turn through
the corner's normal cone within 2e of V, and every other span sees control points of one
piece only. Each piece between corners is then fitted alone with its end points fixed; a
straight piece (samples within `STRAIGHT_TOLERANCE` of its chord) gets no free control
points, its three spans are exactly straight (collinear control points), so its curvature is
exactly zero.
"""

from __future__ import annotations

import numpy as np

from planner.spline_basis import BSPLINE_BASIS, second_difference

CORNER_ANGLE = np.radians(30.0)  # turn at one sample above which `fit` may keep a corner
CORNER_ROUNDING = 1e-3  # corner spans lie within 2 x this x extent of the corner
STRAIGHT_TOLERANCE = 1e-9  # a piece within this x extent of its chord is straight


def corner_samples(xy: np.ndarray, corner_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """The closed polyline (N', 2) with its corners as samples, and their indices.

    A corner is a sample where the polyline turns by more than ``corner_angle``; a run of
    such samples (a corner that falls between samples) becomes one sample where the lines
    of the segments before and after the run meet (kept as is when they barely meet).
    """
    n = len(xy)
    d_in = xy - np.roll(xy, 1, axis=0)
    d_out = np.roll(xy, -1, axis=0) - xy
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    sharp = np.abs(np.arctan2(cross, np.sum(d_in * d_out, axis=1))) > corner_angle
    if sharp.all() or not sharp.any():
        return xy, np.flatnonzero(sharp)
    start = int(np.flatnonzero(~sharp)[0])  # roll so that no run wraps round the end
    xy, sharp = np.roll(xy, -start, axis=0), np.roll(sharp, -start)
    points, corners, i = [], [], 0
    while i < n:
        if not sharp[i]:
            points.append(xy[i])
            i += 1
            continue
        j = i
        while j + 1 < n and sharp[j + 1]:
            j += 1
        corner = xy[i]
        if j > i:  # meet the line into the run with the line out of it
            a, da = xy[i], xy[i] - xy[i - 1]
            b, db = xy[j], xy[(j + 1) % n] - xy[j]
            det = da[0] * db[1] - da[1] * db[0]
            if abs(det) > 1e-6 * np.linalg.norm(da) * np.linalg.norm(db):
                k = ((b - a)[0] * db[1] - (b - a)[1] * db[0]) / det
                corner = a + k * da
        corners.append(len(points))
        points.append(corner)
        i = j + 1
    return np.array(points), np.array(corners, dtype=int)


def end_tangent(points: np.ndarray) -> np.ndarray:
    """Unit tangent at points[0] of a piece (K, 2), from a quadratic through its first few
    samples (the chord when it has only two)."""
    head = points[: min(len(points), 6)]
    if len(head) < 3:
        chord = head[-1] - head[0]
        return chord / np.linalg.norm(chord)
    t = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(head, axis=0), axis=1))]
    slope = np.polyfit(t, head, 2)[1]  # derivative at t = 0
    return slope / np.linalg.norm(slope)


def fit_with_corners(
    xy: np.ndarray, corners: np.ndarray, n_spans: int, smoothing: float
) -> np.ndarray:
    """Control points (L, 2) of a contour with sharp corners at the samples ``corners``.

    Pieces run from corner to corner; per corner five fixed control points, per curved
    piece m >= 2 free ones (the total near ``n_spans``, shared by piece length), per
    straight piece none (module doc). Each curved piece is a least-squares fit of its
    samples, chord-length parameterised over its m + 3 spans, ends fixed.
    """
    n_points = xy.shape[0]
    extent = float(np.ptp(xy, axis=0).max())
    eps = CORNER_ROUNDING * extent
    pieces = []
    for a, b in zip(corners, np.roll(corners, -1), strict=True):
        index = np.arange(a, b + 1 if b > a else b + n_points + 1) % n_points
        pieces.append(xy[index])
    lengths = np.array([np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in pieces])
    straight = []
    for p in pieces:
        chord = p[-1] - p[0]
        across = np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
        straight.append(bool(np.abs((p - p[0]) @ across).max() <= STRAIGHT_TOLERANCE * extent))
    straight = np.array(straight)
    budget = max(n_spans - 5 * len(pieces), 0)
    curved_length = lengths[~straight].sum()
    free = np.where(
        straight, 0, np.maximum(2, np.round(budget * lengths / max(curved_length, 1e-300)))
    ).astype(int)
    d_out = [end_tangent(p) for p in pieces]  # leaving each piece's first corner
    d_in = [-end_tangent(p[::-1]) for p in pieces]  # arriving at each piece's last corner
    out = []
    for j, p in enumerate(pieces):
        v, w = p[0], p[-1]  # the corner ahead (w) is the next piece's v
        head = [v, v + eps * d_out[j], v + 2 * eps * d_out[j]]
        tail = [w - 2 * eps * d_in[j], w - eps * d_in[j], w]
        m = int(free[j])
        if m == 0:  # straight: v, v + e d, v + 2e d, w - 2e d, w - e d (w starts the next)
            out += [v, *head[1:], *tail[:2]]
            continue
        fixed = np.array(head + tail)  # the piece's control points: head, m free, tail
        inner = p[1:-1]
        t = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))][1:-1]
        spans = m + 3
        u = spans * t / lengths[j]  # local parameter over the piece's spans
        span = np.minimum(u.astype(int), spans - 1)
        weights = np.stack([(u - span) ** k for k in range(4)], -1) @ BSPLINE_BASIS
        design = np.zeros((len(inner), m + 6))
        for k in range(4):
            design[np.arange(len(inner)), span + k] = weights[:, k]
        columns = np.r_[0:3, m + 3 : m + 6]
        free_cols = np.arange(3, m + 3)
        penalty = second_difference(m + 6)
        weight2 = smoothing * max(len(inner), 1) / spans
        lhs = design[:, free_cols].T @ design[:, free_cols]
        lhs += weight2 * penalty[:, free_cols].T @ penalty[:, free_cols]
        rhs = design[:, free_cols].T @ (inner - design[:, columns] @ fixed)
        rhs -= weight2 * penalty[:, free_cols].T @ (penalty[:, columns] @ fixed)
        q = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        out += [v, *head[1:], *q, *tail[:2]]
    return np.array(out)
