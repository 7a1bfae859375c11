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


@dataclass(frozen=True)
class _Regions:
    """Per label (arrays over the labels 0..n-1, 0 outside): what the features need of a
    region, all of it sums and maxima, so that two regions merge by adding them."""

    area: np.ndarray  # pixels
    radius: np.ndarray  # largest distance transform of the core inside [px]
    quiet_sum: np.ndarray  # (n, 3) summed colour of the pixels off the colour edges
    quiet_count: np.ndarray  # how many those are
    colour_sum: np.ndarray  # (n, 3) summed colour of all its pixels
    boundary: np.ndarray  # 4-neighbour pixel pairs with another label (0 included)


@dataclass(frozen=True)
class _Pairs:
    """Per pair of neighbouring regions (a < b, sorted by a then b), arrays (P,): sums and
    maxima over the 4-neighbour pixel pairs between them."""

    a: np.ndarray
    b: np.ndarray
    count: np.ndarray  # pixel pairs
    neck_half: np.ndarray  # largest distance transform of the core either side [px]
    edge_sum: np.ndarray  # pixel pairs with a colour edge either side
    jump_sum: np.ndarray  # pixel pairs with a depth step either side


def _measure(labels: np.ndarray, context: PixelMaps) -> tuple[_Regions, _Pairs]:
    """The regions' and their pairs' sums of ``labels`` (int (h, w), 0 outside)."""
    n = int(labels.max()) + 1
    area = np.bincount(labels.ravel(), minlength=n)
    radius = np.zeros(n)  # the largest inscribed radius of each region (0 outside: unused)
    inside = labels > 0
    np.maximum.at(radius, labels[inside], context.dist[inside])
    quiet = context.quiet & inside
    channels = [context.image[..., c] for c in range(3)]
    quiet_sum = np.stack(
        [np.bincount(labels[quiet], weights=c[quiet], minlength=n) for c in channels], axis=1
    )
    colour_sum = np.stack(
        [np.bincount(labels.ravel(), weights=c.ravel(), minlength=n) for c in channels], axis=1
    )
    lp, lq, ip, iq = _neighbour_pairs(labels)
    differ = lp != lq
    lp, lq, ip, iq = lp[differ], lq[differ], ip[differ], iq[differ]
    boundary = np.bincount(lp, minlength=n) + np.bincount(lq, minlength=n)
    inner = (lp > 0) & (lq > 0)
    lp, lq, ip, iq = lp[inner], lq[inner], ip[inner], iq[inner]
    a, b = np.minimum(lp, lq), np.maximum(lp, lq)
    keys, inverse = np.unique(a * n + b, return_inverse=True)
    dist = context.dist.ravel()
    neck_half = np.zeros(len(keys))
    np.maximum.at(neck_half, inverse, np.maximum(dist[ip], dist[iq]))
    edges = context.edges.ravel()
    edge_sum = np.bincount(inverse, weights=(edges[ip] | edges[iq]).astype(float))
    if context.steps is not None:
        steps = context.steps.ravel()
        jump_sum = np.bincount(inverse, weights=(steps[ip] | steps[iq]).astype(float))
    else:
        jump_sum = np.zeros(len(keys))
    regions = _Regions(
        area, radius, quiet_sum, np.bincount(labels[quiet], minlength=n).astype(float),
        colour_sum, boundary,
    )  # fmt: skip
    count = np.bincount(inverse, minlength=len(keys))
    return regions, _Pairs(keys // n, keys % n, count, neck_half, edge_sum, jump_sum)


def _features(r: _Regions, p: _Pairs) -> PairFeatures:
    """`PairFeatures` from the sums: a region's colour is its mean off the colour edges,
    or over all its pixels when fewer than 10 are off them."""
    loud = r.quiet_count < 10  # too few pixels off the edges: all of them
    colour = np.where(loud[:, None], r.colour_sum, r.quiet_sum)
    weights = np.where(loud, r.area, r.quiet_count)
    colour = colour / np.maximum(weights, 1)[:, None]
    pa, pb = p.a, p.b
    ca, cb = colour[pa], colour[pb]
    na, nb = np.linalg.norm(ca, axis=1), np.linalg.norm(cb, axis=1)
    cos = np.sum(ca * cb, axis=1) / np.maximum(na * nb, 1e-9)
    small = np.where(r.area[pa] <= r.area[pb], pa, pb)
    return PairFeatures(
        a=pa,
        b=pb,
        neck=p.neck_half / np.maximum(np.minimum(r.radius[pa], r.radius[pb]), 1e-9),
        angle=np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))),
        brightness=np.minimum(na, nb) / np.maximum(np.maximum(na, nb), 1e-9),
        on_edge=p.edge_sum / p.count,
        jump=p.jump_sum / p.count,
        cut_share=p.count / np.maximum(r.boundary[small], 1),
        small_area=np.minimum(r.area[pa], r.area[pb]).astype(float),
    )


def pair_features(labels: np.ndarray, context: PixelMaps) -> PairFeatures:
    """Features of every pair of neighbouring regions of ``labels`` (int (h, w), 0 outside)."""
    return _features(*_measure(labels, context))


def _merged(r: _Regions, p: _Pairs, k: int) -> tuple[_Regions, _Pairs]:
    """The sums after pair ``k``'s region b joins its region a: b's sums added to a's (its
    pixel pairs with a no longer on either boundary), b's pairs become a's, pairs that
    meet summed; b's entries stay, unused."""
    a, b = int(p.a[k]), int(p.b[k])
    area, radius, boundary = r.area.copy(), r.radius.copy(), r.boundary.copy()
    quiet_sum, quiet_count, colour_sum = (
        r.quiet_sum.copy(),
        r.quiet_count.copy(),
        r.colour_sum.copy(),
    )
    area[a] += area[b]
    radius[a] = max(radius[a], radius[b])
    quiet_sum[a] += quiet_sum[b]
    quiet_count[a] += quiet_count[b]
    colour_sum[a] += colour_sum[b]
    boundary[a] += boundary[b] - 2 * p.count[k]
    keep = np.arange(len(p.a)) != k
    pa, pb = np.where(p.a == b, a, p.a)[keep], np.where(p.b == b, a, p.b)[keep]
    lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
    n = len(area)
    keys, inverse = np.unique(lo * n + hi, return_inverse=True)
    neck_half = np.zeros(len(keys))
    np.maximum.at(neck_half, inverse, p.neck_half[keep])

    def summed(x: np.ndarray) -> np.ndarray:
        return np.bincount(inverse, weights=x[keep], minlength=len(keys))

    pairs = _Pairs(
        keys // n, keys % n, summed(p.count.astype(float)).astype(p.count.dtype), neck_half,
        summed(p.edge_sum), summed(p.jump_sum),
    )  # fmt: skip
    return _Regions(area, radius, quiet_sum, quiet_count, colour_sum, boundary), pairs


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
    regions, pairs = _measure(labels, context)
    root = np.arange(len(regions.area))
    while len(pairs.a):
        score = apart_score(_features(regions, pairs), context.steps is not None, config)
        k = int(np.argmin(score))
        if score[k] > 0:
            break
        root[root == pairs.b[k]] = pairs.a[k]
        regions, pairs = _merged(regions, pairs, k)
    labels = root[labels]
    values = np.unique(labels)
    lut = np.zeros(int(values.max()) + 1, np.int32)
    lut[values[values > 0]] = np.arange(1, int((values > 0).sum()) + 1)
    return lut[labels]
