"""Exact convex partition of polygons, for the collision geometry of planar extrusions.

MuJoCo collides every mesh geom as its convex hull, so a non-convex object must be built
from convex pieces for its concavities to be real in collision. A polygon (the outline of
an extrusion, optionally with holes) is partitioned exactly: ear-clipping triangulation
made constrained-Delaunay (`symgrasp.sim.triangulation`), then Hertel-Mehlhorn: remove diagonals
greedily, longest first, while the union of the two pieces on either side stays convex.
The pieces are convex, do not overlap and cover the polygon exactly; there are at most
four times as many as in an optimal partition. General meshes go through CoACD instead
(`symgrasp.sim.mesh_decompose`).
"""

from __future__ import annotations

import numpy as np

from symgrasp.sim.triangulation import triangulate


def simplify_polygon(points: np.ndarray, tol: float) -> np.ndarray:
    """Douglas-Peucker simplification of a closed polygon, keeping exact vertices.

    The result is a subset of the input vertices in the same order, within ``tol`` of every
    dropped vertex; exactly collinear runs collapse to their end points.

    Args:
        points: vertices, array of shape (N, 2).
        tol: largest distance of a dropped vertex from the simplified boundary [units].

    Returns:
        Array of shape (M, 2), M <= N.
    """
    p = np.asarray(points, dtype=float)
    n = len(p)
    # split the closed curve at two far-apart vertices, simplify both open chains
    i0 = 0
    i1 = int(np.argmax(np.sum((p - p[i0]) ** 2, axis=1)))
    keep = np.zeros(n, dtype=bool)
    keep[[i0, i1]] = True
    stack = [(i0, i1), (i1, i0 + n)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        idx = np.arange(a + 1, b) % n
        pa, pb = p[a % n], p[b % n]
        d = pb - pa
        length = float(np.hypot(*d))
        rel = p[idx] - pa
        dist = np.abs(d[0] * rel[:, 1] - d[1] * rel[:, 0]) / max(length, 1e-300)
        k = int(np.argmax(dist))
        if dist[k] > tol:
            m = a + 1 + k
            keep[m % n] = True
            stack += [(a, m), (m, b)]
    return p[keep]


def is_convex(points: np.ndarray, rel_tol: float = 1e-9) -> bool:
    """True when the closed polygon turns left (or goes straight) at every vertex.

    Args:
        points: vertices, array of shape (N, 2), counter-clockwise.
        rel_tol: tolerated negative turn, relative to the squared extent.
    """
    p = np.asarray(points, dtype=float)
    e1 = np.roll(p, -1, axis=0) - p
    e0 = p - np.roll(p, 1, axis=0)
    turn = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
    return bool(np.all(turn >= -rel_tol * float(np.ptp(p, axis=0).max()) ** 2))


def _merge(a: list[int], b: list[int], u: int, v: int) -> list[int]:
    """Union of CCW index loops ``a`` (holding edge u->v) and ``b`` (holding v->u)."""
    ia, ib = a.index(v), b.index(u)
    a_rot = a[ia:] + a[:ia]  # v ... u
    b_rot = b[ib:] + b[:ib]  # u ... v
    return a_rot + b_rot[1:-1]


def convex_partition(outer: np.ndarray, holes: tuple[np.ndarray, ...] = ()) -> list[np.ndarray]:
    """Exact partition of a polygon (optionally with holes) into convex pieces.

    Hertel-Mehlhorn over an ear-clipping triangulation made constrained-Delaunay by edge
    flips: diagonals are removed, longest first, whenever the merged piece stays convex;
    straight vertices are then dropped.

    Args:
        outer: counter-clockwise boundary, array of shape (N, 2).
        holes: clockwise inner boundaries, each of shape (K, 2).

    Returns:
        Convex counter-clockwise pieces, each an array of shape (k, 2), k >= 3. They do not
        overlap and their union is the polygon.

    Raises:
        SimError: as `symgrasp.sim.triangulation.triangulate`.
    """
    poly, tris = triangulate(outer, holes, delaunay=True)
    pieces: dict[int, list[int]] = {t: list(tri) for t, tri in enumerate(tris.tolist())}
    owner: dict[tuple[int, int], int] = {}
    for pid, loop in pieces.items():
        for i, j in zip(loop, loop[1:] + loop[:1], strict=True):
            owner[(i, j)] = pid
    diagonals = [e for e in owner if e[0] < e[1] and (e[1], e[0]) in owner]
    diagonals.sort(key=lambda e: -float(np.sum((poly[e[0]] - poly[e[1]]) ** 2)))
    for u, v in diagonals:
        pa, pb = owner.get((u, v)), owner.get((v, u))
        if pa is None or pb is None or pa == pb:
            continue
        merged = _merge(pieces[pa], pieces[pb], u, v)
        if not is_convex(poly[merged]):
            continue
        del owner[(u, v)], owner[(v, u)]
        pieces[pa] = merged
        del pieces[pb]
        for i, j in zip(merged, merged[1:] + merged[:1], strict=True):
            owner[(i, j)] = pa
    out = []
    for loop in pieces.values():
        p = poly[loop]
        e1 = np.roll(p, -1, axis=0) - p
        e0 = p - np.roll(p, 1, axis=0)
        turn = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
        out.append(p[turn > 1e-12 * float(np.ptp(p, axis=0).max()) ** 2])
    return out
