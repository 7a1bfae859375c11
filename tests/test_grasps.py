"""find_grasps as a whole: the friction filter and the ranking, squeeze stability, scaling,
expansive grasps, and random and noisy outlines that raise nothing but a SymgraspError."""

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from symgrasp.planner import shapes
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError, SymgraspError
from symgrasp.planner.grasps import find_grasps, squeeze_stability
from tests.grasp_support import WIDE_PADS, check_every_grasp


def test_friction_filter_and_ranking():
    contour = Contour.fit(shapes.cookie_cutter_bell(500))
    everything = find_grasps(contour, WIDE_PADS, include_symmetric=True)
    check_every_grasp(contour, everything)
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
    check_every_grasp(contour, grasps)


def _check_noisy_closed_curve(seed: int, noise: float) -> None:
    """A smooth random closed curve (4 harmonics) with Gaussian noise, fitted and planned:
    a PlannerError or grasps that pass `check_every_grasp`."""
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
    check_every_grasp(contour, grasps)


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
    check_every_grasp(contour, grasps)
    notch = [
        g for g in grasps
        if g.kind == "1" and abs(abs(g.p1[0]) - 0.35) < 0.01 and abs(abs(g.p2[0]) - 0.35) < 0.01
        and g.p1[0] * g.p2[0] < 0 and 0.5 < g.p1[1] < 1.4
    ]  # fmt: skip
    assert notch
    for g in notch:
        assert not g.compressive and not g.accessible and g.reason.startswith("expansive")
    assert all(g.compressive for g in grasps if g.accessible)


def test_suppression_keeps_what_the_greedy_pass_over_all_pairs_keeps():
    """`_suppressed` against the definition written out over every pair: a grasp is kept
    unless both contacts lie within the radius of a kept better one's, in either order,
    the arc lengths wrapping at the perimeter."""
    from symgrasp.planner.grasps import _suppressed

    rng = np.random.default_rng(3)
    length, radius = 10.0, 0.4
    for _ in range(20):
        s = rng.uniform(0.0, length, size=(rng.integers(1, 60), 2))
        s[rng.random(len(s)) < 0.3] = s[0] + rng.normal(0.0, 0.2, 2)  # clusters, some wrapped
        s %= length

        def gap(a, b):
            d = np.abs(a - b) % length
            return np.minimum(d, length - d).max()

        kept = []
        for b in range(len(s)):
            near = [min(gap(s[a], s[b]), gap(s[a], s[b, ::-1])) < radius for a in range(b)]
            kept.append(not any(n and k for n, k in zip(near, kept, strict=True)))
        assert _suppressed(s, radius, length).tolist() == kept
