"""Type 2 grasps, least friction along A (2a) and S (2s), against exact curves and
independent searches: the smile's mouth corners, a banana-like band bridged on its concave
side, the Gaussian bell's flanks and top (paper section 6, appendix A)."""

import numpy as np
import pytest

from symgrasp.planner import shapes
from symgrasp.planner.antisymmetry import antisymmetry_set
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.periodic import periodic_gap
from symgrasp.planner.symmetry import symmetry_set
from tests.grasp_support import (
    WIDE_PADS,
    check_every_grasp,
    exact_friction_minimum,
    grasp_geometry,
    on_a,
    on_s,
)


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
    f, p1, p2, i = exact_friction_minimum(smile, t1, smile, np.linspace(5.0, 5.8, 3001), on_a)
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
    check_every_grasp(contour, grasps)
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
    check_every_grasp(contour, grasps)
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
    check_every_grasp(contour, grasps)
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
    f, _, p2, _ = exact_friction_minimum(top, np.linspace(-0.05, 0.05, 2001), left, y, on_s)
    assert _mu(f) == pytest.approx(0.981, abs=2e-3)
    assert corner - p2[1] < 1e-3  # at the corner: the side's end, not a smooth minimum
    for n, n_spans in ((500, None), (1000, 120), (2000, 200)):
        grasps = find_grasps(Contour.fit(shapes.gaussian_bell(n), n_spans), include_symmetric=True)
        assert not [g for g in grasps if g.kind == "2s" and max(g.p1[1], g.p2[1]) > 0.95]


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
