"""Refinement of grasp seeds (symgrasp.planner.grasp_refine): Newton against the ellipse's axes, the
sign condition of appendix A against direct evaluations of F, convergence with resolution."""

import numpy as np
import pytest

from symgrasp.planner import grasp_refine, shapes
from symgrasp.planner.antisymmetry_brute import random_fourier_contour
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasp_refine import refine_type1, refine_type2
from symgrasp.planner.grasps import default_antisymmetry, find_grasps
from symgrasp.planner.periodic import periodic_gap
from symgrasp.planner.symmetry import symmetry_set
from tests.grasp_support import exact_friction_minimum, grasp_geometry, on_s


def test_a_singular_seed_is_dropped_and_the_others_still_converge():
    """A seed with both fingers at one point has no chord (G is NaN): its Newton step is
    NaN. It is dropped (it once raised IndexError at the next evaluation); the seed near
    the major axis converges to its ends, u = 0 and L / 2 (the fit of an even number of
    spans to a centred ellipse is symmetric)."""
    contour = Contour.fit(shapes.ellipse(400, 1.0, 0.6), n_spans=40)
    seeds = np.array([[3.0, 3.0], [0.1, 20.2]])
    refined = refine_type1(contour, seeds)
    assert refined.shape == (1, 2)
    assert periodic_gap(refined[0], [0.0, 20.0], 40).max() < 1e-6
    np.testing.assert_allclose(np.abs(contour.position(refined[0])), [[1, 0], [1, 0]], atol=1e-4)
    # the ellipse has no type 2 minima on A: F falls to 0 at the axes
    assert refine_type2(contour, seeds, "2a").shape == (0, 2)


def _unchecked_type2(contour: Contour, kind: str, monkeypatch) -> np.ndarray:
    """Refined type 2 critical points with the sign condition and local search disabled
    (the planner before appendix A's sign condition was checked)."""
    sets = default_antisymmetry(contour) if kind == "2a" else symmetry_set(contour)
    branches = sets.branches_u if kind == "2a" else sets.params
    _, seeds = grasp_refine.seeds(contour, branches, sets.closed)
    with monkeypatch.context() as m:
        m.setattr(grasp_refine, "sign_condition", lambda c, u, k: np.ones(len(u), dtype=bool))
        m.setattr(grasp_refine, "is_local_minimum", lambda c, u: np.ones(len(u), dtype=bool))
        return grasp_refine.refine_type2(contour, seeds, kind)


def _descent(contour: Contour, u: np.ndarray, radius: float) -> float:
    """Largest fall of F over 256 directions at ``radius`` in (s1, s2) round u (2,), by
    direct evaluation (no Jacobian): > 0 when some nearby valid grasp needs less."""
    s = contour.arclength(u)
    theta = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
    s1, s2 = s[0] + radius * np.cos(theta), s[1] + radius * np.sin(theta)
    here, near = grasp_geometry(contour, s[0], s[1]), grasp_geometry(contour, s1, s2)
    return float(np.max(np.where(near.valid, here.friction - near.friction, -np.inf)))


@pytest.mark.parametrize(("name", "kind"), [("gaussian_bell", "2s"), ("smile", "2s"),
                                            ("cookie_cutter_bell", "2a")])  # fmt: skip
def test_sign_condition_rejects_the_critical_points_F_descends_from(name, kind, monkeypatch):
    """Minima of F along S (or A) that fail appendix A's sign condition: F falls off the set
    to first order there (the fall over radius h is the same slope at h = 1e-4 and 1e-5
    of the length, at least 0.05); those that pass have no lower F nearby at either radius.
    Measured directly on F by 256 directions, independent of the Jacobian. On the smooth
    ring fit (corner_angle=None), whose ripple gives many critical points to judge."""
    contour = Contour.fit(getattr(shapes, name)(600), corner_angle=None)
    u = _unchecked_type2(contour, kind, monkeypatch)
    passes = grasp_refine.sign_condition(contour, u, kind)
    assert passes.any() and not passes.all()
    for row, ok in zip(u, passes, strict=True):
        h = 1e-4 * contour.length
        fall = [_descent(contour, row, h), _descent(contour, row, 0.1 * h)]
        if ok:
            assert max(fall) <= 1e-9
        else:
            slopes = np.array([fall[0] / h, fall[1] / (0.1 * h)])
            assert slopes.min() > 0.05
            assert slopes[0] == pytest.approx(slopes[1], rel=0.05)  # first order
    np.testing.assert_array_equal(grasp_refine.is_local_minimum(contour, u), passes)


def test_the_bell_loses_the_type2s_grasps_with_opposite_senses(monkeypatch):
    """The issue's census, 600 samples: 7 of 19 type 2s grasps of the Gaussian bell had rows
    of J with opposite senses; `find_grasps` now returns the other 12 (on the smooth ring
    fit of the issue, corner_angle=None)."""
    contour = Contour.fit(shapes.gaussian_bell(600), corner_angle=None)
    now = [g for g in find_grasps(contour, include_symmetric=True) if g.kind == "2s"]
    with monkeypatch.context() as m:
        m.setattr(grasp_refine, "sign_condition", lambda c, u, k: np.ones(len(u), dtype=bool))
        m.setattr(grasp_refine, "is_local_minimum", lambda c, u: np.ones(len(u), dtype=bool))
        before = [g for g in find_grasps(contour, include_symmetric=True) if g.kind == "2s"]
    assert (len(before), len(now)) == (19, 12)


def test_type2_grasps_of_random_curves_have_no_lower_F_nearby():
    """No 2a or 2s grasp returned for 30 random non-convex curves (26 grasps) has a valid
    grasp with lower F on a 61 x 61 grid of the square of half-side 2e-3 x length round it
    in (s1, s2)."""
    rng = np.random.default_rng(0)
    offsets = np.linspace(-2e-3, 2e-3, 61)
    d1, d2 = np.meshgrid(offsets, offsets)
    checked = 0
    for _ in range(30):
        contour = random_fourier_contour(rng, convex=False)
        for g in find_grasps(contour, include_symmetric=True):
            if g.kind == "1":
                continue
            here = grasp_geometry(contour, g.s1, g.s2).friction
            near = grasp_geometry(contour, g.s1 + d1 * contour.length, g.s2 + d2 * contour.length)
            assert np.min(near.friction[near.valid]) >= here - 1e-9, g
            checked += 1
    assert checked >= 20


def _matches(grasps, other, gap: float) -> list[tuple]:
    pairs = []
    for g in grasps:
        close = [
            h
            for h in other
            if h.kind == g.kind
            and min(
                max(np.linalg.norm(g.p1 - h.p1), np.linalg.norm(g.p2 - h.p2)),
                max(np.linalg.norm(g.p1 - h.p2), np.linalg.norm(g.p2 - h.p1)),
            )
            < gap
        ]
        assert len(close) == 1, (g, close)
        pairs.append((g, close[0]))
    return pairs


def test_smile_type2_mu_converges_with_resolution():
    """Every type 2 grasp of the smile fitted with 200 spans (2000 samples) is found again
    with 400 spans (4000 samples), mu_required within 0.6 % (measured: 2a 0.52 %, 2s
    < 0.05 %); the 400-span 2s mouth-corner grasp matches the exact curve's least F on S
    (independent grid search on (cos t, b sin t + k cos^2 t)) to 0.1 %."""
    coarse = find_grasps(Contour.fit(shapes.smile(2000), n_spans=200), include_symmetric=True)
    fine = find_grasps(Contour.fit(shapes.smile(4000), n_spans=400), include_symmetric=True)
    coarse = [g for g in coarse if g.kind != "1"]
    fine = [g for g in fine if g.kind != "1"]
    assert {g.kind for g in coarse} == {"2a", "2s"} and len(coarse) == len(fine) == 5
    for g, h in _matches(coarse, fine, 0.02):
        assert g.mu_required == pytest.approx(h.mu_required, rel=6e-3)
    b, k = 0.35, 0.8

    def smile(t):
        points = np.c_[np.cos(t), b * np.sin(t) + k * np.cos(t) ** 2]
        return points, np.c_[-np.sin(t), b * np.cos(t) - k * np.sin(2 * t)]

    upper, lower = np.linspace(0.6, 1.2, 3001), np.linspace(-0.8, -0.3, 3001)
    f, p1, p2, i = exact_friction_minimum(smile, upper, smile, lower, on_s)
    assert 100 < i < len(upper) - 100  # a minimum inside the window, not its edge
    mu = f / np.sqrt(1 - f * f)
    corner = [g for g in fine if g.kind == "2s" and _gap(g, p1, p2) < 0.01]
    assert len(corner) == 1
    assert corner[0].mu_required == pytest.approx(mu, rel=1e-3)


def _gap(g, q1, q2) -> float:
    same = max(np.linalg.norm(g.p1 - q1), np.linalg.norm(g.p2 - q2))
    return min(same, max(np.linalg.norm(g.p1 - q2), np.linalg.norm(g.p2 - q1)))


@pytest.mark.parametrize(("n", "n_spans"), [(500, None), (1000, None), (2000, None), (2000, 200)])
def test_gaussian_bell_flank_type2s_mu_is_sigma_root_e_at_every_resolution(n, n_spans):
    """The bell's smooth type 2s grasp, the horizontal chord between its flanks' inflections
    (x = +-sigma), needs mu = sigma exp(1/2) = 0.5771 exactly; every fit from 500 to 2000
    samples (48 to 200 spans) gives it to 0.2 % (measured 0.5771 to 0.5779)."""
    sigma = 0.35
    contour = Contour.fit(shapes.gaussian_bell(n), n_spans)
    inflection = np.array([sigma, np.exp(-0.5)])
    flanks = [
        g
        for g in find_grasps(contour, include_symmetric=True)
        if g.kind == "2s" and _gap(g, inflection, inflection * [-1, 1]) < 0.05
    ]
    assert len(flanks) == 1
    assert flanks[0].mu_required == pytest.approx(sigma * np.exp(0.5), rel=2e-3)


def test_prominent_peaks_are_those_of_scipy_find_peaks():
    """The NumPy peak finder of the type 2 seeds against scipy.signal.find_peaks (the
    reference it replaces) on random walks and on small-integer signals full of plateaus,
    at several prominences; plus one hand-worked case: the peaks 3 (plateau middle, index
    2) and 5 rise 1 and 5 above their bases; the 4 at the end is no peak."""
    from scipy.signal import find_peaks

    rng = np.random.default_rng(3)
    for trial in range(600):
        n = int(rng.integers(0, 70))
        if trial % 2:
            x = np.round(rng.standard_normal(n).cumsum(), 1)
        else:
            x = rng.integers(0, 4, n).astype(float)
        for prominence in (0.0, 0.01, 0.5, 1.0, 2.0):
            expected = find_peaks(x, prominence=prominence)[0]
            np.testing.assert_array_equal(grasp_refine.prominent_peaks(x, prominence), expected)
    x = np.array([0.0, 3, 3, 3, 2, 5, 0, 4])
    np.testing.assert_array_equal(grasp_refine.prominent_peaks(x, 1.0), [2, 5])
    np.testing.assert_array_equal(grasp_refine.prominent_peaks(x, 1.5), [5])
