"""Tuning of the touching-object segmentation (`symgrasp.planner.segmentation`), pixels of
the image it is given."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SegmentationConfig:
    """Tuning of `symgrasp.planner.segmentation.split_regions` (pixels of its image).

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
