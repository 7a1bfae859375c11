"""Touching objects separated: one foreground mask split into one region per object.

A plain threshold against the table (`symgrasp.planner.silhouette`) merges objects that touch. This
module cuts each connected foreground region along the lines where two objects meet,
from what one image (and, optionally, its depth) offers:

1. Seeds. Strong colour edges inside the region (gradient magnitude of the smoothed RGB
   image over ``edge_threshold`` grey levels per pixel) and, with depth, depth steps
   (neighbouring pixels more than ``depth_jump_m`` apart) are removed from it. The
   distance transform of what is left has one dome per convex body; domes at least
   ``seed_height_px`` high (the h-maxima: `_reconstruct` by dilation) whose peak is an
   inscribed radius of at least ``min_radius_px`` are seeds, and so is every piece
   between the edges of at least ``min_part_px`` that holds no such dome (a thin object,
   a curved and shaded one: without it a neighbour absorbed them).
2. Regions. A seeded watershed (`scipy.ndimage.watershed_ift`) floods the region on a
   landscape that is high at necks (low distance transform of the whole region), on
   colour edges and on depth steps, so two seeds meet where the outline pinches (the
   paired concavities where two convex bodies touch) or along the edge between two
   objects.
3. Merging. Seeds over-segment on purpose (an object's side wall, a star's arm). Every
   pair of neighbouring regions has features (`PairFeatures`: the neck ratio of the cut,
   the angle between the mean colours, the share of the cut on a colour edge and on a
   depth step, the cut's share of the smaller region's boundary, their brightness ratio,
   the smaller area), and `apart_score` is a logistic model of them: the log-odds that
   the two are different objects. Its weights were fitted (Newton's method, a small ridge)
   to the neighbouring pairs of the first over-segmentation of the tuning scenes
   (`scripts/experiments/bench_segmentation` seeds 1000-1079; 784 pairs without depth,
   672 with, each region at least 20 px^2 and 70 % one object of the renderer's
   segmentation, which labels the pair), and the intercept then raised where
   the whole bench scored best on those scenes (+1.0 without depth, +1.5 with). The pair
   with the lowest score is merged first and the features recomputed, until every pair
   scores over 0. The bench reports on seeds 0-199, which the fit never saw.

A single non-convex object (a star, a smile, an L) has no narrow neck and one colour, so
its seeds merge back: it stays whole (measured in ``scripts/experiments/bench_segmentation``).
Two touching objects of one colour whose outline does not pinch (two squares side by
side: their union is a rectangle) cannot be told apart without depth.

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
        min_area_px: smallest area of a region that is split at all, and of a part [px^2].
        min_part_px: smallest area of a piece between edges that seeds a region [px^2].
        depth_jump_m: depth difference between neighbouring pixels that is an edge [m].
        weights_rgb: `apart_score` weights without depth, of (1, neck ratio (at most 1.5),
            colour angle / 10 deg (at most 3), edge share, depth-step share, log cut share,
            brightness ratio, log smaller area [px^2]).
        weights_depth: the same with depth.
    """

    min_radius_px: float = 5.0
    seed_height_px: float = 2.0
    edge_threshold: float = 15.0
    min_area_px: float = 60.0
    min_part_px: float = 20.0
    depth_jump_m: float = 0.004
    weights_rgb: tuple[float, ...] = (-2.61, -4.56, 2.77, -0.96, 0.0, -0.39, 1.11, 0.54)
    weights_depth: tuple[float, ...] = (-2.17, -5.11, 2.3, -0.55, 3.52, -0.23, 1.13, 0.41)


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


def _oversegment(mask, core, image, depth, config) -> tuple[np.ndarray, int, PixelMaps]:
    """Labels (int32 (h, w), 0 outside, 1..n) of the component cut into parts that are
    each one colour and one dome of the distance transform, their count, and the maps."""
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
    return labels, count, context


@dataclass(frozen=True)
class PairFeatures:
    """What separates two neighbouring regions, arrays (P,) over the P neighbouring pairs.

    Attributes:
        a, b: the two labels, a < b.
        neck: half-width of the cut (largest distance transform of the core on it) over
            the smaller region's inscribed radius.
        angle: angle between the regions' mean colours (RGB vectors) [deg].
        brightness: the darker region's mean colour length over the brighter one's.
        on_edge: fraction of the cut's pixel pairs with a colour edge on either side.
        jump: fraction of the cut's pixel pairs with a depth step on either side (0
            without depth).
        cut_share: pixel pairs of the cut over the smaller region's boundary pixel pairs.
        small_area: area of the smaller region [px^2].
    """

    a: np.ndarray
    b: np.ndarray
    neck: np.ndarray
    angle: np.ndarray
    brightness: np.ndarray
    on_edge: np.ndarray
    jump: np.ndarray
    cut_share: np.ndarray
    small_area: np.ndarray


def _neighbour_pairs(labels: np.ndarray):
    """(label p, label q, flat index p, flat index q) of 4-neighbouring pixels, arrays."""
    flat = np.arange(labels.size).reshape(labels.shape)
    out = []
    for sl_p, sl_q in (
        ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
        ((slice(None, -1), slice(None)), (slice(1, None), slice(None))),
    ):
        out.append(
            (labels[sl_p].ravel(), labels[sl_q].ravel(), flat[sl_p].ravel(), flat[sl_q].ravel())
        )
    return [np.concatenate(x) for x in zip(*out, strict=True)]


def pair_features(labels: np.ndarray, context: PixelMaps) -> PairFeatures:
    """Features of every pair of neighbouring regions of ``labels`` (int (h, w), 0 outside)."""
    n = int(labels.max()) + 1
    area = np.bincount(labels.ravel(), minlength=n)
    radius = np.zeros(n)
    np.maximum.at(radius, labels.ravel(), context.dist.ravel())
    quiet = context.quiet & (labels > 0)
    weights = np.bincount(labels[quiet], minlength=n).astype(float)
    colour = np.stack(
        [
            np.bincount(labels[quiet], weights=context.image[..., c][quiet], minlength=n)
            for c in range(3)
        ],
        axis=1,
    )
    loud = weights < 10  # too few pixels off the edges: all of them
    if loud.any():
        every = np.stack(
            [
                np.bincount(labels.ravel(), weights=context.image[..., c].ravel(), minlength=n)
                for c in range(3)
            ],
            axis=1,
        )
        colour[loud], weights[loud] = every[loud], area[loud]
    colour /= np.maximum(weights, 1)[:, None]
    lp, lq, ip, iq = _neighbour_pairs(labels)
    differ = lp != lq
    lp, lq, ip, iq = lp[differ], lq[differ], ip[differ], iq[differ]
    boundary = np.bincount(lp, minlength=n) + np.bincount(lq, minlength=n)
    inner = (lp > 0) & (lq > 0)
    lp, lq, ip, iq = lp[inner], lq[inner], ip[inner], iq[inner]
    a, b = np.minimum(lp, lq), np.maximum(lp, lq)
    key = a * n + b
    keys, inverse = np.unique(key, return_inverse=True)
    count = np.bincount(inverse)
    pa, pb = keys // n, keys % n
    dist = context.dist.ravel()
    neck_half = np.zeros(len(keys))
    np.maximum.at(neck_half, inverse, np.maximum(dist[ip], dist[iq]))
    edges = context.edges.ravel()
    on_edge = np.bincount(inverse, weights=(edges[ip] | edges[iq]).astype(float)) / count
    if context.steps is not None:
        steps = context.steps.ravel()
        jump = np.bincount(inverse, weights=(steps[ip] | steps[iq]).astype(float)) / count
    else:
        jump = np.zeros(len(keys))
    ca, cb = colour[pa], colour[pb]
    na, nb = np.linalg.norm(ca, axis=1), np.linalg.norm(cb, axis=1)
    cos = np.sum(ca * cb, axis=1) / np.maximum(na * nb, 1e-9)
    small = np.where(area[pa] <= area[pb], pa, pb)
    return PairFeatures(
        a=pa,
        b=pb,
        neck=neck_half / np.maximum(np.minimum(radius[pa], radius[pb]), 1e-9),
        angle=np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))),
        brightness=np.minimum(na, nb) / np.maximum(np.maximum(na, nb), 1e-9),
        on_edge=on_edge,
        jump=jump,
        cut_share=count / np.maximum(boundary[small], 1),
        small_area=np.minimum(area[pa], area[pb]).astype(float),
    )


def apart_score(f: PairFeatures, with_depth: bool, config: SegmentationConfig) -> np.ndarray:
    """Log-odds that each pair of regions is two objects, (P,): a logistic model of the
    pair's features (`SegmentationConfig.weights_rgb`, ``weights_depth``); a region under
    ``min_area_px`` always joins a neighbour (-inf)."""
    x = np.stack(
        [
            np.ones_like(f.neck),
            np.minimum(f.neck, 1.5),
            np.minimum(f.angle, 30.0) / 10.0,
            f.on_edge,
            f.jump,
            np.log(np.maximum(f.cut_share, 1e-3)),
            f.brightness,
            np.log(np.maximum(f.small_area, 1.0)),
        ],
        axis=1,
    )
    w = np.asarray(config.weights_depth if with_depth else config.weights_rgb)
    return np.where(f.small_area >= config.min_area_px, x @ w, -np.inf)


def _merge(labels: np.ndarray, context: PixelMaps, config: SegmentationConfig) -> np.ndarray:
    """Neighbouring regions merged, the pair most alike (lowest `apart_score`) first,
    until every neighbouring pair scores over 0; labels renumbered 1..n."""
    while True:
        f = pair_features(labels, context)
        if not len(f.a):
            break
        score = apart_score(f, context.steps is not None, config)
        k = int(np.argmin(score))
        if score[k] > 0:
            break
        labels[labels == f.b[k]] = f.a[k]
    values = np.unique(labels)
    lut = np.zeros(int(values.max()) + 1, np.int32)
    lut[values[values > 0]] = np.arange(1, int((values > 0).sum()) + 1)
    return lut[labels]


def _split_component(
    mask: np.ndarray,
    core: np.ndarray,
    image: np.ndarray,
    depth: np.ndarray | None,
    config: SegmentationConfig,
) -> np.ndarray:
    """Labels (int32 (h, w), 0 outside, 1..n) of one connected region ``mask`` (bool),
    its necks measured on ``core`` (bool, within the mask)."""
    labels, count, context = _oversegment(mask, core, image, depth, config)
    if count < 2:
        return labels
    return _merge(labels, context, config)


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
    config: SegmentationConfig = SegmentationConfig(),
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
