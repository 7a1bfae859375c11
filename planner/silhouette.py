"""Object silhouettes against the table, with sub-pixel boundaries.

Method (all steps vectorised; the coarse stages run on one pyrDown level when the image
is at least 200 px on its short side):

1. Table model: a quadratic polynomial in (u, v) per colour channel, fitted robustly to
   the image-border strip and refitted to every pixel classified as table. It absorbs a
   smooth lighting gradient.
2. Shadow-tolerant colour distance: a pixel I is compared with the table colour B under
   the best brightness ratio k = clip(I.B / B.B, shadow_ratio) as ``|I - k B|``, so soft
   shadows and mild highlights (the table colour scaled by k inside the ratio range) are
   table. The image is first low-pass filtered so a fine table texture averages out.
   Consequently an object whose colour is the table colour scaled by a ratio inside that
   range (a grey object on a grey table of similar brightness) cannot be separated.
3. Threshold: a robust noise level of that distance on the border strip (median +
   ``noise_factor`` x MAD), never below ``min_contrast``; opening and closing; connected
   components and their holes (``cv2.findContours`` with ``RETR_CCOMP``: outer boundaries
   and, one level down, the boundaries of their holes), outer ones above ``min_area_px``,
   holes above ``min_hole_area_px``. The opening (a 3 x 3 cross) removes anything under 3
   pixels wide at the working resolution: when it removes (most of) a region over
   ``min_area_px`` at half resolution (an object under 6 px wide, e.g. a 400 x 4 px bar),
   the image is looked at again at full resolution for those regions: the silhouettes
   there that meet one replace the half-resolution silhouettes they overlap, and every
   other half-resolution silhouette stands (at full resolution the table's texture and
   the shadows' edges are less smoothed, and the segmentation's sizes, tuned in pixels of
   half resolution, halve: a U on a checker table was cut in two at the edge of the arm's
   shadow there). When nothing is found at half resolution, every full-resolution
   silhouette is taken. A region the opening removes even there (under 3 px wide) is
   named in the error when no object is left.
4. Sub-pixel boundary (`symgrasp.planner.subpixel`): each traced boundary point is moved
   along its normal to the peak of the colour-gradient magnitude of the full-resolution
   image (smoothed by ``refine_sigma_px`` around the object, which averages noise along
   the edge too; a straight step edge's peak does not move, a curved one's by
   ~sigma^2 / 2R), sampled on a profile of +-``refine_radius_px`` and located by
   parabolic interpolation.

Orientation: boundary points are (u, v) pixels (row 0 at the top) ordered
counter-clockwise in the (u, v) coordinates taken as a right-handed frame (shoelace area
> 0), which looks clockwise on screen; this is the orientation `Contour.fit` keeps, so the
inward normal n = (-t2, t1) of the fitted contour points into the object in (u, v).
Holes run the other way, clockwise in (u, v) (shoelace area < 0), as the holes of
`symgrasp.planner.shapes.Outline` do: the material is on the left of both. `Contour.fit` turns a
hole into its own counter-clockwise contour (the hole as a region, its inward normal
pointing into the hole, away from the material), which is what `symgrasp.planner.holes` plans on.

Masks are kept cropped to the silhouette's bounding box (``box_mask``, ``box``): 500
objects in a 10000 x 10000 image would otherwise hold 500 full-size masks. The
``mask`` property builds the full-size mask on request.

Several objects are returned ordered by area, largest first. An object whose mask touches
the image border is returned with ``touches_border = True`` (partly visible: its boundary
there is the image edge, not the object's outline); planners must not grasp it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.segmentation import separated_mask
from symgrasp.planner.segmentation_config import SegmentationConfig
from symgrasp.planner.shapes import polygon_centroid
from symgrasp.planner.subpixel import subpixel_boundary
from symgrasp.planner.table_model import table_distance

DEFAULT_SEGMENTATION = SegmentationConfig()


@dataclass(frozen=True)
class SilhouetteConfig:
    """Tuning of `find_silhouettes`.

    Attributes:
        min_area_px: smallest object area kept [px^2].
        min_hole_area_px: smallest hole area kept [px^2].
        border_px: width of the image-border strip that seeds the table model [px].
        shadow_ratio: (low, high) brightness ratios of the table colour still counted as
            table (soft shadows, highlights).
        noise_factor: threshold = median + noise_factor * 1.4826 * MAD of the border
            distance.
        min_contrast: lowest threshold on the colour distance [grey levels].
        max_table_threshold: a table fit whose threshold exceeds this was pulled off the
            table's colour by objects on the border (clutter): it starts again from the
            border's median colour [grey levels].
        refine_radius_px: half length of the sub-pixel search profile [px].
        refine_sigma_px: Gaussian smoothing of the image for the sub-pixel search [px].
        segmentation: how touching objects are cut apart (`symgrasp.planner.segmentation`, in
            pixels of the working resolution), or None to keep every connected region
            whole.
    """

    min_area_px: float = 150.0
    min_hole_area_px: float = 150.0
    border_px: int = 6
    shadow_ratio: tuple[float, float] = (0.45, 1.12)
    noise_factor: float = 6.0
    min_contrast: float = 18.0
    max_table_threshold: float = 80.0
    refine_radius_px: float = 4.0
    refine_sigma_px: float = 1.2
    segmentation: SegmentationConfig | None = DEFAULT_SEGMENTATION


@dataclass(frozen=True, eq=False)
class Silhouette:
    """One object's silhouette.

    Attributes:
        boundary: sub-pixel boundary points (u, v) [px], about one per 2-3 px of outline
            (one per traced pixel below 200 px image size), shape (N, 2), counter-clockwise
            in (u, v) (see the module docstring).
        area: area enclosed by the outer boundary [px^2] (holes not subtracted).
        centroid: area centroid (u, v) of that region [px], shape (2,).
        box_mask: filled object mask (pixels inside or on the outer boundary, holes
            filled) cropped to ``box``, bool (v1 - v0, u1 - u0).
        box: (u0, v0, u1, v1) the mask's pixel box in the image, end exclusive [px].
        image_size: (width, height) of the image [px].
        touches_border: True if the object is cut by the image border (partly visible).
        holes: sub-pixel boundaries of the holes, each (M, 2) [px], clockwise in (u, v)
            (module docstring), largest first; empty when the object has none.
        hole_areas: their enclosed areas [px^2], positive, in the same order.
    """

    boundary: np.ndarray
    area: float
    centroid: np.ndarray
    box_mask: np.ndarray
    box: tuple[int, int, int, int]
    image_size: tuple[int, int]
    touches_border: bool
    holes: tuple[np.ndarray, ...] = ()
    hole_areas: tuple[float, ...] = ()

    @property
    def mask(self) -> np.ndarray:
        """The filled object mask at full image size, bool (H, W) (a new array each call)."""
        width, height = self.image_size
        full = np.zeros((height, width), bool)
        u0, v0, u1, v1 = self.box
        full[v0:v1, u0:u1] = self.box_mask
        return full

    @property
    def material_mask(self) -> np.ndarray:
        """The object's own pixels at full image size, bool (H, W): those more than half
        inside the outer boundary and not more than half inside a hole (area fractions
        from a 4 x 4 supersampled fill of the box; as a renderer's segmentation samples
        pixel centres, where ``mask`` also holds every pixel the boundary crosses). A new
        array each call."""
        sub = 4
        u0, v0, u1, v1 = self.box
        fine = np.zeros(((v1 - v0) * sub, (u1 - u0) * sub), np.uint8)
        origin = np.array([u0, v0], float)

        def fill(points: np.ndarray, value: int) -> None:
            fixed = ((points - origin + 0.5) * sub - 0.5) * 16
            cv2.fillPoly(fine, [np.round(fixed).astype(np.int32)], value, cv2.LINE_8, 4)

        fill(self.boundary, 255)
        for hole in self.holes:
            fill(hole, 0)
        box = cv2.resize(fine, (u1 - u0, v1 - v0), interpolation=cv2.INTER_AREA) > 127
        width, height = self.image_size
        full = np.zeros((height, width), bool)
        full[v0:v1, u0:u1] = box
        return full


def as_rgb(image: np.ndarray) -> np.ndarray:
    """Validate an image (H, W) or (H, W, 3) uint8 and return it as RGB (H, W, 3) uint8."""
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        kind = type(image).__name__ if not isinstance(image, np.ndarray) else image.dtype
        raise PlannerError(f"image must be a uint8 NumPy array, got {kind}")
    if image.ndim == 2:
        image = image[..., None].repeat(3, axis=2)
    if image.ndim != 3 or image.shape[2] != 3 or min(image.shape[:2]) < 16:
        raise PlannerError(
            f"image must have shape (H, W) or (H, W, 3), H, W >= 16, got {image.shape}"
        )
    return image


MIN_WIDTH_PX = 3  # the 3 x 3 opening removes anything narrower at the working resolution


@dataclass(frozen=True)
class _Detection:
    """The object mask at one working resolution and the thin regions its opening lost."""

    mask: np.ndarray  # uint8 (H / scale, W / scale), after opening and closing
    thresh: float
    scale: int
    lost: tuple[tuple[float, float], ...]  # (area [px^2], width [px]) of removed regions
    lost_mask: np.ndarray | None  # bool, the pixels of those regions (None: there are none)


def _detect(img: np.ndarray, config: SilhouetteConfig, scale: int, depth) -> _Detection:
    work = (cv2.pyrDown(img) if scale == 2 else img).astype(np.float32)
    work = cv2.GaussianBlur(work, (0, 0), 1.0)
    dist, thresh = table_distance(work, config)
    raw = (dist > thresh).astype(np.uint8)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
    opened = cv2.morphologyEx(raw, cv2.MORPH_OPEN, kernel)
    mask = cv2.morphologyEx(opened, cv2.MORPH_CLOSE, kernel, iterations=2)
    if config.segmentation is not None:
        work_depth = (
            None if depth is None else depth[::scale, ::scale][: mask.shape[0], : mask.shape[1]]
        )
        mask = separated_mask(mask, work, work_depth, config.segmentation, core=opened)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(raw, connectivity=8)
    big = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] * scale * scale >= config.min_area_px)
    big = big[big > 0]
    lost, removed = [], big[:0]
    if big.size:
        kept = np.bincount(labels.ravel(), weights=mask.ravel(), minlength=count)
        # a region the opening (mostly) removed: less than half of it is left
        removed = big[kept[big] < 0.5 * stats[big, cv2.CC_STAT_AREA]]
        for label in removed:
            x, y, w, h, area = stats[label]
            region = (labels[y : y + h, x : x + w] == label).astype(np.uint8)
            region = cv2.copyMakeBorder(region, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
            width = 2.0 * float(cv2.distanceTransform(region, cv2.DIST_L2, 3).max()) * scale
            lost.append((float(area * scale * scale), width))
    lost_mask = np.isin(labels, removed) if removed.size else None
    return _Detection(mask, thresh, scale, tuple(lost), lost_mask)


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _silhouettes(img, detection: _Detection, config: SilhouetteConfig) -> list[Silhouette]:
    """The silhouettes of a detection's mask, unsorted."""
    height, width = img.shape[:2]
    scale, mask = detection.scale, detection.mask
    chains, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    hierarchy = hierarchy[0] if hierarchy is not None else np.zeros((0, 4), int)
    hc, wc = mask.shape
    found = []
    for index, chain in enumerate(chains):
        if hierarchy[index, 3] >= 0:  # a hole: taken with its parent
            continue
        if cv2.contourArea(chain) * scale * scale < config.min_area_px or len(chain) < 8:
            continue
        pts_c = chain[:, 0, :]
        touches = bool(
            pts_c[:, 0].min() <= 0
            or pts_c[:, 1].min() <= 0
            or pts_c[:, 0].max() >= wc - 1
            or pts_c[:, 1].max() >= hc - 1
        )
        refined, area = subpixel_boundary(img, chain, scale, config)
        if area < 0:
            refined, area = refined[::-1].copy(), -area
        if area < config.min_area_px:
            continue
        holes = _holes(img, chains, hierarchy, index, scale, config)
        lo = np.maximum(np.floor(refined.min(axis=0)).astype(int) - 1, 0)
        hi = np.minimum(np.ceil(refined.max(axis=0)).astype(int) + 2, [width, height])
        filled = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
        cv2.fillPoly(filled, [np.round((refined - lo) * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        found.append(
            Silhouette(
                boundary=_frozen(refined),
                area=area,
                centroid=_frozen(polygon_centroid(refined)),
                box_mask=_frozen(filled.astype(bool)),
                box=(int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])),
                image_size=(width, height),
                touches_border=touches,
                holes=tuple(_frozen(h) for h, _ in holes),
                hole_areas=tuple(a for _, a in holes),
            )
        )
    return found


def find_silhouettes(
    image: np.ndarray,
    config: SilhouetteConfig = SilhouetteConfig(),
    depth: np.ndarray | None = None,
) -> list[Silhouette]:
    """Every object in an image of a table, largest first, with its holes; touching
    objects cut apart (`symgrasp.planner.segmentation`, unless ``config.segmentation`` is None).

    Args:
        image: RGB (H, W, 3) or grey (H, W) uint8 image, row 0 at the top.
        config: thresholds and sizes.
        depth: the same view's depth along the optical axis [m], (H, W), or None: a cue
            for separating touching objects of different heights.

    Returns:
        Silhouettes ordered by area, descending (partly visible ones included, flagged).

    Raises:
        PlannerError: if the image is not a uint8 image or no object is found (the
            message names thin regions the opening removed, when there are any).
    """
    img = as_rgb(image)
    height, width = img.shape[:2]
    if depth is not None and np.shape(depth) != (height, width):
        raise PlannerError(
            f"depth must have the image's shape {(height, width)}, got {np.shape(depth)}"
        )
    detection = _detect(img, config, 2 if min(height, width) >= 200 else 1, depth)
    found = _silhouettes(img, detection, config)
    if detection.scale == 2 and (detection.lost or not found):
        # thin objects (under 6 px wide) vanish at half resolution: look at full
        lost = detection.lost_mask
        detection = _detect(img, config, 1, depth)
        full = _silhouettes(img, detection, config)
        if found and lost is not None:
            lost = lost.repeat(2, axis=0).repeat(2, axis=1)[:height, :width]
            thin = [s for s in full if _meets(s, lost)]
            taken = np.zeros((height, width), bool)
            for s in thin:
                u0, v0, u1, v1 = s.box
                taken[v0:v1, u0:u1] |= s.box_mask
            full = thin + [s for s in found if not _meets(s, taken)]
        found = full
    if not found:
        if detection.lost:
            area, thin = max(detection.lost)
            raise PlannerError(
                f"no object found in the image: {len(detection.lost)} region(s) differ from "
                f"the table (the largest {area:.0f} px^2) but are only {thin:.1f} px wide, "
                f"under the {MIN_WIDTH_PX} px the silhouette keeps"
            )
        raise PlannerError(
            f"no object found in the image: nothing differs from the table by more than "
            f"{detection.thresh:.0f} grey levels over {config.min_area_px:.0f} px^2"
        )
    found.sort(key=lambda s: -s.area)
    return found


def _meets(silhouette: Silhouette, pixels: np.ndarray) -> bool:
    """Whether a silhouette's mask shares a pixel with ``pixels`` (bool, image size)."""
    u0, v0, u1, v1 = silhouette.box
    return bool((silhouette.box_mask & pixels[v0:v1, u0:u1]).any())


def _holes(img, chains, hierarchy, parent, scale, config) -> list[tuple[np.ndarray, float]]:
    """(clockwise sub-pixel boundary, area [px^2]) of each hole of outer chain ``parent``
    over ``min_hole_area_px``, largest first."""
    holes = []
    child = hierarchy[parent, 2]
    while child >= 0:
        chain = chains[child]
        child = hierarchy[child, 0]
        if cv2.contourArea(chain) * scale * scale < config.min_hole_area_px or len(chain) < 8:
            continue
        refined, area = subpixel_boundary(img, chain, scale, config)
        if area > 0:
            refined, area = refined[::-1].copy(), -area
        if -area >= config.min_hole_area_px:
            holes.append((refined, -area))
    return sorted(holes, key=lambda h: -h[1])
