"""Tests of the fast anti-symmetry set against analytic cases and the brute-force grid."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from symgrasp.planner.antisymmetry import antisymmetry_set, cusps
from symgrasp.planner.antisymmetry_brute import (
    antisymmetry_points_brute,
    cusp_census,
    random_fourier_contour,
    reference_distances,
)
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.periodic import periodic_gap


def ellipse_contour(a: float, b: float, n_spans: int = 32) -> Contour:
    # 2000 samples and an even span count: the fit is centrally symmetric to rounding
    theta = np.linspace(0.0, 2 * np.pi, 2000, endpoint=False)
    return Contour.fit(np.c_[a * np.cos(theta), b * np.sin(theta)], n_spans=n_spans)


def wobbly_contour() -> Contour:
    theta = np.linspace(0.0, 2 * np.pi, 600, endpoint=False)
    radius = 1.0 + 0.3 * np.cos(3 * theta) + 0.1 * np.sin(5 * theta)
    return Contour.fit(np.c_[radius * np.cos(theta), radius * np.sin(theta)], n_spans=24)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def densify(polyline: np.ndarray, closed: bool, per: int = 16) -> np.ndarray:
    """``per`` points per segment along an image-space polyline."""
    ring = np.vstack([polyline, polyline[:1]]) if closed else polyline
    t = np.linspace(0.0, 1.0, per, endpoint=False)[None, :, None]
    step = np.diff(ring, axis=0)[:, None, :]
    return np.vstack([(ring[:-1, None, :] + t * step).reshape(-1, 2), ring[-1:]])


def torus_tree(points: np.ndarray, period: float) -> cKDTree:
    return cKDTree(np.mod(points, period) * (1 - 1e-15), boxsize=period)


def compare_with_brute(contour: Contour, n: int) -> tuple[float, float]:
    """Largest distances, in grid steps, brute -> fast polylines and fast -> brute points."""
    return reference_distances(
        antisymmetry_set(contour, n), antisymmetry_points_brute(contour, n), n
    )


def test_ellipse_antisymmetry_set_is_the_centre() -> None:
    a = 2.0
    aset = antisymmetry_set(ellipse_contour(a, 1.0), 1024)
    assert len(aset.branches_s) == 1 and aset.closed == (True,)
    assert np.abs(np.concatenate(aset.midpoints)).max() < 1e-6 * a
    # and the pairs are antipodal: s2 = s1 + length / 2
    s = aset.branches_s[0]
    assert periodic_gap(s[:, 1], s[:, 0] + aset.length / 2, aset.length).max() < 1e-6 * a


def test_circle_antisymmetry_set_collapses_to_the_centre() -> None:
    aset = antisymmetry_set(ellipse_contour(1.5, 1.5), 1024)
    assert np.abs(np.concatenate(aset.midpoints)).max() < 1e-6 * 1.5
    s = aset.points_s()
    assert periodic_gap(s[:, 1], s[:, 0] + aset.length / 2, aset.length).max() < 1e-6


def test_branch_points_have_parallel_tangents_and_are_consistent() -> None:
    contour = wobbly_contour()
    aset = antisymmetry_set(contour, 1024)
    assert len(aset.branches_s) > 1
    for u, s, mid in zip(aset.branches_u, aset.branches_s, aset.midpoints, strict=True):
        parallel = cross(contour.tangent(u[:, 0]), contour.tangent(u[:, 1]))
        assert np.abs(parallel).max() < 1e-9
        assert np.allclose(contour.arclength(u), s, atol=1e-12)
        assert np.allclose(0.5 * (contour.position(u[:, 0]) + contour.position(u[:, 1])), mid)
        assert periodic_gap(s[:, 0], s[:, 1], contour.length).min() > 0
        assert np.all((s >= 0) & (s < contour.length))


def test_branches_are_continuous_and_hold_both_orderings() -> None:
    contour = wobbly_contour()
    n = 1024
    aset = antisymmetry_set(contour, n)
    h_u = contour.n_spans / n
    for u, closed in zip(aset.branches_u, aset.closed, strict=True):
        ring = np.vstack([u, u[:1]]) if closed else u
        step = periodic_gap(ring[1:], ring[:-1], contour.n_spans)
        # points are at most about one sample apart in the longer coordinate
        assert step.min(axis=1).max() <= 1.01 * h_u
        assert step.max() < 0.5
    points = aset.points_s()
    mirror_gap = torus_tree(points, aset.length).query(points[:, ::-1] * (1 - 1e-15))[0]
    assert mirror_gap.max() < 1e-9


def test_convex_curve_has_one_closed_branch() -> None:
    contour = random_fourier_contour(np.random.default_rng(3), convex=True)
    aset = antisymmetry_set(contour, 512)
    assert len(aset.branches_s) == 1 and aset.closed == (True,)
    s1 = np.sort(aset.branches_s[0][:, 0])
    # s1 runs once round the whole curve
    assert np.diff(np.r_[s1, s1[0] + aset.length]).max() < 3 * aset.length / 512


def test_affine_map_commutes_with_antisymmetry_set() -> None:
    rng = np.random.default_rng(7)
    contour = wobbly_contour()
    aset = antisymmetry_set(contour, 1024)
    for _ in range(5):
        matrix = rng.normal(size=(2, 2))
        while abs(np.linalg.det(matrix)) < 0.3:
            matrix = rng.normal(size=(2, 2))
        shift = rng.normal(size=2)
        mapped = Contour.from_control_points(contour.control_points @ matrix.T + shift)
        mapped_set = antisymmetry_set(mapped, 1024)
        ours = np.concatenate(aset.midpoints) @ matrix.T + shift
        theirs = np.concatenate(mapped_set.midpoints)
        scale = np.ptp(theirs, axis=0).max()
        polyline = np.vstack(
            [densify(m, c) for m, c in zip(mapped_set.midpoints, mapped_set.closed, strict=True)]
        )
        dense_ours = np.vstack(
            [
                densify(m @ matrix.T + shift, c)
                for m, c in zip(aset.midpoints, aset.closed, strict=True)
            ]
        )
        assert cKDTree(polyline).query(ours)[0].max() < 1e-3 * scale
        assert cKDTree(dense_ours).query(theirs)[0].max() < 1e-3 * scale


def test_null_test_never_discards_a_box_with_points() -> None:
    contour = wobbly_contour()
    aset = antisymmetry_set(contour, 512)
    brute = antisymmetry_points_brute(contour, 512)
    edges = aset.pieces_s[:, 0]
    box = np.searchsorted(edges, brute, side="right") - 1
    assert not aset.box_empty[box[:, 0], box[:, 1]].any()
    assert aset.box_has_arc[box[:, 0], box[:, 1]].all()
    # and the test is worth having: most boxes are found empty
    assert aset.box_empty.mean() > 0.7


def _fast_matches_brute_force(curves: int) -> None:
    rng = np.random.default_rng(12)
    worst = np.zeros(2)
    for i in range(curves):
        contour = random_fourier_contour(rng, convex=i % 2 == 0)
        worst = np.maximum(worst, compare_with_brute(contour, 512))
    print(
        f"\nworst distances in grid steps: brute->fast {worst[0]:.3f}, fast->brute {worst[1]:.3f}"
    )
    assert worst[0] < 1.0 and worst[1] < 1.0


def test_fast_matches_brute_force_on_60_random_curves() -> None:
    _fast_matches_brute_force(60)  # the first 60 of the slow test's 200


@pytest.mark.slow
def test_fast_matches_brute_force_on_200_random_curves() -> None:
    _fast_matches_brute_force(200)


def test_cusps_are_equal_curvature_points_of_a() -> None:
    contour = random_fourier_contour(np.random.default_rng(5), convex=True)
    s, points = cusps(contour, antisymmetry_set(contour, 2048))
    u = contour.param(s)
    assert np.all(s[:, 0] < s[:, 1])
    kappa1, kappa2 = contour.curvature(u[:, 0]), contour.curvature(u[:, 1])
    assert np.abs(kappa1 - kappa2).max() < 1e-3 * np.abs(kappa1).max()
    parallel = cross(contour.tangent(u[:, 0]), contour.tangent(u[:, 1]))
    assert np.abs(parallel).max() < 1e-4
    assert np.allclose(points, 0.5 * (contour.position(u[:, 0]) + contour.position(u[:, 1])))


def midpoint_reversals(contour: Contour, aset) -> np.ndarray:
    """Image points where the midpoint polyline reverses along t(s1), with s1 < s2."""
    found = []
    for s, mid, closed in zip(aset.branches_s, aset.midpoints, aset.closed, strict=True):
        if closed:
            s, mid = np.vstack([s, s[:1]]), np.vstack([mid, mid[:1]])
        step = np.diff(mid, axis=0)
        t1 = contour.tangent(contour.param(s[:, 0]))
        along = np.sum(step * (t1[1:] + t1[:-1]), axis=1)
        moving = np.flatnonzero(np.hypot(step[:, 0], step[:, 1]) > 1e-9)
        flips = moving[np.flatnonzero(np.diff(np.signbit(along[moving])))] + 1
        found.extend(mid[j] for j in flips if s[j, 0] < s[j, 1])
    return np.array(found).reshape(-1, 2)


@pytest.mark.parametrize("seed", [None, 0, 1, 2])
def test_cusps_are_where_the_midpoint_curve_reverses(seed: int | None) -> None:
    contour = (
        wobbly_contour()
        if seed is None
        else random_fourier_contour(np.random.default_rng(seed), convex=False)
    )
    aset = antisymmetry_set(contour, 4096)
    _, points = cusps(contour, aset)
    reversals = midpoint_reversals(contour, aset)
    assert len(points) == len(reversals) > 0
    assert cKDTree(reversals).query(points)[0].max() < 1e-4


@pytest.mark.slow  # seconds of worker start-ups / curves; make test-all
def test_cusp_counts_of_convex_curves_are_odd() -> None:
    histogram = cusp_census(n_curves=100, seed=0, n_samples=512)
    print(f"\ncusp counts over 100 random convex curves: {histogram}")
    assert sum(histogram.values()) == 100
    assert all(count % 2 == 1 for count in histogram)


def test_bad_sample_count_raises_planner_error() -> None:
    with pytest.raises(PlannerError, match="n_samples"):
        antisymmetry_set(wobbly_contour(), 8)
    with pytest.raises(PlannerError, match="n_samples"):
        antisymmetry_points_brute(wobbly_contour(), 10.5)


def _check_polygon_or_noisy_curve(
    seed: int, scale: float, noise: float, sides: int, polygon: bool
) -> None:
    """A random star polygon or a noisy circle at a scale: a PlannerError, or an A set
    whose every point has parallel tangents."""
    rng = np.random.default_rng(seed)
    if polygon:  # a random star-shaped polygon, 20 samples per edge
        theta = np.sort(rng.uniform(0.0, 2 * np.pi, sides))
        vertices = np.c_[np.cos(theta), np.sin(theta)] * rng.uniform(0.5, 1.5, (sides, 1))
        ring = np.vstack([vertices, vertices[:1]])
        t = np.linspace(0.0, 1.0, 20, endpoint=False)[None, :, None]
        points = (ring[:-1, None] + t * np.diff(ring, axis=0)[:, None]).reshape(-1, 2)
    else:
        theta = np.linspace(0.0, 2 * np.pi, 300, endpoint=False)
        points = np.c_[np.cos(theta), np.sin(theta)]
    points = scale * (points + noise * rng.normal(size=points.shape))
    try:
        contour = Contour.fit(points)
        aset = antisymmetry_set(contour, 256)
        cusps(contour, aset)
    except PlannerError:
        return
    for u in aset.branches_u:
        parallel = cross(contour.tangent(u[:, 0]), contour.tangent(u[:, 1]))
        assert np.abs(parallel).max() < 1e-6


_polygons_and_curves = given(
    seed=st.integers(0, 2**32 - 1),
    scale=st.sampled_from([1e-6, 1.0, 1e6]),
    noise=st.floats(0.0, 0.02),
    sides=st.integers(3, 12),
    polygon=st.booleans(),
)
# 6 draws in the fast suite, 60 in `make test-all`.
test_polygons_and_noisy_curves_raise_only_planner_errors = settings(max_examples=6, deadline=None)(
    _polygons_and_curves(_check_polygon_or_noisy_curve)
)
test_many_polygons_and_noisy_curves_raise_only_planner_errors = pytest.mark.slow(
    settings(max_examples=60, deadline=None)(_polygons_and_curves(_check_polygon_or_noisy_curve))
)


def _polygon_contour(vertices: np.ndarray, per_side: int = 60) -> Contour:
    """A polygon sampled along its sides (its vertices among the samples), fitted with
    its corners: every side exactly straight (three spans of curvature exactly 0)."""
    step = np.linspace(0.0, 1.0, per_side, endpoint=False)[:, None, None]
    sides = vertices + step * (np.roll(vertices, -1, axis=0) - vertices)
    return Contour.fit(sides.transpose(1, 0, 2).reshape(-1, 2))


def test_straight_sides_are_patches_and_a_corner_against_a_side_is_a_segment() -> None:
    """An acute triangle fitted with sharp corners. Analytically: two points of one side
    have parallel tangents (a 2-D patch of A: each side's three straight pieces pair up,
    3 x 2 ordered pairs per side, and no two pieces of different sides are parallel); the
    corner at a vertex sweeps its normal through the cone that holds the opposite side's
    normal, so A holds the segment {one corner point} x {the whole opposite side}. The
    fast set: patches marked and never traced, every traced point has parallel tangents,
    and for each vertex the segment is there, at one corner point whose tangent is the
    opposite side's, covering the side's straight spans end to end at the sample
    spacing."""
    vertices = np.array([(0.0, 0.0), (2.0, 0.0), (0.8, 1.5)])
    contour = _polygon_contour(vertices)
    n = 256
    aset = antisymmetry_set(contour, n)
    straight = aset.piece_signs == 0
    assert straight.sum() == 9
    direction = contour.tangent(aset.pieces_u.mean(axis=1))
    same_side = np.abs(cross(direction[:, None], direction[None, :])) < 1e-9
    expected = straight[:, None] & straight[None, :] & same_side
    np.fill_diagonal(expected, False)
    np.testing.assert_array_equal(aset.box_patch, expected)
    assert aset.box_patch.sum() == 18
    points = np.concatenate(aset.branches_u)
    parallel = cross(contour.tangent(points[:, 0]), contour.tangent(points[:, 1]))
    assert np.abs(parallel).max() < 1e-9
    piece = np.searchsorted(aset.pieces_u[:, 0], points, side="right") - 1
    assert not (straight[piece[:, 0]] & straight[piece[:, 1]]).any()
    eps = 1e-3 * 2.0  # CORNER_ROUNDING x extent: a corner's spans lie within 2 eps of it
    for k, vertex in enumerate(vertices):
        a, b = vertices[(k + 1) % 3], vertices[(k + 2) % 3]  # the opposite side
        side = (b - a) / np.linalg.norm(b - a)
        p1, p2 = contour.position(points[:, 0]), contour.position(points[:, 1])
        on_side = np.abs(cross(p2 - a, side)) < 1e-12
        at_corner = np.linalg.norm(p1 - vertex, axis=1) < 2 * eps
        segment = points[on_side & at_corner]
        assert np.ptp(segment[:, 0]) < 1e-9  # one corner point
        assert abs(cross(contour.tangent(segment[:1, 0])[0], side)) < 1e-9
        along = np.sort((contour.position(segment[:, 1]) - a) @ side)
        length = float(np.linalg.norm(b - a))
        # end to end: the straight spans run from eps past one corner to eps before the next
        assert along[0] < eps + 1e-9 and along[-1] > length - eps - 1e-9
        # a point at every grid sample u = k L / N along the side
        assert np.diff(np.sort(segment[:, 1])).max() <= contour.n_spans / n + 1e-12


def test_a_smooth_curve_has_no_patch() -> None:
    contour = wobbly_contour()
    aset = antisymmetry_set(contour, 512)
    assert not (aset.piece_signs == 0).any()
    assert not aset.box_patch.any() and not aset.box_patch_edge.any()
