"""Synthetic depth-camera masks of known shapes, and anti-aliased polygon drawings.

A mask (`noisy_mask`) is the pixel-centre rasterisation (640 x 480, row 0 at the top,
pixel (u, v) is column, row) of a true region (`symgrasp.bench.mask_truth.TrueRegion`): an
analytic outline (`symgrasp.planner.shapes` and a few more: polygons, smooth curves, curves
with corners) scaled to 110 to 380 px, rotated and placed at random, minus discs, with the
failure modes of a real sensor's mask:

- edge jitter: the region's signed distance plus a random field (white noise blurred by
  `JITTER_CORRELATION_PX`, std 0.3 to 0.7 px): the boundary wanders by 1 to 2 px at its
  peaks, pixel by pixel;
- ragged runs: discs along the boundary where that field is two to three times stronger;
- missing runs and depth-shadow notches: shallow bites (1 to 2.5 px deep, 12 to 40 px
  long) and deeper notches (3 to 7 px deep, 5 to 12 px wide) cut from the boundary, part
  of the true region (the region the sensor really saw);
- holes: discs of missing depth inside, at least 8 px from the boundary (not part of the
  outer boundary's truth).

Seeds 0-999 are the range the corner fit was tuned on; 1000-1999 are held out
(`symgrasp.bench.outlines`). `polygon_drawing` draws a polygon with cv2.fillPoly and
cv2.LINE_AA instead, noise-free, and `facing_side_middles` says which grasps across its
sides a plan should have.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from symgrasp.bench.mask_truth import HEIGHT, WIDTH, TrueRegion
from symgrasp.planner import shapes

JITTER_CORRELATION_PX = 1.0  # blur of the jitter field's white noise [px]
SIZES_PX = (110.0, 380.0)  # range of a mask's drawn extent [px]
SMALL_SIZES_PX = (30.0, 110.0)  # small objects: a real frame's objects span 14 to 264 px

POLYGONS = ("rectangle", "square", "octagon", "hexagon", "triangle", "trapezoid",
            "l_shape", "t_shape", "u_shape", "cross")  # fmt: skip
SMOOTH = ("circle", "ellipse", "egg", "kidney", "smile", "star", "heart")
MIXED = ("gaussian_bell", "cookie_cutter_bell", "stadium", "d_shape")
SHAPES = POLYGONS + SMOOTH + MIXED


def _regular(k: int, phase: float = 0.0) -> np.ndarray:
    theta = phase + 2 * np.pi * np.arange(k) / k
    return np.c_[np.cos(theta), np.sin(theta)]


def _polygon(name: str, rng: np.random.Generator) -> np.ndarray:
    """Vertices (K, 2), counter-clockwise, about unit size."""
    if name == "rectangle":
        a = rng.uniform(1.3, 2.6)
        return np.array([(-a, -1), (a, -1), (a, 1), (-a, 1)]) / a
    if name == "square":
        return np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], float)
    if name == "octagon":
        return _regular(8, np.pi / 8)
    if name == "hexagon":
        return _regular(6)
    if name == "triangle":
        return _regular(3, np.pi / 2)
    if name == "trapezoid":
        top = rng.uniform(0.3, 0.7)
        return np.array([(-1, -0.6), (1, -0.6), (top, 0.6), (-top, 0.6)])
    return getattr(shapes, name)()


def _smooth(name: str, n: int) -> np.ndarray:
    """A smooth or mixed outline sampled at ``n`` points, counter-clockwise."""
    if name == "stadium":  # two half discs on a rectangle: straight sides meet arcs smoothly
        t = np.linspace(0, 1, n, endpoint=False)
        s = t * (4 + 2 * np.pi * 0.5)
        out = np.empty((n, 2))
        for i, x in enumerate(s):
            if x < 2:
                out[i] = (-1 + x, -0.5)
            elif x < 2 + np.pi * 0.5:
                a = -np.pi / 2 + (x - 2) / 0.5
                out[i] = (1 + 0.5 * np.cos(a), 0.5 * np.sin(a))
            elif x < 4 + np.pi * 0.5:
                out[i] = (1 - (x - 2 - np.pi * 0.5), 0.5)
            else:
                a = np.pi / 2 + (x - 4 - np.pi * 0.5) / 0.5
                out[i] = (-1 + 0.5 * np.cos(a), 0.5 * np.sin(a))
        return out
    if name == "d_shape":  # a half disc on its diameter: two corners between arc and line
        k = int(n * np.pi / (np.pi + 2))
        a = np.linspace(0, np.pi, k, endpoint=False)
        x = np.linspace(-1, 1, n - k, endpoint=False)
        return np.vstack([np.c_[np.cos(a), np.sin(a)], np.c_[x, np.zeros_like(x)]])
    if name == "gaussian_bell":
        return shapes.gaussian_bell(n)
    if name == "cookie_cutter_bell":
        return shapes.cookie_cutter_bell(n)
    return getattr(shapes, name)(n)


@dataclass(frozen=True, eq=False)
class NoisyMask:
    """One synthetic mask.

    Attributes:
        seed: its seed.
        image: the mask as a grey uint8 image (HEIGHT, WIDTH): object 220, table 40.
        truth: the true region (its outer boundary the grasps are checked against).
        jitter_px: the std of the edge jitter [px].
        defects: how many bites, notches and holes were cut.
    """

    seed: int
    image: np.ndarray
    truth: TrueRegion
    jitter_px: float
    defects: tuple[int, int, int]


def _place(points: np.ndarray, rng: np.random.Generator, size: float) -> np.ndarray:
    """Unit-size outline scaled to ``size`` px extent, rotated and placed in the image."""
    points = points - 0.5 * (points.max(0) + points.min(0))
    points = points * (size / np.ptp(points, axis=0).max())
    a = rng.uniform(0, 2 * np.pi)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    points = points @ rot.T
    points = points - 0.5 * (points.max(0) + points.min(0))
    fit = (np.array([WIDTH, HEIGHT]) - 40.0) / np.ptp(points, axis=0)
    points = points * min(1.0, float(fit.min()))  # a rotated box must still fit the image
    half = 0.5 * np.ptp(points, axis=0)
    margin = half + 15.0
    centre = rng.uniform(margin, np.array([WIDTH, HEIGHT]) - margin)
    return points + centre


def true_shape(name: str, rng: np.random.Generator, size: float) -> TrueRegion:
    """The named outline (`SHAPES`) at ``size`` px extent, rotated and placed at random."""
    if name in POLYGONS:
        return TrueRegion.of(name, _place(_polygon(name, rng), rng, size), True, ())
    return TrueRegion.of(name, _place(_smooth(name, 20000), rng, size), False, ())


def _boundary_discs(region: TrueRegion, rng, count: int, depth, length) -> list:
    """Discs cutting ``count`` bites of depth and length drawn from the ranges [px]."""
    discs = []
    for _ in range(count):
        k = int(rng.integers(len(region.dense)))
        q, n = region.dense[k], region.dense_normal[k]
        d, ell = rng.uniform(*depth), rng.uniform(*length)
        r = (ell**2 / 4 + d**2) / (2 * d)
        c = q + (r - d) * n
        discs.append((c[0], c[1], r))
    return discs


def noisy_mask(
    seed: int,
    shape: str | None = None,
    jitter_px: float | None = None,
    defects: bool = True,
    sizes_px: tuple[float, float] = SIZES_PX,
) -> NoisyMask:
    """The synthetic mask of ``seed`` (module doc); ``shape`` and ``jitter_px`` override
    the seed's draw, ``defects`` False cuts no bites, notches or holes, ``sizes_px`` the
    range of the extent drawn (`SMALL_SIZES_PX` for small objects)."""
    rng = np.random.default_rng(seed)
    name = shape or SHAPES[int(rng.integers(len(SHAPES)))]
    size = rng.uniform(*sizes_px)
    base = true_shape(name, rng, size)
    jitter = rng.uniform(0.3, 0.7) if jitter_px is None else jitter_px
    counts = (int(rng.integers(0, 3)), int(rng.integers(0, 3)), int(rng.integers(0, 3)))
    if not defects:
        counts = (0, 0, 0)
    discs = _boundary_discs(base, rng, counts[0], (1.0, 2.5), (12.0, 40.0))
    discs += _boundary_discs(base, rng, counts[1], (3.0, 7.0), (5.0, 12.0))
    holes = []
    lo, hi = base.dense.min(0), base.dense.max(0)
    for _ in range(50):
        if len(holes) == counts[2]:
            break
        c, r = rng.uniform(lo, hi), rng.uniform(3.0, 9.0)
        d, _ = base.signed_distance(c[None])
        if d[0] < -(r + 8.0):
            holes.append((c[0], c[1], r))
    region = TrueRegion.of(name, base.outline, base.polygonal, discs)
    field = cv2.GaussianBlur(rng.normal(size=(HEIGHT, WIDTH)), (0, 0), JITTER_CORRELATION_PX)
    field /= field.std()
    ragged = np.ones((HEIGHT, WIDTH))
    for _ in range(int(rng.integers(0, 3))):  # ragged runs: stronger jitter in a disc
        q = base.dense[int(rng.integers(len(base.dense)))]
        gain, radius = rng.uniform(1.0, 2.0), rng.uniform(8, 20)
        disc = np.zeros((HEIGHT, WIDTH), np.uint8)
        cv2.circle(
            disc, (round(q[0] * 16), round(q[1] * 16)), round(radius * 16), 1, -1, cv2.LINE_8, 4
        )
        ragged += gain * disc
    mask = region.inside_mask(jitter * field * ragged)
    for cu, cv, r in holes:  # holes are not part of the outer boundary's truth
        cv2.circle(mask.view(np.uint8), (round(cu), round(cv)), round(r), 0, -1)
    image = np.where(mask, 220, 40).astype(np.uint8)
    return NoisyMask(seed, image, region, float(jitter), (counts[0], counts[1], len(holes)))


def polygon_drawing(name: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A `POLYGONS` shape at a random size (110 to 380 px), angle and place, drawn with
    anti-aliasing (cv2.fillPoly, cv2.LINE_AA, 1/16 px vertices) in blue on a grey table:
    the RGB image (HEIGHT, WIDTH, 3) and the vertices (K, 2) [px]."""
    rng = np.random.default_rng(seed)
    vertices = _place(_polygon(name, rng), rng, rng.uniform(110, 380))
    image = np.full((HEIGHT, WIDTH, 3), 200, np.uint8)
    fixed = [np.round(vertices * 16).astype(np.int32)]
    cv2.fillPoly(image, fixed, (40, 40, 160), lineType=cv2.LINE_AA, shift=4)
    return image, vertices


def facing_side_middles(vertices: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """For every two antiparallel sides of a counter-clockwise polygon (K, 2) that face
    each other and overlap, the middle double normal across them (its two contacts)."""
    ends = np.roll(vertices, -1, axis=0)
    edges = ends - vertices
    found = []
    for i in range(len(vertices)):
        t = edges[i] / np.linalg.norm(edges[i])
        inward = np.array([-t[1], t[0]])
        for j in range(i + 1, len(vertices)):
            if edges[j] @ t > -np.linalg.norm(edges[j]) * (1 - 1e-9):
                continue  # not antiparallel
            if (vertices[j] - vertices[i]) @ inward <= 0:
                continue  # back to back
            a = np.sort([vertices[i] @ t, ends[i] @ t])
            b = np.sort([vertices[j] @ t, ends[j] @ t])
            low, high = max(a[0], b[0]), min(a[1], b[1])
            if high > low + 1e-9:
                x = 0.5 * (low + high)
                found.append(tuple(v + (x - v @ t) * t for v in (vertices[i], vertices[j])))
    return found
