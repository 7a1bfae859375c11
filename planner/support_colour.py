"""The colour of a support surface fitted on pixels known to be support, and how far every
pixel is from it.

Where `symgrasp.planner.table_model` must guess the table from the image border, here the
support's pixels are given (the depth's plane inliers, or the board found by
`symgrasp.planner.support_surface`). The model is the same kind: a quadratic colour per
channel over the image (a board lit unevenly), fitted by least squares to a subsample of
the given pixels and refitted once without those over the threshold (objects' spill,
specular spots); the distance of a pixel to it tolerates shadows and highlights (the
pixel may be the model colour scaled by a ratio in ``shadow_ratio``); the threshold is the
robust noise of that distance on the support pixels (median + ``noise_factor`` x 1.4826
MAD), never under ``min_contrast``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.errors import PlannerError

FIT_PIXELS = 6000  # subsample of the support pixels the model is fitted to
MIN_PIXELS = 30  # fewer support pixels hold no model


@dataclass(frozen=True)
class SupportColourConfig:
    """Tuning of `fit_support_colour`.

    Attributes:
        shadow_ratio: (low, high) brightness ratios of the model colour still counted as
            support.
        noise_factor: threshold = median + noise_factor * 1.4826 * MAD of the support's
            distances.
        min_contrast: lowest threshold [grey levels].
    """

    shadow_ratio: tuple[float, float] = (0.45, 1.12)
    noise_factor: float = 4.0
    min_contrast: float = 18.0


def _features(u: np.ndarray, v: np.ndarray, width: int, height: int) -> np.ndarray:
    x = 2.0 * u / max(width - 1, 1) - 1.0
    y = 2.0 * v / max(height - 1, 1) - 1.0
    return np.stack([np.ones_like(x), x, y, x * x, x * y, y * y], axis=-1)


@dataclass(frozen=True, eq=False)
class SupportColour:
    """A fitted support colour model.

    Attributes:
        coefficients: quadratic model, (6, 3): per channel, of (1, x, y, x^2, xy, y^2) with
            x, y the pixel coordinates mapped to [-1, 1].
        threshold: distance over which a pixel is not support [grey levels].
        config: the tuning it was fitted with.
    """

    coefficients: np.ndarray
    threshold: float
    config: SupportColourConfig

    def colour(self, width: int, height: int) -> np.ndarray:
        """The model colour at every pixel, float32 (height, width, 3)."""
        x = np.linspace(-1.0, 1.0, width, dtype=np.float32)[None, :]
        y = np.linspace(-1.0, 1.0, height, dtype=np.float32)[:, None]
        planes = []
        for a, b, c, d, e, f in self.coefficients.T.astype(np.float32):
            planes.append(a + b * x + c * y + d * x * x + e * x * y + f * y * y)
        return np.stack(planes, axis=-1)

    def distance(self, image: np.ndarray) -> np.ndarray:
        """Shadow-tolerant distance of each pixel of an RGB image (H, W, 3) to the model,
        float32 (H, W) [grey levels]."""
        height, width = image.shape[:2]
        return _distance(image.astype(np.float32), self.colour(width, height), self.config)


def _distance(pixels: np.ndarray, model: np.ndarray, config: SupportColourConfig) -> np.ndarray:
    """|I - k T| with k = clip(I.T / T.T, shadow_ratio), over the last axis (size 3)."""
    i = [pixels[..., c] for c in range(3)]
    t = [model[..., c] for c in range(3)]
    dot = i[0] * t[0] + i[1] * t[1] + i[2] * t[2]
    norm2 = np.maximum(t[0] * t[0] + t[1] * t[1] + t[2] * t[2], 1e-6)
    k = np.clip(dot / norm2, *config.shadow_ratio)
    d = [i[c] - k * t[c] for c in range(3)]
    return np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])


def fit_support_colour(
    image: np.ndarray,
    support: np.ndarray,
    config: SupportColourConfig = SupportColourConfig(),
    seed: int = 0,
) -> SupportColour:
    """The support's colour model (module docstring).

    Args:
        image: RGB image (H, W, 3), uint8 or float.
        support: pixels known to be support, bool (H, W).
        config: ratios and thresholds.
        seed: seed of the subsample.

    Raises:
        PlannerError: fewer than `MIN_PIXELS` support pixels.
    """
    height, width = image.shape[:2]
    v, u = np.nonzero(support)
    if len(u) < MIN_PIXELS:
        raise PlannerError(f"no support colour: only {len(u)} support pixel(s)")
    if len(u) > FIT_PIXELS:
        pick = np.random.default_rng(seed).choice(len(u), FIT_PIXELS, replace=False)
        u, v = u[pick], v[pick]
    features = _features(u.astype(float), v.astype(float), width, height)
    pixels = image[v, u].astype(float)
    keep = np.ones(len(u), bool)
    for _ in range(2):
        a, b = features[keep], pixels[keep]
        coefficients = np.linalg.solve(a.T @ a + 1e-9 * np.eye(6), a.T @ b)  # 6 x 6 normal eqs
        dist = _distance(pixels, features @ coefficients, config)
        med = float(np.median(dist[keep]))
        mad = float(np.median(np.abs(dist[keep] - med)))
        threshold = max(med + config.noise_factor * 1.4826 * mad, config.min_contrast)
        keep = dist <= threshold
        if keep.sum() < MIN_PIXELS:
            break
    coefficients.setflags(write=False)
    return SupportColour(coefficients=coefficients, threshold=threshold, config=config)
