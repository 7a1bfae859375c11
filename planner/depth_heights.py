"""The extremal contour's heights from one depth image, for an object that may be moving.

Parallax (`symgrasp.planner.parallax`) needs the object still while the camera moves; on a
belt the object moves as far as the camera between views. One depth image taken with the
colour image has no such need: each silhouette point's height is that of the nearest
surface the depth camera sees within `NEIGHBOURHOOD` pixels of it (the object's rim, not
the table behind it), taken along that pixel's ray. The result has the form of a parallax
result (a level plane at the median height), so the grasp sequence's world contour
(`symgrasp.controllers.looking.Looking.world_contour`) uses it unchanged.
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.parallax import ParallaxConfig, ParallaxResult

NEIGHBOURHOOD = 1  # half-size of the window searched for the rim's depth [px]
DEFAULT_CONFIG = ParallaxConfig()


def heights_from_depth(
    boundary: np.ndarray,
    camera: PinholeCamera,
    depth: np.ndarray,
    config: ParallaxConfig = DEFAULT_CONFIG,
) -> ParallaxResult:
    """Heights of a silhouette's boundary points from a depth image taken with it.

    Args:
        boundary: the silhouette's points (u, v) [px], shape (N, 2).
        camera: the camera of the image (its pose and intrinsics).
        depth: depth along the optical axis [m], shape (H, W); 0 or non-finite: none.
        config: the planarity and level tolerances.

    Returns:
        A level plane result: ``heights`` (N,) world z [m] (NaN where no depth),
        ``points_world`` the points on the plane at the median height.

    Raises:
        PlannerError: fewer than 3 points have a depth.
    """
    boundary = np.asarray(boundary, dtype=float)
    h, w = depth.shape
    r = NEIGHBOURHOOD
    cols = np.clip(np.rint(boundary[:, 0] - 0.5).astype(int), 0, w - 1)
    rows = np.clip(np.rint(boundary[:, 1] - 0.5).astype(int), 0, h - 1)
    padded = np.pad(np.where(np.isfinite(depth) & (depth > 0), depth, np.inf), r, "edge")
    near = np.full(len(boundary), np.inf)
    for dv in range(2 * r + 1):
        for du in range(2 * r + 1):
            near = np.minimum(near, padded[rows + dv, cols + du])
    origins, dirs = camera.backproject(boundary)
    forward = -camera.R_world_cam[:, 2]  # the optical axis in the world
    along = near / (dirs @ forward)
    heights = np.where(np.isfinite(along), origins[:, 2] + along * dirs[:, 2], np.nan)
    used = np.isfinite(heights)
    if used.sum() < 3:
        raise PlannerError(f"{int(used.sum())} silhouette points have a depth, need 3")
    height = float(np.median(heights[used]))
    rms = float(np.sqrt(np.mean((heights[used] - height) ** 2)))
    return ParallaxResult(
        heights=heights,
        plane_normal=np.array([0.0, 0.0, 1.0]),
        plane_offset=height,
        rms_residual=rms,
        is_planar=rms <= config.planarity_tol,
        tilt=0.0,
        is_level=True,
        height=height,
        points_world=camera.intersect_plane(boundary, height),
        n_used=int(used.sum()),
        n_dropped=int((~used).sum()),
    )
