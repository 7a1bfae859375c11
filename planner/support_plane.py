"""The support plane (table, tray, floor) of a depth image, fitted by RANSAC.

Method (`fit_support_plane`): plane hypotheses through three points drawn from a random
subset of the back-projected points (a seeded `numpy.random.Generator`: the same points
and seed give the same plane) are scored by how many points lie within
``coarse_threshold_m`` of them; the best is refitted by least squares (SVD) to its inliers,
and then twice more to the points within ``k_sigma`` robust standard deviations (1.4826
MAD of the inliers' distances, never under ``min_threshold_m``) -- the sensor's own noise
sets the final band. The largest plane wins: on a tabletop that is the support.

Frame (`SupportPlane.T_cam_plane`): the plane frame expressed in the camera's optical frame
(`symgrasp.planner.intrinsics`). Its origin is the foot of the perpendicular from the
camera centre, z the plane's normal pointing towards the camera (up from the table), x
the optical x axis (the image's right) projected onto the plane, y = z cross x. A point's
height above the plane is its plane-frame z: ``normal_opt . p_opt + offset_m``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.errors import PlannerError

SAMPLE_POINTS = 2000  # points scoring the hypotheses
ITERATIONS = 200  # hypotheses (three points each)
COARSE_THRESHOLD_M = 0.015  # inlier band of the hypotheses [m]
MIN_THRESHOLD_M = 0.002  # the final band is never narrower [m]
K_SIGMA = 3.0  # the final band in robust standard deviations
MIN_POINTS = 50  # fewer valid points than this hold no plane


@dataclass(frozen=True, eq=False)
class SupportPlane:
    """A fitted plane in the optical frame.

    Attributes:
        normal_opt: unit normal, pointing from the plane towards the camera, shape (3,).
        offset_m: d in ``normal_opt . p + d`` (the height of p above the plane); the
            camera's own height above the plane, > 0 [m].
        threshold_m: the final inlier band: points within it are on the plane [m].
        residual_m: RMS distance of the inliers to the plane [m].
        inlier_fraction: share of the fitted points that are inliers.
        T_cam_plane: the plane frame in the optical frame (module docstring), (4, 4).
    """

    normal_opt: np.ndarray
    offset_m: float
    threshold_m: float
    residual_m: float
    inlier_fraction: float
    T_cam_plane: np.ndarray

    def heights(self, p_opt: np.ndarray) -> np.ndarray:
        """Heights above the plane [m] of optical-frame points (..., 3); shape (...)."""
        return np.asarray(p_opt) @ self.normal_opt.astype(np.float32) + np.float32(self.offset_m)

    def to_plane(self, p_opt: np.ndarray) -> np.ndarray:
        """Optical-frame points (N, 3) [m] -> plane-frame points (N, 3) [m]."""
        R, t = self.T_cam_plane[:3, :3], self.T_cam_plane[:3, 3]
        return (np.asarray(p_opt, dtype=float).reshape(-1, 3) - t) @ R

    def to_cam(self, p_plane: np.ndarray) -> np.ndarray:
        """Plane-frame points (N, 3) [m] -> optical-frame points (N, 3) [m]."""
        R, t = self.T_cam_plane[:3, :3], self.T_cam_plane[:3, 3]
        return np.asarray(p_plane, dtype=float).reshape(-1, 3) @ R.T + t


def plane_frame(normal_opt: np.ndarray, offset_m: float) -> np.ndarray:
    """T_cam_plane (4, 4) of the plane ``normal . p + offset = 0`` (module docstring)."""
    z = np.asarray(normal_opt, dtype=float)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x) < 1e-6:  # the optical x axis is the normal: use y instead
        x = np.array([0.0, 1.0, 0.0]) - z[1] * z
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = -offset_m * z
    return T


def _least_squares(points: np.ndarray) -> tuple[np.ndarray, float]:
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    normal = vt[2]
    return normal, -float(normal @ centre)


def _oriented(normal: np.ndarray, offset: float) -> tuple[np.ndarray, float]:
    """The same plane with its normal towards the camera centre (offset > 0)."""
    return (normal, offset) if offset > 0 else (-normal, -offset)


def fit_support_plane(
    points_opt: np.ndarray,
    seed: int = 0,
    coarse_threshold_m: float = COARSE_THRESHOLD_M,
    min_threshold_m: float = MIN_THRESHOLD_M,
    k_sigma: float = K_SIGMA,
    iterations: int = ITERATIONS,
) -> SupportPlane:
    """The dominant plane of a point cloud (module docstring).

    Args:
        points_opt: valid optical-frame points (N, 3) [m] (e.g. a subsampled depth image).
        seed: seed of the random hypotheses.
        coarse_threshold_m: inlier band of the hypotheses [m].
        min_threshold_m: narrowest final band [m].
        k_sigma: final band in robust standard deviations of the inliers' distances.
        iterations: number of hypotheses.

    Raises:
        PlannerError: too few points, or no plane through them (all on one line).
    """
    points = np.asarray(points_opt, dtype=np.float64).reshape(-1, 3)
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) < MIN_POINTS:
        raise PlannerError(
            f"no support plane: only {len(points)} valid depth point(s), at least {MIN_POINTS} "
            "needed"
        )
    rng = np.random.default_rng(seed)
    sample = points[rng.choice(len(points), min(SAMPLE_POINTS, len(points)), replace=False)]
    triples = sample[rng.integers(0, len(sample), size=(iterations, 3))]  # (I, 3, 3)
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12
    if not ok.any():
        raise PlannerError("no support plane: the depth points are collinear")
    normals = normals[ok] / norms[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, triples[ok, 0])
    scores = (np.abs(sample @ normals.T + offsets) < coarse_threshold_m).sum(axis=0)
    best = int(np.argmax(scores))
    normal, offset = normals[best], float(offsets[best])
    threshold = coarse_threshold_m
    for _ in range(3):
        inliers = np.abs(points @ normal + offset) < threshold
        if inliers.sum() < 3:
            raise PlannerError("no support plane: too few points on any plane")
        normal, offset = _least_squares(points[inliers])
        signed = points @ normal + offset
        near = signed[np.abs(signed) < threshold]
        sigma = 1.4826 * float(np.median(np.abs(near - np.median(near))))
        threshold = float(np.clip(k_sigma * sigma, min_threshold_m, coarse_threshold_m))
    distance = np.abs(points @ normal + offset)
    inliers = distance < threshold
    normal, offset = _oriented(normal, offset)
    frame = plane_frame(normal, offset)
    for array in (normal, frame):
        array.setflags(write=False)
    return SupportPlane(
        normal_opt=normal,
        offset_m=offset,
        threshold_m=threshold,
        residual_m=float(np.sqrt(np.mean(distance[inliers] ** 2))),
        inlier_fraction=float(inliers.mean()),
        T_cam_plane=frame,
    )
