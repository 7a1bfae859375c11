"""Exact convex partitions and triangulations of polygons, checked against independent
references (shoelace areas, matplotlib's point-in-polygon test)."""

import numpy as np
import pytest
from matplotlib.path import Path as MplPath

from symgrasp.planner import shapes
from symgrasp.planner.shapes import signed_area
from symgrasp.sim.errors import SimError
from symgrasp.sim.polygon_partition import convex_partition, is_convex, simplify_polygon
from symgrasp.sim.triangulation import triangulate


def _outlines():
    """Every shapes.py outline as (outer, holes), smooth ones simplified as sim/objects does."""
    for name in shapes.OUTLINE_NAMES:
        o = shapes.get_outline(name, 256)
        tol = 0.007 * float(np.ptp(o.points, axis=0).max())  # 0.5 mm on a 70 mm object
        if o.polygonal:
            yield name, o.points, ()
        else:
            yield (
                name,
                simplify_polygon(o.points, tol),
                tuple(simplify_polygon(h, tol) for h in o.holes),
            )


def _random_star_polygon(seed: int, n: int = 40) -> np.ndarray:
    """A random simple polygon: star-shaped about the origin, radii in [0.2, 1]."""
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(0.2, 1.0, n)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


CASES = [*list(_outlines()), *[(f"random{s}", _random_star_polygon(s), ()) for s in range(8)]]


def _coverage(outer, holes, pieces, n=120):
    """Grid points strictly inside the polygon, and how many pieces contain each."""
    lo, hi = outer.min(axis=0), outer.max(axis=0)
    g = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n)), -1)
    pts = g.reshape(-1, 2) + np.array([1.3e-7, 0.7e-7])  # off every edge through vertices
    inside = MplPath(outer).contains_points(pts)
    for h in holes:
        inside &= ~MplPath(h).contains_points(pts)
    counts = np.zeros(len(pts), dtype=int)
    for p in pieces:
        counts += MplPath(p).contains_points(pts)
    return inside, counts


@pytest.mark.parametrize(("name", "outer", "holes"), CASES, ids=[c[0] for c in CASES])
def test_convex_partition_is_exact(name, outer, holes):
    pieces = convex_partition(outer, holes)
    area = signed_area(outer) + sum(signed_area(h) for h in holes)
    # convex, counter-clockwise, non-degenerate pieces made of the polygon's own vertices
    vertices = {tuple(v) for v in np.vstack([outer, *holes]).tolist()}
    for p in pieces:
        assert len(p) >= 3 and signed_area(p) > 0 and is_convex(p)
        assert {tuple(v) for v in p.tolist()} <= vertices
    # their areas add up to the polygon's exactly ...
    assert sum(signed_area(p) for p in pieces) == pytest.approx(area, rel=1e-12)
    # ... and they neither overlap nor leave gaps (with equal areas, either implies the other,
    # but both are checked on a grid against matplotlib's point-in-polygon test)
    inside, counts = _coverage(outer, holes, pieces)
    assert counts.max() <= 1
    assert np.array_equal(counts == 1, inside)
    # Hertel-Mehlhorn: no two pieces sharing an edge have a convex union
    loops = [[tuple(v) for v in p.tolist()] for p in pieces]
    for i, a in enumerate(loops):
        edges_a = {(a[k], a[(k + 1) % len(a)]) for k in range(len(a))}
        for b in loops[i + 1 :]:
            shared = [(v, u) for u, v in zip(b, b[1:] + b[:1], strict=True) if (v, u) in edges_a]
            for u, v in shared:  # a holds u -> v, b holds v -> u
                ia, ib = a.index(v), b.index(u)
                union = a[ia:] + a[:ia] + (b[ib:] + b[:ib])[1:-1]
                assert not is_convex(np.array(union)), name


def test_partition_piece_counts():
    """Convex shapes stay one piece; polygonal shapes get their minimum number of pieces."""
    expected = {"ellipse": 1, "circle": 1, "egg": 1, "l_shape": 2, "t_shape": 2, "cross": 3,
                "u_shape": 3}  # fmt: skip
    for name, outer, holes in _outlines():
        if name in expected:
            assert len(convex_partition(outer, holes)) == expected[name], name


def test_triangulation_counts_and_area():
    for _name, outer, holes in CASES:
        verts, tris = triangulate(outer, holes)
        n = len(outer) + sum(len(h) for h in holes)
        assert len(tris) == n + 2 * len(holes) - 2  # Euler: T = n + 2h - 2
        a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
        signed = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
        assert np.all(signed > 0)
        area = signed_area(outer) + sum(signed_area(h) for h in holes)
        assert signed.sum() == pytest.approx(area, rel=1e-12)


def _point_segment_distance(p, a, b):
    t = np.clip(np.sum((p - a) * (b - a), -1) / np.sum((b - a) ** 2, -1), 0, 1)
    return np.linalg.norm(p - (a + t[..., None] * (b - a)), axis=-1)


@pytest.mark.parametrize("tol", [1e-3, 1e-2, 5e-2])
def test_simplify_polygon_within_tolerance(tol):
    for name in ("egg", "star", "gear", "smile", "cookie_cutter_bell"):
        p = shapes.get_outline(name, 256).points
        s = simplify_polygon(p, tol)
        assert {tuple(v) for v in s.tolist()} <= {tuple(v) for v in p.tolist()}
        a, b = s, np.roll(s, -1, axis=0)
        d = _point_segment_distance(p[:, None, :], a[None], b[None]).min(axis=1)
        assert d.max() <= tol * (1 + 1e-9)
        assert len(s) < len(p)


def test_simplify_collapses_straight_runs():
    square = np.array([[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1], [0, 1]], dtype=float)
    assert len(simplify_polygon(square, 1e-9)) == 4


@pytest.mark.parametrize(
    ("outer", "holes", "match"),
    [
        (np.array([[0, 0], [0, 1], [1, 1], [1, 0]], dtype=float), (), "counter-clockwise"),
        (np.zeros((2, 2)), (), "N >= 3"),
        (shapes.circle(32), (shapes.circle(16, 0.5),), "holes must be clockwise"),
        (shapes.circle(32), (shapes.circle(16, 0.5)[::-1] + 3.0,), "not inside"),
        (shapes.circle(32), (shapes.circle(16, 0.5)[::-1] + 0.7,), "self-intersecting"),
        (np.array([[0, 0], [2, 0], [2, 2], [1, -1], [0, 2]], dtype=float), (), "self-inter"),
    ],
)
def test_bad_polygons_raise(outer, holes, match):
    with pytest.raises(SimError, match=match):
        convex_partition(outer, holes)
