"""Planners written outside the project, for the plug-in tests (`--planner module:attr`).

`Centroid` is the README's example: jaws through the silhouette's centroid on the table,
closing across the outline's narrower world axis. Each plug-in remembers what it returned
(`PLANNED`), so a test can check that the episode executed exactly that grasp.
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.baselines import pca_grasp
from symgrasp.planner.protocol import Observation, PlanarGrasp
from symgrasp.planner.silhouette import find_silhouettes

PLANNED: list = []  # every grasp a plug-in here returned, in order
NOT_A_PLANNER = 42


class Centroid:
    """Close through the centroid, across the narrower of the world x and y extents."""

    def plan(self, obs: Observation) -> list[PlanarGrasp]:
        sil = find_silhouettes(obs.image)[0]
        table = obs.camera.intersect_plane  # pixels -> points on the plane z = given
        xy = table(sil.boundary, obs.table_height)[:, :2]
        centre = table(sil.centroid[None], obs.table_height)[0, :2]
        extent = {yaw: np.ptp(xy @ [np.cos(yaw), np.sin(yaw)]) for yaw in (0.0, np.pi / 2)}
        yaw = min(extent, key=extent.get)
        grasp = PlanarGrasp.from_pose(*centre, yaw, extent[yaw], kind="centroid")
        PLANNED.append(grasp)
        return [grasp]


class SeededPca:
    """A contour-level plug-in class taking the episode's seed: the PCA baseline."""

    def __init__(self, seed: int):
        self.seed = seed

    def __call__(self, contour, gripper, mu):
        grasp = pca_grasp(contour, gripper)
        PLANNED.append((self.seed, grasp))
        return grasp


def nothing(observation: Observation) -> list[PlanarGrasp]:
    """An image-level function that never finds a grasp."""
    return []


def broken(contour, gripper, mu):
    """A contour-level function with a bug."""
    raise ValueError("the plug-in's own bug")


def confused(observation: Observation):
    """An image-level function returning something that is not a grasp."""
    return ["a grasp, honestly"]
