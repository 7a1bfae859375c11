"""Tracking a planned outline in live images: rigid registration frame to frame, and a
constant-velocity filter that predicts where it will be.

`OutlineTracker` holds the reference outline the grasp was planned on (world x, y [m]);
`OutlineTracker.track` registers it onto a newly seen outline (possibly cut by the image
border: only the seen points are matched, each to its nearest reference point, so a
partial view pulls the pose only where it sees the outline) by point-to-line ICP (each
seen point's distance along the matched reference point's normal, linearised and solved
by least squares; the reference is an ordered closed outline) started from the predicted
pose; the residual is that distance's RMS. The pose (theta, tx,
ty) maps reference to world: p_world = R(theta) p_ref + t. A grasp tracked this way keeps
its contact pair (the same two reference points, moved).

`ConstantVelocityFilter` fits a straight line in time through the measurements of the last
``window`` seconds (least squares per component): for a target moving at constant
velocity its prediction is exact, noise averages out over the window, and a push becomes
a new constant velocity one window after it.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from symgrasp.planner.errors import PlannerError

ICP_ITERATIONS = 20
REFERENCE_POINTS = 240  # reference outline resampled to at most this many points
MIN_SEEN_POINTS = 12  # fewer seen points than this cannot be registered


@dataclass(frozen=True)
class Pose2D:
    """A rigid motion of the plane: p' = R(theta) p + t.

    Attributes:
        theta: rotation [rad].
        t: translation [m], shape (2,).
    """

    theta: float
    t: np.ndarray

    @property
    def R(self) -> np.ndarray:
        """The rotation matrix, (2, 2)."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        return np.array([[c, -s], [s, c]])

    def apply(self, p: np.ndarray) -> np.ndarray:
        """Points (N, 2) or one point (2,) moved [m]."""
        return np.asarray(p, dtype=float) @ self.R.T + self.t

    @property
    def vector(self) -> np.ndarray:
        """(theta, tx, ty), shape (3,)."""
        return np.array([self.theta, *self.t])

    @staticmethod
    def from_vector(v: np.ndarray) -> Pose2D:
        """From (theta, tx, ty)."""
        return Pose2D(float(v[0]), np.asarray(v[1:3], dtype=float))


IDENTITY = Pose2D(0.0, np.zeros(2))


@dataclass(frozen=True)
class TrackResult:
    """One registration: the pose, its RMS residual [m] and the points it matched."""

    pose: Pose2D
    rms: float
    n_points: int


class OutlineTracker:
    """Registers a reference outline onto seen outlines, frame after frame.

    Args:
        reference: the outline planned on, world x, y [m], shape (N, 2).
    """

    def __init__(self, reference: np.ndarray):
        ref = np.asarray(reference, dtype=float)
        if ref.ndim != 2 or ref.shape[1] != 2 or len(ref) < MIN_SEEN_POINTS:
            raise PlannerError(f"a reference outline of shape (N >= 12, 2), got {ref.shape}")
        step = max(1, len(ref) // REFERENCE_POINTS)
        self.reference = ref[::step]
        self.centroid = self.reference.mean(axis=0)
        tangent = np.roll(self.reference, -1, axis=0) - np.roll(self.reference, 1, axis=0)
        normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
        self.normals = normal / np.linalg.norm(normal, axis=1, keepdims=True)
        self.tree = cKDTree(self.reference)

    def track(self, seen: np.ndarray, guess: Pose2D) -> TrackResult:
        """The pose taking the reference onto the seen points, started from ``guess``.

        Args:
            seen: seen outline points, world x, y [m], shape (M, 2) (a part of the outline
                is enough).
            guess: the predicted pose.

        Raises:
            PlannerError: fewer than `MIN_SEEN_POINTS` points.
        """
        seen = np.asarray(seen, dtype=float)
        if len(seen) < MIN_SEEN_POINTS:
            raise PlannerError(f"{len(seen)} outline points seen, need {MIN_SEEN_POINTS}")
        theta, t = guess.theta, guess.t.copy()
        for _ in range(ICP_ITERATIONS):
            pose = Pose2D(theta, t)
            back = (seen - t) @ pose.R  # seen points in the reference frame
            _, nearest = self.tree.query(back)
            q = pose.apply(self.reference[nearest])  # matched reference points, world
            m = self.normals[nearest] @ pose.R.T  # their normals, world
            c = q.mean(axis=0)
            # point-to-line: (q + d_theta J (q - c) + d_t - s) . m = 0, least squares
            jq = np.column_stack([-(q[:, 1] - c[1]), q[:, 0] - c[0]])
            A = np.column_stack([np.sum(jq * m, axis=1), m])
            b = -np.sum((q - seen) * m, axis=1)
            (d_theta, dx, dy), *_ = np.linalg.lstsq(A, b, rcond=None)
            turn = Pose2D(float(d_theta), np.zeros(2))
            theta, t = theta + float(d_theta), turn.apply(t - c) + c + np.array([dx, dy])
            if abs(d_theta) < 1e-10 and np.hypot(dx, dy) < 1e-10:
                break
        pose = Pose2D(theta, t)
        back = (seen - t) @ pose.R
        _, nearest = self.tree.query(back)
        along = np.sum((back - self.reference[nearest]) * self.normals[nearest], axis=1)
        rms = float(np.sqrt(np.mean(along**2)))
        return TrackResult(pose, rms, len(seen))


class ConstantVelocityFilter:
    """Least-squares constant-velocity fit of a vector signal over a sliding window.

    Args:
        window: the time span kept [s].
        dim: the signal's dimension.
    """

    def __init__(self, window: float, dim: int = 3):
        self.window = float(window)
        self.dim = dim
        self._samples: deque[tuple[float, np.ndarray]] = deque()
        self._fit: tuple[float, np.ndarray, np.ndarray] | None = None  # `estimate`, until changed

    def __len__(self) -> int:
        return len(self._samples)

    def update(self, t: float, x: np.ndarray) -> None:
        """Add a measurement ``x`` (dim,) at time ``t`` [s]; drop those older than the window."""
        self._samples.append((float(t), np.asarray(x, dtype=float).copy()))
        self._fit = None
        while self._samples and self._samples[0][0] < t - self.window - 1e-9:
            self._samples.popleft()

    def reset(self, t: float, x: np.ndarray) -> None:
        """Forget every measurement; start again from ``x`` at ``t`` (a surprise)."""
        self._samples.clear()
        self.update(t, x)

    def estimate(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(t_ref, x at t_ref, velocity) of the line fitted through the window; t_ref is
        the window's mean time. One sample: that sample and zero velocity.

        Raises:
            PlannerError: no measurement yet.
        """
        if self._fit is not None:
            return self._fit
        if not self._samples:
            raise PlannerError("no measurement to predict from")
        times = np.array([s[0] for s in self._samples])
        values = np.stack([s[1] for s in self._samples])
        t_ref = float(times.mean())
        mean = values.mean(axis=0)
        dt = times - t_ref
        spread = float(dt @ dt)
        velocity = np.zeros(self.dim) if spread <= 0 else dt @ (values - mean) / spread
        mean.setflags(write=False)
        velocity.setflags(write=False)
        self._fit = (t_ref, mean, velocity)  # kept until the next update or reset
        return self._fit

    def predict(self, t: float) -> np.ndarray:
        """The signal predicted at time ``t`` [s], shape (dim,)."""
        t_ref, x, v = self.estimate()
        return x + v * (t - t_ref)

    def velocity(self) -> np.ndarray:
        """The fitted velocity, shape (dim,) [units/s]."""
        return self.estimate()[2]

    def residual(self) -> np.ndarray:
        """Each component's largest distance of a measurement in the window from the
        fitted line, shape (dim,) [units] (0 for a constant velocity: the motion is steady)."""
        t_ref, x, v = self.estimate()
        times = np.array([s[0] for s in self._samples])
        values = np.stack([s[1] for s in self._samples])
        return np.max(np.abs(values - x - np.outer(times - t_ref, v)), axis=0)
