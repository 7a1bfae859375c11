"""The table's colour model: what in a wrist image is table, and how far each pixel is from it.

A quadratic colour per channel over the image (a table lit unevenly, a broad shadow), fitted
on the image border and then on every pixel it classifies as table; the distance of a pixel
to it tolerates shadows and highlights (the pixel may be the table colour scaled by a ratio
in ``config.shadow_ratio``). `symgrasp.planner.silhouette` thresholds this distance.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import cv2
import numpy as np

from symgrasp.planner.errors import PlannerError

if TYPE_CHECKING:
    from symgrasp.planner.silhouette import SilhouetteConfig


def _table_model(x: np.ndarray, y: np.ndarray, model: np.ndarray) -> list[np.ndarray]:
    """Quadratic table colour per channel on the grid x (W,) by y (H,), in [-1, 1].

    With coefficients (a, b, c, d, e, f) of (1, x, y, x^2, xy, y^2), a channel is
    [1, y, y^2] @ [[a, b, d], [c, e, 0], [f, 0, 0]] @ [1, x, x^2]^T.
    """
    powers_x = np.stack([np.ones_like(x), x, x * x], axis=1)  # (W, 3)
    powers_y = np.stack([np.ones_like(y), y, y * y], axis=1)  # (H, 3)
    planes = []
    for a, b, c, d, e, f in model.T:
        coefficients = np.array([[a, b, d], [c, e, 0.0], [f, 0.0, 0.0]], dtype=x.dtype)
        planes.append(powers_y @ coefficients @ powers_x.T)
    return planes


def _distance(channels: list[np.ndarray], table: list[np.ndarray], ratio_range) -> np.ndarray:
    """|I - k T| with k = clip(I.T / T.T, ratio_range), per pixel."""
    dot = sum(i * t for i, t in zip(channels, table, strict=True))
    norm2 = np.maximum(sum(t * t for t in table), 1e-6)
    k = np.clip(dot / norm2, *ratio_range)
    return np.sqrt(sum((i - k * t) ** 2 for i, t in zip(channels, table, strict=True)))


def _border_mask(shape: tuple[int, int], border_px: int) -> np.ndarray:
    height, width = shape
    b = max(1, min(border_px, min(height, width) // 8))
    border = np.zeros((height, width), bool)
    border[:b] = border[-b:] = True
    border[:, :b] = border[:, -b:] = True
    return border


def _fit_table(features, values, grid, xs, ys, border, first, config):
    """Three passes of the table model on the 4-pixel grid: the first fits the border strip
    (or is ``first``, a given model), the next two every grid pixel classified as table.

    Returns:
        (model coefficients (6, 3), threshold on the shadow-tolerant distance).
    """
    fit_mask = border
    model = first
    for k in range(3):
        if k > 0 or model is None:
            if fit_mask.sum() < 12:
                raise PlannerError("no object found in the image: no table visible at the border")
            a = features[fit_mask]
            model = np.linalg.solve(a.T @ a, a.T @ values[fit_mask])  # 6 x 6 normal equations
        dist = _distance(grid, _table_model(xs, ys, model.astype(np.float32)), config.shadow_ratio)
        d_border = dist[border]
        med = np.median(d_border)
        thresh = max(
            float(med + config.noise_factor * 1.4826 * np.median(np.abs(d_border - med))),
            config.min_contrast,
        )
        fit_mask = dist <= thresh
    return model, thresh


def table_distance(img: np.ndarray, config: SilhouetteConfig) -> tuple[np.ndarray, float]:
    """Shadow-tolerant colour distance to the fitted table model, and its threshold.

    The model is fitted on a 4-pixel grid (`_fit_table`): first to the border strip, then
    twice to every grid pixel classified as table; started again from the border's median
    colour when its threshold exceeds ``config.max_table_threshold``; the distance is then
    evaluated everywhere.
    """
    height, width = img.shape[:2]
    x = np.linspace(-1.0, 1.0, width, dtype=np.float32)
    y = np.linspace(-1.0, 1.0, height, dtype=np.float32)
    sub = (slice(None, None, 4), slice(None, None, 4))
    xs, ys = x[sub[1]], y[sub[0]]
    yy, xx = np.meshgrid(ys, xs, indexing="ij")
    features = np.stack([np.ones_like(xx), xx, yy, xx * xx, xx * yy, yy * yy], axis=-1)
    values = np.ascontiguousarray(img[sub])
    grid = list(cv2.split(values))
    border = _border_mask(img.shape[:2], max(config.border_px, 4))[sub]
    # Quadratic fits, the first to the border strip. When the border is mostly objects (a
    # cluttered table: objects cut by the border pull the quadratic off the table colour,
    # threshold 169 grey levels, nothing found among six objects) the fit starts over from
    # the border's median colour instead.
    start = np.zeros((features.shape[-1], values.shape[-1]))
    start[0] = np.median(values[border], axis=0)
    for first in (None, start):
        model, thresh = _fit_table(features, values, grid, xs, ys, border, first, config)
        if thresh <= config.max_table_threshold:
            break
    channels = list(cv2.split(img))
    table = _table_model(x, y, model.astype(np.float32))
    return _distance(channels, table, config.shadow_ratio), thresh
