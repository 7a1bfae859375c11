"""Comparison planners for the evaluation: the principal minor axis, random antipodal pairs.

Both work in the contour's own frame and units and return the planner's `Grasp` (kind
"pca" or "random", stability None: it is defined for double normals only), or None when
they find no grasp at all. The jaws close along the grasp line (Dex-Net's grasp axis), so
``width`` is the contact distance and ``angle`` the line's direction from p1 to p2; the
gripper's accessibility check (`ParallelJawGripper.access`, as in `find_grasps`) marks a
grasp the flat jaws cannot take as inaccessible, with the reason, and records where a pad
bridging a concavity really rests (``pad_contacts``).

- `pca_grasp`: the jaws close along the minor principal axis of the region the contour
  encloses (the eigenvector of the smaller eigenvalue of its central second moment of
  area), on the line through the region's centroid; the contacts are where that line
  leaves the contour at its two ends (the first points closing jaws touch).
- `random_antipodal_grasp`: Dex-Net's antipodal sampler in the plane. Sample a point on
  the contour uniformly in arc length, a direction inside its friction cone about the
  inward normal (half-angle atan(mu)), and take the line through the point along that
  direction; the contacts are where closing jaws along that line first touch the contour
  (its outermost crossings). A sample is kept when both contacts' normals lie in their
  friction cones (|tan a_i| < mu, cos a1 cos a2 > 0) and the gripper can take it; one kept
  sample is chosen at random. Every random choice comes from the ``rng`` passed in.
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasp_map import GraspGeometry, curve_frames
from symgrasp.planner.grasps import ACCESS_SAMPLES, Grasp
from symgrasp.planner.gripper import Access, ParallelJawGripper

# Gauss-Legendre rule on [0, 1]: 8 nodes integrate the degree-11 polynomial integrands of
# the Green's-theorem area moments of a cubic span exactly.
_GL_T, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_T = 0.5 * (_GL_T + 1.0)
_GL_W = 0.5 * _GL_W
CROSSING_SAMPLES_PER_SPAN = 32
_BISECTIONS = 48
ANTIPODAL_SAMPLES = 100  # sampled lines per random antipodal grasp


def area_moments(contour: Contour) -> tuple[float, np.ndarray, np.ndarray]:
    """Area, centroid and central second moment of the region a contour encloses.

    Exact for the cubic B-spline (Green's theorem, Gauss-Legendre on each span).

    Returns:
        area [units^2]; centroid, shape (2,) [units]; central second moment of area
        [[Ixx, Ixy], [Ixy, Iyy]] with Ixx = integral of (x - cx)^2 dA, shape (2, 2)
        [units^4].
    """
    u = (np.arange(contour.n_spans)[:, None] + _GL_T[None, :]).ravel()
    w = np.tile(_GL_W, contour.n_spans)
    x, y = contour.position(u).T
    dx, dy = contour.derivative(u).T
    area = float(w @ (x * dy - y * dx)) / 2.0
    cx = float(w @ (x * x * dy)) / (2.0 * area)
    cy = float(-(w @ (y * y * dx))) / (2.0 * area)
    xc, yc = x - cx, y - cy
    ixx = float(w @ (xc**3 * dy)) / 3.0
    iyy = float(-(w @ (yc**3 * dx))) / 3.0
    ixy = float(w @ (xc**2 * yc * dy)) / 2.0
    return area, np.array([cx, cy]), np.array([[ixx, ixy], [ixy, iyy]])


def minor_axis(contour: Contour) -> tuple[np.ndarray, np.ndarray]:
    """Centroid and unit minor principal axis of the enclosed region, shapes (2,), (2,).

    The minor axis is the direction in which the region is narrowest in the second-moment
    sense: the eigenvector of the smaller eigenvalue of the central second moment.
    """
    _, centroid, moment = area_moments(contour)
    _, vectors = np.linalg.eigh(moment)
    return centroid, vectors[:, 0]


def line_crossings(
    contour: Contour, point: np.ndarray, direction: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every crossing of the line ``point + lam * direction`` with the contour.

    Crossings are bracketed on a dense parameter grid and refined by bisection to ~1e-14
    of a span; tangential touches without a sign change are not crossings.

    Args:
        contour: the curve.
        point: a point on the line, shape (2,) [units].
        direction: line direction, shape (2,), any non-zero length.

    Returns:
        u: contour parameters of the crossings, shape (K,), sorted by lam; lam: their
        positions along the unit direction [units], shape (K,), ascending.
    """
    _, u, lam = _crossings(contour, np.atleast_2d(point), np.atleast_2d(direction))
    order = np.argsort(lam)
    return u[order], lam[order]


def _crossings(
    contour: Contour, points: np.ndarray, directions: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Crossings of M lines (points (M, 2), directions (M, 2)) with the contour.

    Returns:
        line index, contour parameter u, and lam along the unit direction of each
        crossing, three arrays of shape (K,) in no particular order.
    """
    points = np.asarray(points, dtype=float)
    d = np.asarray(directions, dtype=float)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    grid = np.linspace(0.0, contour.n_spans, contour.n_spans * CROSSING_SAMPLES_PER_SPAN + 1)
    r = contour.position(grid)
    f = _side(r[None, :, :], points[:, None, :], d[:, None, :])  # (M, N + 1)
    f[:, -1] = f[:, 0]
    line, lo_i = np.nonzero((f[:, :-1] <= 0) != (f[:, 1:] <= 0))
    lo, hi = grid[lo_i], grid[lo_i + 1]
    f_lo = f[line, lo_i]
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        f_mid = _side(contour.position(mid), points[line], d[line])
        left = (f_mid <= 0) == (f_lo <= 0)
        lo = np.where(left, mid, lo)
        f_lo = np.where(left, f_mid, f_lo)
        hi = np.where(left, hi, mid)
    u = np.mod(0.5 * (lo + hi), contour.n_spans)
    lam = np.sum((contour.position(u) - points[line]) * d[line], axis=1)
    return line, u, lam


def _side(r: np.ndarray, point: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Signed distance d x (r - point) of points r from lines (broadcast, last axis 2)."""
    rel = r - point
    return d[..., 0] * rel[..., 1] - d[..., 1] * rel[..., 0]


def outermost_contacts(
    contour: Contour, point: np.ndarray, direction: np.ndarray
) -> tuple[float, float]:
    """Where jaws closing along a line first touch the contour: its outermost crossings.

    Returns:
        (u_back, u_front): the crossing parameters at the smallest and largest lam.

    Raises:
        PlannerError: when the line misses the contour.
    """
    u, _ = line_crossings(contour, point, direction)
    if u.size < 2:
        raise PlannerError("the grasp line does not cross the contour")
    return float(u[0]), float(u[-1])


def pca_contacts(contour: Contour) -> tuple[float, float]:
    """Contact parameters (u1, u2) of the principal-minor-axis grasp.

    The line through the centroid along the minor axis; u1 is its outermost crossing in
    the minor axis' negative direction, u2 in its positive direction.
    """
    centroid, axis = minor_axis(contour)
    return outermost_contacts(contour, centroid, axis)


def sample_antipodal_contacts(
    contour: Contour, mu: float, rng: np.random.Generator, n_samples: int
) -> np.ndarray:
    """Dex-Net-style antipodal samples that pass the friction-cone test at ``mu``.

    Each sample: s uniform in [0, length), a direction at an angle uniform in
    (-atan mu, atan mu) from the inward normal at r(s), the line through r(s) along it,
    and its outermost crossings as the contacts (u1 where the line enters, u2 where it
    leaves). Kept when the pair is compressive with |tan a1|, |tan a2| < mu.

    Returns:
        Kept contact parameters (u1, u2), array of shape (K, 2), in sampling order.
    """
    s = rng.uniform(0.0, contour.length, n_samples)
    angle = rng.uniform(-np.arctan(mu), np.arctan(mu), n_samples)
    u = contour.param(s)
    points = contour.position(u)
    normals = contour.normal(u)
    c, sn = np.cos(angle), np.sin(angle)
    directions = np.column_stack(
        [c * normals[:, 0] - sn * normals[:, 1], sn * normals[:, 0] + c * normals[:, 1]]
    )
    line, u_cross, lam = _crossings(contour, points, directions)
    if line.size == 0:
        return np.zeros((0, 2))
    # per line: the crossing of least lam (where it enters) and of largest lam (leaves)
    order = np.lexsort((lam, line))
    line, u_cross = line[order], u_cross[order]
    first = np.flatnonzero(np.r_[True, line[1:] != line[:-1]])
    last = np.r_[first[1:] - 1, line.size - 1]
    pairs = np.column_stack([u_cross[first], u_cross[last]])[last > first]
    geometry = GraspGeometry.from_frames(
        curve_frames(contour, pairs[:, 0]), curve_frames(contour, pairs[:, 1])
    )
    keep = geometry.compressive & (geometry.mu_required < mu)
    return pairs[keep]


def pca_grasp(contour: Contour, gripper: ParallelJawGripper | None = None) -> Grasp | None:
    """The principal-minor-axis baseline grasp (module doc).

    Args:
        contour: the closed curve.
        gripper: parallel-jaw gripper for the accessibility check; None skips it.

    Returns:
        The grasp (possibly inaccessible, with the reason), or None when the minor axis
        line through the centroid misses the contour.
    """
    try:
        u1, u2 = pca_contacts(contour)
    except PlannerError:
        return None
    return _grasps(contour, np.array([[u1, u2]]), "pca", gripper)[0]


def random_antipodal_grasp(
    contour: Contour,
    gripper: ParallelJawGripper | None,
    mu: float,
    rng: np.random.Generator,
    n_samples: int = ANTIPODAL_SAMPLES,
) -> Grasp | None:
    """The random antipodal baseline grasp (module doc).

    Args:
        contour: the closed curve.
        gripper: parallel-jaw gripper; None skips the accessibility check.
        mu: friction coefficient of the cone test, > 0.
        rng: the source of every random choice.
        n_samples: lines sampled.

    Returns:
        A grasp chosen uniformly among the executable samples (accessible, or bridging a
        concavity) that pass the cone test; if there is none, one of the passing ones
        (inaccessible, with the reason);
        None when no sample passes.
    """
    if not (np.isfinite(mu) and mu > 0):
        raise PlannerError(f"friction coefficient mu must be a positive number, got {mu}")
    if int(n_samples) != n_samples or n_samples < 1:
        raise PlannerError(f"n_samples must be a positive integer, got {n_samples}")
    pairs = sample_antipodal_contacts(contour, mu, rng, int(n_samples))
    if len(pairs) == 0:
        return None
    grasps = _grasps(contour, pairs, "random", gripper)
    executable = [g for g in grasps if g.executable]
    pool = executable or grasps
    return pool[int(rng.integers(len(pool)))]


def _grasps(
    contour: Contour, pairs: np.ndarray, kind: str, gripper: ParallelJawGripper | None
) -> list[Grasp]:
    """`Grasp` records of contact parameter pairs (K, 2), fingers ordered s1 < s2."""
    s = np.column_stack([contour.arclength(pairs[:, 0]), contour.arclength(pairs[:, 1])])
    swap = s[:, 0] > s[:, 1]
    s[swap] = s[swap, ::-1]
    u = pairs.copy()
    u[swap] = u[swap, ::-1]
    g = GraspGeometry.from_frames(curve_frames(contour, u[:, 0]), curve_frames(contour, u[:, 1]))
    closing = -g.r_hat  # the jaws close along the grasp line, jaw 1 towards p2
    verdicts = [Access(True, "")] * len(u)
    if gripper is not None:
        samples_u = np.linspace(0.0, contour.n_spans, ACCESS_SAMPLES, endpoint=False)
        outline, outline_s = contour.position(samples_u), contour.arclength(samples_u)
        verdicts = gripper.access(outline, outline_s, g.p1, g.p2, closing)
    grasps = []
    for i, verdict in enumerate(verdicts):
        grasps.append(
            Grasp(
                kind=kind,
                s1=float(s[i, 0]),
                s2=float(s[i, 1]),
                u1=float(u[i, 0]),
                u2=float(u[i, 1]),
                p1=g.p1[i].copy(),
                p2=g.p2[i].copy(),
                width=float(g.distance[i]),
                angle=float(np.arctan2(closing[i, 1], closing[i, 0])),
                mu_required=float(g.mu_required[i]) if g.valid[i] else float("inf"),
                compressive=bool(g.compressive[i]),
                stability=None,
                accessible=bool(verdict.accessible),
                reason=verdict.reason,
                pad_contacts=verdict.pad_contacts,
            )
        )
    return grasps
