"""Candidate grasps on the ordered branches of A or S: seeds, then Newton refinement.

The branches (`symgrasp.planner.antisymmetry`, `symgrasp.planner.symmetry`) are polylines
of parameter pairs
(u1, u2). On them, the critical points of section 6 are seeded at the sampled vertices and
refined by Newton's method in the spline parameters (u1, u2) (the conditions are invariant
under reparameterisation):

    type 1   zeros of G = (sin a1, sin a2) (A and S meet): seeded where sin a1 changes sign
             along a branch, refined by damped Newton on G = 0 with the analytic Jacobian
             (`GraspGeometry.jacobian`); converged to |step| < `_STEP_TOLERANCE` in s.
    type 2a  critical points of G on A (appendix A): seeded at the local minima of F over
             the branch vertices, refined by Newton on the 2-D system
             {a1 - a2 = 0, det J = 0}, J = dG/ds the Jacobian of the grasp map.
    type 2s  the same on S: {a1 + a2 = 0, det J = 0}.

det J = c1 c2 (k1 k2 - (c1 k2 + c2 k1) / R) (c_i = cos a_i, k_i = kappa_i); Newton solves
R^2 det J / (c1 c2) = 0, dimensionless. det J = 0 is the first-order condition; the sign
condition of appendix A decides whether the critical point is an extremum of F. With
det J = 0 the rows of J are parallel, J2 = lambda J1, and J is symmetric (the Hessian of R),
so J1 . J2 = J12 (J11 + J22) with J12 = c1 c2 / R > 0 on a valid grasp:

    2a  (G1 = G2)   no step lowers |G1| and |G2| together iff dG1 dG2 <= 0, i.e. condition
                    (13) J11 J12 + J21 J22 <= 0, i.e. trace J <= 0;
    2s  (G1 = -G2)  iff dG1 dG2 >= 0 (the rows parallel with the same sense), trace J >= 0.

A converged point failing its sign condition has a first-order descent of F off the set
and is dropped (`sign_condition`); every survivor is then verified by a local search in
(s1, s2): F on rings of radii `LOCAL_RADII` x length round it is nowhere lower by more than
`LOCAL_TOLERANCE` (`is_local_minimum`). Type 2 seeds must have a prominence of
`MIN_PROMINENCE` in F along their branch: ripples of a fitted spline (its curvature is
only piecewise linear) make shallow local minima. Rows that do not converge are dropped;
the survivors are parameter pairs, not yet grasps (validity, merging and ranking:
`symgrasp.planner.grasps`).
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasp_map import GraspGeometry, frame_pair
from symgrasp.planner.periodic import periodic_difference, wrap_angle
from symgrasp.planner.symmetry import sigma

MIN_PROMINENCE = 0.01  # least rise of F around a type 2 minimum [sin of an angle]
SIGN_TOLERANCE = 1e-6  # R trace J may have the wrong sign by this much (dimensionless)
LOCAL_RADII = (1e-5, 1e-4, 1e-3)  # rings of the local search [x contour length]
LOCAL_DIRECTIONS = 32  # directions per ring of the local search
LOCAL_TOLERANCE = 1e-9  # a neighbour lower than F by more than this refutes a minimum
_NEWTON_ITERATIONS = 12
_STEP_TOLERANCE = 1e-9  # Newton converged when its last step is below this [s units]
_FD_STEP = 1e-6  # finite-difference step for the type 2 Jacobians [span parameter]


def seeds(
    contour: Contour, branches: tuple[np.ndarray, ...], closed: tuple[bool, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Seeds on ordered branches of (u1, u2): type 1 zeros and type 2 minima of F.

    Type 1: between consecutive valid vertices where sin a1 changes sign (linearly
    interpolated). Type 2: vertices where F has a local minimum of prominence at least
    `MIN_PROMINENCE`: a minimum counts when F rises by that much on both sides before
    reaching a lower value (invalid vertices count as F = 1). Minima next to a sign change
    of sin a1 are type 1 zeros, not type 2 minima.

    Args:
        contour: the closed curve.
        branches: polylines of parameter pairs, each of shape (K, 2).
        closed: per branch, whether it is a loop (its last vertex joins its first).

    Returns:
        type 1 seeds (K1, 2) and type 2 seeds (K2, 2), as parameters (u1, u2).
    """
    if not branches:
        return np.zeros((0, 2)), np.zeros((0, 2))
    sizes = np.array([len(b) for b in branches])
    start = np.repeat(np.cumsum(sizes) - sizes, sizes)
    size = np.repeat(sizes, sizes)
    local = np.arange(sizes.sum()) - start
    is_closed = np.repeat(np.asarray(closed, dtype=bool), sizes)
    nxt = np.where(~is_closed & (local == size - 1), -1, start + (local + 1) % size)
    prv = np.where(~is_closed & (local == 0), -1, start + (local - 1) % size)
    u = np.vstack(branches)
    g = GraspGeometry.from_frames(*frame_pair(contour, u))
    sin_a1, valid = g.sin_a1, g.valid
    # type 1
    k = np.flatnonzero(nxt >= 0)
    j = nxt[k]
    change = valid[k] & valid[j] & (np.sign(sin_a1[k]) != np.sign(sin_a1[j]))
    k, j = k[change], j[change]
    weight = (sin_a1[k] / (sin_a1[k] - sin_a1[j]))[:, None]
    step = periodic_difference(u[j], u[k], contour.n_spans)
    type1 = np.mod(u[k] + weight * step, contour.n_spans)
    # type 2: one signal -F over all branches (closed ones three times round), separated
    # by barriers higher than any -F so that no prominence reaches across branches
    f = np.where(valid & np.isfinite(g.friction), g.friction, 1.0)
    index, core = [np.array([-1])], [np.array([False])]
    for first, n, loop in zip(np.cumsum(sizes) - sizes, sizes, closed, strict=True):
        ids = np.arange(first, first + n)
        index += [np.tile(ids, 3) if loop else ids, np.array([-1])]
        middle = np.ones(n, dtype=bool)
        core += [np.r_[~middle, middle, ~middle] if loop else middle, np.array([False])]
    index, core = np.concatenate(index), np.concatenate(core)
    signal = np.where(index >= 0, -f[index], 2.0)
    peaks = prominent_peaks(signal, MIN_PROMINENCE)
    k = index[peaks[core[peaks]]]
    sign = np.sign(sin_a1)
    k = k[(sign[k] == sign[prv[k]]) & (sign[k] == sign[nxt[k]]) & (f[k] < 1.0)]
    return type1, u[k]


def prominent_peaks(x: np.ndarray, min_prominence: float) -> np.ndarray:
    """Indices of the local maxima of ``x`` whose prominence is at least ``min_prominence``.

    The peaks of ``scipy.signal.find_peaks(x, prominence=min_prominence)`` in NumPy
    (importing scipy.signal costs every process about 0.4 s): a plateau's peak is its
    middle sample, rounded down; a maximum at either end is none; the prominence is the
    peak's height above the higher of the lowest values on each side before a higher
    sample or the end. Vectorised over the peaks with sparse tables of range maxima and
    minima (O(N log N)).

    Args:
        x: finite signal, shape (N,).
        min_prominence: least prominence kept, in the units of ``x``.

    Returns:
        increasing peak indices, shape (K,) int.
    """
    x = np.asarray(x, dtype=float)
    n = len(x)
    if n < 3:
        return np.zeros(0, dtype=int)
    start = np.flatnonzero(np.r_[True, x[1:] != x[:-1]])  # runs of equal samples
    end = np.r_[start[1:] - 1, n - 1]
    level = x[start]
    top = np.flatnonzero((level[1:-1] > level[:-2]) & (level[1:-1] > level[2:])) + 1
    peaks = (start[top] + end[top]) // 2
    height = x[peaks]
    highest, lowest = _sparse_table(x, np.maximum), _sparse_table(x, np.minimum)
    left, right = peaks.copy(), peaks + 1  # grown while every sample stays <= the peak
    for k in range(len(highest) - 1, -1, -1):
        w = 1 << k
        ok = left - w >= 0
        ok[ok] = highest[k][left[ok] - w] <= height[ok]
        left[ok] -= w
        ok = right + w <= n
        ok[ok] = highest[k][right[ok]] <= height[ok]
        right[ok] += w
    base = np.maximum(_range_min(lowest, left, peaks + 1), _range_min(lowest, peaks, right))
    return peaks[height - base >= min_prominence]


def _sparse_table(x: np.ndarray, reduce: np.ufunc) -> list[np.ndarray]:
    """Level k holds ``reduce`` over x[i : i + 2^k] for every i, shape (N - 2^k + 1,)."""
    table, width = [x], 1
    while 2 * width <= len(x):
        table.append(reduce(table[-1][:-width], table[-1][width:]))
        width *= 2
    return table


def _range_min(lowest: list[np.ndarray], lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """min x[lo:hi] per row (non-empty ranges) from the minima table, shape (K,)."""
    k = np.frexp(hi - lo)[1] - 1  # floor(log2(hi - lo)), exactly
    out = np.empty(len(lo))
    for level in np.unique(k):
        rows = k == level
        t = lowest[level]
        out[rows] = np.minimum(t[lo[rows]], t[hi[rows] - (1 << level)])
    return out


def _geometry(contour: Contour, u: np.ndarray) -> tuple[GraspGeometry, np.ndarray, np.ndarray]:
    """Geometry at parameter pairs u (M, 2), with the speeds ds/du at both contacts."""
    f1, f2 = frame_pair(contour, u)
    return GraspGeometry.from_frames(f1, f2), f1.speed, f2.speed


def refine_type1(contour: Contour, u: np.ndarray) -> np.ndarray:
    """Damped Newton on G(u1, u2) = 0 from seeds u (K, 2); returns the converged rows."""
    converged = np.zeros(len(u), dtype=bool)
    for _ in range(_NEWTON_ITERATIONS):
        u = u[np.isfinite(u).all(axis=1)]  # a singular step leaves NaN: that seed is lost
        if len(u) == 0:
            return u
        g, v1, v2 = _geometry(contour, u)
        jac = g.jacobian * np.stack([v1, v2], axis=-1)[:, None, :]  # dG/du
        step_u = -_damped_solve(jac, g.G)
        u = np.mod(u + step_u, contour.n_spans)
        step_s = np.abs(step_u) * np.stack([v1, v2], axis=-1)
        converged = np.nan_to_num(step_s.max(axis=1), nan=np.inf) < _STEP_TOLERANCE
        if converged.all():
            break
    return u[converged & np.isfinite(u).all(axis=1)]


def _type2_residual(contour: Contour, u: np.ndarray, kind: str) -> np.ndarray:
    """(set equation, R^2 det J / (c1 c2)) at (u1, u2), shape (M, 2) (module doc)."""
    g, _, _ = _geometry(contour, u)
    c1, c2, r = g.cos_a1, g.cos_a2, g.distance
    if kind == "2a":
        on_set = wrap_angle(np.arctan2(g.sin_a1, c1) - np.arctan2(g.sin_a2, c2))
    else:
        on_set = sigma(g)
    k1r, k2r = g.kappa1 * r, g.kappa2 * r
    return np.stack([on_set, k1r * k2r - c1 * k2r - c2 * k1r], axis=-1)


def sign_condition(contour: Contour, u: np.ndarray, kind: str) -> np.ndarray:
    """Appendix A's sign condition at critical points u (M, 2) of G: bool (M,).

    2a: condition (13), J11 J12 + J21 J22 <= 0; 2s: the rows of J with the same sense,
    J1 . J2 >= 0. Both reduce to the sign of trace J (module doc), tested as R trace J
    against `SIGN_TOLERANCE`.
    """
    g, _, _ = _geometry(contour, u)
    jac = g.jacobian
    trace = (jac[:, 0, 0] + jac[:, 1, 1]) * g.distance
    return trace <= SIGN_TOLERANCE if kind == "2a" else trace >= -SIGN_TOLERANCE


def is_local_minimum(contour: Contour, u: np.ndarray) -> np.ndarray:
    """Local search in (s1, s2): no valid neighbour has a lower F, bool (M,).

    The neighbours are `LOCAL_DIRECTIONS` points on each ring of radius r x length,
    r in `LOCAL_RADII`, round (s1, s2) (mapped to u by the local speeds ds/du); a neighbour
    refutes the minimum when it is a valid grasp with F lower by more than `LOCAL_TOLERANCE`.
    """
    if len(u) == 0:
        return np.zeros(0, dtype=bool)
    g, v1, v2 = _geometry(contour, u)
    theta = 2 * np.pi * np.arange(LOCAL_DIRECTIONS) / LOCAL_DIRECTIONS
    rings = np.asarray(LOCAL_RADII)[:, None, None] * np.stack([np.cos(theta), np.sin(theta)], -1)
    step_s = contour.length * rings.reshape(-1, 2)  # (P, 2)
    step_u = step_s[None] / np.stack([v1, v2], axis=-1)[:, None, :]  # (M, P, 2)
    near = (u[:, None, :] + step_u).reshape(-1, 2)
    h, _, _ = _geometry(contour, near)
    lower = h.valid & (h.friction < np.repeat(g.friction, len(step_s)) - LOCAL_TOLERANCE)
    return ~lower.reshape(len(u), -1).any(axis=1)


def refine_type2(contour: Contour, u: np.ndarray, kind: str) -> np.ndarray:
    """Newton (finite-difference Jacobian) on the type 2 conditions; converged rows.

    Args:
        contour: the closed curve.
        u: seeds (K, 2) from `seeds`.
        kind: "2a" (on A) or "2s" (on S).

    Returns:
        The minima (K', 2), K' <= K: rows that converged within one span of their seed
        to a point needing no more friction than the seed, meeting the sign condition of
        their kind (`sign_condition`) and confirmed by the local search
        (`is_local_minimum`).
    """
    if len(u) == 0:
        return u
    start = u.copy()
    converged = np.zeros(len(u), dtype=bool)
    h = _FD_STEP
    for _ in range(_NEWTON_ITERATIONS):
        finite = np.isfinite(u).all(axis=1)  # a singular step leaves NaN: that seed is lost
        u, start = u[finite], start[finite]
        if len(u) == 0:
            return u
        dx, dy = np.array([h, 0.0]), np.array([0.0, h])
        probes = np.concatenate([u + dx, u - dx, u + dy, u - dy, u])
        res = _type2_residual(contour, probes, kind).reshape(5, len(u), 2)
        jac = np.stack([(res[0] - res[1]) / (2 * h), (res[2] - res[3]) / (2 * h)], axis=-1)
        step_u = -_damped_solve(jac, res[4])
        # keep the step local: a type 2 minimum lies within a few samples of its seed
        size = np.abs(step_u).max(axis=1, keepdims=True)
        step_u *= np.minimum(1.0, 0.25 / np.maximum(size, 1e-300))
        u = np.mod(u + step_u, contour.n_spans)
        step_s = np.nan_to_num(size[:, 0], nan=np.inf) * contour.length / contour.n_spans
        converged = step_s < _STEP_TOLERANCE
        if converged.all():
            break
    near = np.abs(periodic_difference(u, start, contour.n_spans)).max(axis=1) < 1.0
    # Newton finds any stationary point: keep it only if it is no worse than its seed
    both = _geometry(contour, np.concatenate([u, start]))[0].friction
    rises = both[: len(u)] > both[len(u) :] + 1e-9
    u = u[converged & near & ~rises & np.isfinite(u).all(axis=1)]
    u = u[sign_condition(contour, u, kind)]
    return u[is_local_minimum(contour, u)]


def _damped_solve(jac: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve jac x = rhs per row (M, 2, 2), (M, 2); Levenberg damping when near-singular."""
    jt = np.swapaxes(jac, -1, -2)
    normal = jt @ jac
    scale = np.trace(normal, axis1=-2, axis2=-1)
    normal = normal + (1e-14 * scale + 1e-300)[:, None, None] * np.eye(2)
    return np.linalg.solve(normal, (jt @ rhs[..., None]))[..., 0]
