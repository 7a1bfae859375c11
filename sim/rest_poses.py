"""Stable rest orientations of a rigid body from its convex hull (quasi-static model)."""

from __future__ import annotations

import mujoco
import numpy as np

_MIN_REST_PROBABILITY = 0.1  # stable poses less likely than this are not offered
_REST_HEIGHT_TOL = 0.02  # rest poses whose centre-of-mass heights differ less (x size) merge
_REST_MARGIN = 0.005  # least distance (x size) of the centre of mass inside a rest facet


def _fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = np.pi * (1.0 + 5**0.5) * i
    r = np.sqrt(1.0 - z**2)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def _facet_margin(points: np.ndarray, normal: np.ndarray) -> float:
    """Distance [m] from the origin's projection onto a planar convex facet to its edges.

    Args:
        points: the facet's vertices, shape (P, 3); normal: its unit normal, shape (3,).

    Returns:
        The margin, negative when the projection falls outside (or the facet is a sliver).
    """
    from scipy.spatial import ConvexHull, QhullError

    e1 = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    flat = np.column_stack([points @ e1, points @ np.cross(normal, e1)])  # origin -> (0, 0)
    try:
        return -float(np.max(ConvexHull(flat).equations[:, 2]))
    except QhullError:
        return -1.0


def _triangle_margins(triangles: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """`_facet_margin` of many single-triangle facets at once.

    Args:
        triangles: vertices of each triangle, shape (T, 3, 3) [m]; normals: their unit
            plane normals, shape (T, 3).

    Returns:
        Per triangle the least signed distance [m] from the origin's projection onto its
        plane to its three edge lines (positive inside), -1 for a sliver, shape (T,).
    """
    a = triangles
    b = np.roll(triangles, -1, axis=1)
    edge = b - a  # (T, 3 edges, 3)
    inward = np.cross(normals[:, None, :], edge)  # left of each edge, in the plane
    length = np.linalg.norm(edge, axis=2)
    foot = np.einsum("tj,tj->t", normals, a[:, 0])[:, None] * normals  # origin projected
    centroid = a.mean(axis=1)
    to_foot = np.einsum("tej,tej->te", inward, foot[:, None, :] - a)
    to_centroid = np.einsum("tej,tej->te", inward, centroid[:, None, :] - a)
    with np.errstate(divide="ignore", invalid="ignore"):
        signed = to_foot * np.sign(to_centroid) / length
    sliver = (length <= 1e-12 * max(1.0, float(np.abs(a).max(initial=0.0)))).any(axis=1)
    sliver |= (np.abs(to_centroid) <= 1e-15).any(axis=1)
    return np.where(sliver, -1.0, signed.min(axis=1))


def stable_quats(vertices: np.ndarray, samples: int = 3000) -> np.ndarray:
    """Stable rest orientations of a rigid body with its centre of mass at the origin.

    Quasi-static model: resting with outward direction d down, the centre of mass is
    h(d) = max_v v.d above the table (the support function). The steepest descents of h
    over a Fibonacci sampling of the sphere end near the rest poses; each end is snapped to
    the lowest hull facet within 15 degrees on which the centre of mass projects at least
    ``_REST_MARGIN`` x size inside the edges (a faceted near-sphere, e.g. an apple on its
    side, has only marginal facets and rolls off them), and the fraction of directions
    ending there is the pose's probability. Facets at the same height are one pose (an
    object's symmetric copies, or a solid of revolution lying on its side; the one with the
    widest margin represents them); poses less likely than `_MIN_REST_PROBABILITY` are
    dropped.

    Args:
        vertices: points of the object's surface, shape (V, 3) [m].
        samples: directions sampled on the sphere.

    Returns:
        Quaternions (w, x, y, z) rotating each pose's facet normal onto -z, most probable
        first, shape (K, 4), K >= 1.
    """
    from scipy.spatial import ConvexHull, cKDTree

    size = float(np.ptp(vertices, axis=0).max())
    hull = ConvexHull(vertices)
    planes, group = np.unique(np.round(hull.equations, 9), axis=0, return_inverse=True)
    group = group.ravel()
    normals = planes[:, :3] / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
    heights = -planes[:, 3]
    # the hull triangles of each facet: one sort instead of a mask over all faces per facet
    order = np.argsort(group, kind="stable")
    starts = np.searchsorted(group[order], np.arange(len(planes) + 1))
    margins = _triangle_margins(vertices[hull.simplices], normals[group])
    single = np.diff(starts) == 1
    facet_margin = np.full(len(planes), np.nan)
    facet_margin[single] = margins[order[starts[:-1][single]]]

    def margin(f: int) -> float:
        if np.isnan(facet_margin[f]):  # a facet of several coplanar triangles
            triangles = hull.simplices[order[starts[f] : starts[f + 1]]]
            facet_margin[f] = _facet_margin(vertices[np.unique(triangles)], normals[f])
        return float(facet_margin[f])

    dirs = _fibonacci_sphere(samples)
    support = vertices[hull.vertices]
    h = np.concatenate(  # blocks of directions: (samples, V) at once is gigabytes
        [np.max(block @ support.T, axis=1) for block in np.array_split(dirs, -(-samples // 64))]
    )
    _, nbr = cKDTree(dirs).query(dirs, k=7)
    parent = nbr[np.arange(samples), np.argmin(h[nbr], axis=1)]
    while not np.array_equal(parent[parent], parent):
        parent = parent[parent]
    normal_tree = cKDTree(normals)
    chord = 2.0 * np.sin(np.radians(15.0) / 2.0)  # 15 degrees between unit vectors
    weight: dict[int, float] = {}
    for root in np.unique(parent):
        near = np.sort(np.array(normal_tree.query_ball_point(dirs[root], chord), dtype=int))
        near = near[normals[near] @ dirs[root] > np.cos(np.radians(15.0))]
        for f in near[np.argsort(heights[near])]:
            if margin(f) >= _REST_MARGIN * size:
                weight[f] = weight.get(f, 0.0) + float(np.mean(parent == root))
                break
    if not weight:  # no facet with the margin: the lowest facet always holds the COM
        weight[int(np.argmin(heights))] = 1.0
    poses: list[tuple[float, float, int]] = []  # (height, probability, widest facet)
    for f in sorted(weight, key=lambda f: heights[f]):
        for i, (hc, pc, fc) in enumerate(poses):
            if abs(hc - heights[f]) < _REST_HEIGHT_TOL * size:
                poses[i] = (hc, pc + weight[f], f if margin(f) > margin(fc) else fc)
                break
        else:
            poses.append((float(heights[f]), weight[f], int(f)))
    total = sum(p[1] for p in poses)
    keep = sorted((p for p in poses if p[1] >= _MIN_REST_PROBABILITY * total), key=lambda p: -p[1])
    quats = np.zeros((len(keep), 4))
    for q, (_, _, f) in zip(quats, keep, strict=True):
        q_up = np.zeros(4)
        mujoco.mju_quatZ2Vec(q_up, -normals[f])  # rotates +z onto -n
        mujoco.mju_negQuat(q, q_up)  # rotates -n onto +z, i.e. n onto -z
    return quats
