"""Optimal grasps against analytic answers and independent searches (paper section 6)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from symgrasp.planner import shapes
from symgrasp.planner.antisymmetry import antisymmetry_set
from symgrasp.planner.bspline import Contour
from symgrasp.planner.corner_fit import CORNER_ANGLE
from symgrasp.planner.errors import PlannerError, SymgraspError
from symgrasp.planner.grasps import find_grasps, squeeze_stability
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.periodic import periodic_gap
from symgrasp.planner.symmetry import symmetry_set
from tests.grasp_support import grasp_geometry

# pads half as deep as a unit-size object: contacts of a 2a grasp may be offset across them
WIDE_PADS = ParallelJawGripper(jaw_thickness=0.1, jaw_depth=0.5, max_opening=3.0, clearance=0.05)


def _stability(rho1: float, rho2: float, width: float) -> float:
    return 2 / np.pi * np.arctan((rho1 + rho2 - width) / width)


def _check_every_grasp(contour: Contour, grasps: list) -> None:
    """Validity and mu_required recomputed from the contour at the returned arc lengths;
    no two grasps are the same pair of contacts (in either finger order, s wraps)."""
    points = [(g.p1, g.p2) for g in grasps]
    for i, (a1, a2) in enumerate(points):
        for b1, b2 in points[:i]:
            same = max(np.linalg.norm(a1 - b1), np.linalg.norm(a2 - b2))
            swapped = max(np.linalg.norm(a1 - b2), np.linalg.norm(a2 - b1))
            assert min(same, swapped) > 1e-6
    for g in grasps:
        geo = grasp_geometry(contour, g.s1, g.s2)
        assert geo.valid, g
        expected = max(abs(np.tan(np.arctan2(geo.sin_a1, geo.cos_a1))),
                       abs(np.tan(np.arctan2(geo.sin_a2, geo.cos_a2))))  # fmt: skip
        # the friction angle is well conditioned even for near-tangent contacts (F -> 1,
        # mu -> inf), where mu itself amplifies the s <-> u round trip's rounding
        assert np.arctan(g.mu_required) == pytest.approx(np.arctan(expected), abs=1e-8)
        if expected < 100:
            assert g.mu_required == pytest.approx(expected, rel=1e-6, abs=1e-9)
        np.testing.assert_allclose(g.p1, geo.p1, atol=1e-9)
        np.testing.assert_allclose(g.p2, geo.p2, atol=1e-9)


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
    _check_every_grasp(contour, grasps)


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
    _check_every_grasp(contour, grasps)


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


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _exact_friction_minimum(piece1, t1, piece2, t2, on_set):
    """Least F over the pairs of a set (A or S) with contacts on two pieces of an exact
    outline, by brute force: on the grid t1 x t2 of the pieces' own parameters, the zero
    crossings of ``on_set`` along t2 (linearly interpolated, re-evaluated exactly), valid
    and compressive, F = max |sin a_i| at each (paper eq. 3-4, 10).

    Args:
        piece1, piece2: t -> (points (N, 2), derivatives (N, 2)) of the outline, with
            the derivative along the counter-clockwise direction.
        t1, t2: parameter grids, shapes (N1,), (N2,).
        on_set: (p1, T1, p2, T2) -> the set's equation, zero on the set (broadcasting).

    Returns:
        (F, p1, p2, index of the minimum in t1).
    """
    p1, d1 = piece1(t1)
    p2, d2 = piece2(t2)
    T1, T2 = _unit(d1), _unit(d2)
    c = on_set(p1[:, None], T1[:, None], p2[None], T2[None])
    i, j = np.nonzero(np.signbit(c[:, :-1]) != np.signbit(c[:, 1:]))
    w = c[i, j] / (c[i, j] - c[i, j + 1])
    q2, e2 = piece2(t2[j] + w * (t2[j + 1] - t2[j]))
    q1, e1, e2 = p1[i], T1[i], _unit(e2)
    chord = _unit(q1 - q2)
    n1, n2 = np.c_[-e1[:, 1], e1[:, 0]], np.c_[-e2[:, 1], e2[:, 0]]
    compressive = (-np.sum(n1 * chord, -1) > 0) & (np.sum(n2 * chord, -1) > 0)
    friction = np.maximum(np.abs(np.sum(e1 * chord, -1)), np.abs(np.sum(e2 * chord, -1)))
    k = int(np.argmin(np.where(compressive, friction, np.inf)))
    return friction[k], q1[k], q2[k], int(i[k])


def _on_a(p1, T1, p2, T2):  # parallel tangents
    return T1[..., 0] * T2[..., 1] - T1[..., 1] * T2[..., 0]


def _on_s(p1, T1, p2, T2):  # equal and opposite angles: chord along t1 + t2
    return np.sum((T1 - T2) * (p1 - p2), axis=-1)


def _mu(friction: float) -> float:
    return float(friction / np.sqrt(1.0 - friction**2))


def _smile_type2a_reference() -> tuple[float, np.ndarray, np.ndarray]:
    """mu and contacts of the smile's type 2a minimum from the left mouth corner down to
    the right half of the lower lip, on the exact curve (cos t, b sin t + k cos^2 t)
    (`shapes.smile` with its defaults b = 0.35, k = 0.8): 3001 x 3001 grid, corner
    t in [2.8, 3.14], lip t in [5.0, 5.8]. The minimum must be inside the corner's window
    (a local minimum along A, not the window's edge)."""
    b, k = 0.35, 0.8

    def smile(t):
        points = np.c_[np.cos(t), b * np.sin(t) + k * np.cos(t) ** 2]
        return points, np.c_[-np.sin(t), b * np.cos(t) - k * np.sin(2 * t)]

    t1 = np.linspace(2.8, 3.14, 3001)
    f, p1, p2, i = _exact_friction_minimum(smile, t1, smile, np.linspace(5.0, 5.8, 3001), _on_a)
    assert 100 < i < len(t1) - 100
    return _mu(f), p1, p2


def test_smile_axis_grasp_is_inaccessible_and_type2a_grasps_rank_first(capsys):
    """Figure 9a: the type 1 grasp on the axis cannot be made as planned, the mouth's lips
    stand in front of the top contact (0, b). Flat 0.5-deep pads rest on the lips at their
    edges, x = +-0.25, y = 0.35 sqrt(1 - 0.25^2) + 0.8 0.25^2 = 0.3889 (bridging the mouth),
    so the planned grasp is returned as inaccessible (reason "bridging: ..."), executable
    only on the bridge, ranked after the nearby type 2a grasps, which the pads reach as
    planned."""
    contour = Contour.fit(shapes.smile(500))
    grasps = find_grasps(contour, WIDE_PADS)
    _check_every_grasp(contour, grasps)
    axis = [g for g in grasps if g.kind == "1" and abs(g.p1[0]) < 1e-3 and abs(g.p2[0]) < 1e-3]
    assert len(axis) == 1
    assert not axis[0].accessible and axis[0].bridging and axis[0].executable
    assert axis[0].reason.startswith("bridging:")
    lips = max(axis[0].pad_contacts, key=len)
    assert np.allclose(np.sort(lips[:, 0]), [-0.25, 0.25], atol=0.01)
    assert np.allclose(lips[:, 1], 0.35 * np.sqrt(1 - 0.25**2) + 0.8 * 0.25**2, atol=0.005)
    near = [g for g in grasps if g.kind == "2a" and g.accessible and not g.bridging]
    assert near
    assert grasps.index(near[0]) < grasps.index(axis[0])
    with capsys.disabled():
        for g in near:
            print(f"\nsmile type 2a: mu_required {g.mu_required:.3f} at {g.p1.round(3)}, "
                  f"{g.p2.round(3)}")  # fmt: skip
    assert all(g.compressive for g in near)
    # the corner-to-lip minima (and their mirror images) of the exact curve are among them;
    # this 62-span fit rounds the mouth corners (by up to 0.008), which moves them by 3 %
    mu, p1, p2 = _smile_type2a_reference()
    for q1, q2 in ((p1, p2), (p1 * [-1, 1], p2 * [-1, 1])):
        match = [g for g in near if _contacts_gap(g, q1, q2) < 0.015]
        assert len(match) == 1
        assert match[0].mu_required == pytest.approx(mu, rel=0.04)


def _contacts_gap(g, q1: np.ndarray, q2: np.ndarray) -> float:
    """Distance of a grasp's contacts to (q1, q2), in either finger order."""
    same = max(np.linalg.norm(g.p1 - q1), np.linalg.norm(g.p2 - q2))
    return min(same, max(np.linalg.norm(g.p1 - q2), np.linalg.norm(g.p2 - q1)))


def test_smile_type2a_minimum_matches_the_exact_curve():
    """On a fit that follows the exact curve closely (4000 samples, 400 spans), the
    corner-to-lip type 2a grasp needs the friction of the exact curve's minimum of F along
    A (mu = 0.2112, from an independent grid search), to 0.2 %, at its contacts."""
    contour = Contour.fit(shapes.smile(4000), n_spans=400)
    mu, p1, p2 = _smile_type2a_reference()
    for q1, q2 in ((p1, p2), (p1 * [-1, 1], p2 * [-1, 1])):
        match = [g for g in find_grasps(contour, WIDE_PADS) if _contacts_gap(g, q1, q2) < 2e-3]
        assert len(match) == 1 and match[0].kind == "2a" and match[0].accessible
        assert match[0].mu_required == pytest.approx(mu, rel=2e-3)


def _banana_band() -> np.ndarray:
    """Inner arc: radius 1 about the origin, +-60 degrees; outer arc: radius 1.6 about
    (-0.1, 0), +-58 degrees; joined by semicircular caps (points CCW)."""
    inner_t = np.linspace(np.pi / 3, -np.pi / 3, 200)
    outer_t = np.linspace(-np.radians(58), np.radians(58), 300)
    outer = np.column_stack([-0.1 + 1.6 * np.cos(outer_t), 1.6 * np.sin(outer_t)])
    inner = np.column_stack([np.cos(inner_t), np.sin(inner_t)])

    def cap(start: np.ndarray, end: np.ndarray) -> np.ndarray:
        centre, radius = 0.5 * (start + end), 0.5 * np.linalg.norm(end - start)
        t = np.arctan2(*(start - centre)[::-1]) + np.linspace(0, np.pi, 40)[1:-1]
        return centre + radius * np.column_stack([np.cos(t), np.sin(t)])

    return np.vstack([outer, cap(outer[-1], inner[0]), inner, cap(inner[-1], outer[0])])


def test_banana_like_band_is_grasped_across_its_middle_by_bridging_its_concave_side():
    """A curved band, the banana seen from above: its type 1 grasp on the symmetry axis
    joins (1, 0) on the concave inner arc and (1.5, 0) on the outer one. Pads 0.5 deep rest
    on the inner arc at y = +-0.25, x = sqrt(1 - 0.25^2), short of (1, 0) by the sagitta
    0.0318: inaccessible as planned, executable on the bridge."""
    contour = Contour.fit(_banana_band(), n_spans=64)
    grasps = find_grasps(contour, WIDE_PADS, mu=1.0)
    _check_every_grasp(contour, grasps)
    middle = [g for g in grasps if g.kind == "1" and np.allclose(g.midpoint, [1.25, 0], atol=1e-3)]
    assert len(middle) == 1 and middle[0].width == pytest.approx(0.5, abs=1e-3)
    g = middle[0]
    assert not g.accessible and g.bridging and g.executable and g.mu_required < 1e-6
    assert g.reason.startswith("bridging:")
    assert float(g.reason.split()[7]) == pytest.approx(1 - np.sqrt(1 - 0.25**2), rel=0.1)
    inner, outer = sorted(g.pad_contacts, key=lambda p: p[:, 0].mean())
    assert np.allclose(np.sort(inner[:, 1]), [-0.25, 0.25], atol=0.01)
    assert np.allclose(inner[:, 0], np.sqrt(1 - 0.25**2), atol=0.003)
    np.testing.assert_allclose(outer, [[1.5, 0.0]], atol=1e-3)
    # ranked: grasps reached as planned, then bridging ones, then the inaccessible
    groups = [0 if x.accessible else 1 if x.bridging else 2 for x in grasps]
    assert groups == sorted(groups)


def test_gaussian_bell_type2s_grasps_across_its_flanks_and_none_from_its_top(capsys):
    """Across the flanks of the bell y = exp(-x^2 / (2 sigma^2)), a horizontal chord
    (mirror pairs are on S) needs mu = tan a = 1 / |y'(x)|, least at the inflection
    x = sigma: mu = sigma exp(1/2) (sigma = 0.35). From its top to a vertical side, S
    on the exact outline joins contacts within a few hundredths of the apex to the side,
    and F falls along it until the side ends at the tail's corner (next test). A fit rounds
    that corner and F has a minimum along S there (mu 0.81 / 0.85 at 500 samples), but the
    rows of J have opposite senses (appendix A): F falls off S, so it is no optimal grasp
    and is not returned (tests/test_grasp_refine.py measures the fall)."""
    sigma = 0.35
    contour = Contour.fit(shapes.gaussian_bell(500))
    grasps = [g for g in find_grasps(contour, include_symmetric=True) if g.kind == "2s"]
    _check_every_grasp(contour, grasps)
    inflection = np.array([sigma, np.exp(-0.5)])
    # F is flat at its minimum: where it lies is ill-conditioned (the fit moves it by
    # 0.02), what it needs is not
    flanks = [g for g in grasps if _contacts_gap(g, inflection, inflection * [-1, 1]) < 0.05]
    assert len(flanks) == 1
    assert flanks[0].mu_required == pytest.approx(sigma * np.exp(0.5), rel=5e-3)
    assert not [g for g in grasps if max(g.p1[1], g.p2[1]) > 0.95]
    with capsys.disabled():
        for g in flanks:
            print(f"\nbell type 2s: mu_required {g.mu_required:.4f} at {g.p1.round(3)}, "
                  f"{g.p2.round(3)}")  # fmt: skip


def test_type2s_from_the_bells_top_is_corner_limited_on_the_exact_outline():
    """By an independent grid search on the exact outline: the least F on S between the
    top near the apex (x in [-0.05, 0.05]) and the left side x = -1 (y from the tail's
    corner down to the base) is at the corner, mu = 0.981: the end of the side, not a
    smooth minimum. Fits round the corner; the minimum of F along S they make there fails
    the sign condition at every resolution (no 2s grasp from the top is returned)."""
    sigma, base = 0.35, -0.25
    corner = float(np.exp(-1 / (2 * sigma**2)))

    def top(x):  # counter-clockwise: x decreasing
        return np.c_[x, np.exp(-(x**2) / (2 * sigma**2))], -np.c_[
            np.ones_like(x), -x / sigma**2 * np.exp(-(x**2) / (2 * sigma**2))
        ]

    def left(y):  # downwards
        return np.c_[-np.ones_like(y), y], np.c_[np.zeros_like(y), -np.ones_like(y)]

    y = np.linspace(corner, base, 1501)
    f, _, p2, _ = _exact_friction_minimum(top, np.linspace(-0.05, 0.05, 2001), left, y, _on_s)
    assert _mu(f) == pytest.approx(0.981, abs=2e-3)
    assert corner - p2[1] < 1e-3  # at the corner: the side's end, not a smooth minimum
    for n, n_spans in ((500, None), (1000, 120), (2000, 200)):
        grasps = find_grasps(Contour.fit(shapes.gaussian_bell(n), n_spans), include_symmetric=True)
        assert not [g for g in grasps if g.kind == "2s" and max(g.p1[1], g.p2[1]) > 0.95]


def test_friction_filter_and_ranking():
    contour = Contour.fit(shapes.cookie_cutter_bell(500))
    everything = find_grasps(contour, WIDE_PADS, include_symmetric=True)
    _check_every_grasp(contour, everything)
    assert {g.kind for g in everything} == {"1", "2a", "2s"}
    for mu in (0.05, 0.3, 1.0):
        kept = find_grasps(contour, WIDE_PADS, mu=mu, include_symmetric=True)
        assert [(g.s1, g.s2) for g in kept] == [
            (g.s1, g.s2) for g in everything if g.mu_required < mu
        ]
    accessible = [g.accessible for g in everything]
    assert accessible == sorted(accessible, reverse=True)
    for group in (True, False):
        ranked = [g for g in everything if g.accessible == group]
        kinds = [g.kind == "1" for g in ranked]
        assert kinds == sorted(kinds, reverse=True)
        stab = [g.stability for g in ranked if g.kind == "1"]
        assert stab == sorted(stab, reverse=True)
        mus = [g.mu_required for g in ranked if g.kind != "1"]
        assert mus == sorted(mus)
    with pytest.raises(PlannerError, match="mu"):
        find_grasps(contour, mu=-0.1)


_polygon = st.lists(st.tuples(st.floats(0.3, 1.0), st.floats(0.0, 1.0)), min_size=5, max_size=14)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_polygon, st.booleans())
@example(  # flat-stretch centring once produced NaN contacts here (an IndexError)
    [(0.5, 0), (1, 0), (0.5, 1), (1, 1), (0.375, 0.625), (1, 0), (1, 0), (1, 0), (0.5, 0),
     (1, 1)],
    False,
)  # fmt: skip
def test_random_polygons_never_raise_anything_else(vertices, include_symmetric):
    """Star-shaped random polygons (radius, angle fraction), densified and fitted."""
    radius = np.array([r for r, _ in vertices])
    angle = np.sort(np.array([a for _, a in vertices])) * 2 * np.pi
    corners = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    step = np.linspace(0, 1, 12, endpoint=False)[:, None, None]
    points = (corners + step * (np.roll(corners, -1, axis=0) - corners)).transpose(1, 0, 2)
    try:
        contour = Contour.fit(points.reshape(-1, 2))
        grasps = find_grasps(contour, WIDE_PADS, include_symmetric=include_symmetric)
    except SymgraspError:
        return
    _check_every_grasp(contour, grasps)


def _check_noisy_closed_curve(seed: int, noise: float) -> None:
    """A smooth random closed curve (4 harmonics) with Gaussian noise, fitted and planned:
    a PlannerError or grasps that pass `_check_every_grasp`."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    harmonics = rng.normal(0, 0.15, (2, 4)) / np.arange(1, 5)
    r = (
        1
        + harmonics[0] @ np.cos(np.outer(np.arange(1, 5), t))
        + harmonics[1] @ np.sin(np.outer(np.arange(1, 5), t))
    )
    points = np.column_stack([r * np.cos(t), r * np.sin(t)]) + rng.normal(0, noise, (300, 2))
    try:
        contour = Contour.fit(points)
        grasps = find_grasps(contour, WIDE_PADS, include_symmetric=True)
    except SymgraspError:
        return
    _check_every_grasp(contour, grasps)


@pytest.mark.parametrize(("seed", "noise"), [(0, 0.0), (1, 0.006)])
def test_noisy_closed_curves_never_raise_anything_else(seed, noise):
    # Two fixed curves in the fast suite (a noisier one costs seconds: the corner fit reads
    # the noise as corners, and every piece between them brings grasps); `make test-all`
    # draws 10 from hypothesis.
    _check_noisy_closed_curve(seed, noise)


@pytest.mark.slow
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.05))
def test_many_noisy_closed_curves_never_raise_anything_else(seed, noise):
    _check_noisy_closed_curve(seed, noise)


def test_squeeze_stability_of_flat_and_curved_contacts():
    # two unit circles' worth of curvature across a width of 1: rho1 + rho2 - w = 1
    assert squeeze_stability(1.0, 1.0, 1.0, True) == pytest.approx(0.5)
    # a pointed contact on a flat face is stable whatever the fitted ripple's sign
    assert squeeze_stability(5.0, -1e-4, 2.0, True) == 1.0
    assert squeeze_stability(5.0, 1e-4, 2.0, True) == 1.0
    # expansive grasp in a circular hole of radius 1 (kappa = -1): neutral
    assert squeeze_stability(-1.0, -1.0, 2.0, False) == pytest.approx(0.0, abs=1e-12)


def test_flat_base_contact_ranks_as_stable():
    """Cookie cutter: the grasp from the knob's top down to the flat base is squeeze-stable
    (rho of the base is infinite), whatever the sign of the fit's ripple on the base."""
    contour = Contour.fit(shapes.cookie_cutter_bell(600))
    vertical = [g for g in find_grasps(contour) if g.kind == "1" and abs(np.cos(g.angle)) < 1e-3
                and min(g.p1[1], g.p2[1]) < 0.01]  # fmt: skip
    assert len(vertical) == 1 and vertical[0].stability == 1.0


@pytest.mark.parametrize("name", ["smile", "cookie_cutter_bell", "gaussian_bell"])
def test_type2_grasps_are_local_minima_of_friction_on_their_set(name):
    """Each 2a grasp has antiparallel tangents (it is on A) and each 2s grasp equal and
    opposite angles (on S); along the nearest branch of an independent, denser A or S, no
    point within 1 % of the perimeter (path length in C-space) needs less friction."""
    contour = Contour.fit(getattr(shapes, name)(500))
    length = contour.length
    grasps = [g for g in find_grasps(contour, include_symmetric=True) if g.kind != "1"]
    # the bell's corner fit has no 2a grasp (the smooth ring's was ripple)
    assert {g.kind for g in grasps} == ({"2s"} if name == "gaussian_bell" else {"2a", "2s"})
    dense = {
        "2a": antisymmetry_set(contour, 4096).branches_s,
        "2s": symmetry_set(contour, 480).branches,
    }
    for g in grasps:
        geo = grasp_geometry(contour, g.s1, g.s2)
        if g.kind == "2a":
            assert abs(geo.sin_a1 - geo.sin_a2) < 1e-9 and abs(geo.cos_a1 - geo.cos_a2) < 1e-9
        else:
            assert abs(geo.sin_a1 + geo.sin_a2) < 1e-9 and abs(geo.cos_a1 - geo.cos_a2) < 1e-9
        best = None
        for branch in dense[g.kind]:
            for pair in ([g.s1, g.s2], [g.s2, g.s1]):
                gap = periodic_gap(branch, pair, length).max(axis=1)
                j = int(np.argmin(gap))
                if best is None or gap[j] < best[0]:
                    best = (gap[j], branch, j)
        gap, branch, j = best
        assert gap < 0.005 * length
        step = periodic_gap(branch[1:], branch[:-1], length)
        path = np.r_[0.0, np.cumsum(np.hypot(*step.T))]
        near = branch[np.abs(path - path[j]) < 0.01 * length]
        around = grasp_geometry(contour, near[:, 0], near[:, 1])
        assert np.min(around.friction[around.valid]) >= geo.friction - 1e-7


def test_grasps_scale_with_the_contour():
    """Pixels or metres: a contour 400 times larger gives the same grasps, 400 times apart."""
    points = shapes.smile(500)
    small = find_grasps(Contour.fit(points), WIDE_PADS, include_symmetric=True)
    large = find_grasps(Contour.fit(400.0 * points), WIDE_PADS.scaled(400.0),
                        include_symmetric=True)  # fmt: skip
    assert [(g.kind, g.accessible) for g in small] == [(g.kind, g.accessible) for g in large]
    for a, b in zip(small, large, strict=True):
        np.testing.assert_allclose(400.0 * a.p1, b.p1, atol=1e-6)
        assert b.mu_required == pytest.approx(a.mu_required, rel=1e-6, abs=1e-9)
        assert b.width == pytest.approx(400.0 * a.width, rel=1e-9)


def test_grasps_across_the_notch_of_a_u_are_expansive():
    """Inside the U's notch the inward normals point into the walls, away from each other:
    valid expansive grasps, which closing jaws cannot make."""
    corners = shapes.u_shape()
    step = np.linspace(0, 1, 40, endpoint=False)[:, None, None]
    points = (corners + step * (np.roll(corners, -1, 0) - corners)).transpose(1, 0, 2)
    contour = Contour.fit(points.reshape(-1, 2), n_spans=80)
    grasps = find_grasps(contour, WIDE_PADS)
    _check_every_grasp(contour, grasps)
    notch = [
        g for g in grasps
        if g.kind == "1" and abs(abs(g.p1[0]) - 0.35) < 0.01 and abs(abs(g.p2[0]) - 0.35) < 0.01
        and g.p1[0] * g.p2[0] < 0 and 0.5 < g.p1[1] < 1.4
    ]  # fmt: skip
    assert notch
    for g in notch:
        assert not g.compressive and not g.accessible and g.reason.startswith("expansive")
    assert all(g.compressive for g in grasps if g.accessible)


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


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grasp_across_two_flat_sides_is_centred_on_their_overlap(seed):
    """A parallelogram (horizontal sides y = -+0.5 over x in [-0.6, 1] and [-1, 0.6]) with
    seeded noise of 0.002: the double normals across the horizontal sides lie anywhere on the
    overlap x in [-0.6, 0.6] (the fit's ripple picks some, up to 0.3 off the middle); the
    planner returns one grasp there, on the vertical line through the overlap's middle
    x = 0 (half way between the sides' centres -0.2 and 0.2), flat (index 1), needing only
    the ripple's friction."""
    from symgrasp.planner.flat_stretch import FLAT_SIN

    corners = np.array([(-0.6, -0.5), (1.0, -0.5), (0.6, 0.5), (-1.0, 0.5)])
    side = np.linspace(0, 1, 80, endpoint=False)[:, None]
    points = np.vstack(
        [c + side * (n - c) for c, n in zip(corners, np.roll(corners, -1, 0), strict=True)]
    )
    points += np.random.default_rng(seed).normal(0.0, 0.002, points.shape)
    contour = Contour.fit(points, n_spans=40)
    grasps = find_grasps(contour, WIDE_PADS)
    _check_every_grasp(contour, grasps)
    across = [g for g in grasps if g.kind == "1" and abs(g.width - 1.0) < 0.01]
    assert len(across) == 1
    (g,) = across
    assert abs(g.midpoint[0]) < 0.01 and abs(g.p1[0] - g.p2[0]) < 0.01  # sides tilt by noise
    assert g.stability == 1.0 and g.accessible and not g.bridging
    assert g.mu_required <= np.tan(np.arcsin(FLAT_SIN))
    assert grasps[0] is g  # the natural grasp: flat, narrowest


def _world_outline(points: np.ndarray, seed: int) -> np.ndarray:
    """An outline [m] as the grasp sequence sees it: resampled every 0.8 mm along the
    polygon (the wrist camera's boundary spacing) with 0.02 mm of seeded noise (twice the
    sub-pixel noise measured on flat faces in the simulation)."""
    ring = np.vstack([points, points[:1]])
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(ring, axis=0), axis=1))]
    t = np.arange(0.0, s[-1], 8e-4)
    samples = np.c_[np.interp(t, s, ring[:, 0]), np.interp(t, s, ring[:, 1])]
    return samples + np.random.default_rng(seed).normal(0.0, 2e-5, samples.shape)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_world_smoothing_keeps_the_bells_flat_base_from_reading_concave(seed):
    """What `SMOOTHING_WORLD` is for. A 70 mm Gaussian bell (35 mm per unit): its
    squeeze-stable grasp joins the apex and the flat base (width 1.25 units = 43.75 mm,
    less the fit's rounding of the apex). Fitted with `SMOOTHING_WORLD` it is the first
    grasp, index > 0.9; with `SMOOTHING_DEFAULT` on the smooth ring fit (corner_angle=None)
    the corners' ripple makes the base concave at the contact, the same grasp reads
    unstable (index < -0.5) and a wider one ranks first; the default corner fit reads it
    stable (> 0.9) with either smoothing. A box (60 x 45 mm) keeps its grasp across the
    45 mm sides either way: parallel flat sides are centred by `symgrasp.planner.flat_stretch`,
    whatever the ripple."""
    from symgrasp.planner.spline_fit import SMOOTHING_DEFAULT, SMOOTHING_WORLD

    jaws = ParallelJawGripper(jaw_thickness=0.015, jaw_depth=0.025, max_opening=0.1,
                              clearance=0.01)  # the simulated gripper  # fmt: skip
    bell = _world_outline(0.035 * shapes.gaussian_bell(512), seed)

    def apex_to_base(grasps):
        return [g for g in grasps if g.kind == "1" and abs(np.cos(g.angle)) < 0.05
                and abs(g.width - 0.04375) < 2e-3]  # fmt: skip

    world = find_grasps(Contour.fit(bell, smoothing=SMOOTHING_WORLD), jaws, mu=1.0)
    (g,) = apex_to_base(world)
    assert world[0] is g and g.accessible and g.stability > 0.9
    # the ringing comes from fitting the corners smoothly: the default corner fit keeps
    # the base flat (stable) even with the light smoothing, the smooth ring does not
    light = find_grasps(Contour.fit(bell, smoothing=SMOOTHING_DEFAULT), jaws, mu=1.0)
    (g,) = apex_to_base(light)
    assert g.stability > 0.9
    ring = Contour.fit(bell, smoothing=SMOOTHING_DEFAULT, corner_angle=None)
    light = find_grasps(ring, jaws, mu=1.0)
    (g,) = apex_to_base(light)
    assert g.stability < -0.5 and light[0].width > g.width + 0.01
    box = _world_outline(np.array([(-0.03, -0.0225), (0.03, -0.0225), (0.03, 0.0225),
                                   (-0.03, 0.0225)]), seed)  # fmt: skip
    for smoothing in (SMOOTHING_DEFAULT, SMOOTHING_WORLD):
        first = find_grasps(Contour.fit(box, smoothing=smoothing), jaws, mu=1.0)[0]
        assert first.width == pytest.approx(0.045, abs=2e-4) and first.stability == 1.0
        assert first.accessible and abs(first.midpoint[0]) < 1e-3  # centred on the sides


def test_square_fitted_with_corners_has_its_two_side_intervals_centred():
    """A unit square fitted with sharp corners: its sides are exactly straight, so each
    pair of opposite sides is a 2-D patch of A holding an interval of double normals; the
    planner returns the middle of each, exactly (contacts at the sides' midpoints, width 1,
    mu 0, index 1), ranked first. The only other type 1 grasps are the two diagonals
    between corners (the corners' normal cones hold the diagonal), squeeze-unstable."""
    square = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], dtype=float)
    step = np.linspace(0.0, 1.0, 60, endpoint=False)[:, None, None]
    points = (square + step * (np.roll(square, -1, 0) - square)).transpose(1, 0, 2)
    contour = Contour.fit(points.reshape(-1, 2), corner_angle=CORNER_ANGLE)
    grasps = find_grasps(contour)
    assert [g.kind for g in grasps] == ["1"] * 4
    sides, diagonals = grasps[:2], grasps[2:]
    for g in sides:
        mids = sorted([tuple(np.round(g.p1, 12)), tuple(np.round(g.p2, 12))])
        assert mids in ([(0.0, 0.5), (1.0, 0.5)], [(0.5, 0.0), (0.5, 1.0)])
        assert g.width == pytest.approx(1.0, abs=1e-12) and g.mu_required < 1e-12
        assert g.stability == 1.0
    for g in diagonals:
        assert g.width == pytest.approx(np.sqrt(2), abs=1e-3) and g.stability < 0


def _facing_side_middles(vertices: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """From a polygon's vertices alone: for every two antiparallel sides facing each other
    whose projections overlap, the middle double normal (its two contacts)."""
    ends = np.roll(vertices, -1, 0)
    edges = ends - vertices
    found = []
    for i in range(len(vertices)):
        t = edges[i] / np.linalg.norm(edges[i])
        inward = np.array([-t[1], t[0]])
        for j in range(i + 1, len(vertices)):
            if edges[j] @ t > -np.linalg.norm(edges[j]) * (1 - 1e-12):
                continue  # not antiparallel
            if (vertices[j] - vertices[i]) @ inward <= 0:
                continue  # back to back
            a = np.sort([vertices[i] @ t, ends[i] @ t])
            b = np.sort([vertices[j] @ t, ends[j] @ t])
            low, high = max(a[0], b[0]), min(a[1], b[1])
            if high > low + 1e-12:  # sides meeting in one point do not count
                x = 0.5 * (low + high)
                on = [v + (x - v @ t) * t for v in (vertices[i], vertices[j])]
                found.append((on[0], on[1]))
    return found


@pytest.mark.parametrize("name", ["l_shape", "t_shape", "u_shape", "cross", "square"])
def test_two_facing_straight_sides_give_one_grasp_their_middle(name):
    """A polygon sampled along its sides, fitted with its corners (exactly straight sides):
    the squeezing type 1 grasps with both contacts on sides (away from the corners'
    rounding) are exactly the middle double normals of the facing antiparallel side pairs,
    computed from the vertices alone; no other member of those intervals is returned
    (an expansive one across the U's notch, between back-to-back sides, is another
    matter). No gripper."""
    if name == "square":
        vertices = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], dtype=float)
    else:
        vertices = getattr(shapes, name)()
    step = np.linspace(0.0, 1.0, 60, endpoint=False)[:, None, None]
    points = (vertices + step * (np.roll(vertices, -1, 0) - vertices)).transpose(1, 0, 2)
    contour = Contour.fit(points.reshape(-1, 2))
    eps = 1e-3 * float(np.ptp(vertices, axis=0).max())  # corner_fit.CORNER_ROUNDING
    edges = np.roll(vertices, -1, 0) - vertices

    def on_a_side(p: np.ndarray) -> bool:
        if np.linalg.norm(vertices - p, axis=1).min() < 2 * eps:
            return False  # a corner's rounding
        t = np.clip(np.sum((p - vertices) * edges, axis=1) / np.sum(edges**2, axis=1), 0, 1)
        return bool(np.linalg.norm(vertices + t[:, None] * edges - p, axis=1).min() < 1e-9)

    grasps = [g for g in find_grasps(contour) if g.kind == "1"]
    across = [g for g in grasps if g.compressive and on_a_side(g.p1) and on_a_side(g.p2)]
    expected = _facing_side_middles(vertices)
    assert len(across) == len(expected) > 0
    for a, b in expected:
        gap = [
            min(np.abs(np.r_[g.p1 - a, g.p2 - b]).max(), np.abs(np.r_[g.p1 - b, g.p2 - a]).max())
            for g in across
        ]
        assert min(gap) < 1e-9
        g = across[int(np.argmin(gap))]
        assert g.mu_required < 1e-12 and g.stability == 1.0
