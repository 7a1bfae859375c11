"""From an object's pixel outline and the depth to its metric outline on the support plane,
and from a grasp planned there back to the camera.

Heights along an outline (`boundary_heights`): each outline point's height is read from
the heights (above the support, `symgrasp.planner.rgbd_objects`) a few pixels inside the
object along the outline's normal (`INSET_PX`: the outline pixel itself mixes object and
background) and extrapolated to the outline by a straight line through them (a side wall
seen at a tilt rises from the support at the outline, a top is flat: either way the line
gives the height at the edge); where none of them has depth (the sensor's shadow along an
edge), the same line through reads deeper inside (`DEEP_INSET_PX`); remaining gaps are
interpolated along the outline, and a median filter of `HEIGHT_FILTER` points runs along
it.

Metric outline (`edge_points`): the measured points just inside each outline pixel are
dropped along the normal onto the support, and their footprint extrapolated to the edge.
A tilted camera sees an object's sides, and its image outline runs along the bottom edge
on the near side and the top edge on the far side: dropped, both land on the object's
footprint, where one height for the whole outline (`symgrasp.planner.pipeline`'s metric
plans) would stretch it by height x tan(tilt). (Intersecting each pixel's ray with the
plane at the point's height, `outline_on_plane`, is the same in exact arithmetic but
multiplies a height's error by 1 / tan of the ray's elevation: a grazing ray and a tall
object's top throw the point metres away.)

Grasps (`metric_fields`): the jaws close parallel to the support. The grasp's centre lies
between the contacts at half the object's local top (the `TOP_PERCENTILE` of the heights
of its pixels within half a jaw depth of the grasp line): ``approach_depth_m`` is how far
the pads' centre goes below that top, and the fingertips stay above the support.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasps import Grasp
from symgrasp.planner.intrinsics import Intrinsics
from symgrasp.planner.rgbd_objects import TOP_PERCENTILE
from symgrasp.planner.support_plane import SupportPlane

INSET_PX = (2.0, 3.0, 4.0, 5.0)  # outline heights are read this far inside the object [px]
DEEP_INSET_PX = (8.0, 11.0, 14.0)  # ... or, where none of those has depth, this far
FOOTPRINT_PERCENTILES = (2.0, 98.0)  # an object's footprint box: these percentiles ...
FOOTPRINT_MARGIN_M = 0.01  # ... of its points on the plane, grown by this much [m]
HEIGHT_FILTER = 9  # points in the median filter of the heights along an outline
GRASP_FRACTION = 0.5  # the centre closes at this fraction of the object's local top
MIN_HALF_BAND_M = 0.003  # the local top is read at least this far either side of the line


@dataclass(frozen=True, eq=False)
class MetricGrasp:
    """Where the gripper goes for one grasp, in the camera's optical frame
    (`symgrasp.planner.intrinsics`), with its pixel measures.

    Attributes:
        center_opt: the point midway between the pads where they close, shape (3,) [m].
        axis_opt: unit closing direction, from the p1 jaw towards p2, parallel to the
            support, shape (3,).
        width_m: opening at the contacts along the closing line [m].
        approach_depth_m: how far below the object's local top the centre is [m] (along
            the support's normal).
        top_m: the object's local top above the support [m].
        s1_px, s2_px: the contacts' arc lengths along the pixel contour [px].
        width_px: the width measured between the contacts' pixels [px].
    """

    center_opt: np.ndarray
    axis_opt: np.ndarray
    width_m: float
    approach_depth_m: float
    top_m: float
    s1_px: float
    s2_px: float
    width_px: float


def _circular_median(values: np.ndarray, size: int) -> np.ndarray:
    half = size // 2
    return np.median([np.roll(values, k) for k in range(-half, half + 1)], axis=0)


def _at_the_edge(reads: np.ndarray, insets) -> tuple[np.ndarray, np.ndarray]:
    """(height at inset 0 (N,), known (N,) bool) from heights read at ``insets`` (K, N): a
    least-squares line through the valid reads (`_line_at_zero`), never above the highest
    of them nor below 0."""
    h, known = _line_at_zero(reads, insets)
    h = np.minimum(h, np.max(np.where(np.isfinite(reads), reads, -np.inf), axis=0))
    return np.where(known, np.maximum(h, 0.0), np.nan), known


def boundary_heights(
    points_px: np.ndarray, heights: np.ndarray, fallback: float, inward: float = 1.0
) -> np.ndarray:
    """Heights [m] of a closed outline's points (N, 2) [px] read inside the object (module
    docstring): shape (N,).

    Args:
        points_px: the outline, counter-clockwise in (u, v) (its normal (-t2, t1) points
            inside), densely sampled.
        heights: heights above the support, (H, W) [m], NaN where unknown.
        fallback: the height where none is known along the whole outline [m].
        inward: +1 when the object is inside the outline, -1 when outside it (a hole).
    """
    tangent = np.roll(points_px, -1, axis=0) - np.roll(points_px, 1, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normal = inward * np.column_stack([-tangent[:, 1], tangent[:, 0]])
    rows, cols = heights.shape

    def read(insets) -> np.ndarray:
        out = []
        for inset in insets:
            p = np.round(points_px + inset * normal).astype(int)
            u, v = np.clip(p[:, 0], 0, cols - 1), np.clip(p[:, 1], 0, rows - 1)
            out.append(heights[v, u])
        return np.array(out)  # (K, N)

    h, known = _at_the_edge(read(INSET_PX), INSET_PX)
    deep_h, deep_known = _at_the_edge(read(DEEP_INSET_PX), DEEP_INSET_PX)
    h = np.where(known, h, deep_h)  # a missing edge (a sensor's shadow): look deeper
    known |= deep_known
    h = h[known]
    if not known.any():
        return np.full(len(points_px), float(fallback))
    index = np.arange(len(points_px))
    filled = np.interp(index, index[known], h, period=len(points_px))
    if len(filled) >= HEIGHT_FILTER:
        filled = _circular_median(filled, HEIGHT_FILTER)
    return np.maximum(filled, 0.0)


def _line_at_zero(values: np.ndarray, insets) -> tuple[np.ndarray, np.ndarray]:
    """(value at inset 0 (N,), known (N,)) of a least-squares line through the finite
    ``values`` (K, N) read at ``insets`` (one read: that read)."""
    x = np.asarray(insets, dtype=float)[:, None]
    w = np.isfinite(values).astype(float)
    r = np.nan_to_num(values)
    s0, s1, s2 = w.sum(0), (w * x).sum(0), (w * x * x).sum(0)
    t0, t1 = (w * r).sum(0), (w * x * r).sum(0)
    det = s0 * s2 - s1 * s1
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.where(det > 1e-9, (s2 * t0 - s1 * t1) / det, t0 / s0)
    return value, s0 > 0


def edge_points(
    points_px: np.ndarray,
    points_opt: np.ndarray,
    heights: np.ndarray,
    intrinsics: Intrinsics,
    plane: SupportPlane,
    fallback: float,
    inward: float = 1.0,
    footprint: np.ndarray | None = None,
) -> np.ndarray:
    """The outline's points on the plane, (N, 3) plane frame [m]: x, y the footprint, z
    the height at the edge (module docstring).

    Each point's measured neighbours inside the object (`INSET_PX`, else `DEEP_INSET_PX`)
    are dropped onto the support along its normal; a line through their (x, y) against
    the inset, at inset 0, is the footprint point (a side wall drops onto one point at any
    inset, a top recedes with it). Dropping measured points never amplifies the depth's
    noise, where intersecting a ray with a height would (by 1 / tan of the ray's
    elevation). Points with no depth near them are interpolated along the outline; with
    none at all, the rays meet the plane at the ``fallback`` height.

    Args:
        points_px: the outline (N, 2) [px], counter-clockwise in (u, v).
        points_opt: every pixel's optical-frame point (H, W, 3) [m], NaN where invalid.
        heights: every pixel's height above the support (H, W) [m], NaN where invalid.
        intrinsics, plane: the camera's and the support's.
        fallback: the height where no depth is known along the whole outline [m].
        inward: +1 when the object is inside the outline, -1 when outside it (a hole).
        footprint: the object's own points on the plane (M, 2) [m], or None: a read
            outside their `FOOTPRINT_PERCENTILES` box grown by `FOOTPRINT_MARGIN_M` is a
            flying pixel or the background seen past the edge, and left out.
    """
    box = None
    if footprint is not None and len(footprint):
        lo, hi = np.percentile(footprint, FOOTPRINT_PERCENTILES, axis=0)
        box = (lo - FOOTPRINT_MARGIN_M, hi + FOOTPRINT_MARGIN_M)
    tangent = np.roll(points_px, -1, axis=0) - np.roll(points_px, 1, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normal = inward * np.column_stack([-tangent[:, 1], tangent[:, 0]])
    rows, cols = heights.shape
    n = len(points_px)
    out = np.full((n, 3), np.nan)
    known = np.zeros(n, bool)
    for insets in (INSET_PX, DEEP_INSET_PX):
        p = np.round(points_px[None] + np.asarray(insets)[:, None, None] * normal[None]).astype(int)
        u, v = np.clip(p[..., 0], 0, cols - 1), np.clip(p[..., 1], 0, rows - 1)
        h = heights[v, u]  # (K, N)
        q = plane.to_plane(points_opt[v, u].reshape(-1, 3)).reshape(*h.shape, 3)
        q[..., 2] = h
        q[~np.isfinite(h)] = np.nan
        if box is not None:
            outside = np.any((q[..., :2] < box[0]) | (q[..., :2] > box[1]), axis=-1)
            q[outside], h = np.nan, np.where(outside, np.nan, h)
        fit = [_line_at_zero(q[..., c], insets) for c in range(2)]
        z, ok = _at_the_edge(h, insets)
        new = ok & ~known
        out[new] = np.column_stack([fit[0][0], fit[1][0], z])[new]
        known |= ok
    if not known.any():
        return outline_on_plane(points_px, np.full(n, float(fallback)), intrinsics, plane)
    index = np.arange(n)
    for c in range(3):
        out[:, c] = np.interp(index, index[known], out[known, c], period=n)
        if n >= HEIGHT_FILTER:
            out[:, c] = _circular_median(out[:, c], HEIGHT_FILTER)
    return out


def outline_on_plane(
    points_px: np.ndarray, h: np.ndarray, intrinsics: Intrinsics, plane: SupportPlane
) -> np.ndarray:
    """Plane-frame points (N, 3) [m] of outline pixels (N, 2) at heights h (N,) [m]: x, y on
    the support, z the height (module docstring).

    Raises:
        PlannerError: a pixel's ray does not meet its height's plane in front of the
            camera (the pixel is above the support's horizon).
    """
    rays = intrinsics.rays(points_px)
    towards = rays @ plane.normal_opt
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (np.asarray(h, dtype=float) - plane.offset_m) / towards
    if not np.all(np.isfinite(t) & (t > 0)):
        raise PlannerError("an outline pixel's ray does not meet the support plane")
    return plane.to_plane(t[:, None] * rays)


def tidy_outline(q_plane: np.ndarray, min_step: float) -> np.ndarray:
    """The outline's points (N, 3) (plane frame) without the pile-ups of vertical edges.

    An upright edge of the object (a box's corner, a cylinder's side seen at a tilt) is a
    run of outline pixels whose points all drop onto one footprint point: there the
    dropped outline dithers back and forth by the depth's noise, and its spline would
    curl into tiny loops (grasps of no width). Points closer than ``min_step`` [m] to the
    last one kept are dropped, then, twice, every point where the outline turns back
    (its two segments at more than 90 degrees) over a step under 3 ``min_step``.
    """
    keep = [0]
    for i in range(1, len(q_plane)):
        if np.linalg.norm(q_plane[i, :2] - q_plane[keep[-1], :2]) >= min_step:
            keep.append(i)
    q = q_plane[keep]
    for _ in range(2):
        if len(q) < 8:
            break
        a = q[:, :2] - np.roll(q[:, :2], 1, axis=0)
        b = np.roll(q[:, :2], -1, axis=0) - q[:, :2]
        short = np.minimum(np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)) < 3 * min_step
        spike = (np.einsum("ij,ij->i", a, b) < 0) & short
        spike &= ~np.roll(spike, 1)  # of two neighbouring spikes drop one per pass
        q = q[~spike]
    return q


def plane_to_pixels(q_plane: np.ndarray, intrinsics: Intrinsics, plane: SupportPlane):
    """Pixels (N, 2) of plane-frame points (N, 3) [m]."""
    return intrinsics.project(plane.to_cam(q_plane))


def contacts_in_plane(
    grasps: tuple[Grasp, ...], q_outline: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(contacts (K, 2, 3) in the plane frame [m], outline indices (K, 2)): each contact
    at the height of the nearest outline point of ``q_outline`` (N, 3)."""
    if not grasps:
        return np.zeros((0, 2, 3)), np.zeros((0, 2), int)
    xy = np.array([[g.p1, g.p2] for g in grasps], dtype=float)  # (K, 2, 2)
    d = np.linalg.norm(xy[:, :, None, :] - q_outline[None, None, :, :2], axis=-1)
    nearest = np.argmin(d, axis=-1)  # (K, 2)
    contacts = np.concatenate([xy, q_outline[nearest, 2][..., None]], axis=-1)
    return contacts, nearest


def _local_top(grasp: Grasp, q_object: np.ndarray, half_band: float, fallback: float) -> float:
    """`TOP_PERCENTILE` of the heights of the object's points (M, 3) (plane frame) within
    ``half_band`` of the grasp's contact segment, or ``fallback`` when none is."""
    a, b = np.asarray(grasp.p1, float), np.asarray(grasp.p2, float)
    ab = b - a
    t = np.clip((q_object[:, :2] - a) @ ab / max(float(ab @ ab), 1e-18), 0.0, 1.0)
    near = np.linalg.norm(q_object[:, :2] - (a + t[:, None] * ab), axis=1) <= half_band
    if not near.any():
        return fallback
    return float(np.percentile(q_object[near, 2], TOP_PERCENTILE))


def metric_fields(
    grasps: tuple[Grasp, ...],
    contacts_px: np.ndarray,
    plane: SupportPlane,
    q_object: np.ndarray,
    top: float,
    half_band: float,
    pixel_samples: np.ndarray,
    pixel_length: float,
) -> tuple[MetricGrasp, ...]:
    """The optical-frame place and pixel measures of each grasp planned in the plane frame.

    Args:
        grasps: grasps on the object's metric outline (plane-frame x, y [m]).
        contacts_px: their contacts' pixels, (K, 2, 2).
        plane: the support.
        q_object: the object's points in the plane frame (M, 3) [m] (z the height).
        top: the object's top [m], where no point is near a grasp line.
        half_band: the local top is read within this distance of the grasp line [m].
        pixel_samples: the pixel contour sampled uniformly in arc length from s = 0, (N, 2).
        pixel_length: its length [px].
    """
    R = plane.T_cam_plane[:3, :3]
    step = pixel_length / len(pixel_samples)
    out = []
    for g, px in zip(grasps, contacts_px, strict=True):
        local = _local_top(g, q_object, max(half_band, MIN_HALF_BAND_M), top)
        centre_h = GRASP_FRACTION * local
        mid = 0.5 * (np.asarray(g.p1, float) + np.asarray(g.p2, float))
        centre = plane.to_cam(np.array([[mid[0], mid[1], centre_h]]))[0]
        axis = R @ np.array([np.cos(g.angle), np.sin(g.angle), 0.0])
        s_px = [step * float(np.argmin(np.linalg.norm(pixel_samples - p, axis=1))) for p in px]
        chord_m = float(np.linalg.norm(np.asarray(g.p2) - np.asarray(g.p1)))
        chord_px = float(np.linalg.norm(px[1] - px[0]))
        width_px = chord_px * g.width / chord_m if chord_m > 0 else 0.0
        for array in (centre, axis):
            array.setflags(write=False)
        out.append(
            MetricGrasp(
                center_opt=centre,
                axis_opt=axis,
                width_m=float(g.width),
                approach_depth_m=float(local - centre_h),
                top_m=float(local),
                s1_px=s_px[0],
                s2_px=s_px[1],
                width_px=float(width_px),
            )
        )
    return tuple(out)
