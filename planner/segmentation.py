"""Touching objects separated: one foreground mask split into one region per object.

A plain threshold against the table (`symgrasp.planner.silhouette`) merges objects that touch. This
module cuts each connected foreground region along the lines where two objects meet,
from what one image (and, optionally, its depth) offers:

1. Seeds (`symgrasp.planner.segmentation_regions`). Strong colour edges inside the region
   (gradient magnitude of the smoothed RGB image over ``edge_threshold`` grey levels per
   pixel) and, with depth, depth steps (neighbouring pixels more than ``depth_jump_m``
   apart) are removed from it. The distance transform of what is left has one dome per
   convex body; domes at least ``seed_height_px`` high (the h-maxima: `_reconstruct` by
   dilation) whose peak is an inscribed radius of at least ``min_radius_px`` are seeds,
   and so is every piece between the edges of at least ``min_part_px`` that holds no such
   dome (a thin object, a curved and shaded one: without it a neighbour absorbed them).
2. Regions (the same module). A seeded watershed (`cv2.watershed`, the landscape in 8
   bits) floods the region on a landscape that is high at necks (low distance transform
   of the whole region), on colour edges and on depth steps, so two seeds meet where the outline
   pinches (the paired concavities where two convex bodies touch) or along the edge
   between two objects.
3. Merging (`symgrasp.planner.segmentation_merge`). Seeds over-segment on purpose (an
   object's side wall, a star's arm). Every pair of neighbouring regions has features
   (`PairFeatures`: the neck ratio of the cut, the angle between the mean colours, the
   share of the cut on a colour edge and on a depth step, the cut's share of the smaller
   region's boundary, their brightness ratio, the smaller area), and `apart_score` is a
   logistic model of them: the log-odds that the two are different objects. Its weights
   were fitted (Newton's method, a small ridge) to the neighbouring pairs of the first
   over-segmentation of the tuning scenes (`scripts/experiments/bench_segmentation` seeds
   1000-1079; 784 pairs without depth, 672 with, each region at least 20 px^2 and 70 %
   one object of the renderer's segmentation, which labels the pair), and the intercept
   then raised where the whole bench scored best on those scenes (+1.0 without depth,
   +1.5 with). The pair with the lowest score is merged first and the features
   recomputed, until every pair scores over 0. The bench reports on seeds 0-199, which
   the fit never saw.

A single non-convex object (a star, a smile, an L) has no narrow neck and one colour, so
its seeds merge back: it stays whole (measured in ``scripts/experiments/bench_segmentation``).
Two touching objects of one colour whose outline does not pinch (two squares side by
side: their union is a rectangle) cannot be told apart without depth.

The thresholds and weights: `symgrasp.planner.segmentation_config.SegmentationConfig`.
Pure NumPy/SciPy/OpenCV on image arrays; pixels throughout.
"""

from __future__ import annotations

import cv2
import numpy as np

from symgrasp.planner.segmentation_config import SegmentationConfig
from symgrasp.planner.segmentation_merge import merge_regions
from symgrasp.planner.segmentation_regions import oversegment

PAD_PX = 3  # margin around a region's box when it is cut out of the image [px]
_DEFAULT_CONFIG = SegmentationConfig()  # the defaults of `split_regions`, `separated_mask`


def _split_component(
    mask: np.ndarray,
    core: np.ndarray,
    image: np.ndarray,
    depth: np.ndarray | None,
    config: SegmentationConfig,
) -> np.ndarray:
    """Labels (int32 (h, w), 0 outside, 1..n) of one connected region ``mask`` (bool),
    its necks measured on ``core`` (bool, within the mask)."""
    labels, count, context = oversegment(mask, core, image, depth, config)
    if count < 2:
        return labels
    return merge_regions(labels, context, config)


def _splits(mask, image, depth, config, core):
    """(components (int32 (H, W), 8-connected regions of the mask in raster order), the
    splits: ((v0, v1, u0, u1) box, labels (int32 over the box) of the component's objects)
    of every component that holds two or more objects)."""
    fg = np.asarray(mask).astype(bool)
    inner = fg if core is None else fg & np.asarray(core).astype(bool)
    img = np.asarray(image, np.float32)
    count, components, stats, _ = cv2.connectedComponentsWithStats(
        fg.astype(np.uint8), connectivity=8, ltype=cv2.CV_32S
    )
    height, width = fg.shape
    splits = []
    for c in range(1, count):
        x, y, w, h, area = stats[c]
        if area < 2 * config.min_area_px:
            continue
        x0, y0 = max(x - PAD_PX, 0), max(y - PAD_PX, 0)
        x1, y1 = min(x + w + PAD_PX, width), min(y + h + PAD_PX, height)
        crop = components[y0:y1, x0:x1] == c
        d = None if depth is None else np.asarray(depth, np.float32)[y0:y1, x0:x1]
        core_crop = crop & inner[y0:y1, x0:x1]
        parts = _split_component(crop, core_crop, img[y0:y1, x0:x1], d, config)
        if parts.max() > 1:
            splits.append(((y0, y1, x0, x1), parts))
    return components, splits


def split_regions(
    mask: np.ndarray,
    image: np.ndarray,
    depth: np.ndarray | None = None,
    config: SegmentationConfig = _DEFAULT_CONFIG,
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
    components, splits = _splits(mask, image, depth, config, core)
    out = components.copy()
    next_label = int(components.max()) + 1
    for (v0, v1, u0, u1), parts in splits:
        view = out[v0:v1, u0:u1]
        extra = parts > 1
        view[extra] = parts[extra] + next_label - 2
        next_label += int(parts.max()) - 1
    return _raster_order(out)


def separated_mask(
    mask: np.ndarray,
    image: np.ndarray,
    depth: np.ndarray | None = None,
    config: SegmentationConfig = _DEFAULT_CONFIG,
    core: np.ndarray | None = None,
) -> np.ndarray:
    """The foreground mask with touching objects cut apart (`cut_apart` of
    `split_regions`, arguments as there), uint8 (H, W), 1 = object; only the components
    that hold several objects are touched (one object alone costs its test, no more)."""
    out = np.asarray(mask).astype(np.uint8)
    for (v0, v1, u0, u1), parts in _splits(mask, image, depth, config, core)[1]:
        view = out[v0:v1, u0:u1]
        view[(parts > 0) & (cut_apart(parts) == 0)] = 0
    return out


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
