"""Merging the over-segmented parts of a region back into objects (step 3 of
`symgrasp.planner.segmentation`).

Every pair of neighbouring regions has features (`PairFeatures`), and `apart_score` is a
logistic model of them: the log-odds that the two are different objects (its weights and
how they were fitted: `symgrasp.planner.segmentation`). The pair with the lowest score is
merged first and the features recomputed, until every pair scores over 0. Pixels
throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.segmentation_config import SegmentationConfig
from symgrasp.planner.segmentation_regions import PixelMaps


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
    radius = np.zeros(n)  # the largest inscribed radius of each region (0 outside: unused)
    inside = labels > 0
    np.maximum.at(radius, labels[inside], context.dist[inside])
    quiet = context.quiet & inside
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


def merge_regions(labels: np.ndarray, context: PixelMaps, config: SegmentationConfig) -> np.ndarray:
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
