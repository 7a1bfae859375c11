"""One connected foreground region over-segmented into parts (steps 1 and 2 of
`symgrasp.planner.segmentation`): seeds, then a seeded watershed.

Seeds: strong colour edges and depth steps are removed from the region; the distance
transform of what is left has one dome per convex body, and its high domes (the h-maxima,
`_reconstruct` by dilation) are seeds, as is every piece between the edges that holds no
dome. Regions: a seeded watershed floods the region on a landscape that is high at necks,
on colour edges and on depth steps. Pixels throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from symgrasp.planner.segmentation_config import SegmentationConfig

LANDSCAPE_LEVELS = 255  # quantisation of the watershed landscape (cv2.watershed: 8 bits)
EDGE_WEIGHT = 0.5  # landscape: an edge at the threshold weighs half the deepest neck
RIM_PX = 2  # width of the mask's rim left out of the watershed flood [px]


def colour_gradient(image: np.ndarray) -> np.ndarray:
    """Colour gradient magnitude of a float RGB image (H, W, 3), shape (H, W) [grey levels
    per px] (Sobel, per channel, root of the sum of squares)."""
    gx = cv2.Sobel(image, cv2.CV_32F, 1, 0, ksize=3) / 8.0
    gy = cv2.Sobel(image, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    return np.sqrt(np.sum(gx * gx + gy * gy, axis=2))


def _reconstruct(marker: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """Morphological reconstruction by dilation of ``marker`` under ``limit`` (float)."""
    kernel = np.ones((3, 3), np.uint8)
    rec = np.minimum(marker, limit)
    while True:
        for _ in range(8):
            rec = np.minimum(cv2.dilate(rec, kernel), limit)
        grown = np.minimum(cv2.dilate(rec, kernel), limit)
        if np.array_equal(grown, rec):
            return rec
        rec = grown


def _seeds(interior: np.ndarray, config: SegmentationConfig) -> tuple[np.ndarray, int]:
    """Seed labels (int32, 0 = none) of the distance transform's domes, and their count."""
    dist = cv2.distanceTransform(interior.astype(np.uint8), cv2.DIST_L2, 5)
    h = config.seed_height_px
    domes = (dist - _reconstruct(dist - h, dist)) >= h - 1e-3
    domes &= dist >= config.min_radius_px
    count, labels = cv2.connectedComponents(domes.astype(np.uint8), connectivity=8)
    return labels, count - 1


def _depth_edges(mask: np.ndarray, depth: np.ndarray, jump_m: float) -> np.ndarray:
    """Pixels of the mask with a 4-neighbour in the mask more than ``jump_m`` [m] nearer or
    further, bool (h, w)."""
    out = np.zeros(mask.shape, bool)
    for axis in (0, 1):
        d = np.abs(np.diff(depth, axis=axis)) > jump_m
        both = np.logical_and(
            mask[:-1] if axis == 0 else mask[:, :-1], mask[1:] if axis == 0 else mask[:, 1:]
        )
        d &= both
        if axis == 0:
            out[:-1] |= d
            out[1:] |= d
        else:
            out[:, :-1] |= d
            out[:, 1:] |= d
    return out


@dataclass(frozen=True)
class PixelMaps:
    """Per-pixel maps of one component shared by the over-segmentation and the merging."""

    mask: np.ndarray  # bool (h, w)
    image: np.ndarray  # float RGB (h, w, 3)
    dist: np.ndarray  # distance transform of the core [px]
    edges: np.ndarray  # bool: colour gradient over the edge threshold
    quiet: np.ndarray  # bool: pixels away from edges (their colour is the region's)
    steps: np.ndarray | None  # bool: depth steps (None without depth)


def oversegment(
    mask: np.ndarray,
    core: np.ndarray,
    image: np.ndarray,
    depth: np.ndarray | None,
    config: SegmentationConfig,
) -> tuple[np.ndarray, int, PixelMaps]:
    """Labels (int32 (h, w), 0 outside, 1..n) of the component cut into parts that are
    each one colour and one dome of the distance transform, their count, and the maps.

    Args:
        mask: the connected region, bool (h, w).
        core: the pixels of the mask where its necks are measured, bool (h, w).
        image: its float RGB image, (h, w, 3).
        depth: depth along the optical axis [m], (h, w), or None.
        config: thresholds.
    """
    grad = colour_gradient(image)
    edges = grad > config.edge_threshold
    steps = None if depth is None else _depth_edges(mask, depth, config.depth_jump_m)
    interior = mask & ~edges if steps is None else mask & ~edges & ~steps
    seeds, count = _seeds(interior, config)
    # Every part of the interior between edges big enough and without a dome of its own
    # (a thin object, a curved, shaded one) is a seed as a whole.
    n_parts, parts, stats, _ = cv2.connectedComponentsWithStats(
        interior.astype(np.uint8), connectivity=4
    )
    has_seed = np.zeros(n_parts, bool)
    has_seed[np.unique(parts[seeds > 0])] = True
    for p in range(1, n_parts):
        if not has_seed[p] and stats[p, cv2.CC_STAT_AREA] >= config.min_part_px:
            count += 1
            seeds[parts == p] = count
    dist_all = cv2.distanceTransform(core.astype(np.uint8), cv2.DIST_L2, 5)
    quiet = ~cv2.dilate(edges.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    context = PixelMaps(mask, image, dist_all, edges, quiet, steps)
    if count < 2:
        return mask.astype(np.int32), 1, context
    peak = max(float(dist_all.max()), 1e-6)
    landscape = (peak - dist_all) / peak + EDGE_WEIGHT * np.minimum(grad / config.edge_threshold, 4)
    if steps is not None:
        landscape += 2 * EDGE_WEIGHT * steps
    landscape = np.round(landscape / landscape[mask].max() * (LANDSCAPE_LEVELS - 1))
    landscape[~mask] = LANDSCAPE_LEVELS
    # Flood the mask without its rim (where one seed's flood could run around another
    # object at the level of the table), then give every rim pixel its nearest region.
    inside = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=RIM_PX)
    markers = seeds.astype(np.int32)
    markers[~inside.astype(bool)] = count + 1
    grey = cv2.cvtColor(landscape.astype(np.uint8), cv2.COLOR_GRAY2BGR)
    labels = cv2.watershed(grey, markers)  # floods ``markers`` in place; -1 on the dams
    assigned = ((labels >= 1) & (labels <= count)).astype(np.uint8)
    _, nearest = cv2.distanceTransformWithLabels(
        1 - assigned, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL
    )
    lut = np.zeros(int(nearest.max()) + 1, np.int32)
    lut[nearest[assigned > 0]] = labels[assigned > 0]
    labels = np.where(mask, lut[nearest], 0)
    return labels, count, context
