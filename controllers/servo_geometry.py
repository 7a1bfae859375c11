"""The closed loop's geometry on the table plane (`symgrasp.controllers.servo`): a grasp
moved by a tracked rigid motion, the far side of an outline from the camera, sightings of
a centroid moved from the table to the contour's height, when a moving point leaves a
circle."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from symgrasp.controllers.state import WorldGrasp
from symgrasp.planner.tracking import Pose2D

# Sightings of the object's centroid: (time [s], the camera's position (3,) [m], where the
# ray through the silhouette's centroid meets the table (2,) [m]).
Sightings = list[tuple[float, np.ndarray, np.ndarray]]


def far_side(outline: np.ndarray, nadir: np.ndarray) -> np.ndarray:
    """Which points of a closed outline (N, 2) [m] face away from the point under the
    camera ``nadir`` (2,) [m]: their outward normal points away from it, (N,) bool."""
    tangent = np.roll(outline, -1, axis=0) - np.roll(outline, 1, axis=0)
    x, y = outline[:, 0], outline[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    outward = np.column_stack([tangent[:, 1], -tangent[:, 0]]) * np.sign(area)
    return np.sum(outward * (outline - nadir), axis=1) > 0


def sightings_at(sightings: Sightings, height: float, table_z: float) -> list:
    """Each sighting's ray moved from the table to the plane at ``height`` [m] (the
    extremal contour's): [(time [s], point (2,) [m])] (a tall object's centroid seen from a
    moving camera lies on the table at a place that moves with the camera)."""
    out = []
    for t, camera, xy in sightings:
        s = (camera[2] - height) / (camera[2] - table_z)
        out.append((t, camera[:2] + s * (np.asarray(xy) - camera[:2])))
    return out


def moved_grasp(grasp: WorldGrasp, pose: Pose2D) -> WorldGrasp:
    """A world grasp carried by a rigid motion of the table plane (heights kept)."""

    def move(p: np.ndarray) -> np.ndarray:
        return np.array([*pose.apply(p[:2]), p[2]])

    axis = None if grasp.axis_xy is None else pose.apply(grasp.axis_xy[:2])
    return replace(
        grasp,
        p1_world=move(grasp.p1_world),
        p2_world=move(grasp.p2_world),
        closing=float(grasp.closing + pose.theta),
        axis_xy=axis,
    )


def leaving_time(p: np.ndarray, v: np.ndarray, radius: float) -> float:
    """When a point at ``p`` (2,) [m] moving at ``v`` (2,) [m/s] leaves the circle of
    ``radius`` [m] about the origin [s] (0 outside it, inf when still)."""
    a, b, c = float(v @ v), float(p @ v), float(p @ p - radius * radius)
    if c >= 0.0:
        return 0.0
    if a <= 0.0:
        return np.inf
    return float((-b + np.sqrt(b * b - a * c)) / a)
