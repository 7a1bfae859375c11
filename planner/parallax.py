"""Height of the extremal contour from small known camera motions (paper section 7).

View 0 sees the contour as the closed curve c0; after a small known motion (typically a
transverse translation t of a few cm) view k sees c_k. A contour point x0 of view 0 lies
on the ray from camera 0 through it; the image of that ray in view k is its epipolar line
(for a pure translation parallel to the image plane it is the line through x0 along the
image motion direction, and a point at depth Z moves f |t| / Z pixels along it). The
point's match in view k is where that line crosses c_k, on the same side (the normals of
c0 at x0 and of c_k at the crossing agree); triangulating the two rays gives the point's
depth. The component of the image motion along the contour normal, the normal image
motion, is what the crossing measures; where the epipolar line runs nearly along the
contour (|e . n0| < ``min_aperture``: the aperture problem) a view gives no depth there.
With several views each point uses every view that sees it well, weighted by
(|e . n0| x baseline)^2; points no view measures are dropped.

A plane is fitted to the triangulated points by total least squares (one robust refit
without gross outliers); its rms residual decides planarity and the angle of its normal
from the world z axis decides whether it is level. The contour's planar approximation is
every view-0 point back-projected onto that plane: `ParallaxResult.points_world`.

Curves are closed polylines in pixels (u, v), either orientation; dense samples of a
`Contour` (e.g. ``contour.sample(200)[1]``) or silhouette boundaries.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.shapes import signed_area


@dataclass(frozen=True)
class ParallaxConfig:
    """Tuning of `height_from_parallax`.

    Attributes:
        min_aperture: smallest |cos| between a view's epipolar direction and the contour
            normal at a point for that view to measure the point.
        depth_range: (near, far) depths in camera 0 accepted for a match [m].
        planarity_tol: largest rms plane residual of a planar contour [m].
        level_tol: largest tilt of the plane normal from world z for a level contour [rad].
    """

    min_aperture: float = 0.35
    depth_range: tuple[float, float] = (0.02, 5.0)
    planarity_tol: float = 0.003
    level_tol: float = np.deg2rad(5.0)


@dataclass(frozen=True, eq=False)
class ParallaxResult:
    """The extremal contour in the world.

    Attributes:
        heights: world z of each view-0 point from triangulation [m], shape (N,), NaN
            where no view measured the point (outliers of the plane fit keep theirs).
        plane_normal: unit normal of the fitted plane (z component >= 0), shape (3,).
        plane_offset: d in n . p = d [m].
        rms_residual: rms distance of the used points to the plane [m].
        is_planar: rms_residual <= planarity_tol.
        tilt: angle between the plane normal and world z [rad].
        is_level: tilt <= level_tol.
        height: mean world z of ``points_world`` [m].
        points_world: every view-0 point back-projected onto the plane [m], shape (N, 3).
        n_used: points measured and kept in the plane fit.
        n_dropped: points unmeasured (aperture, no match) or rejected as outliers.
    """

    heights: np.ndarray
    plane_normal: np.ndarray
    plane_offset: float
    rms_residual: float
    is_planar: bool
    tilt: float
    is_level: bool
    height: float
    points_world: np.ndarray
    n_used: int
    n_dropped: int


def _checked(curve: np.ndarray, name: str) -> np.ndarray:
    curve = np.asarray(curve, dtype=float)
    if curve.ndim != 2 or curve.shape[1] != 2 or len(curve) < 6:
        raise PlannerError(
            f"{name} must be a closed polyline of shape (N >= 6, 2), got {curve.shape}"
        )
    if not np.all(np.isfinite(curve)):
        raise PlannerError(f"{name} contains NaN or infinity")
    return curve


def _orientation(curve: np.ndarray) -> float:
    """+1 if the closed polyline runs counter-clockwise in (u, v), else -1."""
    return 1.0 if signed_area(curve) > 0 else -1.0


def _normals(curve: np.ndarray) -> np.ndarray:
    """Inward unit normals of a closed polyline (N, 2) at its vertices, either orientation."""
    tangent = np.roll(curve, -1, axis=0) - np.roll(curve, 1, axis=0)
    tangent *= _orientation(curve) / np.linalg.norm(tangent, axis=1, keepdims=True)
    return np.column_stack([-tangent[:, 1], tangent[:, 0]])


def _ray_depths(o0, d0, ok, dk) -> np.ndarray:
    """Parameter along rays o0 + lam d0 (N, 3) of their closest approach to rays ok + mu dk."""
    w = o0 - ok
    b = np.sum(d0 * dk, axis=-1)
    d = np.sum(d0 * w, axis=-1)
    e = np.sum(dk * w, axis=-1)
    denom = 1.0 - b * b  # unit directions
    with np.errstate(divide="ignore", invalid="ignore"):
        return (b * e - d) / denom


def _match_view(points0, normals0, curve_k, cam0, camk, config):
    """Depth along each view-0 ray from view k, and the aperture weight; NaN if unmatched."""
    origins0, dirs0 = cam0.backproject(points0)
    near, far = config.depth_range
    # The epipolar line of every point: the image in view k of two points on its ray.
    ea = camk.project(origins0 + near * dirs0)
    eb = camk.project(origins0 + far * dirs0)
    e = eb - ea
    e /= np.linalg.norm(e, axis=1, keepdims=True)
    aperture = np.abs(np.sum(e * normals0, axis=1))
    # Crossings of each line x = ea + tau e with every segment q_j + sig (q_{j+1} - q_j).
    q = curve_k
    dq = np.roll(q, -1, axis=0) - q
    rel = q[None, :, :] - ea[:, None, :]  # (N, M, 2)
    cross_e_dq = e[:, None, 0] * dq[None, :, 1] - e[:, None, 1] * dq[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        sig = (rel[..., 0] * e[:, None, 1] - rel[..., 1] * e[:, None, 0]) / cross_e_dq
        tau = (rel[..., 0] * dq[None, :, 1] - rel[..., 1] * dq[None, :, 0]) / cross_e_dq
    seg_normal = _orientation(q) * np.column_stack([-dq[:, 1], dq[:, 0]])  # inward
    same_side = (normals0 @ seg_normal.T) > 0
    hit = (sig >= 0) & (sig < 1) & same_side & np.isfinite(tau)
    rows, cols = np.nonzero(hit)
    xk = ea[rows] + tau[rows, cols, None] * e[rows]
    ok, dk = camk.backproject(xk)
    lam = _ray_depths(origins0[rows], dirs0[rows], ok, dk)
    p = origins0[rows] + lam[:, None] * dirs0[rows]
    depth0 = cam0.depth(p)
    depthk = camk.depth(p)
    good = (depth0 > near) & (depth0 < far) & (depthk > 0) & np.isfinite(lam)
    rows, depth0 = rows[good], depth0[good]
    counts = np.bincount(rows, minlength=len(points0))
    unique = counts[rows] == 1
    prior = np.median(depth0[unique]) if unique.any() else np.median(depth0) if len(rows) else 0
    # Several crossings (a non-convex curve): keep the one nearest the typical depth.
    order = np.lexsort((np.abs(depth0 - prior), rows))
    first = np.ones(len(order), bool)
    first[1:] = rows[order][1:] != rows[order][:-1]
    depth = np.full(len(points0), np.nan)
    depth[rows[order][first]] = depth0[order][first]
    return depth, aperture


def _fit_plane(points: np.ndarray) -> tuple[np.ndarray, float]:
    centre = points.mean(axis=0)
    normal = np.linalg.svd(points - centre, full_matrices=False)[2][-1]
    if normal[2] < 0:
        normal = -normal
    return normal, float(normal @ centre)


def height_from_parallax(
    curves_px: Sequence[np.ndarray],
    cameras: Sequence[PinholeCamera],
    config: ParallaxConfig = ParallaxConfig(),
) -> ParallaxResult:
    """Triangulate the contour of view 0 against the other views and fit its plane.

    Args:
        curves_px: the contour seen in each view, closed polylines (N_k, 2) [px]; view 0
            first, its points are the ones measured.
        cameras: the camera of each view (known poses), same length, >= 2.
        config: tolerances.

    Returns:
        The contour's heights, plane, planarity verdict and world points.

    Raises:
        PlannerError: on mismatched inputs, or fewer than 3 measurable points.
    """
    if len(curves_px) != len(cameras) or len(cameras) < 2:
        raise PlannerError(
            f"parallax needs one curve per camera and >= 2 views, got {len(curves_px)} curves "
            f"and {len(cameras)} cameras"
        )
    curves = [_checked(c, f"curve of view {k}") for k, c in enumerate(curves_px)]
    points0 = curves[0]
    normals0 = _normals(points0)
    cam0 = cameras[0]
    inv_depth_sum = np.zeros(len(points0))
    weight_sum = np.zeros(len(points0))
    for curve_k, camk in zip(curves[1:], cameras[1:], strict=True):
        baseline = np.linalg.norm(camk.position - cam0.position)
        if baseline < 1e-9:
            continue  # no motion, no parallax
        depth, aperture = _match_view(points0, normals0, curve_k, cam0, camk, config)
        use = np.isfinite(depth) & (aperture >= config.min_aperture)
        w = np.where(use, (aperture * baseline) ** 2, 0.0)
        inv_depth_sum += np.where(use, w / np.where(use, depth, 1.0), 0.0)
        weight_sum += w
    measured = weight_sum > 0
    if measured.sum() < 3:
        raise PlannerError(
            f"parallax: only {int(measured.sum())} contour points could be matched between "
            "the views (too little motion, or the curves do not correspond)"
        )
    origins0, dirs0 = cam0.backproject(points0)
    scale = np.abs(dirs0 @ cam0.R_world_cam[:, 2])  # depth per unit length along the ray
    depth = np.where(measured, weight_sum / np.where(measured, inv_depth_sum, 1.0), np.nan)
    triangulated = origins0 + (depth / scale)[:, None] * dirs0
    return _contour_plane(triangulated, measured, origins0, dirs0, config)


def measured_contour(
    points_world: np.ndarray, config: ParallaxConfig = ParallaxConfig()
) -> ParallaxResult:
    """The extremal contour from points measured in 3-D (a depth camera's outline, each
    point at its own height), as `height_from_parallax` gives it from triangulation: the
    same plane fit, outlier rule and verdicts; ``points_world`` are the points themselves.

    Args:
        points_world: the contour's points in the world [m], (N, 3), N >= 3, finite.
        config: tolerances.
    """
    points = np.asarray(points_world, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 3:
        raise PlannerError(f"a measured contour needs (N >= 3, 3) points, got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise PlannerError("a measured contour's points must be finite")
    return _contour_plane(points, np.ones(len(points), dtype=bool), None, None, config)


def _contour_plane(triangulated, measured, origins0, dirs0, config) -> ParallaxResult:
    """The plane fit of measured contour points (N, 3) and the verdicts; with rays
    (origins0, dirs0) the points back-projected onto the plane along them, else the
    points themselves."""
    heights = np.where(measured, triangulated[:, 2], np.nan)
    used = measured.copy()
    normal, offset = _fit_plane(triangulated[used])
    residual = triangulated @ normal - offset
    mad = np.median(np.abs(residual[used] - np.median(residual[used])))
    used &= np.abs(residual) <= max(4.0 * 1.4826 * mad, config.planarity_tol)
    if used.sum() >= 3:
        normal, offset = _fit_plane(triangulated[used])
    else:
        used = measured
    residual = triangulated[used] @ normal - offset
    rms = float(np.sqrt(np.mean(residual**2)))
    if origins0 is None:
        points_world = np.array(triangulated)
    else:
        denom = dirs0 @ normal
        if np.any(np.abs(denom) < 1e-9):
            raise PlannerError("parallax: the fitted plane contains a viewing ray of camera 0")
        points_world = origins0 + ((offset - origins0 @ normal) / denom)[:, None] * dirs0
    tilt = float(np.arccos(np.clip(normal[2], -1.0, 1.0)))
    for arr in (heights, normal, points_world):
        arr.setflags(write=False)
    return ParallaxResult(
        heights=heights,
        plane_normal=normal,
        plane_offset=float(offset),
        rms_residual=rms,
        is_planar=rms <= config.planarity_tol,
        tilt=tilt,
        is_level=tilt <= config.level_tol,
        height=float(points_world[:, 2].mean()),
        points_world=points_world,
        n_used=int(used.sum()),
        n_dropped=int(len(triangulated) - used.sum()),
    )
