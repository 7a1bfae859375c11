"""The symmetry set S in C-space (paper equation 1): grid, contouring, Newton refinement.

S is the set of finger pairs whose friction angles are equal and opposite, a1 = -a2
(figure 2a): the two points lie on a circle tangent to the curve at both (consistently
oriented), i.e. sin a1 = -sin a2 with cos a1 = cos a2. In terms of the chord direction
phi and the tangent directions theta_i, a1 + a2 = 2 phi - theta1 - theta2 (see
`symgrasp.planner.grasp_map`), so S is the zero set of

    sigma(s1, s2) = arg( R^2 conj(t(s1)) conj(t(s2)) ),   R = r(s1) - r(s2) as a complex number.

The other zero set of tan a1 + tan a2, sigma = pi (sin a1 = sin a2, cos a1 = -cos a2), is
never a valid grasp and is left out. sigma is smooth away from the diagonal s1 = s2, where
it tends to 0 (every short chord is nearly symmetric), so a band of cells along the
diagonal is excluded; branches of S end there at the curve's vertices. Where sigma stays
below `SIGMA_FLOOR` over a whole neighbourhood of grid points (pairs on one circular arc or
one straight segment: every such chord is "symmetric") the set is degenerate, a region
rather than curves, and is not contoured: a circle has no S branches at all.

The set is computed on an n x n torus grid uniform in arc length, contoured at sigma = 0
(contourpy marching squares, cells with cos sigma < 0 masked), the pieces joined across the
periodic seams, and every vertex projected onto sigma = 0 by Newton steps along grad sigma
(to ~1e-12). Both finger orders are kept, so the set is mirror-symmetric about s1 = s2.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import contourpy
import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasp_map import CurveFrames, GraspGeometry, curve_frames
from symgrasp.planner.periodic import periodic_gap

_NEWTON_ITERATIONS = 4
SIGMA_FLOOR = 1e-4  # grid points with |sin(a1 + a2)| below this all round are not contoured
_DIAGONAL_BAND = 2.0  # excluded half-width around s1 = s2 [grid cells]
_MAX_RESIDUAL = 1e-8  # |sigma| above which a refined vertex is dropped [rad]


@dataclass(frozen=True)
class SymmetrySet:
    """The symmetry set of a contour as ordered C-space branches and their images.

    Attributes:
        length: arc length of the contour [units].
        closed: per branch, True when it is a closed loop (its last vertex joins its first).
        branches: polylines of (s1, s2) arc lengths in [0, length), each of shape (M, 2);
            consecutive vertices are neighbours on S (values wrap at ``length``).
        params: the same vertices as spline parameters (u1, u2), each of shape (M, 2).
        centres: centres of the bitangent circles, each of shape (M, 2) [units]; NaN where
            the circle degenerates to a line (cos a ~ 0).
        midpoints: chord midpoints (r(s1) + r(s2)) / 2, each of shape (M, 2) [units].
    """

    length: float
    closed: tuple[bool, ...]
    branches: tuple[np.ndarray, ...]
    params: tuple[np.ndarray, ...]
    centres: tuple[np.ndarray, ...]
    midpoints: tuple[np.ndarray, ...]


def default_grid_size(contour: Contour) -> int:
    """Grid cells per side used by `symmetry_set`: clamp(4 L, 128, 320) for L spans."""
    return int(np.clip(4 * contour.n_spans, 128, 320))


def sigma(g: GraspGeometry) -> np.ndarray:
    """a1 + a2 wrapped into (-pi, pi] [rad]; zero on S (equation 1, valid part)."""
    return np.arctan2(
        g.sin_a1 * g.cos_a2 + g.cos_a1 * g.sin_a2, g.cos_a1 * g.cos_a2 - g.sin_a1 * g.sin_a2
    )


def symmetry_set(contour: Contour, n_grid: int | None = None) -> SymmetrySet:
    """Compute the symmetry set S of ``contour``.

    Args:
        contour: the closed curve.
        n_grid: grid samples per side (>= 16); default `default_grid_size`.

    Returns:
        The `SymmetrySet`; its branches satisfy a1 + a2 = 0 to about 1e-10 rad.

    Raises:
        PlannerError: for a grid that is too small.
    """
    n = default_grid_size(contour) if n_grid is None else n_grid
    if int(n) != n or n < 16:
        raise PlannerError(f"n_grid must be an integer >= 16, got {n_grid}")
    n = int(n)
    length = contour.length
    s_grid = length * np.arange(n + 1) / n
    u_grid = contour.param(s_grid[:-1])
    frames = curve_frames(contour, u_grid)
    z_point = frames.point[:, 0] + 1j * frames.point[:, 1]
    z_tangent = frames.tangent[:, 0] + 1j * frames.tangent[:, 1]
    chord = z_point[None, :] - z_point[:, None]  # [j, i] = r(s_i) - r(s_j): x = s1, y = s2
    with np.errstate(invalid="ignore", divide="ignore"):
        phase = chord**2 * np.conj(z_tangent)[None, :] * np.conj(z_tangent)[:, None]
        phase = phase / np.abs(chord) ** 2
    k = np.arange(n)
    gap = periodic_gap(k[None, :], k[:, None], n)
    flat = _max_of_neighbours(np.abs(np.nan_to_num(phase.imag))) < SIGMA_FLOOR
    masked = (gap < _DIAGONAL_BAND) | ~(phase.real > 0) | flat
    wrap = np.r_[k, 0]
    z = np.ma.masked_array(phase.imag[np.ix_(wrap, wrap)], mask=masked[np.ix_(wrap, wrap)])
    generator = contourpy.contour_generator(
        s_grid, s_grid, z, line_type=contourpy.LineType.Separate
    )
    pieces = [p for p in generator.lines(0.0) if len(p) >= 2]
    u_of_s = np.r_[u_grid, contour.n_spans + u_grid[0]]
    joined = _join_periodic(pieces, length)
    if not joined:
        return SymmetrySet(length, (), (), (), (), ())
    loop = [_same_point(p[0], p[-1], length) and len(p) > 3 for p in joined]
    joined = [p[:-1] if is_loop else p for p, is_loop in zip(joined, loop, strict=True)]
    sizes = [len(p) for p in joined]
    piece_id = np.concatenate([np.full(len(p), i) for i, p in enumerate(joined)])
    u = np.interp(np.mod(np.vstack(joined), length), s_grid, u_of_s) % contour.n_spans
    u, f1, g, good = _refine(contour, u)
    s = np.column_stack([contour.arclength(u[:, 0]), contour.arclength(u[:, 1])])
    with np.errstate(invalid="ignore", divide="ignore"):
        radius = np.where(np.abs(g.cos_a1) > 1e-9, g.distance / (2.0 * g.cos_a1), np.nan)
    centre = g.p1 + radius[:, None] * f1.normal
    midpoint = 0.5 * (g.p1 + g.p2)
    # a branch is a run of consecutive converged vertices of one joined piece
    starts = np.r_[True, (piece_id[1:] != piece_id[:-1]) | ~good[:-1]] & good
    label = np.cumsum(starts)
    edges = np.flatnonzero(np.diff(np.r_[-1, np.where(good, label, -1), -1]))
    runs = [(a, b) for a, b in itertools.pairwise(edges) if good[a] and b - a >= 2]
    # a loop stays closed when every one of its vertices converged
    closed = [loop[piece_id[a]] and b - a == sizes[piece_id[a]] for a, b in runs]
    return SymmetrySet(
        length,
        tuple(closed),
        tuple(s[a:b] for a, b in runs),
        tuple(u[a:b] for a, b in runs),
        tuple(centre[a:b] for a, b in runs),
        tuple(midpoint[a:b] for a, b in runs),
    )


def _max_of_neighbours(a: np.ndarray) -> np.ndarray:
    """The maximum over each cell's 3 x 3 neighbourhood of a periodic grid, shape of ``a``
    (``scipy.ndimage.maximum_filter(a, size=3, mode="wrap")``, whose import costs 0.2 s)."""
    a = np.maximum(np.maximum(a, np.roll(a, 1, axis=0)), np.roll(a, -1, axis=0))
    return np.maximum(np.maximum(a, np.roll(a, 1, axis=1)), np.roll(a, -1, axis=1))


def _refine(
    contour: Contour, u: np.ndarray
) -> tuple[np.ndarray, CurveFrames, GraspGeometry, np.ndarray]:
    """Project vertices (u1, u2), shape (M, 2), onto sigma = 0 by Newton steps.

    Returns:
        The projected parameters (M, 2), the frames at u1, the geometry, and a bool mask
        (M,) of the vertices that converged onto a valid grasp.
    """
    finite = np.ones(len(u), dtype=bool)
    for _ in range(_NEWTON_ITERATIONS):
        f1 = curve_frames(contour, u[:, 0])
        f2 = curve_frames(contour, u[:, 1])
        g = GraspGeometry.from_frames(f1, f2)
        grad = np.column_stack(
            [
                (2 * g.cos_a1 / g.distance - g.kappa1) * f1.speed,
                (2 * g.cos_a2 / g.distance - g.kappa2) * f2.speed,
            ]
        )
        with np.errstate(invalid="ignore", divide="ignore"):
            step = sigma(g) / np.sum(grad * grad, axis=1)
            moved = np.mod(u - step[:, None] * grad, contour.n_spans)
        # a zero gradient (a chord between two straight sides, both of them on S) stops
        # a vertex where it is; it is dropped below
        finite &= np.isfinite(moved).all(axis=1)
        u = np.where(finite[:, None], moved, u)
    f1 = curve_frames(contour, u[:, 0])
    g = GraspGeometry.from_frames(f1, curve_frames(contour, u[:, 1]))
    good = (np.abs(sigma(g)) < _MAX_RESIDUAL) & g.valid & finite
    return u, f1, g, good


def _same_point(p: np.ndarray, q: np.ndarray, period: float) -> bool:
    return bool(np.all(periodic_gap(p, q, period) < 1e-9 * period))


def _join_periodic(pieces: list[np.ndarray], period: float) -> list[np.ndarray]:
    """Join polylines cut by the seams of the torus [0, period)^2 into longer polylines.

    Two pieces join where an end of one equals an end of the other modulo ``period``.
    """
    scale = 1e6 / period

    def key(point: np.ndarray) -> tuple[int, int]:
        wrapped = np.mod(np.round(point * scale), round(period * scale))
        return int(wrapped[0]), int(wrapped[1])

    ends: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for index, piece in enumerate(pieces):
        if np.allclose(piece[0], piece[-1]):
            continue  # closed loop inside the domain
        for end in (0, -1):
            ends.setdefault(key(piece[end]), []).append((index, end))
    used = [False] * len(pieces)
    joined = []
    for start, piece in enumerate(pieces):
        if used[start]:
            continue
        used[start] = True
        chain = [piece]
        for direction in (-1, 0):  # grow at the tail, then at the head
            while True:
                tip = chain[-1][-1] if direction == -1 else chain[0][0]
                partner = next(((i, e) for i, e in ends.get(key(tip), []) if not used[i]), None)
                if partner is None:
                    break
                index, end = partner
                used[index] = True
                other = pieces[index]
                if direction == -1:
                    chain.append(other[1:] if end == 0 else other[::-1][1:])
                else:
                    chain.insert(0, other[:-1] if end == -1 else other[::-1][:-1])
        joined.append(np.vstack(chain))
    return joined
