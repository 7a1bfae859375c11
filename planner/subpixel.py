"""Sub-pixel boundaries of traced silhouette chains (step 4 of
`symgrasp.planner.silhouette`).

Each traced boundary point is moved along its normal to the peak of the colour-gradient
magnitude of the full-resolution image (smoothed by ``refine_sigma_px`` around the object),
sampled on a profile of +-``refine_radius_px`` and located by parabolic interpolation.
Pixels throughout.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import cv2
import numpy as np

from symgrasp.planner.shapes import signed_area

if TYPE_CHECKING:
    from symgrasp.planner.silhouette import SilhouetteConfig


def refine_to_edge(
    image: np.ndarray, points: np.ndarray, config: SilhouetteConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Move points (N, 2) along their normals to the colour-gradient peak of the RGB uint8
    image (H, W, 3); returns (points, ok)."""
    radius = config.refine_radius_px
    # Smooth (in 2-D, so noise also averages along the edge) only around the points.
    pad = int(np.ceil(radius + 4 * config.refine_sigma_px)) + 2
    lo = np.maximum(np.floor(points.min(axis=0)).astype(int) - pad, 0)
    hi = np.minimum(np.ceil(points.max(axis=0)).astype(int) + pad + 1, image.shape[1::-1])
    crop = image[lo[1] : hi[1], lo[0] : hi[0]].astype(np.float32)
    crop = cv2.GaussianBlur(crop, (0, 0), config.refine_sigma_px)
    ext = np.concatenate([points[-3:], points, points[:3]])
    kernel = np.array([1, 4, 6, 4, 1], float) / 16
    smooth = np.stack([np.convolve(ext[:, k], kernel, mode="same")[3:-3] for k in (0, 1)], 1)
    tangent = np.roll(smooth, -1, axis=0) - np.roll(smooth, 1, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    step = 0.5
    offsets = np.arange(-radius, radius + step / 2, step)  # (K,)
    samples = (points - lo)[:, None, :] + offsets[None, :, None] * normal[:, None, :]  # (N, K, 2)
    maps = samples.astype(np.float32)
    profile = cv2.remap(
        crop, maps[..., 0], maps[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )  # (N, K, 3)
    g = np.array([1.0, 4.0, 6.0, 4.0, 1.0], np.float32) / 16  # ~Gaussian, sigma 1 sample
    profile = cv2.filter2D(profile, -1, g[None, :], borderType=cv2.BORDER_REPLICATE)
    grad = np.linalg.norm(np.diff(profile, axis=1), axis=2)  # (N, K-1) at mid-offsets
    j = np.argmax(grad, axis=1)
    ok = (j > 0) & (j < grad.shape[1] - 1)
    jc = np.clip(j, 1, grad.shape[1] - 2)
    rows = np.arange(len(points))
    g0, g1, g2 = grad[rows, jc - 1], grad[rows, jc], grad[rows, jc + 1]
    denom = g0 - 2 * g1 + g2
    delta = np.where(denom < 0, 0.5 * (g0 - g2) / np.where(denom < 0, denom, -1.0), 0.0)
    offset = offsets[0] + step * (jc + 0.5 + np.clip(delta, -0.5, 0.5))
    return points + offset[:, None] * normal, ok


def subpixel_boundary(img, chain, scale, config) -> tuple[np.ndarray, float]:
    """Sub-pixel boundary of a traced chain (K, 1, 2) and its signed area [px^2].

    Where the refinement folds the boundary (an object so thin that the search profile
    of one edge reaches the other: the refined area under half the traced one), the
    traced pixel chain itself is the boundary.
    """
    traced = chain[:, 0, :].astype(float) * scale
    refined, ok = refine_to_edge(img, traced, config)
    if ok.mean() >= 0.5:
        refined = refined[ok]
    area = signed_area(refined)
    if abs(area) < 0.5 * abs(signed_area(traced)):
        return traced, signed_area(traced)
    return refined, area
