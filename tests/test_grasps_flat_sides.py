"""Grasps across straight and flat sides: one grasp centred on two flat sides' overlap
(`symgrasp.planner.flat_stretch`), a flat base kept flat by the world smoothing and the
corner fit, and exactly the middle double normals of a polygon's facing sides."""

import numpy as np
import pytest

from symgrasp.bench.noisy_masks import facing_side_middles
from symgrasp.planner import shapes
from symgrasp.planner.bspline import Contour
from symgrasp.planner.corner_fit import CORNER_ANGLE
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from tests.grasp_support import WIDE_PADS, check_every_grasp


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
    check_every_grasp(contour, grasps)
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
    expected = facing_side_middles(vertices)
    assert len(across) == len(expected) > 0
    for a, b in expected:
        gap = [
            min(np.abs(np.r_[g.p1 - a, g.p2 - b]).max(), np.abs(np.r_[g.p1 - b, g.p2 - a]).max())
            for g in across
        ]
        assert min(gap) < 1e-9
        g = across[int(np.argmin(gap))]
        assert g.mu_required < 1e-12 and g.stability == 1.0
