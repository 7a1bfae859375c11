"""Exact analytic closed outlines: the paper's curves and shapes with concavities.

One definition serves the tests, the figures and the simulated extrusions (sim/objects.py).
Every outline is about unit size (largest extent 1.5 to 2.5), centred near the origin,
counter-clockwise, in a right-handed (x, y) frame with y up. Smooth shapes are sampled at
``n`` points (uniform in their own parameter); polygonal shapes return their exact vertices
(``n`` is ignored) and are flagged ``polygonal`` so that a convex partition can be exact.
The polygon measures every layer shares live here too: `signed_area`, `polygon_centroid`,
`point_in_polygon`, `polyline_distance` and `segment_distance`.

The generic egg is defined by its support function
``h(theta) = 1 + 0.15 cos 2 theta + 0.04 cos 3(theta - 0.4)``, so its width function is
``w(theta) = h(theta) + h(theta + pi) = 2 + 0.3 cos 2 theta`` exactly: its only double
normals (type 1 grasps) are along theta = 0 (width 2.3, unstable) and theta = pi/2
(width 1.7, squeeze-stable), and the odd harmonic makes it free of mirror symmetry.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.x_sweep import x_candidates


@dataclass(frozen=True)
class Outline:
    """A closed planar outline.

    Attributes:
        name: registry name.
        points: counter-clockwise boundary, array of shape (N, 2), not repeating the first
            point at the end.
        polygonal: True when ``points`` are the exact vertices of a polygon.
        holes: inner boundaries (clockwise), each of shape (M, 2); empty for simple shapes.
    """

    name: str
    points: np.ndarray
    polygonal: bool = False
    holes: tuple[np.ndarray, ...] = field(default_factory=tuple)


def _t(n: int) -> np.ndarray:
    if n < 8:
        raise PlannerError(f"an outline needs at least 8 samples, got {n}")
    return np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)


def _ccw(points: np.ndarray) -> np.ndarray:
    return points if signed_area(points) > 0 else points[::-1].copy()


def signed_area(points: np.ndarray) -> float:
    """Signed area of a closed polygon [units^2]; positive when counter-clockwise."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_centroid(points: np.ndarray) -> np.ndarray:
    """Area centroid of a closed simple polygon, array of shape (2,) [units]."""
    x, y = points[:, 0], points[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    return np.array([np.sum((x + xn) * cross), np.sum((y + yn) * cross)]) / (3.0 * np.sum(cross))


def polyline_distance(
    points: np.ndarray, polygon: np.ndarray, reach: float | None = None
) -> np.ndarray:
    """Distance of each point (N, 2) from the closed polygon (M, 2), shape (N,).

    With ``reach`` [units], the sides are first searched within reach of each point only
    (`symgrasp.planner.x_sweep`): the same distances, faster when the points are near the
    polygon; a point further than ``reach`` from every side is measured against all.
    """
    a = polygon
    ab = np.roll(polygon, -1, axis=0) - a
    if reach is None:
        return segment_distance(points[:, None, :], a[None], ab[None]).min(axis=1)
    b = a + ab
    index, mask = x_candidates(
        np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0]), points[:, 0], reach
    )
    near = segment_distance(points[:, None, :], a[index], ab[index])
    out = np.where(mask, near, np.inf).min(axis=1)
    far = out > reach
    if far.any():
        out[far] = polyline_distance(points[far], polygon)
    return out


def segment_distance(p: np.ndarray, a: np.ndarray, ab: np.ndarray) -> np.ndarray:
    """Distance of points p from the segments a -> a + ab, all broadcast together: arrays
    (..., 2) [units] -> (...); a segment of length 0 is its point."""
    length2 = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / length2, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def point_in_polygon(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Even-odd test: which points lie inside a closed polygon.

    Args:
        polygon: vertices (N, 2), either orientation, not repeating the first at the end.
        points: query points (G, 2).

    Returns:
        bool array (G,): True inside (a horizontal ray to +x crosses the boundary an odd
        number of times); points on the boundary may fall either way.
    """
    x, y = polygon[:, 0], polygon[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    px, py = points[:, :1], points[:, 1:]
    crosses = (y > py) != (yn > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x + (py - y) * (xn - x) / (yn - y)
    return np.count_nonzero(crosses & (x_at > px), axis=1) % 2 == 1


def ellipse(n: int = 256, a: float = 1.0, b: float = 0.6) -> np.ndarray:
    """Ellipse with semi-axes ``a`` (along x) and ``b`` (along y), centred at the origin."""
    t = _t(n)
    return np.column_stack([a * np.cos(t), b * np.sin(t)])


def circle(n: int = 256, r: float = 1.0) -> np.ndarray:
    """Circle of radius ``r`` centred at the origin."""
    return ellipse(n, r, r)


EGG_SUPPORT = (0.15, 0.04, 0.4)  # (a2, a3, phase3): h = 1 + a2 cos 2t + a3 cos 3(t - phase3)


def egg(n: int = 256) -> np.ndarray:
    """The generic egg: convex, no mirror symmetry, two double normals (see module doc)."""
    a2, a3, ph = EGG_SUPPORT
    t = _t(n)
    h = 1.0 + a2 * np.cos(2 * t) + a3 * np.cos(3 * (t - ph))
    dh = -2 * a2 * np.sin(2 * t) - 3 * a3 * np.sin(3 * (t - ph))
    return np.column_stack([h * np.cos(t) - dh * np.sin(t), h * np.sin(t) + dh * np.cos(t)])


def smile(n: int = 256, b: float = 0.35, k: float = 0.8) -> np.ndarray:
    """The "smile" of figure 9a: an ellipse sheared by a parabola, (cos t, b sin t + k cos^2 t).

    Mirror-symmetric about x = 0. Its double normal on the axis joins (0, -b) and (0, b);
    the mouth's corners rise to y = k > b, so parallel jaws cannot reach (0, b).
    """
    t = _t(n)
    return np.column_stack([np.cos(t), b * np.sin(t) + k * np.cos(t) ** 2])


def gaussian_bell(
    n: int = 256, sigma: float = 0.35, half_width: float = 1.0, base: float = -0.25
) -> np.ndarray:
    """The Gaussian "bell" of figure 9b: y = exp(-x^2 / (2 sigma^2)) above a flat base.

    The Gaussian runs over x in [-half_width, half_width]; vertical sides drop from its
    tails to a flat base at y = ``base`` (< 0, so the corners are not thin wedges).
    Mirror-symmetric about x = 0; sampled at about ``n`` points, corners included.
    """
    m = max(n // 3, 8)
    x_top = np.linspace(half_width, -half_width, m)
    top = np.column_stack([x_top, np.exp(-(x_top**2) / (2 * sigma**2))])
    y_tail = float(top[-1, 1])
    k = max(m // 6, 2)
    y_side = np.linspace(y_tail, base, k + 1)[1:-1]
    left = np.column_stack([np.full_like(y_side, -half_width), y_side])
    x_base = np.linspace(-half_width, half_width, m)
    bottom = np.column_stack([x_base, np.full_like(x_base, base)])
    right = np.column_stack([np.full_like(y_side, half_width), y_side[::-1]])
    return _ccw(np.vstack([top, left, bottom, right]))


def cookie_cutter_bell(n: int = 256) -> np.ndarray:
    """A bell-shaped cookie cutter (figures 3 and 10): flared rim, waist, dome and a knob.

    Built from a right-half profile x = w(y), y in [0, 1.7], mirrored; mirror-symmetric
    about x = 0, with concavities at the flare of the rim and under the knob.
    """
    m = max(n // 2, 16)
    y = np.linspace(0.0, 1.7, m)
    body = 0.42 + 0.12 * (1.0 - y / 1.3) + 0.35 * np.exp(-y / 0.12)
    dome = np.sqrt(np.clip(1.0 - ((y - 0.95) / 0.5).clip(0.0) ** 2, 0.0, 1.0))
    knob = 0.13 * np.sqrt(np.clip(1.0 - ((y - 1.56) / 0.14) ** 2, 0.0, 1.0))
    w = np.maximum(body * dome, knob)
    keep = w > 1e-3
    right = np.column_stack([w[keep], y[keep]])
    left = right[::-1] * np.array([-1.0, 1.0])
    base_x = np.linspace(-right[0, 0], right[0, 0], max(m // 3, 4), endpoint=False)[1:]
    base = np.column_stack([base_x, np.zeros_like(base_x)])
    return _ccw(np.vstack([right, left, base]))


def kidney(n: int = 256) -> np.ndarray:
    """A kidney (bean): polar r = 1 + 0.3 cos t - 0.25 cos 2t, with a dent at t = pi."""
    t = _t(n)
    r = 1.0 - 0.25 * np.cos(2 * t) - 0.35 * np.cos(t)
    return np.column_stack([r * np.cos(t), 0.8 * r * np.sin(t)])


def heart(n: int = 256) -> np.ndarray:
    """A heart: the classic trigonometric heart curve, scaled to about 2 across."""
    t = _t(n)
    x = 16 * np.sin(t) ** 3
    y = 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t) - np.cos(4 * t)
    return _ccw(np.column_stack([x, y]) / 16.0)


def crescent(n: int = 256) -> np.ndarray:
    """A crescent: the unit disc minus a disc of radius 0.8 centred at (0.45, 0)."""
    m = max(n // 2, 8)
    c, r2 = 0.45, 0.8
    # intersection points of the two circles
    xi = (1 + c**2 - r2**2) / (2 * c)
    yi = np.sqrt(1 - xi**2)
    a_outer = np.arctan2(yi, xi)
    t_outer = np.linspace(a_outer, 2 * np.pi - a_outer, m)
    outer = np.column_stack([np.cos(t_outer), np.sin(t_outer)])
    a_inner = np.arctan2(yi, xi - c)
    t_inner = np.linspace(2 * np.pi - a_inner, a_inner, m)[1:-1]
    inner = np.column_stack([c + r2 * np.cos(t_inner), r2 * np.sin(t_inner)])
    return _ccw(np.vstack([outer, inner]))


def star(n: int = 256, points: int = 5, inner: float = 0.55) -> np.ndarray:
    """A smooth star: polar r = 1 - (1 - inner) (1 - cos(k t)) / 2 with k arms."""
    t = _t(n)
    r = 1.0 - (1.0 - inner) * 0.5 * (1 - np.cos(points * t))
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def gear(n: int = 512, teeth: int = 10, depth: float = 0.15) -> np.ndarray:
    """A gear: polar radius switching smoothly between 1 and 1 - depth, ``teeth`` teeth."""
    t = _t(n)
    r = 1.0 - depth * 0.5 * (1 + np.tanh(4.0 * np.cos(teeth * t)))
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def _polygon(vertices: list[tuple[float, float]]) -> np.ndarray:
    return _ccw(np.asarray(vertices, dtype=float))


def l_shape() -> np.ndarray:
    """An L: 1.6 tall, 1.2 wide, arms 0.5 thick (exact polygon)."""
    return _polygon([(0, 0), (1.2, 0), (1.2, 0.5), (0.5, 0.5), (0.5, 1.6), (0, 1.6)])


def t_shape() -> np.ndarray:
    """A T: bar 1.6 wide and 0.5 thick on a stem 0.5 wide, 1.6 tall overall."""
    return _polygon(
        [(-0.25, 0), (0.25, 0), (0.25, 1.1), (0.8, 1.1), (0.8, 1.6), (-0.8, 1.6), (-0.8, 1.1),
         (-0.25, 1.1)]
    )  # fmt: skip


def cross() -> np.ndarray:
    """A plus-shaped cross, 1.8 across, arms 0.6 wide."""
    a, b = 0.3, 0.9
    return _polygon(
        [(a, -b), (a, -a), (b, -a), (b, a), (a, a), (a, b), (-a, b), (-a, a), (-b, a), (-b, -a),
         (-a, -a), (-a, -b)]
    )  # fmt: skip


def u_shape() -> np.ndarray:
    """A U: 1.6 wide, 1.4 tall, walls 0.45 thick, base 0.45 thick, notch 0.7 wide."""
    return _polygon(
        [(-0.8, 0), (0.8, 0), (0.8, 1.4), (0.35, 1.4), (0.35, 0.45), (-0.35, 0.45), (-0.35, 1.4),
         (-0.8, 1.4)]
    )  # fmt: skip


def ring_outer(n: int = 256) -> np.ndarray:
    """Outer boundary of the ring (radius 1); the hole is :func:`ring_inner`."""
    return circle(n, 1.0)


def ring_inner(n: int = 256) -> np.ndarray:
    """The ring's hole (radius 0.6), clockwise as a hole: the expansive-grasp case."""
    return circle(n, 0.6)[::-1].copy()


# The washer's hole radius as a fraction of its outer radius. At the catalogue's 78 mm
# (`symgrasp.sim.objects`) the hole is 62.4 mm across: the closed jaws (outer faces 30 mm apart,
# plus 10 mm clearance each side, 25 mm deep: a 50 x 25 mm rectangle, corners 27.95 mm
# from its centre) fit into it with 3.2 mm to spare at the corners; the ring's 42 mm hole
# takes no closed jaws.
WASHER_INNER = 0.8


def washer_outer(n: int = 256) -> np.ndarray:
    """Outer boundary of the washer (radius 1); the hole is :func:`washer_inner`."""
    return circle(n, 1.0)


def washer_inner(n: int = 256) -> np.ndarray:
    """The washer's hole (radius `WASHER_INNER`), clockwise: wide enough for closed jaws."""
    return circle(n, WASHER_INNER)[::-1].copy()


_SMOOTH: dict[str, Callable[[int], np.ndarray]] = {
    "ellipse": ellipse,
    "circle": circle,
    "egg": egg,
    "smile": smile,
    "gaussian_bell": gaussian_bell,
    "cookie_cutter_bell": cookie_cutter_bell,
    "kidney": kidney,
    "heart": heart,
    "crescent": crescent,
    "star": star,
    "gear": gear,
    "ring": ring_outer,
    "washer": washer_outer,
}
_HOLES: dict[str, Callable[[int], np.ndarray]] = {"ring": ring_inner, "washer": washer_inner}
_POLYGONS: dict[str, Callable[[], np.ndarray]] = {
    "l_shape": l_shape,
    "t_shape": t_shape,
    "cross": cross,
    "u_shape": u_shape,
}

OUTLINE_NAMES: tuple[str, ...] = tuple(_SMOOTH) + tuple(_POLYGONS)


def get_outline(name: str, n: int = 256) -> Outline:
    """The named outline, sampled at ``n`` points when smooth.

    Raises:
        PlannerError: for an unknown name (the message lists the known ones).
    """
    if name in _POLYGONS:
        return Outline(name, _POLYGONS[name](), polygonal=True)
    if name in _SMOOTH:
        holes = (_HOLES[name](n),) if name in _HOLES else ()
        return Outline(name, _SMOOTH[name](n), polygonal=False, holes=holes)
    raise PlannerError(f"unknown outline {name!r}; known: {', '.join(OUTLINE_NAMES)}")
