"""Touching objects separated: one foreground mask split into one region per object.

A plain threshold against the table (`planner.silhouette`) merges objects that touch. This
module cuts each connected foreground region along the lines where two objects meet,
from what one image (and, optionally, its depth) offers:

1. Seeds. Strong colour edges inside the region (gradient magnitude of the smoothed RGB
   image over ``edge_threshold`` grey levels per pixel) are removed from it; the distance
   transform of what is left has one dome per convex body (a body of one colour, or
   the part of one object between its edges). Domes at least ``seed_height_px`` high (the
   h-maxima: `_reconstruct` by dilation) whose peak is an inscribed radius of at least
   ``min_radius_px`` are the seeds.
2. Regions. A seeded watershed (`scipy.ndimage.watershed_ift`) floods the region on a
   landscape that is high at necks (low distance transform of the whole region) and on
   colour edges, so two seeds meet where the outline pinches (the paired concavities
   where two convex bodies touch) or along the colour edge between two objects.
3. Merging. Seeds over-segment on purpose (an object's side wall, a star's arm); every
   pair of neighbouring regions is merged unless one cue says "two objects":
   - neck: the cut between them is narrow, its half-width (largest distance transform of
     the whole region along the cut) under ``neck_ratio`` times the smaller region's
     inscribed radius: the outline pinches to a point there, as where two discs touch;
   - colour: their mean colours point in directions more than ``hue_angle_deg`` apart
     (the angle between the mean RGB vectors: a shading change, the darker side wall of
     the same object, scales the vector and keeps the angle) and the cut runs along an
     edge (at least ``edge_support`` of its pixels over ``edge_threshold``);
   - depth (when given): the surfaces on the two sides of the cut are flat (depth slope
     under ``flat_slope`` metres per pixel) and differ by more than ``depth_step_m``.
   The pair most alike (largest neck ratio) is merged first, and the statistics of the
   merged region recomputed, until every neighbouring pair is kept apart.

A single non-convex object (a star, a smile, an L) has no narrow neck and one colour, so
its seeds merge back: it stays whole (measured in ``scripts/experiments/bench_segmentation``).
Two touching objects of one colour whose outline does not pinch (two squares side by
side: their union is a rectangle) cannot be told apart by these cues.

Pure NumPy/SciPy/OpenCV on image arrays; pixels throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

PAD_PX = 3  # margin around a region's box when it is cut out of the image [px]
LANDSCAPE_LEVELS = 4000  # quantisation of the watershed landscape (uint16)
EDGE_WEIGHT = 0.5  # landscape: an edge at the threshold weighs half the deepest neck
RIM_PX = 2  # width of the mask's rim left out of the watershed flood [px]


@dataclass(frozen=True)
class SegmentationConfig:
    """Tuning of `split_regions` (pixels of the image it is given).

    Attributes:
        min_radius_px: smallest inscribed radius of a seed [px].
        seed_height_px: smallest height of a seed's dome of the distance transform [px].
        edge_threshold: colour gradient magnitude counted as an edge [grey levels / px].
        neck_ratio: a cut narrower than this times the smaller inscribed radius separates.
        hue_angle_deg: mean colours further apart than this (angle between RGB vectors)
            separate, when the cut runs along an edge [deg].
        edge_support: fraction of the cut's pixels on an edge for the colour cue.
        depth_step_m: depth difference across a cut between flat surfaces that separates
            [m].
        flat_slope: largest depth slope of a flat surface [m / px].
        min_area_px: smallest area of a region that is split at all, and of a part [px^2].
    """

    min_radius_px: float = 5.0
    seed_height_px: float = 2.0
    edge_threshold: float = 15.0
    neck_ratio: float = 0.4
    hue_angle_deg: float = 8.0
    edge_support: float = 0.3
    depth_step_m: float = 0.004
    flat_slope: float = 0.001
    min_area_px: float = 60.0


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


@dataclass
class _Region:
    """Statistics of one region of the watershed (mutable while merging)."""

    mask: np.ndarray  # bool (h, w)
    radius: float  # largest distance transform of the whole component inside it [px]
    colour: np.ndarray  # mean RGB of its pixels away from edges, shape (3,)


def _region(mask, dist_all, image, quiet) -> _Region:
    inner = mask & quiet
    if inner.sum() < 10:
        inner = mask
    return _Region(mask, float(dist_all[mask].max()), image[inner].mean(axis=0))


def _cut(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pixels of either mask with a 4-neighbour in the other, bool (h, w)."""
    cross = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], np.uint8)
    near_a = cv2.dilate(a.astype(np.uint8), cross).astype(bool)
    near_b = cv2.dilate(b.astype(np.uint8), cross).astype(bool)
    return (a & near_b) | (b & near_a)


def _angle_deg(c1: np.ndarray, c2: np.ndarray) -> float:
    cos = float(c1 @ c2) / max(float(np.linalg.norm(c1) * np.linalg.norm(c2)), 1e-9)
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def _depth_step(a, b, cut, depth, config) -> bool:
    """Whether flat surfaces on the two sides of the cut differ in depth by a step."""
    band = cv2.dilate(cut.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
    gy, gx = np.gradient(depth)
    flat = np.hypot(gx, gy) < config.flat_slope
    side_a, side_b = band & a & flat & ~cut, band & b & flat & ~cut
    if side_a.sum() < 5 or side_b.sum() < 5:
        return False
    return abs(float(np.median(depth[side_a]) - np.median(depth[side_b]))) > config.depth_step_m


def _apart(r1: _Region, r2: _Region, cut, dist_all, edges, depth, config) -> tuple[bool, float]:
    """(keep the two regions apart, neck ratio of the cut between them)."""
    ratio = float(dist_all[cut].max()) / max(min(r1.radius, r2.radius), 1e-9)
    if ratio < config.neck_ratio:
        return True, ratio
    on_edge = float(edges[cut].mean())
    if _angle_deg(r1.colour, r2.colour) > config.hue_angle_deg and on_edge >= config.edge_support:
        return True, ratio
    if depth is not None and _depth_step(r1.mask, r2.mask, cut, depth, config):
        return True, ratio
    return False, ratio


def _split_component(
    mask: np.ndarray,
    core: np.ndarray,
    image: np.ndarray,
    depth: np.ndarray | None,
    config: SegmentationConfig,
) -> np.ndarray:
    """Labels (int32 (h, w), 0 outside, 1..n) of one connected region ``mask`` (bool),
    its necks measured on ``core`` (bool, within the mask)."""
    grad = colour_gradient(image)
    edges = grad > config.edge_threshold
    thin_edges = edges & mask
    interior = mask & ~thin_edges
    seeds, count = _seeds(interior, config)
    if count < 2:
        return mask.astype(np.int32)
    dist_all = cv2.distanceTransform(core.astype(np.uint8), cv2.DIST_L2, 5)
    peak = float(dist_all.max())
    landscape = (peak - dist_all) / peak + EDGE_WEIGHT * np.minimum(grad / config.edge_threshold, 4)
    landscape = np.round(landscape / landscape[mask].max() * (LANDSCAPE_LEVELS - 1))
    landscape[~mask] = LANDSCAPE_LEVELS
    from scipy import ndimage  # here: `symgrasp plan` on one object loads no scipy

    # Flood the mask without its rim (where one seed's flood could run around another
    # object at the level of the table), then give every rim pixel its nearest region.
    inside = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=RIM_PX)
    markers = seeds.astype(np.int16)
    markers[~inside.astype(bool)] = count + 1
    labels = ndimage.watershed_ift(landscape.astype(np.uint16), markers).astype(np.int32)
    assigned = (labels >= 1) & (labels <= count)
    _, (iv, iu) = ndimage.distance_transform_edt(~assigned, return_indices=True)
    labels = np.where(mask, labels[iv, iu], 0)
    quiet = ~cv2.dilate(edges.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    regions = {
        k: _region(labels == k, dist_all, image, quiet)
        for k in range(1, count + 1)
        if (labels == k).any()
    }
    while len(regions) > 1:
        best = None  # (neck ratio, k1, k2) of the pair most alike that must merge
        for k1 in regions:
            for k2 in regions:
                if k2 <= k1:
                    continue
                cut = _cut(regions[k1].mask, regions[k2].mask)
                if not cut.any():
                    continue
                apart, ratio = _apart(regions[k1], regions[k2], cut, dist_all, edges, depth, config)
                too_small = min(regions[k1].mask.sum(), regions[k2].mask.sum()) < config.min_area_px
                if (not apart or too_small) and (best is None or ratio > best[0]):
                    best = (ratio, k1, k2)
        if best is None:
            break
        _, k1, k2 = best
        merged = regions[k1].mask | regions.pop(k2).mask
        regions[k1] = _region(merged, dist_all, image, quiet)
    out = np.zeros(mask.shape, np.int32)
    for label, region in enumerate(regions.values(), start=1):
        out[region.mask] = label
    return out


def split_regions(
    mask: np.ndarray,
    image: np.ndarray,
    depth: np.ndarray | None = None,
    config: SegmentationConfig = SegmentationConfig(),
    core: np.ndarray | None = None,
) -> np.ndarray:
    """One label per object in a foreground mask, touching objects separated.

    Args:
        mask: foreground (objects against the table), bool or uint8 (H, W).
        image: the image it came from, RGB (H, W, 3), uint8 or float (smoothing it first
            helps: the edges are its gradient).
        depth: depth along the optical axis [m], (H, W), or None.
        config: thresholds.
        core: the pixels of the mask that themselves differ from the table, bool (H, W),
            or None for the whole mask: a mask closed by morphology fills the crevice
            where two bodies touch; the necks are measured on the core, where it is open.

    Returns:
        Labels, int32 (H, W): 0 for the table, 1..n for the objects (connected regions of
        the mask, each split into its objects), in raster order of their first pixel.
    """
    fg = np.asarray(mask).astype(bool)
    inner = fg if core is None else fg & np.asarray(core).astype(bool)
    img = np.asarray(image, np.float32)
    count, components, stats, _ = cv2.connectedComponentsWithStats(
        fg.astype(np.uint8), connectivity=8
    )
    out = np.zeros(fg.shape, np.int32)
    height, width = fg.shape
    next_label = 1
    for c in range(1, count):
        x, y, w, h, area = stats[c]
        x0, y0 = max(x - PAD_PX, 0), max(y - PAD_PX, 0)
        x1, y1 = min(x + w + PAD_PX, width), min(y + h + PAD_PX, height)
        crop = components[y0:y1, x0:x1] == c
        if area >= 2 * config.min_area_px:
            d = None if depth is None else np.asarray(depth, np.float32)[y0:y1, x0:x1]
            core_crop = crop & inner[y0:y1, x0:x1]
            parts = _split_component(crop, core_crop, img[y0:y1, x0:x1], d, config)
        else:
            parts = crop.astype(np.int32)
        n = int(parts.max())
        view = out[y0:y1, x0:x1]
        view[parts > 0] = parts[parts > 0] + next_label - 1
        next_label += n
    return _raster_order(out)


def _raster_order(labels: np.ndarray) -> np.ndarray:
    values, first = np.unique(labels.ravel(), return_index=True)
    order = [v for _, v in sorted(zip(first, values, strict=True)) if v > 0]
    lut = np.zeros(labels.max() + 1, np.int32)
    lut[order] = np.arange(1, len(order) + 1)
    return lut[labels]


def cut_apart(labels: np.ndarray) -> np.ndarray:
    """The foreground mask (uint8 (H, W), 1 = object) of a label image (int (H, W), 0 =
    table) with the objects cut apart: of every two 8-neighbouring pixels with different
    object labels the one with the higher label is cleared, so no two objects stay
    8-connected."""
    height, width = labels.shape
    padded = np.pad(labels, 1)
    out = (labels > 0).astype(np.uint8)
    for dv in (-1, 0, 1):
        for du in (-1, 0, 1):
            neighbour = padded[1 + dv : 1 + dv + height, 1 + du : 1 + du + width]
            out[(neighbour > 0) & (labels > neighbour)] = 0
    return out
