"""Objects on a support surface that does not fill the frame (a board or a tray on a bench,
clutter at the frame's edges), from colour alone.

`symgrasp.planner.silhouette` takes the image border for table; on a bench it is clutter,
and every object it finds touches the border. Here the support is found instead:

1. Colour regions. The image (at half resolution from 200 px up, smoothed) is clustered
   into `CLUSTERS` colours (k-means on CIE Lab with the lightness halved, so a shaded
   wall of a tray is the colour of its floor; seeded, so deterministic); each cluster's
   8-connected regions are candidate supports.
2. The support: of the candidates over ``min_support_share`` of the image that hold an
   object (a hole of at least ``min_area_px``), the one whose extent (the region with its
   holes filled) is largest among those clear of the image border, else among all. A
   support holds its objects, and clutter at the edges is not inside it; a board on a
   bench is a hole of the bench, and the board is the support.
3. Its colour is refitted on its own pixels (`symgrasp.planner.support_colour`: a smooth
   quadratic, shadow-tolerant), the support is what matches it within the support's
   extent, and the objects are the holes of that: the regions the support encloses.
   Touching objects are cut apart as in clutter (`symgrasp.planner.segmentation`) and the
   outlines refined in the colour image (`symgrasp.planner.mask_silhouettes`).

An object on the support's edge (partly off it) is not enclosed by it and is not found;
`find_support_silhouettes` says what it found when it finds no object.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from symgrasp.planner.colour_lab import rgb_to_lab
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.mask_silhouettes import OutlineConfig, silhouettes_from_mask
from symgrasp.planner.segmentation import separated_mask
from symgrasp.planner.segmentation_config import SegmentationConfig
from symgrasp.planner.silhouette import Silhouette, as_rgb
from symgrasp.planner.support_colour import SupportColourConfig, fit_support_colour

CLUSTERS = 5  # colours of the k-means
KMEANS_SAMPLES = 4000  # pixels the k-means is fitted to
KMEANS_ROUNDS = 12  # Lloyd iterations
LIGHTNESS_WEIGHT = 0.5  # Lab's L counts half: shading keeps a surface's cluster


@dataclass(frozen=True)
class SupportConfig:
    """Tuning of `find_support_silhouettes`.

    Attributes:
        min_support_share: least share of the image a support covers (its extent).
        seed: seed of the k-means.
        colour: the support colour model's tuning.
        outline: sizes (``min_area_px``: the smallest object) and the colour refinement.
        segmentation: how touching objects are cut apart, or None to keep regions whole.
    """

    min_support_share: float = 0.08
    seed: int = 0
    colour: SupportColourConfig = field(default_factory=SupportColourConfig)
    outline: OutlineConfig = field(default_factory=OutlineConfig)
    segmentation: SegmentationConfig | None = field(default_factory=SegmentationConfig)


def _clusters(lab: np.ndarray, seed: int) -> np.ndarray:
    """k-means labels (h, w) of the weighted Lab image (h, w, 3): k-means++ starts."""
    rng = np.random.default_rng(seed)
    pixels = lab.reshape(-1, 3)
    sample = pixels[rng.choice(len(pixels), min(KMEANS_SAMPLES, len(pixels)), replace=False)]
    centres = [sample[rng.integers(len(sample))]]
    for _ in range(CLUSTERS - 1):
        d2 = np.min([np.sum((sample - c) ** 2, axis=1) for c in centres], axis=0)
        if d2.sum() <= 0:
            break
        centres.append(sample[rng.choice(len(sample), p=d2 / d2.sum())])
    centres = np.array(centres)
    for _ in range(KMEANS_ROUNDS):
        near = np.argmin(((sample[:, None, :] - centres[None]) ** 2).sum(-1), axis=1)
        for k in range(len(centres)):
            if np.any(near == k):
                centres[k] = sample[near == k].mean(axis=0)
    labels = np.argmin(((pixels[:, None, :] - centres[None]) ** 2).sum(-1), axis=1)
    return labels.reshape(lab.shape[:2])


def _filled(region: np.ndarray) -> np.ndarray:
    """The region with every hole (a background part that does not reach the border) filled."""
    _, labels = cv2.connectedComponents((~region).astype(np.uint8), connectivity=4)
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    outside = np.isin(labels, border) & ~region
    return ~outside


def _best_support(labels: np.ndarray, min_share: float, min_hole: float) -> np.ndarray | None:
    """The support (bool): of the candidate regions holding a hole of at least
    ``min_hole`` working pixels, the one with the largest extent among those clear of the
    image border (a board among clutter, on a bench that runs off the frame), else among
    all; None when no candidate holds a hole."""
    kernel = np.ones((3, 3), np.uint8)
    total = labels.size
    best, best_key = None, (False, 0)
    for k in range(int(labels.max()) + 1):
        cluster = cv2.morphologyEx((labels == k).astype(np.uint8), cv2.MORPH_OPEN, kernel)
        count, parts, stats, _ = cv2.connectedComponentsWithStats(cluster, connectivity=8)
        for p in range(1, count):
            x, y, w, h, area = stats[p]
            if area < min_share * total:
                continue
            region = parts == p
            extent = _filled(region)
            holes = (extent & ~region).astype(np.uint8)
            n, _, hstats, _ = cv2.connectedComponentsWithStats(holes, connectivity=8)
            if n <= 1 or hstats[1:, cv2.CC_STAT_AREA].max() < min_hole:
                continue
            clear = x > 0 and y > 0 and x + w < labels.shape[1] and y + h < labels.shape[0]
            key = (clear, int(extent.sum()))
            if key > best_key:
                best, best_key = region, key
    return best


def find_support_silhouettes(
    image: np.ndarray, config: SupportConfig = SupportConfig()
) -> list[Silhouette]:
    """The objects lying wholly on the image's support surface, largest first (module doc).

    Raises:
        PlannerError: no support surface holding an object (naming what was found).
    """
    img = as_rgb(image)
    height, width = img.shape[:2]
    scale = 2 if min(height, width) >= 200 else 1
    work = cv2.GaussianBlur(img.astype(np.float32), (0, 0), 1.0)[::scale, ::scale]
    lab = rgb_to_lab(work / 255.0)
    lab[..., 0] *= LIGHTNESS_WEIGHT
    min_hole = config.outline.min_area_px / scale**2
    seed_region = _best_support(_clusters(lab, config.seed), config.min_support_share, min_hole)
    if seed_region is None:
        raise PlannerError(
            "no support surface found: no colour region over "
            f"{100 * config.min_support_share:.0f} % of the image encloses an object"
        )
    colour = fit_support_colour(work, seed_region, config.colour, seed=config.seed)
    support = colour.distance(work) <= colour.threshold
    kernel = np.ones((3, 3), np.uint8)
    support = cv2.morphologyEx(support.astype(np.uint8), cv2.MORPH_OPEN, kernel).astype(bool)
    count, parts = cv2.connectedComponents(support.astype(np.uint8), connectivity=8)
    overlap = np.bincount(parts[seed_region], minlength=count)
    overlap[0] = 0
    support = parts == int(np.argmax(overlap))
    objects = _filled(support) & ~support
    objects = cv2.morphologyEx(objects.astype(np.uint8), cv2.MORPH_OPEN, kernel)
    if config.segmentation is not None and objects.any():
        objects = separated_mask(objects, work, None, config.segmentation)
    found = silhouettes_from_mask(img, objects, scale, config.outline)
    if not found:
        share = 100.0 * _filled(support).mean()
        raise PlannerError(
            f"no object lies wholly on the support surface found ({share:.0f} % of the "
            f"image): nothing over {config.outline.min_area_px:.0f} px^2 inside it differs "
            "from its colour"
        )
    return found
