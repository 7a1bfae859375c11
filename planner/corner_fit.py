"""A contour fit that keeps sharp corners sharp and straight sides straight.

`symgrasp.planner.bspline.Contour.fit` uses it by default (``corner_angle=CORNER_ANGLE``):
where the outline has corners (`corner_samples`), the fit keeps them sharp and the sides
between them straight where they are; an outline without corners gets the smooth ring fit,
unchanged. Which turns are corners depends on the outline's noise
(`symgrasp.planner.boundary_noise`): on an exact or clean outline a sample that turns by
more than the angle at one sample, or two straight arms blurred together over a few
samples (an anti-aliased polygon's silhouette); on a noisy one (a mask's boundary) a
sharp-corner model that explains the samples around it far better than a smooth curve
(`symgrasp.planner.corner_model`): the one-sample test read a mask's staircase and jitter
as corners, and the two-sample pieces between them as straight sides (top grasps claiming
mu 0 where the boundary needs 0.1 to 0.75).

Each corner V gets the control points V - 2e d_in, V - e d_in, V, V + e d_out,
V + 2e d_out (d_in, d_out the unit tangents of the pieces meeting there, e =
`CORNER_ROUNDING` x the outline's extent): the two spans holding both tangents turn through
the corner's normal cone within 2e of V. A straight piece (every sample within the noise
model's ``tolerance`` of its chord: round-off on an exact outline, about 1 px on a
silhouette) keeps all five fixed, along its chord, and gets no free control points: its
three spans are exactly straight (collinear control points), curvature exactly zero.
Straight pieces parallel within that tolerance are made exactly parallel first
(`symgrasp.planner.parallel_sides`). On a noisy outline a curved piece leaves its corners
along its arm's line (`_arm_tangent`), not a 6-sample quadratic's tangent.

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

from symgrasp.planner.boundary_noise import noise_model
from symgrasp.planner.corner_model import (
    ARM_SAMPLES,
    MAX_HALF_GAP,
    Corner,
    corners_in_noise,
    straight_corners,
)
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.lines import tls_lines
from symgrasp.planner.parallel_sides import snap_parallel
from symgrasp.planner.spline_basis import BSPLINE_BASIS, second_difference

CORNER_ANGLE = np.radians(30.0)  # turn at one sample above which `fit` may keep a corner
CORNER_ROUNDING = 1e-3  # corner spans lie within 2 x this x extent of the corner


def _turn(xy: np.ndarray, k: int) -> np.ndarray:
    """Turn [rad] at every sample of a closed polyline (N, 2) between its chords to the
    k-th sample before and after."""
    d_in = xy - np.roll(xy, k, axis=0)
    d_out = np.roll(xy, -k, axis=0) - xy
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    return np.abs(np.arctan2(cross, np.sum(d_in * d_out, axis=1)))


def _sample_runs(xy: np.ndarray, corner_angle: float) -> list[tuple[int, int, np.ndarray]]:
    """The one-sample corners: (first, last, corner point) of every run of sharp samples
    (indices into xy, last < first when the run wraps round the end).

    A sharp sample turns by more than ``corner_angle`` between its neighbouring segments
    and also between its chords to the second and to the third samples before and after:
    noise of standard deviation sigma on samples h apart turns a straight side's segments
    by about 2.4 sigma / h rad, its k-sample chords by 1 / k of that, while a real corner
    turns all three (on a parallelogram with sigma = h / 10 the one-sample test alone found
    18 to 26 corners instead of 4). A run (a corner that falls between samples) becomes
    the point where the lines of the segments before and after it meet, when they meet
    within the run's reach (its extent and one segment either side); otherwise its
    sharpest sample.
    """
    n = len(xy)
    turn = _turn(xy, 1)
    sharp = (turn > corner_angle) & (_turn(xy, 2) > corner_angle) & (_turn(xy, 3) > corner_angle)
    if sharp.all():  # every sample a corner (a polygon given by its vertices)
        return [(k, k, xy[k]) for k in range(n)]
    if not sharp.any():
        return []
    runs, i = [], int(np.flatnonzero(~sharp)[0])
    for step in range(n):
        k = (i + step) % n
        if sharp[k] and not sharp[k - 1]:
            j = k
            while sharp[(j + 1) % n]:
                j = (j + 1) % n
            runs.append((k, j))
    found = []
    for i, j in runs:
        span = np.arange(i, j + 1 if j >= i else j + n + 1) % n
        corner = xy[span[int(np.argmax(turn[span]))]]
        if len(span) > 1:  # meet the line into the run with the line out of it
            a, da = xy[i], xy[i] - xy[i - 1]
            b, db = xy[j], xy[(j + 1) % n] - xy[j]
            det = da[0] * db[1] - da[1] * db[0]
            if abs(det) > 1e-6 * np.linalg.norm(da) * np.linalg.norm(db):
                k = ((b - a)[0] * db[1] - (b - a)[1] * db[0]) / det
                meet = a + k * da
                reach = np.linalg.norm(b - a) + np.linalg.norm(da) + np.linalg.norm(db)
                if np.linalg.norm(meet - xy[span].mean(axis=0)) <= reach:
                    corner = meet
        found.append((i, j, corner))
    return found


def _model_corners(corners: list[Corner], n: int) -> list[tuple[int, int, np.ndarray]]:
    """(first, last, vertex) of the samples each noise-scale corner replaces: its
    rounding, c - q + 1 .. c + q - 1 (c itself for q <= 1)."""
    half = [max(c.half_gap - 1, 0) for c in corners]
    return [
        ((c.centre - h) % n, (c.centre + h) % n, c.vertex)
        for c, h in zip(corners, half, strict=True)
    ]


def _near(runs, corner, n: int) -> list:
    """The ``runs`` whose samples overlap the ``corner``'s, widened by `MAX_HALF_GAP` + 1."""
    apart = _apart(runs, [corner], n, MAX_HALF_GAP + 1)
    return [r for r in runs if not any(r is a for a in apart)]


def _apart(extra, kept, n: int, margin: int) -> list:
    """The ``extra`` corners whose samples lie more than ``margin`` samples from every one
    of ``kept``."""
    taken = np.zeros(n, dtype=bool)
    for i, j, _ in kept:
        length = (j - i) % n
        taken[(i + np.arange(-margin, length + margin + 1)) % n] = True
    return [r for r in extra if not taken[(r[0] + np.arange((r[1] - r[0]) % n + 1)) % n].any()]


def corner_samples(xy: np.ndarray, corner_angle: float) -> tuple[np.ndarray, np.ndarray]:
    """The closed polyline (N', 2) with its corners as samples, and their indices.

    Which corners depends on the outline's noise (`symgrasp.planner.boundary_noise`):

    - exact or clean (sample-to-sample noise under a fiftieth of the spacing): the
      one-sample test (`_sample_runs`), and where it finds none, two straight arms blurred
      together across a few samples (`symgrasp.planner.corner_model.straight_corners`: an
      anti-aliased polygon's silhouette);
    - noisy (a mask's boundary): the corners of the sharp-corner model tested against the
      samples (`symgrasp.planner.corner_model.corners_in_noise`); the one-sample test would
      read the jitter as corners.

    Each corner replaces the samples of its run or rounding by one point, where the lines
    before and after it meet. The polyline starts at the first sample that is in no corner.
    """
    n = len(xy)
    noise = noise_model(xy)
    fits_model = n > 2 * (ARM_SAMPLES + MAX_HALF_GAP) + 2
    if noise.noisy and fits_model:
        found = _model_corners(corners_in_noise(xy, noise, corner_angle), n)
    else:
        found = _sample_runs(xy, corner_angle)
        if fits_model:  # two straight arms: their vertex, in place of a run at it
            straight = _model_corners(straight_corners(xy, noise, corner_angle), n)
            # unless the run's own point is that vertex (an exact polygon's: kept, bit
            # for bit as before, where the lines' intersection differs by round-off)
            same = [
                c for c in straight
                if _near([r for r in found if np.linalg.norm(r[2] - c[2]) <= noise.tolerance], c, n)
            ]  # fmt: skip
            straight = [c for c in straight if not any(c is k for k in same)]
            found = straight + _apart(found, straight, n, MAX_HALF_GAP + 1)
    if not found:
        return xy, np.zeros(0, dtype=int)
    if len(found) == n:
        return xy, np.arange(n)
    inside = np.zeros(n, dtype=bool)
    first = {}
    for i, j, point in found:
        inside[(i + np.arange((j - i) % n + 1)) % n] = True
        first[i] = point
    start = int(np.flatnonzero(~inside)[0])
    points, corners = [], []
    for k in (start + np.arange(n)) % n:
        if k in first:
            corners.append(len(points))
            points.append(first[k])
        elif not inside[k]:
            points.append(xy[k])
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
    if np.count_nonzero(np.diff(t) > 1e-9 * t[-1]) < 2:  # repeated samples: the chord
        chord = head[-1] - head[0]
        return chord / np.linalg.norm(chord)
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
    noise = noise_model(xy)
    eps = CORNER_ROUNDING * noise.extent
    index = [np.arange(a, b + 1 if b > a else b + n_points + 1) % n_points for a, b in
             zip(corners, np.roll(corners, -1), strict=True)]  # fmt: skip
    straight = np.array([_is_straight(xy[i], noise.tolerance) for i in index])
    # straight sides parallel within the noise made exactly parallel (`parallel_sides`)
    snapped = snap_parallel(xy, corners, straight, noise.tolerance)
    pieces = [snapped[i] for i in index]
    lengths = np.array([np.linalg.norm(np.diff(p, axis=0), axis=1).sum() for p in pieces])
    if not (np.all(np.isfinite(lengths)) and lengths.sum() > 0):
        raise PlannerError("cannot fit the outline: a degenerate piece between corners")
    # a curved piece gets the span density of the smooth fit (n_spans over the whole
    # length): the corners' spans are spatially tiny and take nothing from it
    free = np.where(straight, 0, np.maximum(2, np.round(n_spans * lengths / lengths.sum())))
    free = free.astype(int)
    tangent = _arm_tangent if noise.noisy else end_tangent
    d_out, d_in = [], []  # leaving each piece's first corner, arriving at its last
    for p, flat in zip(pieces, straight, strict=True):
        out_j, in_j = tangent(p), -tangent(p[::-1])
        if flat:  # exactly along the chord, so that the spans are exactly straight (an
            # exact polygon's own tangents are the chord's to round-off: kept, as before)
            chord = (p[-1] - p[0]) / float(np.linalg.norm(p[-1] - p[0]))
            if min(out_j @ chord, in_j @ chord) < 1.0 - 1e-12:
                out_j = in_j = chord
        d_out.append(out_j)
        d_in.append(in_j)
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


def _is_straight(p: np.ndarray, tolerance: float) -> bool:
    """Whether every sample of a piece (K, 2) lies within ``tolerance`` of its chord."""
    chord = p[-1] - p[0]
    size = float(np.linalg.norm(chord))
    across = np.array([-chord[1], chord[0]]) / max(size, 1e-300)
    return bool(size > 0 and np.abs((p - p[0]) @ across).max() <= tolerance)


def _arm_tangent(points: np.ndarray) -> np.ndarray:
    """Unit tangent at points[0] (a corner) of a noisy piece (K, 2): the total-least-squares
    line of the arm after it, its next `ARM_SAMPLES` + 1 samples, pointing away from the
    corner (the 6-sample quadratic of `end_tangent` turns with the noise); `end_tangent`
    for a piece of fewer than 4 samples."""
    arm = points[1 : ARM_SAMPLES + 2]
    if len(arm) < 3:
        return end_tangent(points)
    direction = tls_lines(arm[None])[1][0]
    if direction @ (arm[-1] - points[0]) < 0:
        direction = -direction
    return direction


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
