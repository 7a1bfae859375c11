"""The object's relief from one depth image: its top surface, its column, its centre of mass.

A camera looking down at an object on a table sees its top surface: the depth of each
pixel inside the silhouette puts a world point on it (`relief_from_depth`). The column
model fills the space under that surface down to the table; it is what the robot can
know of the object's volume without looking under it (overhangs count as solid). Its
centroid is the centre of mass of a uniform object of that shape:

    c_xy = sum_i h_i a_i p_i / sum_i h_i a_i
    c_z = table + sum_i (h_i^2 / 2) a_i / sum_i h_i a_i

with h_i the height of pixel i's surface point p_i above the table and a_i the horizontal
area that pixel covers there. For a pinhole camera of focal lengths (fx, fy), a ray at
angle alpha from the optical axis meets a horizontal surface at depth Z (along the axis)
over

    a = Z^2 cos(alpha) / (fx fy |d_z|)

square metres, d the ray's unit direction (Z^2 / (fx fy) looking straight down). Where the
silhouette's area centroid takes a thin flat lobe as heavy as the thick body, the column
weighs each by its height: on the lobed 3-D solids of `symgrasp.sim.novel3d` the area
centroid was off the true centre of mass by several millimetres, the whole tolerance of a
grasp near the friction limit (docs/RESULTS.md, issue 23).

Depths are along the optical axis [m] (the wrist camera's `render` convention; 0, NaN or
infinite readings are skipped); pixels (u, v) as everywhere (`symgrasp.planner`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError

EDGE_ERODE = 1  # pixels dropped inside the silhouette's edge (they mix object and table) [px]
MIN_PIXELS = 10  # fewest measured pixels of a relief


@dataclass(frozen=True, eq=False)
class Relief:
    """An object's top surface seen from above.

    Attributes:
        points: world points of the surface [m], shape (N, 3).
        areas: horizontal area each point stands for [m^2], shape (N,).
        table_height: world z of the table top [m].
    """

    points: np.ndarray
    areas: np.ndarray
    table_height: float

    @property
    def heights(self) -> np.ndarray:
        """Each point's height above the table [m], >= 0, shape (N,)."""
        return np.maximum(self.points[:, 2] - self.table_height, 0.0)

    def centre_of_mass(self) -> np.ndarray:
        """The column model's centroid (module doc), world [m], shape (3,).

        Raises:
            PlannerError: when no point stands above the table.
        """
        w = self.heights * self.areas
        total = float(w.sum())
        if not total > 0:
            raise PlannerError("the relief has no point above the table")
        xy = (w[:, None] * self.points[:, :2]).sum(axis=0) / total
        z = self.table_height + float((0.5 * self.heights**2 * self.areas).sum()) / total
        return np.array([xy[0], xy[1], z])

    def volume(self) -> float:
        """The column model's volume [m^3]."""
        return float((self.heights * self.areas).sum())


def relief_from_depth(
    depth: np.ndarray,
    camera: PinholeCamera,
    boundary_px: np.ndarray,
    table_height: float,
) -> Relief:
    """The top surface inside a silhouette from a depth image.

    Args:
        depth: depth along the optical axis [m], shape (H, W).
        camera: the camera that took it (intrinsics and pose).
        boundary_px: the silhouette's boundary in that image, closed polyline (N, 2) [px].
        table_height: world z of the table top [m].

    Raises:
        PlannerError: fewer than `MIN_PIXELS` measured pixels inside the boundary.
    """
    depth = np.asarray(depth, dtype=float)
    if depth.ndim != 2:
        raise PlannerError(f"depth must be an (H, W) image, got shape {depth.shape}")
    mask = np.zeros(depth.shape, np.uint8)
    cv2.fillPoly(mask, [np.round(np.asarray(boundary_px)).astype(np.int32)], 1)
    if EDGE_ERODE:
        mask = cv2.erode(mask, np.ones((2 * EDGE_ERODE + 1,) * 2, np.uint8))
    v, u = np.nonzero(mask)
    z_opt = depth[v, u]
    good = np.isfinite(z_opt) & (z_opt > 0)
    if good.sum() < MIN_PIXELS:
        raise PlannerError(
            f"the depth image measures {int(good.sum())} pixels inside the silhouette"
        )
    uv = np.column_stack([u[good], v[good]]).astype(float)
    z_opt = z_opt[good]
    origins, dirs = camera.backproject(uv)
    forward = -camera.R_world_cam[:, 2]  # the optical axis in the world (looking along -z)
    cos_alpha = dirs @ forward
    points = origins + (z_opt / cos_alpha)[:, None] * dirs
    fx, fy = camera.focal
    areas = z_opt**2 * cos_alpha / (fx * fy * np.maximum(np.abs(dirs[:, 2]), 1e-9))
    return Relief(points, areas, float(table_height))


def relief_centre(relief: Relief) -> np.ndarray | None:
    """The column model's centre of mass seen from above [m], shape (2,), or None when the
    relief stands nowhere above the table."""
    try:
        return relief.centre_of_mass()[:2]
    except PlannerError:
        return None
