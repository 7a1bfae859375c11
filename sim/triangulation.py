"""Triangulation of simple polygons with holes: ear clipping, optional Delaunay flips.

Holes are joined to the counter-clockwise outer boundary by zero-width bridges (Eberly,
"Triangulation by ear clipping", 2008); the best-shaped ear is cut first. The visual
meshes of the extrusions use the ear-clipping triangles; the exact convex partition
(`symgrasp.sim.polygon_partition`) starts from the same triangles made constrained-Delaunay by edge
flips.
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.shapes import point_in_polygon, signed_area
from symgrasp.sim.errors import SimError


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _bridge_holes(
    outer: list[tuple[float, float]], holes: list[list[tuple[float, float]]]
) -> list[tuple[float, float]]:
    """Join clockwise holes to a counter-clockwise outer boundary by zero-width bridges.

    Each hole's rightmost vertex M is joined to a vertex of the boundary visible from it
    (Eberly, "Triangulation by ear clipping", 2008), giving one weakly simple polygon in
    which the bridge endpoints appear twice.
    """
    poly = list(outer)
    for hole in sorted(holes, key=lambda h: -max(x for x, _ in h)):
        m = max(range(len(hole)), key=lambda i: hole[i][0])
        mx, my = hole[m]
        best_x, best_edge = np.inf, -1
        for i in range(len(poly)):
            (ax, ay), (bx, by) = poly[i], poly[(i + 1) % len(poly)]
            if (ay - my) * (by - my) > 0 or ay == by:
                continue
            x = ax + (my - ay) * (bx - ax) / (by - ay)
            if mx <= x < best_x:
                best_x, best_edge = x, i
        if best_edge < 0:
            raise SimError("a hole is not inside the outer boundary")
        ia, ib = best_edge, (best_edge + 1) % len(poly)
        p = ia if poly[ia][0] > poly[ib][0] else ib
        ix = (best_x, my)
        # a reflex vertex inside triangle (M, I, P) would block the view: take the one
        # making the smallest angle with the ray
        best_angle = np.inf
        for j, q in enumerate(poly):
            prev, nxt = poly[j - 1], poly[(j + 1) % len(poly)]
            if j == p or _cross(prev, q, nxt) > 0:
                continue
            c = (_cross((mx, my), ix, q), _cross(ix, poly[p], q), _cross(poly[p], (mx, my), q))
            if min(c) >= 0 or max(c) <= 0:
                angle = abs(np.arctan2(q[1] - my, q[0] - mx))
                if angle < best_angle:
                    best_angle, p = angle, j
        loop = hole[m:] + hole[: m + 1]
        poly = poly[: p + 1] + loop + poly[p:]
    return poly


def _min_angle_cos(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float]) -> float:
    """Cosine of the smallest angle of triangle (a, b, c): lower is a better-shaped ear."""
    worst = -1.0
    for p, q, r in ((a, b, c), (b, c, a), (c, a, b)):
        u = (q[0] - p[0], q[1] - p[1])
        v = (r[0] - p[0], r[1] - p[1])
        nu, nv = np.hypot(*u), np.hypot(*v)
        worst = max(worst, (u[0] * v[0] + u[1] * v[1]) / max(nu * nv, 1e-300))
    return worst


def _ear_clip(pts: list[tuple[float, float]], eps: float) -> list[tuple[int, int, int]]:
    """Triangles (counter-clockwise index triples) of a weakly simple CCW polygon.

    Among the current ears the best-shaped one (largest smallest angle) is cut first, which
    avoids fans of slivers and lets Hertel-Mehlhorn merge more. Only reflex vertices can lie
    inside an ear and cutting an ear changes only its neighbours' status, so each cut
    re-examines two vertices.
    """
    n = len(pts)
    prev = [(i - 1) % n for i in range(n)]
    nxt = [(i + 1) % n for i in range(n)]
    alive = set(range(n))

    def turn(i: int) -> float:
        return _cross(pts[prev[i]], pts[i], pts[nxt[i]])

    xy = np.asarray(pts, dtype=float)
    reflex = np.array([turn(i) <= eps for i in range(n)])

    def ear_quality(i: int) -> float | None:
        if turn(i) <= eps:
            return None
        a, b, c = pts[prev[i]], pts[i], pts[nxt[i]]
        q = xy[reflex]
        blocking = np.ones(len(q), dtype=bool)
        for o, d in ((a, b), (b, c), (c, a)):  # inside or on the triangle ...
            blocking &= (d[0] - o[0]) * (q[:, 1] - o[1]) - (d[1] - o[1]) * (q[:, 0] - o[0]) >= -eps
        for corner in (a, b, c):  # ... and not one of its corners (or a bridge copy of one)
            blocking &= (q[:, 0] != corner[0]) | (q[:, 1] != corner[1])
        return None if blocking.any() else _min_angle_cos(a, b, c)

    quality = {i: ear_quality(i) for i in alive}
    tris: list[tuple[int, int, int]] = []
    while len(alive) > 3:
        ears = [i for i in alive if quality[i] is not None]
        if ears:
            i = min(ears, key=lambda e: (quality[e], e))
            tris.append((prev[i], i, nxt[i]))
        else:
            # only straight (zero-area) corners left to cut: drop one without a triangle
            flat = sorted(i for i in alive if abs(turn(i)) <= eps)
            if not flat:
                raise SimError("polygon triangulation failed: is the outline self-intersecting?")
            i = flat[0]
        i0, i2 = prev[i], nxt[i]
        nxt[i0], prev[i2] = i2, i0
        alive.discard(i)
        reflex[i] = False
        for j in (i0, i2):
            reflex[j] = reflex[j] and turn(j) <= eps
        for j in (i0, i2):
            quality[j] = ear_quality(j)
    i = min(alive)
    if turn(i) > eps:
        tris.append((prev[i], i, nxt[i]))
    return tris


def _incircle(a, b, c, d) -> float:
    """Positive when d lies inside the circumcircle of the CCW triangle (a, b, c)."""
    rows = [(p[0] - d[0], p[1] - d[1]) for p in (a, b, c)]
    m = [(x, y, x * x + y * y) for x, y in rows]
    return (
        m[0][0] * (m[1][1] * m[2][2] - m[2][1] * m[1][2])
        - m[0][1] * (m[1][0] * m[2][2] - m[2][0] * m[1][2])
        + m[0][2] * (m[1][0] * m[2][1] - m[2][0] * m[1][1])
    )


def _delaunay_flips(
    pts: list[tuple[float, float]], tris: list[tuple[int, int, int]], eps: float
) -> list[tuple[int, int, int]]:
    """Lawson flips of the diagonals until the triangulation is constrained-Delaunay.

    Boundary edges (bridges included: their two sides have different vertex indices) are
    never flipped, so the triangles still tile the same polygon; fewer slivers and fans
    leave Hertel-Mehlhorn more diagonals to remove.
    """
    tris = [tuple(t) for t in tris]
    edge: dict[tuple[int, int], int] = {}
    for ti, t in enumerate(tris):
        for k in range(3):
            edge[(t[k], t[(k + 1) % 3])] = ti
    stack = [e for e in edge if e[0] < e[1] and (e[1], e[0]) in edge]
    # the in-circle determinant scales as length^4 = (eps / 1e-12)^2: ignore rounding-level
    # values (cocircular points, e.g. a sampled circle) or the flips would cycle
    tol = 1e-9 * (eps / 1e-12) ** 2
    flips_left = 4 * len(pts) ** 2  # Lawson flipping needs O(n^2) flips; a hard bound
    while stack and flips_left > 0:
        u, v = stack.pop()
        ta, tb = edge.get((u, v)), edge.get((v, u))
        if ta is None or tb is None:
            continue
        a = next(x for x in tris[ta] if x not in (u, v))
        b = next(x for x in tris[tb] if x not in (u, v))
        if _incircle(pts[u], pts[v], pts[a], pts[b]) <= tol:
            continue
        if _cross(pts[u], pts[b], pts[a]) <= eps or _cross(pts[b], pts[v], pts[a]) <= eps:
            continue
        for t in (ta, tb):
            for k in range(3):
                del edge[(tris[t][k], tris[t][(k + 1) % 3])]
        tris[ta], tris[tb] = (u, b, a), (b, v, a)
        flips_left -= 1
        for t in (ta, tb):
            for k in range(3):
                edge[(tris[t][k], tris[t][(k + 1) % 3])] = t
        stack += [(min(e), max(e)) for e in ((u, b), (b, v), (v, a), (a, u))]
    return tris


def _check_simple(loops: list[np.ndarray]) -> None:
    """Raise unless no two edges of the closed loops cross or touch (except neighbours)."""
    a = np.vstack(loops)
    b = np.vstack([np.roll(p, -1, axis=0) for p in loops])
    loop = np.concatenate([np.full(len(p), i) for i, p in enumerate(loops)])
    index = np.concatenate([np.arange(len(p)) for p in loops])
    size = np.concatenate([np.full(len(p), len(p)) for p in loops])

    def orient(p, q, r):  # sign of the turn p -> q -> r, broadcast over edge pairs
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))  # fmt: skip

    A, B = a[:, None], b[:, None]
    C, D = a[None], b[None]
    crossing = (orient(A, B, C) * orient(A, B, D) <= 0) & (orient(C, D, A) * orient(C, D, B) <= 0)
    # boxes must overlap too (collinear, disjoint edges have all orientations zero)
    for k in range(2):
        crossing &= np.maximum(A[..., k], B[..., k]) >= np.minimum(C[..., k], D[..., k])
        crossing &= np.maximum(C[..., k], D[..., k]) >= np.minimum(A[..., k], B[..., k])
    same = loop[:, None] == loop[None]
    gap = np.abs(index[:, None] - index[None])
    neighbours = same & ((gap <= 1) | (gap == size[:, None] - 1))
    if np.any(crossing & ~neighbours):
        raise SimError("the outline is self-intersecting (or a hole touches a boundary)")


def _prepare(outer: np.ndarray, holes: tuple[np.ndarray, ...]) -> tuple[np.ndarray, float]:
    """Bridged polygon vertices (M, 2) with the area tolerance for the orientation tests."""
    outer = np.asarray(outer, dtype=float)
    if outer.ndim != 2 or outer.shape[1] != 2 or len(outer) < 3:
        raise SimError(f"a polygon needs an (N >= 3, 2) array, got shape {outer.shape}")
    scale = float(np.ptp(outer, axis=0).max())
    eps = 1e-12 * scale**2
    if signed_area(outer) <= eps:
        raise SimError("the outer boundary must be counter-clockwise with positive area")
    hole_lists = []
    for h in holes:
        h = np.asarray(h, dtype=float)
        if signed_area(h) >= -eps:
            raise SimError("holes must be clockwise with positive area")
        hole_lists.append([tuple(q) for q in h.tolist()])
    loops = [outer, *(np.asarray(h, dtype=float) for h in holes)]
    _check_simple(loops)
    for h in loops[1:]:  # with no crossings a hole is wholly inside or wholly outside
        if not point_in_polygon(outer, h[:1])[0]:
            raise SimError("a hole is not inside the outer boundary")
    poly = _bridge_holes([tuple(q) for q in outer.tolist()], hole_lists)
    return np.asarray(poly, dtype=float), eps


def triangulate(
    outer: np.ndarray, holes: tuple[np.ndarray, ...] = (), delaunay: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate a simple polygon, optionally with holes, by ear clipping.

    Args:
        outer: counter-clockwise boundary, array of shape (N, 2).
        holes: clockwise inner boundaries, each of shape (K, 2), strictly inside ``outer``.
        delaunay: then flip diagonals until the triangulation is constrained-Delaunay
            (same vertices and boundary, fewer slivers).

    Returns:
        vertices: array of shape (M, 2) (the boundary vertices; bridge endpoints repeated),
        triangles: counter-clockwise index triples into ``vertices``, shape (T, 3).

    Raises:
        SimError: bad orientation, a hole outside, or a self-intersecting outline.
    """
    poly, eps = _prepare(outer, holes)
    pts = [tuple(q) for q in poly.tolist()]
    tris = _ear_clip(pts, eps)
    if delaunay:
        tris = _delaunay_flips(pts, tris, eps)
    return poly, np.asarray(tris, dtype=int).reshape(-1, 3)
