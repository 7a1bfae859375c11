"""Straight sides that are parallel within the noise, made exactly parallel.

Two opposite sides of a rasterised rectangle come out of the fit parallel to about
1e-4 rad, not to round-off; but two facing sides are one interval of double normals only
when they are exactly antiparallel (`symgrasp.planner.flat_stretch.straight_side_pairs`),
and otherwise A has no branch across them: the refined type 1 grasps end in the corners
(the octagon's opposite corners, its four side-pair grasps missing). So before the corner
fit builds its control points (`symgrasp.planner.corner_fit.fit_with_corners`), straight
pieces whose directions agree within what their samples allow are given one direction:

- piece i may turn by up to 2 tolerance / length_i (its ends move by the tolerance), so
  pieces i and j may be parallel when their directions (modulo pi) differ by at most the
  sum; groups are the connected sets of such pairs, tried longest first. An anti-aliased
  octagon's silhouette (cv2.fillPoly, LINE_AA) has opposite sides up to 1.1 degrees
  apart, each within 0.06 px of its own line;
- a group's direction is the length-weighted mean (doubled angles, so that antiparallel
  sides agree); each piece's new line runs through the centroid of its samples;
- a corner between two straight pieces moves to their new lines' intersection, one next
  to a curved piece onto the straight piece's new line;
- a group's change is kept only if every straight piece's samples still lie within the
  tolerance of its new chord. Pieces already parallel to round-off (an exact polygon's)
  are left bit for bit as they are.
"""

from __future__ import annotations

import numpy as np

_ROUND_OFF = 1e-12  # directions this close are already parallel [rad]


def _intersection(p: np.ndarray, d: np.ndarray, q: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Where the lines p + s d and q + t e meet (d, e not parallel)."""
    det = d[0] * e[1] - d[1] * e[0]
    return p + ((q - p)[0] * e[1] - (q - p)[1] * e[0]) / det * d


def _groups(angle: np.ndarray, allowed: np.ndarray) -> list[list[int]]:
    """Connected sets of pieces whose angles (mod pi) differ by at most the sum of their
    allowances."""
    n = len(angle)
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            gap = abs((angle[i] - angle[j] + 0.5 * np.pi) % np.pi - 0.5 * np.pi)
            if gap <= allowed[i] + allowed[j]:
                parent[root(i)] = root(j)
    found: dict[int, list[int]] = {}
    for i in range(n):
        found.setdefault(root(i), []).append(i)
    return [g for g in found.values() if len(g) > 1]


def snap_parallel(
    xy: np.ndarray, corners: np.ndarray, straight: np.ndarray, tolerance: float
) -> np.ndarray:
    """The polyline (N, 2) with its corner samples moved so that straight pieces parallel
    within the tolerance are exactly parallel (module doc); ``xy`` itself when there is
    nothing to do or the result would leave a piece's samples beyond the tolerance.

    Args:
        xy: closed polyline with its corners as samples, (N, 2) [units].
        corners: indices of the corners (K,); piece k runs from corners[k] to
            corners[k + 1].
        straight: (K,) bool, piece k is straight (fitted exactly along its chord).
        tolerance: how far a straight piece's samples may lie from its chord [units].
    """
    n = len(xy)
    index = [np.arange(a, b + 1 if b > a else b + n + 1) % n for a, b in
             zip(corners, np.roll(corners, -1), strict=True)]  # fmt: skip
    pieces = np.flatnonzero(straight)
    if len(pieces) < 2 or not np.all(np.isfinite(xy)):
        return xy
    start, end = xy[corners[pieces]], xy[np.roll(corners, -1)[pieces]]
    length = np.linalg.norm(end - start, axis=1)
    angle = np.arctan2(*(end - start).T[::-1])
    # each straight piece's line: a point on it and its direction (its chord, to start)
    lines = {int(k): (start[g], (end[g] - start[g]) / length[g]) for g, k in enumerate(pieces)}
    out = xy
    groups = sorted(_groups(angle, 2.0 * tolerance / length), key=lambda g: -length[g].sum())
    for group in groups:
        common = 0.5 * np.angle(np.sum(length[group] * np.exp(2j * angle[group])))
        if np.all(np.abs(np.sin(angle[group] - common)) <= _ROUND_OFF):
            continue  # parallel to round-off already
        trial = dict(lines)
        for g in group:  # the common direction, in the piece's own sense, through the
            k = int(pieces[g])  # centroid of its samples between its corners
            d = np.array([np.cos(common), np.sin(common)])
            inner = xy[index[k][1:-1]] if len(index[k]) > 2 else xy[index[k]]
            trial[k] = (inner.mean(axis=0), d if d @ (end[g] - start[g]) > 0 else -d)
        moved = _corners_on(xy, corners, trial)
        if all(_deviation(moved[index[k]]) <= tolerance for k in pieces):
            lines, out = trial, moved
    return out


def _corners_on(xy: np.ndarray, corners: np.ndarray, lines: dict) -> np.ndarray:
    """The polyline with each corner where the lines of its straight pieces put it: the
    intersection of two, or the foot on one next to a curved piece."""
    out = xy.copy()
    count = len(corners)
    for k in range(count):  # corner k joins piece k - 1 (arriving) and piece k (leaving)
        before, after = lines.get((k - 1) % count), lines.get(k)
        v = xy[corners[k]]
        crossing = before is not None and after is not None
        if crossing and abs(before[1][0] * after[1][1] - before[1][1] * after[1][0]) > 1e-9:
            out[corners[k]] = _intersection(*before, *after)
        elif before is not None or after is not None:
            point, d = before if before is not None else after
            out[corners[k]] = point + ((v - point) @ d) * d
    return out


def _deviation(p: np.ndarray) -> float:
    """Largest distance of a piece's samples (K, 2) from its chord [units]."""
    chord = p[-1] - p[0]
    size = float(np.linalg.norm(chord))
    if not (np.all(np.isfinite(p)) and size > 0):
        return np.inf
    across = np.array([-chord[1], chord[0]]) / size
    return float(np.abs((p - p[0]) @ across).max())
