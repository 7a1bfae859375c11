"""Brute-force reference for the anti-symmetry set, and random smooth test curves.

A reference (cost O(N^2)) for the tests, the benchmark and the evaluation's "brute"
comparison planner (`find_grasps(..., antisymmetry=antisymmetry_set_brute)`); the planner
itself uses the fast `symgrasp.planner.antisymmetry`.

a(s1, s2) = n(s1) . t(s2) = t(s1) x t(s2) is sampled on the grid s_k = k length / N, and
every sign change of a along an edge of the grid (a row edge s2 = s_j -> s_{j+1} or a
column edge s1 = s_i -> s_{i+1}) gives a point of A at the linearly interpolated zero
(`_grid_crossings`, the one grid of this module). Because a(s2, s1) = -a(s1, s2), the
column-edge crossings mirror the row-edge ones, so the result holds both orderings
(s1, s2) and (s2, s1), like the fast set. One diagonal band is left out: grid nodes within
`DIAGONAL_CELLS` steps of s1 = s2 (a vanishes identically on the diagonal), and every edge
with an end among them.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from symgrasp.planner.antisymmetry import AntiSymmetrySet, antisymmetry_set, cusps
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.periodic import periodic_gap

DIAGONAL_CELLS = 2  # grid nodes this many steps or fewer from s1 = s2 are left out
BRUTE_SAMPLES_PER_SPAN = 8  # default grid samples per span (each axis) of the A set
_ROWS_PER_BLOCK = 256


def _grid_crossings(contour: Contour, n_samples: int) -> tuple[np.ndarray, ...]:
    """Zero crossings of a(s1, s2) on the edges of the N x N grid, outside the band.

    An edge joins two grid nodes off the diagonal band (`DIAGONAL_CELLS`); it holds a
    crossing where the sign bits of a at its ends differ (a node where a is exactly +0
    counts as positive), at the linearly interpolated zero.

    Args:
        contour: the closed counter-clockwise contour.
        n_samples: N, grid samples per axis (>= 16); the grid step is length / N.

    Returns:
        (kind, row, col, frac, tangent): the crossing on the edge from node (row, col) to
        (row, col + 1) (kind 0, a row edge) or to (row + 1, col) (kind 1, a column edge),
        indices mod N, lies at the fraction ``frac`` of the edge, arrays of shape (P,),
        kind 0 first, each kind in row-major order of its node; and the unit tangents at
        the grid nodes, (N, 2), from which a[i, j] = t_i x t_j.

    Raises:
        PlannerError: for a non-integer N or N < 16.
    """
    if int(n_samples) != n_samples or n_samples < 16:
        raise PlannerError(f"n_samples must be an integer >= 16, got {n_samples}")
    n = int(n_samples)
    u, _ = contour.sample(n)
    tangent = contour.tangent(u)
    tx, ty = tangent[:, 0], tangent[:, 1]
    found: list[list[tuple[np.ndarray, ...]]] = [[], []]
    for first in range(0, n, _ROWS_PER_BLOCK):  # blocks of rows: N x N does not fit
        rows = np.arange(first, min(first + _ROWS_PER_BLOCK, n) + 1) % n  # and the next
        a = tx[rows, None] * ty[None, :] - ty[rows, None] * tx[None, :]  # a[i, j]
        negative = np.signbit(a)
        here = a[:-1]
        for kind, ahead, ahead_negative in (
            (0, np.roll(here, -1, axis=1), np.roll(negative[:-1], -1, axis=1)),
            (1, a[1:], negative[1:]),
        ):
            r, c = np.nonzero((negative[:-1] != ahead_negative) & (here != ahead))
            i = rows[r]
            off_band = periodic_gap(c, i, n) > DIAGONAL_CELLS
            off_band &= periodic_gap(c + 1 - kind, i + kind, n) > DIAGONAL_CELLS
            r, c = r[off_band], c[off_band]
            a0, a1 = here[r, c], ahead[r, c]
            found[kind].append((rows[r], c, a0 / (a0 - a1)))
    row, col, frac = (np.concatenate(x) for x in zip(*found[0], *found[1], strict=True))
    kind = np.repeat([0, 1], [sum(len(f[0]) for f in found[k]) for k in (0, 1)])
    return kind, row, col, frac, tangent


def antisymmetry_points_brute(contour: Contour, n_samples: int) -> np.ndarray:
    """Points of A from the zero crossings of a(s1, s2) on an N x N arc length grid.

    Args:
        contour: the closed counter-clockwise contour.
        n_samples: N, grid samples per axis (>= 16); the grid step is length / N.

    Returns:
        Points (s1, s2) of A, both orderings (row and column edges), array of shape
        (P, 2) [units].
    """
    kind, row, col, frac, _ = _grid_crossings(contour, n_samples)
    points = np.c_[row + frac * (kind == 1), col + frac * (kind == 0)]
    return np.mod(points * (contour.length / int(n_samples)), contour.length)


def _torus_polyline(branch: np.ndarray, closed: bool, period: float, per: int) -> np.ndarray:
    """``per`` points per segment along a polyline wrapped on the torus [0, period)^2."""
    ring = np.vstack([branch, branch[:1]]) if closed else branch
    step = np.diff(ring, axis=0)
    step -= period * np.round(step / period)
    t = np.linspace(0.0, 1.0, per, endpoint=False)[None, :, None]
    points = np.vstack([(ring[:-1, None, :] + t * step[:, None, :]).reshape(-1, 2), ring[-1:]])
    return np.mod(points, period)


def reference_distances(
    aset: AntiSymmetrySet, reference: np.ndarray, n_samples: int
) -> tuple[float, float]:
    """How far the fast set and the grid reference are from each other, in grid steps.

    Args:
        aset: the fast anti-symmetry set.
        reference: `antisymmetry_points_brute` output for the same contour, (P, 2).
        n_samples: the reference's N (grid step h = length / N).

    Returns:
        The largest distance [h] from a reference point to the fast branches (as
        polylines), and from a fast point to the nearest reference point, leaving out
        fast points within DIAGONAL_CELLS + 2 steps of s1 = s2 (cells the reference skips).
        Distances are Euclidean on the torus [0, length)^2; NaN when a side is empty.
    """
    length = aset.length
    h = length / n_samples
    shrink = 1.0 - 1e-15  # keeps s = length - tiny inside the periodic box

    def tree(points: np.ndarray) -> cKDTree:
        return cKDTree(np.mod(points, length) * shrink, boxsize=length)

    fast = aset.points_s()
    fast = fast[periodic_gap(fast[:, 0], fast[:, 1], length) > (DIAGONAL_CELLS + 2) * h]
    if len(reference) == 0 or len(fast) == 0:
        return float("nan"), float("nan")
    dense = np.vstack(
        [
            _torus_polyline(b, c, length, per=8)
            for b, c in zip(aset.branches_s, aset.closed, strict=True)
        ]
    )
    to_fast = tree(dense).query(np.mod(reference, length) * shrink)[0].max()
    to_reference = tree(reference).query(np.mod(fast, length) * shrink)[0].max()
    return float(to_fast / h), float(to_reference / h)


def random_fourier_contour(rng: np.random.Generator, convex: bool) -> Contour:
    """A random smooth closed curve: a Fourier-perturbed circle, stretched, fitted.

    r(theta) = 1 + sum_{k=2..6} (a_k cos k theta + b_k sin k theta) with a_k, b_k normal
    with standard deviation 0.04 / k^2 (convex) or 0.25 / k^2 (mostly not convex), the
    x axis stretched by a factor in [0.6, 1.4], sampled at 400 points and fitted with
    8 to 32 spans. Convex curves are redrawn until the fitted contour has no inflection;
    non-convex ones until r > 0.2 (so the curve is simple).

    Args:
        rng: the random generator (its state advances).
        convex: whether the curve must be strictly convex.
    """
    theta = np.linspace(0.0, 2 * np.pi, 400, endpoint=False)
    k = np.arange(2, 7)[:, None]
    while True:
        amplitude = rng.normal(0.0, 1.0, (2, 5, 1)) / k**2 * (0.04 if convex else 0.25)
        radius = 1.0 + np.sum(
            amplitude[0] * np.cos(k * theta) + amplitude[1] * np.sin(k * theta), axis=0
        )
        stretch = rng.uniform(0.6, 1.4)
        n_spans = int(rng.integers(8, 33))
        if radius.min() <= 0.2:
            continue
        points = np.c_[stretch * radius * np.cos(theta), radius * np.sin(theta)]
        contour = Contour.fit(points, n_spans=n_spans)
        if not convex or len(contour.inflections()) == 0:
            return contour


def cusp_census(n_curves: int = 100, seed: int = 0, n_samples: int = 1024) -> dict[int, int]:
    """Histogram of the cusp counts of A over random smooth convex curves (appendix B).

    Args:
        n_curves: number of curves from `random_fourier_contour(rng, convex=True)`.
        seed: seed of the generator.
        n_samples: samples N for `antisymmetry_set`.

    Returns:
        {cusp count: number of curves with that count}, sorted by count.
    """
    rng = np.random.default_rng(seed)
    counts: dict[int, int] = {}
    for _ in range(n_curves):
        contour = random_fourier_contour(rng, convex=True)
        s, _ = cusps(contour, antisymmetry_set(contour, n_samples))
        counts[len(s)] = counts.get(len(s), 0) + 1
    return dict(sorted(counts.items()))


def antisymmetry_set_brute(contour: Contour, n_samples: int | None = None) -> AntiSymmetrySet:
    """The anti-symmetry set from the N x N grid, chained into ordered branches.

    The zero crossings of a(s1, s2) on the edges of the grid cells (`_grid_crossings`) are
    joined as in marching squares: a cell with two crossing edges links them; a saddle
    cell (four) links them in the two pairs that keep the corners with the sign of the
    cell's mean together. Every crossing then has at most two links, so the links form
    open paths (ending at the diagonal band left out, `DIAGONAL_CELLS`) and closed loops:
    the branches. Both finger orderings appear (a is antisymmetric, so each branch has a
    mirror, or is its own). The grid has no pieces or boxes: those fields are empty
    arrays. Consecutive branch points are at most about one grid step apart.

    Args:
        contour: the closed counter-clockwise contour.
        n_samples: N, grid samples per axis (>= 16); the grid step is length / N. Default
            (None): max(64, `BRUTE_SAMPLES_PER_SPAN` x spans), the "brute" planner's grid.

    Returns:
        The set in the fast algorithm's form (`symgrasp.planner.antisymmetry.AntiSymmetrySet`).
    """
    if n_samples is None:
        n_samples = max(64, BRUTE_SAMPLES_PER_SPAN * contour.n_spans)
    kind, row, col, frac, t = _grid_crossings(contour, n_samples)
    n = int(n_samples)
    points = np.c_[row + frac * (kind == 1), col + frac * (kind == 0)] * (contour.length / n)
    ident = np.full((2, n, n), -1)
    ident[kind, row, col] = np.arange(len(kind))
    # cell (i, j): bottom (i, j) -> (i, j+1), top (i+1, j) -> (i+1, j+1), left, right
    cell_edges = np.stack(
        [ident[0], np.roll(ident[0], -1, axis=0), ident[1], np.roll(ident[1], -1, axis=1)]
    )
    present = cell_edges >= 0
    count = present.sum(axis=0)
    ci, cj = np.nonzero(count == 2)
    order = np.argsort(~present[:, ci, cj], axis=0, kind="stable")[:2]
    links = [np.take_along_axis(cell_edges[:, ci, cj], order, axis=0).T]
    si, sj = np.nonzero(count == 4)
    if len(si):

        def a(i: np.ndarray, j: np.ndarray) -> np.ndarray:
            i, j = i % n, j % n
            return t[i, 0] * t[j, 1] - t[i, 1] * t[j, 0]

        corners = a(si, sj) + a(si + 1, sj) + a(si, sj + 1)
        corners += a(si + 1, sj + 1)
        same = np.signbit(corners) == np.signbit(a(si, sj))  # (i, j) joins (i+1, j+1)
        bottom, top, left, right = cell_edges[:, si, sj]
        links.append(np.c_[bottom, np.where(same, right, left)])
        links.append(np.c_[top, np.where(same, left, right)])
    links = np.concatenate(links)
    branches_s, closed = _walk(points, links, contour.length)
    branches_u = tuple(contour.param(b.ravel()).reshape(b.shape) for b in branches_s)
    midpoints = tuple(
        0.5 * (contour.position(b[:, 0]) + contour.position(b[:, 1])) for b in branches_u
    )
    return AntiSymmetrySet(
        branches_s=branches_s,
        branches_u=branches_u,
        midpoints=midpoints,
        closed=closed,
        pieces_u=np.zeros((0, 2)),
        pieces_s=np.zeros((0, 2)),
        piece_signs=np.zeros(0),
        box_empty=np.zeros((0, 0), dtype=bool),
        box_has_arc=np.zeros((0, 0), dtype=bool),
        box_patch=np.zeros((0, 0), dtype=bool),
        box_patch_edge=np.zeros((0, 0), dtype=bool),
        length=contour.length,
    )


def _walk(
    points: np.ndarray, links: np.ndarray, length: float
) -> tuple[tuple[np.ndarray, ...], tuple[bool, ...]]:
    """Order points (P, 2) joined by links (K, 2) of degree <= 2 into paths and loops."""
    neighbours = [[] for _ in range(len(points))]
    for p, q in links.tolist():
        neighbours[p].append(q)
        neighbours[q].append(p)
    seen = np.zeros(len(points), dtype=bool)
    branches, closed = [], []
    ends = [p for p, nb in enumerate(neighbours) if len(nb) < 2]
    for start in ends + list(range(len(points))):  # open paths first, then the loops
        if seen[start]:
            continue
        path, previous, here = [start], -1, start
        seen[start] = True
        while True:
            following = [q for q in neighbours[here] if q != previous and not seen[q]]
            if not following:
                break
            previous, here = here, following[0]
            seen[here] = True
            path.append(here)
        is_loop = len(path) > 2 and start in neighbours[here]
        if len(path) >= 2:
            branches.append(np.mod(points[path], length))
            closed.append(bool(is_loop))
    return tuple(branches), tuple(closed)
