"""The truth of a synthetic mask, and the independent check of a grasp against it.

A true region is an analytic outline in pixels (a polygon's vertices, or a smooth curve
sampled densely) minus discs (bites, notches). `TrueRegion` holds the outline resampled
every `DENSE_PX`; its signed distance is exact to that polyline (the segments either side
of the nearest sample, `scipy.spatial.cKDTree`), and its gradient is the outward normal of
the nearest boundary point, which at a polygon's corner is the direction from the vertex:
a corner's normals fan across its cone. Nothing here uses the planner.

`check_grasp` measures a grasp against it: each contact within ``tol_px`` of the true
boundary, and the grasp's claimed ``mu_required`` within ``tol_mu`` of the friction the
true boundary needs at those contacts (max |tan a_i| of the true normals against the
closing chord, paper eq. 4-5), taken as the range over the true normals within ``tol_px``
of each contact (a disc of 481 points), so that a contact at a true corner may use any
normal of its cone.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.spatial import cKDTree

from symgrasp.planner import shapes

WIDTH, HEIGHT = 640, 480  # image size [px]
DENSE_PX = 0.05  # spacing of the dense truth samples [px]
BAND_PX = 8.0  # the mask's signed distance is exact within this of the outline [px]


def _ccw(points: np.ndarray) -> np.ndarray:
    return points if shapes.signed_area(points) > 0 else points[::-1].copy()


def _densify(ring: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along a closed polyline (K, 2) no more than ``spacing`` apart, vertices kept,
    and the index of the side each lies on (the side starting at it, for a vertex)."""
    edge = np.roll(ring, -1, axis=0) - ring
    k = np.maximum(1, np.ceil(np.linalg.norm(edge, axis=1) / spacing).astype(int))
    side = np.repeat(np.arange(len(ring)), k)
    start = np.cumsum(k) - k
    frac = (np.arange(k.sum()) - start[side]) / k[side]
    return ring[side] + frac[:, None] * edge[side], side


@dataclass(frozen=True, eq=False)
class TrueRegion:
    """A true region in pixels: an outline minus discs.

    Attributes:
        name: the outline's name.
        outline: the outline's vertices (polygon) or samples (smooth), (K, 2) [px],
            counter-clockwise in (u, v).
        polygonal: True when ``outline`` holds exact vertices.
        discs: (centre u, centre v, radius) of every disc removed, (D, 3) [px].
        dense: the outline sampled every `DENSE_PX`, (M, 2) [px].
        dense_normal: outward unit normals there, (M, 2).
    """

    name: str
    outline: np.ndarray
    polygonal: bool
    discs: np.ndarray
    dense: np.ndarray
    dense_normal: np.ndarray

    @classmethod
    def of(cls, name: str, outline: np.ndarray, polygonal: bool, discs) -> TrueRegion:
        outline = _ccw(np.asarray(outline, float))
        dense, side = _densify(outline, DENSE_PX)
        if polygonal:  # each sample takes its side's normal (a vertex: the side after it)
            edge = np.roll(outline, -1, 0) - outline
            tangent = (edge / np.linalg.norm(edge, axis=1)[:, None])[side]
        else:
            tangent = np.roll(dense, -1, 0) - np.roll(dense, 1, 0)
            tangent /= np.linalg.norm(tangent, axis=1)[:, None]
        # counter-clockwise in (u, v): inward (-t2, t1), outward (t2, -t1)
        normal = np.c_[tangent[:, 1], -tangent[:, 0]]
        return cls(name, outline, polygonal, np.asarray(discs, float).reshape(-1, 3), dense,
                   normal)  # fmt: skip

    @property
    def _tree(self) -> cKDTree:
        tree = self.__dict__.get("_tree_cache")
        if tree is None:
            tree = cKDTree(self.dense)
            object.__setattr__(self, "_tree_cache", tree)
        return tree

    def _outline_distance(self, p: np.ndarray, bound: float = np.inf):
        """Signed distance to the outline (> 0 outside) and its gradient (the outward unit
        normal of the nearest boundary point) at points (N, 2), NaN beyond ``bound``: exact
        to the dense polyline, on its segments either side of the nearest sample; where the
        nearest point is a vertex (a polygon's corner) the gradient is the direction from
        it, so that a corner's normals fan across its cone."""
        dist, k = self._tree.query(p, distance_upper_bound=bound)
        far = ~np.isfinite(dist)
        m = len(self.dense)
        k = np.where(far, 0, k)
        vertex = self.dense[k]
        best = np.full(len(p), np.inf)
        signed = np.zeros(len(p))
        grad = np.zeros((len(p), 2))
        normals = []
        for a, b in (((k - 1) % m, k), (k, (k + 1) % m)):
            e = self.dense[b] - self.dense[a]
            normal = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
            normals.append(normal)
            t = np.sum((p - self.dense[a]) * e, axis=1) / np.sum(e * e, axis=1)
            foot = self.dense[a] + np.clip(t, 0.0, 1.0)[:, None] * e
            d = np.linalg.norm(p - foot, axis=1)
            take = (t > 0) & (t < 1) & (d < best)
            side = np.where(np.sum((p - foot) * normal, axis=1) >= 0, 1.0, -1.0)
            best = np.where(take, d, best)
            signed = np.where(take, side * d, signed)
            grad = np.where(take[:, None], normal, grad)
        offset = p - vertex
        d_vertex = np.linalg.norm(offset, axis=1)
        at_vertex = d_vertex <= best
        side = np.where(np.sum(offset * (normals[0] + normals[1]), axis=1) >= 0, 1.0, -1.0)
        fan = side[:, None] * offset / np.maximum(d_vertex, 1e-12)[:, None]
        fan = np.where((d_vertex > 1e-9)[:, None], fan, normals[1])
        signed = np.where(at_vertex, side * d_vertex, signed)
        grad = np.where(at_vertex[:, None], fan, grad)
        return np.where(far, np.nan, signed), grad

    def signed_distance(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance to the region [px] (> 0 outside), and the outward unit normal of
        the nearest boundary (the gradient of the distance), at points (N, 2)."""
        p = np.atleast_2d(np.asarray(p, float))
        d, grad = self._outline_distance(p)
        for cu, cv, r in self.discs:
            off = p - (cu, cv)
            rho = np.maximum(np.linalg.norm(off, axis=1), 1e-12)
            d_disc = r - rho  # the region's distance outside it: > 0 inside the disc
            take = d_disc > d
            d = np.where(take, d_disc, d)
            grad = np.where(take[:, None], -off / rho[:, None], grad)
        return d, grad

    def inside_mask(self, jitter: np.ndarray | None = None) -> np.ndarray:
        """Pixel-centre mask (HEIGHT, WIDTH) of the region, its distance plus ``jitter``
        (HEIGHT, WIDTH) [px] negative. The distance is evaluated only in a band of
        `BAND_PX` around the outline and the discs (beyond it a coarse fill decides)."""
        coarse = np.zeros((HEIGHT, WIDTH), np.uint8)
        cv2.fillPoly(coarse, [np.round(self.dense * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        edge = np.zeros((HEIGHT, WIDTH), np.uint8)
        cv2.polylines(edge, [np.round(self.dense * 16).astype(np.int32)], True, 1, 1, cv2.LINE_8, 4)
        for cu, cv, r in self.discs:
            cv2.circle(edge, (round(cu * 16), round(cv * 16)), round(r * 16), 1, 1, cv2.LINE_8, 4)
        near = cv2.distanceTransform(1 - edge, cv2.DIST_L2, 3) <= BAND_PX
        vv, uu = np.nonzero(near)
        pts = np.c_[uu, vv].astype(float)
        d, _ = self._outline_distance(pts, BAND_PX)
        inside = coarse[vv, uu].astype(bool)
        # beyond the outline's band only the sign matters: the coarse fill's
        d = np.where(np.isfinite(d), d, np.where(inside, -BAND_PX, BAND_PX))
        for cu, cv, r in self.discs:
            d = np.maximum(d, r - np.linalg.norm(pts - (cu, cv), axis=1))
        if jitter is not None:
            d = d + jitter[vv, uu]
        mask = coarse.astype(bool)
        for cu, cv, r in self.discs:  # far from every edge: inside a disc is outside
            inside_disc = np.zeros((HEIGHT, WIDTH), np.uint8)
            cv2.circle(
                inside_disc, (round(cu * 16), round(cv * 16)), round(r * 16), 1, -1, cv2.LINE_8, 4
            )
            mask &= ~inside_disc.astype(bool)
        mask[vv, uu] = d < 0
        return mask


@dataclass(frozen=True)
class GraspCheck:
    """A grasp measured against the true region.

    Attributes:
        offset_px: each contact's distance from the true boundary, (2,) [px].
        mu_true: (least, greatest) friction the true boundary needs at the contacts over
            the true normals within the tolerance of them.
        passed: both contacts within the tolerance and the claimed mu_required within
            ``tol_mu`` of that range.
    """

    offset_px: np.ndarray
    mu_true: tuple[float, float]
    passed: bool


# sample points of the disc of unit radius: its centre and rings at 1/4 .. 1, 96 directions
_ANGLES = np.linspace(0, 2 * np.pi, 96, endpoint=False)
_RING = np.vstack(
    [np.zeros((1, 2))]
    + [r * np.c_[np.cos(_ANGLES), np.sin(_ANGLES)] for r in (0.25, 0.5, 0.75, 1.0)]
)


def check_grasp(region: TrueRegion, p1, p2, mu_required: float, tol_px: float = 1.0,
                tol_mu: float = 0.05) -> GraspCheck:  # fmt: skip
    """Check one grasp's contacts ``p1``, ``p2`` (2,) [px] and its claimed ``mu_required``
    against the true region (module doc)."""
    p = np.array([p1, p2], float)
    d, _ = region.signed_distance(p)
    chord = p[1] - p[0]
    chord /= np.linalg.norm(chord)
    ranges = []
    for k, towards in ((0, chord), (1, -chord)):
        _, outward = region.signed_distance(p[k] + tol_px * _RING)
        cos = -outward @ towards  # inward normal against the direction to the other contact
        sin = np.abs(outward[:, 0] * towards[1] - outward[:, 1] * towards[0])
        mu = np.where(cos > 1e-9, sin / np.maximum(cos, 1e-9), np.inf)
        ranges.append((float(mu.min()), float(mu.max())))
    low = max(r[0] for r in ranges)
    high = max(r[1] for r in ranges)
    near = bool(np.all(np.abs(d) <= tol_px))
    return GraspCheck(np.abs(d), (low, high),
                      near and low - tol_mu <= mu_required <= high + tol_mu)  # fmt: skip
