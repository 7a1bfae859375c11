"""The analytic outlines: orientation, simplicity, and the egg's exact width function."""

import numpy as np
import pytest

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.shapes import OUTLINE_NAMES, egg, get_outline, point_in_polygon, signed_area


def _segments_cross(points: np.ndarray) -> bool:
    """Brute force: does any pair of non-adjacent edges of the closed polygon intersect?"""
    p = points
    q = np.roll(points, -1, axis=0)
    n = len(p)
    d = q - p
    for i in range(n):
        j = np.arange(i + 2, n)
        if i == 0:
            j = j[j != n - 1]
        if j.size == 0:
            continue
        r, s = d[i], d[j]
        denom = r[0] * s[:, 1] - r[1] * s[:, 0]
        w = p[j] - p[i]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[:, 0] * s[:, 1] - w[:, 1] * s[:, 0]) / denom
            u = (w[:, 0] * r[1] - w[:, 1] * r[0]) / denom
        if np.any((denom != 0) & (t > 0) & (t < 1) & (u > 0) & (u < 1)):
            return True
    return False


@pytest.mark.parametrize("name", OUTLINE_NAMES)
def test_outline_is_ccw_simple_and_unit_sized(name):
    o = get_outline(name, 200)
    assert signed_area(o.points) > 0
    assert not _segments_cross(o.points)
    extent = np.ptp(o.points, axis=0).max()
    assert 1.2 < extent < 2.6
    for hole in o.holes:
        assert signed_area(hole) < 0


def test_egg_width_function_is_exact():
    # width along direction theta: support h(theta) + h(theta + pi) = 2 + 0.3 cos 2 theta
    pts = egg(4096)
    for theta in np.linspace(0, np.pi, 13):
        u = np.array([np.cos(theta), np.sin(theta)])
        width = (pts @ u).max() + (pts @ -u).max()
        assert width == pytest.approx(2 + 0.3 * np.cos(2 * theta), abs=1e-5)


def test_egg_is_convex_and_not_mirror_symmetric():
    pts = egg(360)
    e1 = np.roll(pts, -1, axis=0) - pts
    e2 = np.roll(e1, -1, axis=0)
    assert np.all(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] > 0)
    # a mirror-symmetric curve has a reflection mapping the point set onto itself
    c = pts.mean(axis=0)
    best = np.inf
    for phi in np.linspace(0, np.pi, 180, endpoint=False):
        u = np.array([np.cos(phi), np.sin(phi)])
        rel = pts - c
        mirrored = c + rel - 2 * np.outer(rel @ u, u)
        d = np.min(np.linalg.norm(mirrored[:, None] - pts[None], axis=2), axis=1).max()
        best = min(best, d)
    assert best > 0.02


def test_unknown_outline_lists_names():
    with pytest.raises(PlannerError, match="known: ellipse"):
        get_outline("dodecahedron")


@pytest.mark.parametrize("clockwise", [False, True])
def test_point_in_polygon_against_analytic_regions(clockwise):
    """The L shape (unit squares at (0, 0), (1, 0), (0, 1)) and a 400-gon inscribed in the
    unit circle: grid points off the boundaries are inside exactly where the region's
    formula says, for either orientation of the vertices."""
    xy = np.random.default_rng(0).uniform(-1.5, 2.5, (4000, 2))
    l_shape = np.array([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], dtype=float)
    circle = np.c_[np.cos(np.linspace(0, 2 * np.pi, 400, endpoint=False)),
                   np.sin(np.linspace(0, 2 * np.pi, 400, endpoint=False))]  # fmt: skip
    in_l = (xy >= 0).all(axis=1) & (xy <= 2).all(axis=1) & ~((xy > 1).all(axis=1))
    near_l = np.min(np.abs(np.c_[xy, xy - 1, xy - 2]), axis=1) < 1e-9
    radius = np.linalg.norm(xy, axis=1)
    for polygon, inside, skip in (
        (l_shape, in_l, near_l),
        (circle, radius < 1, np.abs(radius - 1) < 1e-4),  # the chords cut 3e-5 deep
    ):
        polygon = polygon[::-1] if clockwise else polygon
        found = point_in_polygon(polygon, xy)
        assert np.array_equal(found[~skip], inside[~skip])
        assert 0.1 < inside.mean() < 0.9
