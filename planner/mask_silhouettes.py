"""Silhouettes of a binary object mask, their outlines refined in the colour image where a
colour edge is there to refine them.

The depth of an RGB-D frame (`symgrasp.planner.rgbd_objects`) and a support surface found
by colour (`symgrasp.planner.support_surface`) both end in a mask of objects at some
working resolution. Its regions are traced (``cv2.findContours``, ``RETR_CCOMP``: outer
boundaries and their holes), scaled to full resolution and moved half a working pixel
outwards (a traced chain runs through the outermost object pixels' centres, half a pixel
inside the mask's edge). Each point is then moved along its normal to the peak of the
colour-gradient magnitude (the image smoothed by ``refine_sigma_px``) within
``refine_radius_px``, parabolically interpolated -- but only where that peak is a real edge
(at least ``edge_threshold`` grey levels per pixel, inside the search profile): a depth
edge with no colour edge (a grey box on a grey table) keeps its traced place. The moves
are median-filtered along the outline, so one stray edge does not kink it.

Results are `symgrasp.planner.silhouette.Silhouette`, ordered by area, largest first, with
the orientation conventions documented there (outer boundaries counter-clockwise in
(u, v), holes clockwise).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from symgrasp.planner.shapes import polygon_centroid, signed_area
from symgrasp.planner.silhouette import Silhouette

PROFILE_STEP_PX = 0.5  # sampling of the search profile along the normal [px]
MOVE_FILTER = 5  # points in the median filter of the moves along an outline


@dataclass(frozen=True)
class OutlineConfig:
    """Tuning of `silhouettes_from_mask`.

    Attributes:
        min_area_px: smallest object area kept [px^2 at full resolution].
        min_hole_area_px: smallest hole area kept [px^2].
        refine_radius_px: half length of the colour search profile [px].
        refine_sigma_px: Gaussian smoothing of the image for the search [px].
        edge_threshold: least colour-gradient magnitude that moves a point [grey levels
            per px].
    """

    min_area_px: float = 150.0
    min_hole_area_px: float = 150.0
    refine_radius_px: float = 3.0
    refine_sigma_px: float = 1.2
    edge_threshold: float = 10.0


def _normals(points: np.ndarray) -> np.ndarray:
    """Unit normals (N, 2) of a closed polyline, (-t2, t1) of its smoothed tangent."""
    ext = np.concatenate([points[-3:], points, points[:3]])
    kernel = np.array([1, 4, 6, 4, 1], float) / 16
    smooth = np.stack([np.convolve(ext[:, k], kernel, mode="same")[3:-3] for k in (0, 1)], 1)
    tangent = np.roll(smooth, -1, axis=0) - np.roll(smooth, 1, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    return np.column_stack([-tangent[:, 1], tangent[:, 0]])


def edge_strength(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """Colour-gradient magnitude of an RGB image (h, w, 3) smoothed by ``sigma_px``,
    float32 (h, w) [grey levels per px] (Sobel per channel, root of the sum of squares)."""
    smooth = cv2.GaussianBlur(image.astype(np.float32), (0, 0), sigma_px)
    gx = cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    gy = cv2.Sobel(smooth, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    total = cv2.transform(gx * gx + gy * gy, np.ones((1, 3), np.float32))
    return np.sqrt(total)


def refine_outline(image: np.ndarray, points: np.ndarray, config: OutlineConfig) -> np.ndarray:
    """Points (N, 2) [px] of a closed outline in an RGB image (H, W, 3) moved to the
    colour edge along their normals where there is one (module docstring)."""
    radius = config.refine_radius_px
    pad = int(np.ceil(radius + 4 * config.refine_sigma_px)) + 2
    lo = np.maximum(np.floor(points.min(axis=0)).astype(int) - pad, 0)
    hi = np.minimum(np.ceil(points.max(axis=0)).astype(int) + pad + 1, image.shape[1::-1])
    gradient = edge_strength(image[lo[1] : hi[1], lo[0] : hi[0]], config.refine_sigma_px)
    normal = _normals(points)
    offsets = np.arange(-radius, radius + PROFILE_STEP_PX / 2, PROFILE_STEP_PX)  # (K,)
    local = points - lo
    samples = (local[:, None, :] + offsets[None, :, None] * normal[:, None, :]).astype(np.float32)
    profile = cv2.remap(
        gradient,
        samples[..., 0],
        samples[..., 1],
        cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_REPLICATE,
    )  # (N, K)
    j = np.argmax(profile, axis=1)
    rows = np.arange(len(points))
    peak = profile[rows, j]
    ok = (j > 0) & (j < len(offsets) - 1) & (peak >= config.edge_threshold)
    jc = np.clip(j, 1, len(offsets) - 2)
    g0, g1, g2 = profile[rows, jc - 1], profile[rows, jc], profile[rows, jc + 1]
    denom = g0 - 2 * g1 + g2
    delta = np.where(denom < 0, 0.5 * (g0 - g2) / np.where(denom < 0, denom, -1.0), 0.0)
    move = np.where(ok, offsets[0] + PROFILE_STEP_PX * (jc + np.clip(delta, -0.5, 0.5)), 0.0)
    if len(move) >= MOVE_FILTER:
        half = MOVE_FILTER // 2
        move = np.median([np.roll(move, k) for k in range(-half, half + 1)], axis=0)
    return points + move[:, None] * normal


def _outline(chain: np.ndarray, scale: int, image, config: OutlineConfig, hole: bool):
    """A traced chain (K, 1, 2) of the working mask as a full-resolution outline (K, 2)
    [px], refined in ``image`` unless it is None; ``hole``: the chain bounds a hole."""
    points = chain[:, 0, :].astype(float) * scale
    if len(points) >= 3:
        # n = (-t2, t1) points into the polygon when its signed area is positive: move
        # half a working pixel out of the mask (out of an outline, into a hole)
        side = np.sign(signed_area(points)) * (1.0 if hole else -1.0)
        points = points + side * 0.5 * scale * _normals(points)
    return points if image is None else refine_outline(image, points, config)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def silhouettes_from_mask(
    image: np.ndarray,
    mask: np.ndarray,
    scale: int = 1,
    config: OutlineConfig = OutlineConfig(),
    partly: np.ndarray | None = None,
    refine: bool = True,
) -> list[Silhouette]:
    """The silhouettes of an object mask, largest first (module docstring).

    Args:
        image: the full-resolution RGB image (H, W, 3), uint8.
        mask: objects, bool or uint8 at the working resolution (H / scale, W / scale);
            pixel (i, j) of it is pixel (scale i, scale j) of the image.
        scale: working-resolution factor (1 or 2).
        config: sizes and edge thresholds.
        partly: bool at the working resolution, pixels that make a region partly visible
            when it touches them (default: the mask's border rows and columns).
        refine: move the outlines to the colour edges (False: the traced outlines).
    """
    height, width = image.shape[:2]
    source = image if refine else None
    work = np.ascontiguousarray(mask, dtype=np.uint8)
    if partly is None:
        partly = np.zeros(work.shape, bool)
        partly[0], partly[-1], partly[:, 0], partly[:, -1] = True, True, True, True
    chains, hierarchy = cv2.findContours(work, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    hierarchy = hierarchy[0] if hierarchy is not None else np.zeros((0, 4), int)
    found = []
    for index, chain in enumerate(chains):
        if hierarchy[index, 3] >= 0 or len(chain) < 8:
            continue
        if cv2.contourArea(chain) * scale * scale < config.min_area_px:
            continue
        boundary = _outline(chain, scale, source, config, hole=False)
        area = signed_area(boundary)
        if area < 0:
            boundary, area = boundary[::-1].copy(), -area
        if area < config.min_area_px:
            continue
        pts = chain[:, 0, :]
        touches = bool(partly[pts[:, 1], pts[:, 0]].any())
        holes = _holes(chains, hierarchy, index, scale, source, config)
        lo = np.maximum(np.floor(boundary.min(axis=0)).astype(int) - 1, 0)
        hi = np.minimum(np.ceil(boundary.max(axis=0)).astype(int) + 2, [width, height])
        filled = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
        cv2.fillPoly(filled, [np.round((boundary - lo) * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        found.append(
            Silhouette(
                boundary=_frozen(boundary),
                area=float(area),
                centroid=_frozen(polygon_centroid(boundary)),
                box_mask=_frozen(filled.astype(bool)),
                box=(int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])),
                image_size=(width, height),
                touches_border=touches,
                holes=tuple(_frozen(h) for h, _ in holes),
                hole_areas=tuple(a for _, a in holes),
            )
        )
    found.sort(key=lambda s: -s.area)
    return found


def _holes(chains, hierarchy, parent, scale, image, config) -> list[tuple[np.ndarray, float]]:
    """(clockwise refined boundary, area [px^2]) of each hole of outer chain ``parent``
    over ``min_hole_area_px``, largest first."""
    holes = []
    child = hierarchy[parent, 2]
    while child >= 0:
        chain = chains[child]
        child = hierarchy[child, 0]
        if len(chain) < 8 or cv2.contourArea(chain) * scale * scale < config.min_hole_area_px:
            continue
        boundary = _outline(chain, scale, image, config, hole=True)
        area = signed_area(boundary)
        if area > 0:
            boundary, area = boundary[::-1].copy(), -area
        if -area >= config.min_hole_area_px:
            holes.append((boundary, -area))
    return sorted(holes, key=lambda h: -h[1])
