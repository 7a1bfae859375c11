"""A contour fit that keeps sharp corners sharp and straight sides straight.

`symgrasp.planner.bspline.Contour.fit` uses it by default (``corner_angle=CORNER_ANGLE``): where the
sampled outline turns by more than the angle at one sample, the fit keeps the corner sharp
and the sides straight; an outline without such a sample gets the smooth ring fit,
unchanged. Each corner V gets the control points V - 2e d_in, V - e d_in, V, V + e d_out,
V + 2e d_out (d_in, d_out the unit tangents of the pieces meeting there, e =
`CORNER_ROUNDING` x the outline's extent): the two spans holding both tangents turn through
the corner's normal cone within 2e of V. A straight piece (samples within
`STRAIGHT_TOLERANCE` of its chord) keeps all five fixed and gets no free control points:
its three spans are exactly straight (collinear control points), curvature exactly zero.

A curved piece keeps only V and V + e d_out (and w - e d_in, w at its far corner) fixed;
the next ones (V + 2e d_out, w - 2e d_in) are free like its inner control points. Fixing
them too (the first version) forced r'' = 0, zero curvature, at both ends of every curved
piece; the fit answered the curvature it could not have there with ripple (the cookie
cutter: 36 inflections, 22 type 2a and 32 type 2s grasps). Freed, the turn still happens
within about 2e of V (a span starting at V with speed e leaves along its free control
point within e^1.5 / h^0.5 of V, h the span size), and the cookie cutter's fit has 12
inflections, 4 type 2a and 1 type 2s grasp (tests/test_corners.py).
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.spline_basis import BSPLINE_BASIS, second_difference

CORNER_ANGLE = np.radians(30.0)  # turn at one sample above which `fit` may keep a corner
CORNER_ROUNDING = 1e-3  # corner spans lie within 2 x this x extent of the corner
STRAIGHT_TOLERANCE = 1e-9  # a piece within this x extent of its chord is straight


def _turn(xy: np.ndarray, k: int) -> np.ndarray:
    """Turn [rad] at every sample of a closed polyline (N, 2) between its chords to the
    k-th sample before and after."""
    d_in = xy - np.roll(xy, k, axis=0)
    d_out = np.roll(xy, -k, axis=0) - xy
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    return np.abs(np.arctan2(cross, np.sum(d_in * d_out, axis=1)))


def corner_samples(xy: np.ndarray, corner_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """The closed polyline (N', 2) with its corners as samples, and their indices.

    A corner is a sample where the polyline turns by more than ``corner_angle`` between
    its neighbouring segments and also between its chords to the second and to the third
    samples before and after: noise of standard deviation sigma on samples h apart turns a
    straight side's segments by about 2.4 sigma / h rad, its k-sample chords by 1 / k of
    that, while a real corner turns all three (on a parallelogram with sigma = h / 10 the
    one-sample test alone found 18 to 26 corners instead of 4). A run of such samples (a corner that
    falls between samples) becomes one sample where the lines of the segments before and
    after the run meet, when they meet within the run's reach (its extent and one segment
    either side); otherwise the run's sharpest sample.
    """
    n = len(xy)
    turn = _turn(xy, 1)
    sharp = (turn > corner_angle) & (_turn(xy, 2) > corner_angle) & (_turn(xy, 3) > corner_angle)
    if sharp.all() or not sharp.any():
        return xy, np.flatnonzero(sharp)
    start = int(np.flatnonzero(~sharp)[0])  # roll so that no run wraps round the end
    xy, sharp, turn = np.roll(xy, -start, axis=0), np.roll(sharp, -start), np.roll(turn, -start)
    points, corners, i = [], [], 0
    while i < n:
        if not sharp[i]:
            points.append(xy[i])
            i += 1
            continue
        j = i
        while j + 1 < n and sharp[j + 1]:
            j += 1
        corner = xy[i + int(np.argmax(turn[i : j + 1]))]
        if j > i:  # meet the line into the run with the line out of it
            a, da = xy[i], xy[i] - xy[i - 1]
            b, db = xy[j], xy[(j + 1) % n] - xy[j]
            det = da[0] * db[1] - da[1] * db[0]
            if abs(det) > 1e-6 * np.linalg.norm(da) * np.linalg.norm(db):
                k = ((b - a)[0] * db[1] - (b - a)[1] * db[0]) / det
                meet = a + k * da
                run = xy[i : j + 1]
                reach = np.linalg.norm(b - a) + np.linalg.norm(da) + np.linalg.norm(db)
                if np.linalg.norm(meet - run.mean(axis=0)) <= reach:
                    corner = meet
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
    if not (np.all(np.isfinite(head)) and t[-1] > 0):
        raise PlannerError("cannot fit the outline: a degenerate piece between corners")
    slope = np.polyfit(t, head, 2)[1]  # derivative at t = 0
    return slope / np.linalg.norm(slope)


def fit_with_corners(
    xy: np.ndarray, corners: np.ndarray, n_spans: int, smoothing: float
) -> np.ndarray:
    """Control points (L, 2) of a contour with sharp corners at the samples ``corners``.

    Pieces run from corner to corner; per corner five control points, per curved piece
    m >= 2 more, ``n_spans`` x its share of the length (the smooth fit's span density),
    per straight piece none (module doc); so L = 5 corners + the curved pieces' m. Each
    curved piece is a least-squares fit of its samples, chord-length parameterised over its
    m + 3 spans, its two control points at each corner fixed (`_fit_piece`).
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
        size = np.linalg.norm(chord)
        across = np.array([-chord[1], chord[0]]) / max(size, 1e-300)
        flat = np.abs((p - p[0]) @ across).max() <= STRAIGHT_TOLERANCE * extent
        straight.append(bool(size > 0 and flat))
    straight = np.array(straight)
    # a curved piece gets the span density of the smooth fit (n_spans over the whole
    # length): the corners' spans are spatially tiny and take nothing from it
    free = np.where(straight, 0, np.maximum(2, np.round(n_spans * lengths / lengths.sum())))
    free = free.astype(int)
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
        # curved: the corner points next to the piece (v + 2e d, w - 2e d) are free too
        q = _fit_piece(p, np.array(head[:2]), np.array(tail[1:]), m + 2, smoothing)
        out += [v, head[1], *q, tail[1]]
    return np.array(out)


def _fit_piece(
    p: np.ndarray, head: np.ndarray, tail: np.ndarray, n_free: int, smoothing: float
) -> np.ndarray:
    """The free control points (n_free, 2) of a curved piece between two corners.

    The piece's control points are ``head`` (2, 2: v, v + e d_out), the free ones and
    ``tail`` (2, 2: w - e d_in, w), over n_free + 1 uniform spans: a least-squares fit of
    its samples ``p`` (K, 2, from corner v to corner w), chord-length parameterised, with
    the smoothing on the second differences from v + e d_out to w - e d_in (not on the
    corner's own tight spacing).
    """
    inner = p[1:-1]
    spans = n_free + 1
    chord = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    u = spans * chord[1:-1] / chord[-1]
    span = np.minimum(u.astype(int), spans - 1)
    weights = np.stack([(u - span) ** k for k in range(4)], -1) @ BSPLINE_BASIS
    design = np.zeros((len(inner), n_free + 4))
    for k in range(4):
        design[np.arange(len(inner)), span + k] = weights[:, k]
    fixed = np.vstack([head, tail])
    columns = np.r_[0:2, n_free + 2 : n_free + 4]
    free_cols = np.arange(2, n_free + 2)
    penalty = second_difference(n_free + 4)[1:-1]  # rows v + e d .. w - e d
    weight2 = smoothing * max(len(inner), 1) / spans
    lhs = design[:, free_cols].T @ design[:, free_cols]
    lhs += weight2 * penalty[:, free_cols].T @ penalty[:, free_cols]
    rhs = design[:, free_cols].T @ (inner - design[:, columns] @ fixed)
    rhs -= weight2 * penalty[:, free_cols].T @ (penalty[:, columns] @ fixed)
    if not (np.all(np.isfinite(lhs)) and np.all(np.isfinite(rhs))):
        raise PlannerError("cannot fit the outline: a piece between corners has no length")
    return np.linalg.lstsq(lhs, rhs, rcond=None)[0]
