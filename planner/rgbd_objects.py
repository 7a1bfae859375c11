"""The objects of an RGB-D frame: what stands above the support plane.

Method (`find_rgbd_objects`):

1. Plane. Every pixel is back-projected (`symgrasp.planner.intrinsics`); the valid points
   of a ``plane_stride`` grid fit the support plane (`symgrasp.planner.support_plane`,
   RANSAC, seeded).
2. Relief and noise (`_relief`, at the working resolution: every second pixel of images at
   least 200 px on their short side). A real support is not flat to the sensor: a tray
   sags, a depth camera bends a plane by a centimetre. The support points' heights
   averaged by a Gaussian ``relief_sigma_m`` wide (normalised convolution, three rounds)
   are the support's relief; a pixel's height is measured from it. The noise band is
   ``k_sigma`` robust standard deviations of the support points about it at their median
   distance, and grows as depth^2 (structured light, stereo).
3. Classes: support (valid, within the band), above (valid, higher than the band and
   ``min_height_m``), invalid (no depth: NaN -- zeros, holes, shadows, out of range).
4. Colour. The support's colour is fitted on the support pixels
   (`symgrasp.planner.support_colour`): the depth says where the table is, so no image
   border is assumed to be table. A pixel "differs" when it is farther from that model
   than its threshold.
5. Objects. The above pixels (lone flying pixels opened away, speckled missing depth kept)
   seed regions that grow over the neighbouring pixels that differ in colour and that the
   depth does not call support (a black or shiny object's missing depth, an edge the
   sensor saw from one camera only); a region that differs in colour and is not above,
   but whose valid pixels (at least ``min_low_pixels``) stand on average over
   ``min_low_height_m`` and half the band, is a low object (in the noise pixel by pixel,
   not on average). Holes with no support pixel in them are filled (an object's own
   missing depth); holes through which the support shows stay. A region at least
   ``on_support_share`` inside the support's extent (the convex hull of its largest
   region) stands on it; the others are obstacles (a tray's walls, clutter beyond it).
   Touching objects are cut apart as in clutter (`symgrasp.planner.segmentation`, on
   necks and depth steps only: an object's print and shading are not cuts), and their
   outlines refined in the colour image where it has an edge
   (`symgrasp.planner.mask_silhouettes`). One cut by the image border is partly visible,
   as in `symgrasp.planner.silhouette`.

Flat objects with no height above the noise (a sheet of paper) do not stand above the
plane and are not found; transparent ones are found where the sensor sees them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.intrinsics import Intrinsics
from symgrasp.planner.mask_silhouettes import OutlineConfig, silhouettes_from_mask
from symgrasp.planner.segmentation import separated_mask
from symgrasp.planner.segmentation_config import SegmentationConfig
from symgrasp.planner.silhouette import Silhouette
from symgrasp.planner.support_colour import SupportColourConfig, fit_support_colour
from symgrasp.planner.support_plane import SupportPlane, fit_support_plane

TOP_PERCENTILE = 95.0  # an object's top: this percentile of its heights (noise-robust)


@dataclass(frozen=True)
class RGBDConfig:
    """Tuning of `find_rgbd_objects`.

    Attributes:
        min_height_m: least height above the support of an object's pixels [m] (and at
            least twice the noise band).
        min_low_height_m: least median height of a low object's pixels [m] (and at
            least half the noise band): a region that differs from the support in colour
            and stands this high on average, though in the noise pixel by pixel.
        min_low_pixels: least valid pixels of such a region [working px].
        relief_sigma_m: scale of the support's relief [m] (a Gaussian of this width on
            the support at its median distance).
        k_sigma: the support's noise band in robust standard deviations.
        min_band_m: narrowest noise band [m].
        plane_stride: the plane is fitted to every plane_stride-th pixel in u and v.
        on_support_share: least share of a region inside the support's extent for it to
            stand on the support (the others are obstacles: walls, clutter beyond it).
        seed: seed of the plane's RANSAC and of the colour model's subsample.
        colour: the support colour model's tuning.
        outline: sizes and the colour refinement of the outlines.
        segmentation: how touching objects are cut apart, or None to keep regions whole.
    """

    min_height_m: float = 0.006
    min_low_height_m: float = 0.003
    min_low_pixels: int = 40
    relief_sigma_m: float = 0.03
    k_sigma: float = 3.0
    min_band_m: float = 0.002
    plane_stride: int = 6
    on_support_share: float = 0.5
    seed: int = 0
    colour: SupportColourConfig = field(default_factory=SupportColourConfig)
    outline: OutlineConfig = field(default_factory=OutlineConfig)
    segmentation: SegmentationConfig | None = field(default_factory=SegmentationConfig)


@dataclass(frozen=True, eq=False)
class RGBDObjects:
    """The support plane and what stands on it.

    Attributes:
        plane: the fitted support plane.
        points_opt: every pixel's optical-frame point, float32 (H, W, 3) [m], NaN where
            the depth is invalid.
        heights: every pixel's height above the support, float32 (H, W) [m], NaN where
            invalid: above the plane less the support's relief (its smooth deviation
            from the plane: a sagging tray, a sensor's low-order distortion).
        band_m: the support's noise band [m]: heights within it are support.
        relief_m: the largest deviation of the support from its plane over the image [m].
        silhouettes: the objects standing on the support, largest first (partly visible
            ones, cut by the image border, flagged).
        tops: each object's top above the support [m] (`TOP_PERCENTILE` of its heights).
        obstacles: the regions above the plane beyond the support's extent (a tray's
            walls, clutter around it): not objects to grasp, but in the jaws' way (empty
            when not asked for).
        object_mask: the objects' pixels at the working resolution, bool.
        scale: the working resolution's factor (1 or 2).
    """

    plane: SupportPlane
    points_opt: np.ndarray
    heights: np.ndarray
    band_m: float
    relief_m: float
    silhouettes: tuple[Silhouette, ...]
    tops: tuple[float, ...]
    obstacles: tuple[Silhouette, ...]
    object_mask: np.ndarray
    scale: int


def _low_objects(differs, valid, residual, low_lift: float, min_valid: int) -> np.ndarray:
    """The 8-connected regions of ``differs`` whose valid pixels (at least ``min_valid``)
    have a median ``residual`` (a height, scaled) over ``low_lift``: low objects, in the
    noise pixel by pixel but not on average. Bool like ``differs``."""
    count, labels = cv2.connectedComponents(differs.astype(np.uint8), connectivity=8)
    measured = valid & (labels > 0)
    lab, res = labels[measured], residual[measured]
    order = np.lexsort((res, lab))
    lab, res = lab[order], res[order]
    counts = np.bincount(lab, minlength=count)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    has = counts >= max(min_valid, 1)
    median = np.full(count, -np.inf)
    median[has] = res[starts[has] + counts[has] // 2]
    keep = median > low_lift
    keep[0] = False
    return keep[labels]


def _grow(seeds: np.ndarray, allowed: np.ndarray) -> np.ndarray:
    """The 8-connected components of ``allowed | seeds`` that hold a seed pixel, bool."""
    count, labels = cv2.connectedComponents((allowed | seeds).astype(np.uint8), connectivity=8)
    keep = np.zeros(count, bool)
    keep[np.unique(labels[seeds])] = True
    keep[0] = False
    return keep[labels]


def _fill_blind_holes(mask: np.ndarray, support: np.ndarray) -> np.ndarray:
    """The mask with every enclosed hole that holds no support pixel filled."""
    count, labels = cv2.connectedComponents((~mask).astype(np.uint8), connectivity=4)
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    has_support = np.zeros(count, bool)
    has_support[np.unique(labels[support & ~mask])] = True
    fill = ~has_support
    fill[border] = False
    fill[0] = False  # label 0 is the mask itself
    return mask | fill[labels]


def _relief(h, valid, growth, plane: SupportPlane, sigma_px: float, config):
    """(relief, band): the support's smooth deviation from its plane, float32 like ``h``
    [m], and its noise band [m] where ``growth`` (float32 like ``h``) is 1; the band at a
    pixel is ``band * growth`` there.

    The relief is the support points' heights averaged by a Gaussian of ``sigma_px``
    (normalised convolution: the average of the support points near each pixel, objects
    left out); the band is ``k_sigma`` robust standard deviations (1.4826 MAD) of the
    support points about it. Three rounds: the support points of each are those within
    the band of the one before (at first the plane's inliers).
    """
    step = max(1, int(sigma_px // 3))  # the relief is smooth: found on a coarser grid
    values = np.nan_to_num(h[::step, ::step]).astype(np.float32)
    valid, growth = valid[::step, ::step], growth[::step, ::step]
    weight = (valid & (np.abs(values) < plane.threshold_m * growth)).astype(np.float32)
    relief, band = np.zeros_like(values), plane.threshold_m
    for _ in range(3):
        if weight.sum() < 12:
            break
        total = cv2.GaussianBlur(weight, (0, 0), sigma_px / step)
        blurred = cv2.GaussianBlur(values * weight, (0, 0), sigma_px / step)
        relief = blurred / np.maximum(total, 1e-6)
        residual = values - relief
        r = (residual / growth)[weight > 0]
        sigma = 1.4826 * float(np.median(np.abs(r - np.median(r))))
        band = float(np.clip(config.k_sigma * sigma, config.min_band_m, plane.threshold_m))
        weight = (valid & (np.abs(residual) < band * growth)).astype(np.float32)
    rows, cols = h.shape
    return cv2.resize(relief, (cols, rows), interpolation=cv2.INTER_LINEAR), band


def _support_region(support: np.ndarray) -> np.ndarray:
    """The support's extent: the convex hull of its largest 8-connected region (closed),
    bool (a table, a tray, a board is convex; an object's depth shadow can open a bay in
    the region itself)."""
    closed = cv2.morphologyEx(support.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(closed, connectivity=8)
    extent = np.zeros(support.shape, np.uint8)
    if count > 1:
        largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        # the hull of a region is the hull of its outer boundary's pixels (and 30 times
        # cheaper than the hull of every pixel)
        chains, _ = cv2.findContours(
            (labels == largest).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE
        )
        cv2.fillConvexPoly(extent, cv2.convexHull(np.vstack(chains)), 1)
    return extent.astype(bool)


def _on_support(mask: np.ndarray, region: np.ndarray, share: float) -> np.ndarray:
    """Labels of the regions of ``mask`` at least ``share`` inside the support's extent:
    bool like the mask (the others are obstacles beyond the support)."""
    count, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    inside = np.bincount(labels[region], minlength=count)
    total = np.bincount(labels.ravel(), minlength=count)
    keep = inside >= share * np.maximum(total, 1)
    keep[0] = False
    return keep[labels]


def find_rgbd_objects(
    color: np.ndarray,
    depth: np.ndarray,
    intrinsics: Intrinsics,
    config: RGBDConfig = RGBDConfig(),
    obstacles: bool = True,
) -> RGBDObjects:
    """The support plane of an RGB-D frame and the objects standing on it (module doc).

    Args:
        color: RGB image (H, W, 3), uint8.
        depth: registered depth along the optical axis, float32 (H, W) [m], NaN where
            invalid (`symgrasp.planner.depth_image.as_depth`).
        intrinsics: the camera's.
        config: thresholds and sizes.
        obstacles: trace the obstacles beyond the support too (False: ``obstacles`` empty).

    Raises:
        PlannerError: no plane, or nothing stands on it.
    """
    height, width = depth.shape
    points = intrinsics.backproject(depth)
    stride = config.plane_stride
    plane = fit_support_plane(points[::stride, ::stride].reshape(-1, 3), seed=config.seed)
    scale = 2 if min(height, width) >= 200 else 1
    h = plane.heights(points[::scale, ::scale])
    valid = np.isfinite(h)
    z = depth[::scale, ::scale]
    z_ref = float(np.nanmedian(z[valid & (np.abs(np.nan_to_num(h)) < plane.threshold_m)]))
    growth = np.clip((np.nan_to_num(z, nan=z_ref) / z_ref) ** 2, 0.25, 9.0).astype(np.float32)
    sigma_px = float(np.clip(config.relief_sigma_m * intrinsics.fx / (z_ref * scale), 3.0, 60.0))
    relief, band = _relief(h, valid, growth, plane, sigma_px, config)
    h = np.where(valid, h - relief, np.nan)
    image = cv2.GaussianBlur(color.astype(np.float32), (0, 0), 1.0)[::scale, ::scale]
    values = np.nan_to_num(h)
    band_map = band * growth  # the noise grows as depth^2 (structured light, stereo)
    support = valid & (np.abs(values) <= band_map)
    lift = max(config.min_height_m, band)
    above = valid & (values > np.maximum(config.min_height_m, band_map))
    colour = fit_support_colour(image, support, config.colour, seed=config.seed)
    kernel = np.ones((3, 3), np.uint8)
    differs = (colour.distance(image) > colour.threshold).astype(np.uint8)
    differs = cv2.morphologyEx(differs, cv2.MORPH_OPEN, kernel).astype(bool)
    # lone flying pixels go; scattered missing depth inside an object does not break it
    seeds = above & cv2.morphologyEx(
        (above | ~valid).astype(np.uint8), cv2.MORPH_OPEN, kernel
    ).astype(bool)
    # a low object: its median height over the noise there (heights scaled to z_ref)
    low_lift = max(config.min_low_height_m, 0.5 * band)
    grown = _grow(seeds, differs & ~support) | _low_objects(
        differs & ~above, valid, values / growth, low_lift, config.min_low_pixels
    )
    grown = cv2.morphologyEx(grown.astype(np.uint8), cv2.MORPH_CLOSE, kernel).astype(bool)
    grown = _fill_blind_holes(grown, support)
    mask = _on_support(grown, _support_region(support), config.on_support_share)
    border = np.zeros(mask.shape, bool)
    border[0], border[-1], border[:, 0], border[:, -1] = True, True, True, True
    outline = config.outline
    outside = []
    if obstacles:
        beyond = grown & ~mask
        outside = silhouettes_from_mask(color, beyond, scale, outline, border, refine=False)
    if config.segmentation is not None and mask.any():
        core = mask & (seeds | differs)
        work_depth = np.where(valid, depth[::scale, ::scale], np.nan).astype(np.float32)
        flat = np.full_like(image, 128.0)  # cut by necks and depth steps, not print or shading
        mask = separated_mask(mask, flat, work_depth, config.segmentation, core=core) > 0
    found = silhouettes_from_mask(color, mask, scale, outline, border)
    if not found:
        raise PlannerError(
            f"no object found in the RGB-D frame: nothing over {outline.min_area_px:.0f} px^2 "
            f"stands more than {1e3 * lift:.0f} mm above the support plane"
        )
    full = plane.heights(points)
    if scale > 1:
        relief = cv2.resize(relief, (width, height), interpolation=cv2.INTER_LINEAR)
    heights = (full - relief).astype(np.float32)
    tops = []
    for sil in found:
        u0, v0, u1, v1 = sil.box
        inside = heights[v0:v1, u0:u1][sil.box_mask]
        inside = inside[np.isfinite(inside)]
        tops.append(float(np.percentile(inside, TOP_PERCENTILE)) if inside.size else lift)
    for array in (points, heights, mask):
        array.setflags(write=False)
    return RGBDObjects(
        plane=plane,
        points_opt=points,
        heights=heights,
        band_m=band,
        relief_m=float(np.abs(relief).max()),
        silhouettes=tuple(found),
        tops=tuple(tops),
        obstacles=tuple(outside),
        object_mask=mask,
        scale=scale,
    )
