"""Type 1 grasps (double normals) against analytic answers and independent searches: the
ellipse's axes, the circle's diameters, the egg's width function, the A and S sets in the
image, a dense grid and the brute-force planner (paper section 6)."""

import numpy as np
import pytest

from symgrasp.planner import shapes
from symgrasp.planner.antisymmetry import antisymmetry_set
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.periodic import periodic_gap
from symgrasp.planner.symmetry import symmetry_set
from tests.grasp_support import WIDE_PADS, check_every_grasp, grasp_geometry


def _stability(rho1: float, rho2: float, width: float) -> float:
    return 2 / np.pi * np.arctan((rho1 + rho2 - width) / width)


def test_ellipse_has_two_type1_grasps_along_its_axes():
    a, b = 1.0, 0.6
    contour = Contour.fit(shapes.ellipse(2000, a, b), n_spans=200)
    grasps = find_grasps(contour)
    assert [g.kind for g in grasps] == ["1", "1"]
    minor, major = grasps  # the stable one ranks first
    for g, end in ((minor, np.array([0.0, b])), (major, np.array([a, 0.0]))):
        ends = sorted([g.p1, g.p2], key=lambda p: float(p @ end))
        np.testing.assert_allclose(ends[1], end, atol=1e-6)
        np.testing.assert_allclose(ends[0], -end, atol=1e-6)
        assert g.mu_required < 1e-9 and g.compressive
    # squeeze stability from the analytic radii of curvature at the axis ends
    assert minor.stability == pytest.approx(_stability(a * a / b, a * a / b, 2 * b), abs=1e-3)
    assert major.stability == pytest.approx(_stability(b * b / a, b * b / a, 2 * a), abs=1e-3)
    assert minor.stability > 0 > major.stability
    assert minor.width == pytest.approx(2 * b, abs=1e-6)
    check_every_grasp(contour, grasps)


def test_circle_returns_spread_out_diameters():
    contour = Contour.fit(shapes.circle(500))
    for include_symmetric in (False, True):
        grasps = find_grasps(contour, WIDE_PADS, include_symmetric=include_symmetric)
        assert len(grasps) >= 4
        for g in grasps:
            assert g.kind == "1" and g.accessible
            assert g.width == pytest.approx(2.0, abs=1e-3)
            np.testing.assert_allclose(g.p1, -g.p2, atol=1e-3)
            assert abs(g.stability) < 1e-2  # rho1 + rho2 = w: neutral
        angles = np.sort(np.mod([g.angle for g in grasps], np.pi))
        assert np.diff(angles).min() > 0.01  # no near-duplicates
    check_every_grasp(contour, grasps)


def test_egg_has_two_type1_grasps_with_the_analytic_widths():
    """shapes.egg has width function w(theta) = 2 + 0.3 cos 2 theta: double normals along
    theta = 0 (w = 2.3, unstable) and pi / 2 (w = 1.7, stable); w'' = -1.2 cos 2 theta."""
    contour = Contour.fit(shapes.egg(2000), n_spans=200)
    type1 = [g for g in find_grasps(contour, include_symmetric=True) if g.kind == "1"]
    assert len(type1) == 2
    stable, unstable = type1
    assert stable.width == pytest.approx(1.7, abs=1e-5)
    assert unstable.width == pytest.approx(2.3, abs=1e-5)
    assert abs(np.sin(stable.angle)) == pytest.approx(1.0, abs=1e-5)
    assert abs(np.cos(unstable.angle)) == pytest.approx(1.0, abs=1e-5)
    # w'' / w from the width function itself, independent of the curvature formula
    assert stable.stability == pytest.approx(2 / np.pi * np.arctan(1.2 / 1.7), abs=1e-3)
    assert unstable.stability == pytest.approx(2 / np.pi * np.arctan(-1.2 / 2.3), abs=1e-3)


def _segments(polylines):
    return np.concatenate([np.stack([p[:-1], p[1:]], axis=1) for p in polylines if len(p) > 1])


def _crossings(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    p, r = a[:, None, 0], a[:, None, 1] - a[:, None, 0]
    q, s = b[None, :, 0], b[None, :, 1] - b[None, :, 0]

    def cross(x, y):
        return x[..., 0] * y[..., 1] - x[..., 1] * y[..., 0]

    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(q - p, s) / cross(r, s)
        w = cross(q - p, r) / cross(r, s)
    i, j = np.nonzero((t >= 0) & (t <= 1) & (w >= 0) & (w <= 1))
    return (p + t[..., None] * r)[i, j]


def test_egg_image_space_sets_meet_at_spurious_points_too():
    """Figure 6: in the image the A and S midpoint sets meet at the type 1 midpoints (where
    they touch: both run perpendicular to the grasp line) and at spurious points, where
    the A pair and the S pair with that midpoint are different pairs of fingers."""
    contour = Contour.fit(shapes.egg(1000), n_spans=100)
    anti, sym = antisymmetry_set(contour, 2048), symmetry_set(contour, 400)
    type1 = [g for g in find_grasps(contour) if g.kind == "1"]
    meet = list(_crossings(_segments(anti.midpoints), _segments(sym.midpoints)))
    a_mid, a_pair = np.vstack(anti.midpoints), np.vstack(anti.branches_s)
    s_mid, s_pair = np.vstack(sym.midpoints), np.vstack(sym.branches)
    touching = np.linalg.norm(a_mid[:, None] - s_mid[None], axis=2).min(axis=1) < 1e-4
    meet += list(a_mid[touching])
    points = []
    for p in meet:
        if all(np.linalg.norm(p - q) > 1e-2 for q in points):
            points.append(p)

    def pair_gap(p, q):  # either finger order
        return min(periodic_gap(p, r, contour.length).max() for r in (q, q[::-1]))

    near_type1 = [min(np.linalg.norm(g.midpoint - p) for g in type1) < 1e-2 for p in points]
    spurious = 0
    for p, genuine in zip(points, near_type1, strict=True):
        pa = a_pair[np.argmin(np.linalg.norm(a_mid - p, axis=1))]
        ps = s_pair[np.argmin(np.linalg.norm(s_mid - p, axis=1))]
        if genuine:
            assert pair_gap(pa, ps) < 0.02 * contour.length  # the very same fingers
        else:
            spurious += pair_gap(pa, ps) > 0.05 * contour.length  # different fingers
    print(f"egg: A and S midpoint sets meet at {len(points)} points, {spurious} spurious")
    assert sum(near_type1) == 2
    assert spurious >= 2


@pytest.mark.parametrize("name", ["egg", "kidney", "smile", "star"])
def test_type1_against_dense_grid_search(name):
    """Cells of an independent 400 x 400 grid where both sin a1 and sin a2 change sign (a
    valid, compressive or expansive pair) match the type 1 grasps, up to suppression."""
    contour = Contour.fit(getattr(shapes, name)(600))
    n = 400
    h = contour.length / n
    s = h * np.arange(n)
    g = grasp_geometry(contour, *np.meshgrid(s, s, indexing="ij"))

    def changes(f):
        corners = [f, np.roll(f, -1, 0), np.roll(f, -1, 1), np.roll(f, (-1, -1), (0, 1))]
        signs = np.sign(corners)
        return signs.min(axis=0) != signs.max(axis=0)

    cell = changes(g.sin_a1) & changes(g.sin_a2) & (g.cos_a1 * g.cos_a2 > 0.5)
    cell &= periodic_gap(s[:, None], s[None, :], contour.length) > 5 * h
    grid = np.column_stack(np.nonzero(cell)) * h + 0.5 * h
    found = np.array([(g.s1, g.s2) for g in find_grasps(contour) if g.kind == "1"])
    found = np.vstack([found, found[:, ::-1]])

    def distance(p, q):
        d = periodic_gap(p[:, None, :], q[None, :, :], contour.length)
        return d.max(axis=2).min(axis=1)

    assert len(grid) >= 2
    assert distance(found, grid).max() < 2 * h
    # every grid zero is a returned grasp, or within the suppression radius of one
    assert distance(grid, found).max() < 0.01 * contour.length + 2 * h


@pytest.mark.parametrize("name", ["ellipse", "egg", "smile"])
def test_brute_force_planner_finds_the_fast_planners_type1_grasps(name):
    """The same selection on A from the N x N grid (the "brute" planner): its branches are
    ordered (neighbours within a grid step) and lie within a grid step of the fast set, and
    after Newton refinement its type 1 grasps are the fast ones, well within the grid step
    h = length / N."""
    from symgrasp.planner.antisymmetry_brute import (
        BRUTE_SAMPLES_PER_SPAN,
        antisymmetry_set_brute,
        reference_distances,
    )

    points = shapes.ellipse(400, 1.0, 0.6) if name == "ellipse" else getattr(shapes, name)(400)
    contour = Contour.fit(points)
    n = max(64, BRUTE_SAMPLES_PER_SPAN * contour.n_spans)
    h = contour.length / n
    brute = antisymmetry_set_brute(contour)  # the default grid: the brute planner's
    np.testing.assert_array_equal(brute.points_s(), antisymmetry_set_brute(contour, n).points_s())
    for branch, closed in zip(brute.branches_s, brute.closed, strict=True):
        step = np.diff(np.vstack([branch, branch[:1]]) if closed else branch, axis=0)
        step -= contour.length * np.round(step / contour.length)
        assert np.abs(step).max() <= h * (1 + 1e-9)
    to_fast, to_brute = reference_distances(antisymmetry_set(contour, 1024), brute.points_s(), n)
    assert to_fast < 1.0 and to_brute < 1.0
    fast = [g for g in find_grasps(contour) if g.kind == "1"]
    slow = find_grasps(contour, antisymmetry=antisymmetry_set_brute)
    slow = [g for g in slow if g.kind == "1"]
    assert len(fast) == len(slow) >= 2
    for g in fast:
        gap = min(max(abs(g.s1 - b.s1), abs(g.s2 - b.s2)) for b in slow)
        assert gap < 1e-3 * h
