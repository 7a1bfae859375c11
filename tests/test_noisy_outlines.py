"""Outlines from noisy masks and anti-aliased drawings (issue 19, part 1): corners decided
at the noise's scale (`symgrasp.planner.boundary_noise`, `corner_model`, `parallel_sides`),
checked against the analytic truth of synthetic masks (`symgrasp.bench.noisy_masks`,
`symgrasp.bench.mask_truth`: the true boundary's normals at the contacts against the
closing line, never the planner's). The sweeps over many seeds are slow tests; the figures
before and after are `symgrasp.bench.outlines`."""

import numpy as np
import pytest

from symgrasp.bench.mask_truth import check_grasp
from symgrasp.bench.noisy_masks import (
    POLYGONS,
    facing_side_middles,
    noisy_mask,
    polygon_drawing,
)
from symgrasp.bench.outlines import JAWS_PX, drawing_scores, mask_scores
from symgrasp.planner import shapes
from symgrasp.planner.boundary_noise import noise_model
from symgrasp.planner.bspline import Contour
from symgrasp.planner.corner_fit import CORNER_ANGLE, corner_samples
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.parallel_sides import snap_parallel
from symgrasp.planner.pipeline import plan_image
from symgrasp.planner.silhouette import find_silhouettes
from symgrasp.planner.spline_fit import SMOOTHING_IMAGE


def _straight_sides(contour: Contour) -> list[tuple[np.ndarray, np.ndarray]]:
    """The exactly straight runs of spans of a contour: their two ends, (2,) each."""
    intervals, signs = contour.subspans()
    whole = (signs == 0) & (intervals[:, 1] - intervals[:, 0] > 1 - 1e-12)
    spans = np.unique(np.floor(intervals[whole, 0]).astype(int))
    if spans.size == 0:
        return []
    runs = np.split(spans, np.flatnonzero(np.diff(spans) > 1) + 1)
    if len(runs) > 1 and runs[0][0] == 0 and runs[-1][-1] == contour.n_spans - 1:
        runs = [np.r_[runs[-1], runs[0]], *runs[1:-1]]
    return [tuple(contour.position(np.array([r[0], r[-1] + 1.0]))) for r in runs]


def _samples_along(points: np.ndarray, a: np.ndarray, b: np.ndarray, margin: float) -> np.ndarray:
    """Distances from the line a-b of the samples that project onto the segment at least
    ``margin`` from its ends and lie within 3 px of it."""
    t = b - a
    length = float(np.linalg.norm(t))
    t /= length
    along = (points - a) @ t
    across = np.abs((points - a) @ np.array([-t[1], t[0]]))
    return across[(along > margin) & (along < length - margin) & (across < 3.0)]


def test_the_noise_model_tells_exact_from_measured_outlines():
    """An exact polygon measures no noise (straight to round-off, the one-sample corner
    test as before); white noise is measured within 15 %; a silhouette's tolerance stays
    under half its spacing (about 1 px)."""
    square = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], float)
    step = np.linspace(0, 1, 60, endpoint=False)[:, None, None]
    exact = (square + step * (np.roll(square, -1, 0) - square)).transpose(1, 0, 2).reshape(-1, 2)
    model = noise_model(exact)
    assert model.sigma < 1e-12 and not model.noisy and model.tolerance <= 1e-9
    circle = shapes.circle(600) + np.random.default_rng(0).normal(0, 1e-3, (600, 2))
    model = noise_model(circle)
    assert model.sigma == pytest.approx(1e-3, rel=0.15) and model.noisy
    image, _ = polygon_drawing("octagon", 0)
    model = noise_model(find_silhouettes(image)[0].boundary)
    assert not model.noisy and model.tolerance <= 0.5 * model.spacing


@pytest.mark.parametrize(("name", "seed"), [("octagon", 0), ("octagon", 11), ("rectangle", 3)])
def test_a_drawn_polygon_gets_one_grasp_per_pair_of_facing_sides(name, seed):
    """cv2.fillPoly with LINE_AA, at a random size and angle: every side is fitted exactly
    straight, with the silhouette's samples along it within 1 px of its line, facing sides
    exactly antiparallel, and the plan has exactly one type 1 grasp across each pair of
    facing sides (the issue: 25 for the octagon, 8 for a rectangle), and nothing else but
    the diagonals through opposite corners (which the raw-boundary audit may drop: a fitted
    corner lies over 1 px outside the drawing's rounded one)."""
    image, vertices = polygon_drawing(name, seed)
    (obj,) = plan_image(image).objects
    sides = _straight_sides(obj.contour)
    assert len(sides) == len(vertices)
    for a, b in sides:
        assert _samples_along(obj.silhouette.boundary, a, b, 2.0).max() <= 1.0
    expected = facing_side_middles(vertices)
    across = [g for g in obj.grasps if g.kind == "1" and g.stability == 1.0]
    assert len(across) == len(expected)
    for p, q in expected:  # at the middle of the overlap (the drawing is ~0.7 px fat)
        gap = [
            min(max(np.linalg.norm(g.p1 - p), np.linalg.norm(g.p2 - q)),
                max(np.linalg.norm(g.p1 - q), np.linalg.norm(g.p2 - p)))
            for g in across
        ]  # fmt: skip
        assert min(gap) < 1.5
    assert all(g.mu_required < 1e-9 for g in across)
    diagonals = len(vertices) // 2 * (len(vertices) % 2 == 0)
    assert len(expected) <= len(obj.grasps) <= len(expected) + diagonals


@pytest.mark.parametrize(("shape", "seed"), [("octagon", 1), ("l_shape", 3), ("d_shape", 2)])
def test_straight_pieces_of_a_noisy_mask_hold_its_samples_within_a_pixel(shape, seed):
    """Edge jitter, bites and notches: wherever the fit declares a piece straight, the
    silhouette's samples along it lie within 1 px of its line."""
    mask = noisy_mask(seed, shape=shape)
    boundary = find_silhouettes(mask.image)[0].boundary
    contour = Contour.fit(boundary, smoothing=SMOOTHING_IMAGE)
    for a, b in _straight_sides(contour):
        near = _samples_along(boundary, a, b, 2.0)
        assert near.size == 0 or near.max() <= 1.0


@pytest.mark.parametrize("shape", ["circle", "ellipse", "egg"])
def test_a_noisy_mask_of_a_smooth_shape_has_no_corner(shape):
    """Jitter of 0.7 px on a smooth outline: no corner, the smooth ring fit exactly (the
    one-sample test found dozens, each bringing straight pieces and false grasps)."""
    mask = noisy_mask(0, shape=shape, jitter_px=0.7, defects=False)
    boundary = find_silhouettes(mask.image)[0].boundary
    assert len(corner_samples(boundary, CORNER_ANGLE)[1]) == 0
    fitted = Contour.fit(boundary, smoothing=SMOOTHING_IMAGE)
    ring = Contour.fit(boundary, smoothing=SMOOTHING_IMAGE, corner_angle=None)
    np.testing.assert_array_equal(fitted.control_points, ring.control_points)


@pytest.mark.parametrize(
    ("shape", "seed"),
    [("rectangle", 0), ("octagon", 1), ("u_shape", 2), ("circle", 0), ("ellipse", 5),
     ("stadium", 3)],
)  # fmt: skip
def test_the_top_grasps_of_a_noisy_mask_match_the_true_shape(shape, seed):
    """Sizes 110 to 380 px at random angles, edge jitter, ragged runs, bites, notches,
    holes: the first three accessible grasps touch the true boundary within 1 px and
    claim the friction it needs there within 0.05. (Masks that pass with a margin, 0.8 px
    and 0.04; over seeds 0-199 the top grasp passes on about four in five masks, the top
    three on three in five: the slow sweep below.)"""
    mask = noisy_mask(seed, shape=shape)
    (obj,) = plan_image(mask.image, gripper=JAWS_PX, grasp_mode="external").objects
    top = [g for g in obj.grasps if g.accessible][:3]
    assert top
    for g in top:
        check = check_grasp(mask.truth, g.p1, g.p2, g.mu_required)
        assert check.passed, (g.kind, g.mu_required, check)


def test_a_noisy_closed_curve_is_fitted_smooth_and_planned_quickly():
    """tests/test_grasps.py's noisy closed curve at noise 0.02 (about the sample spacing):
    no corner, so the ring fit, and a few dozen grasps (the one-sample test: ~1500
    grasps, 10 s)."""
    rng = np.random.default_rng(0)
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    harmonics = rng.normal(0, 0.15, (2, 4)) / np.arange(1, 5)
    k = np.arange(1, 5)
    r = 1 + harmonics[0] @ np.cos(np.outer(k, t)) + harmonics[1] @ np.sin(np.outer(k, t))
    points = np.column_stack([r * np.cos(t), r * np.sin(t)]) + rng.normal(0, 0.02, (300, 2))
    assert len(corner_samples(points, CORNER_ANGLE)[1]) == 0
    assert len(find_grasps(Contour.fit(points), include_symmetric=True)) < 100


def test_sides_parallel_within_the_noise_are_made_exactly_parallel():
    """A rectangle's top side tilted by 2e-3 rad (its samples within 0.01 of the line):
    both long sides come out exactly antiparallel, the short ones too, every sample still
    within the tolerance; an exact rectangle is returned as it is."""
    corners = np.array([(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)])
    exact = np.vstack([a + np.linspace(0, 1, 40, endpoint=False)[:, None] * (b - a)
                       for a, b in zip(corners, np.roll(corners, -1, 0), strict=True)])  # fmt: skip
    index = np.arange(0, 160, 40)
    straight = np.ones(4, dtype=bool)
    assert snap_parallel(exact, index, straight, 0.01) is exact
    tilted = exact.copy()
    tilted[80:120, 1] += 2e-3 * (2.0 - tilted[80:120, 0])  # from (2, 1.004) to (0, 1)
    tilted[80, 1] = 1.004
    snapped = snap_parallel(tilted, index, straight, 0.01)
    v = snapped[index]
    sides = np.roll(v, -1, axis=0) - v
    unit = sides / np.linalg.norm(sides, axis=1)[:, None]
    assert unit[0] @ unit[2] == pytest.approx(-1.0, abs=1e-15)
    assert unit[1] @ unit[3] == pytest.approx(-1.0, abs=1e-15)


# --------------------------------------------------------------------------- slow sweeps


@pytest.mark.slow
def test_every_drawn_polygon_gets_one_grasp_per_pair_of_facing_sides():
    """9 polygons x 12 sizes and angles (`symgrasp.bench.outlines.drawing_scores`):
    measured 107 of 108 (a cross whose axis-aligned sides measure almost no noise)."""
    right, _ = drawing_scores(range(12))
    assert right >= 0.98


@pytest.mark.slow
def test_most_noisy_masks_have_top_grasps_that_match_the_truth():
    """Seeds 0-199 (`symgrasp.bench.outlines.mask_scores`): the top grasp passes the
    check on most masks (measured 0.81; before issue 19, the one-sample corners: 0.82)
    and every accessible grasp on a quarter of them (before: 0.15)."""
    scores = mask_scores(range(200))
    assert scores.top1 >= 0.75 and scores.every_grasp >= 0.2


@pytest.mark.slow
def test_noisy_masks_of_gently_curved_shapes_have_no_corner():
    """Defect-free masks of the circle, ellipse, egg and stadium, seeds 0-299: at most one
    in fifty has a corner (measured: none). Tighter features do get some: the star's
    valleys and the kidney's dent, which the silhouette's closing fills into a kink, and
    the smile's tips (measured 83 %, 40 % and 71 % of those masks with one or more)."""
    found = []
    for seed in range(300):
        mask = noisy_mask(seed, defects=False)
        if mask.truth.name in ("circle", "ellipse", "egg", "stadium"):
            boundary = find_silhouettes(mask.image)[0].boundary
            found.append(len(corner_samples(boundary, CORNER_ANGLE)[1]) > 0)
    assert np.mean(found) <= 0.02


@pytest.mark.slow
def test_noisy_polygon_masks_keep_their_corners():
    """Polygon masks, seeds 0-299, without bites: four in five true vertices are found
    within 1 px (measured 0.85; the rest are mostly reflex corners the silhouette's
    closing fills, and the octagon's 45 degree turns)."""
    hits = []
    for seed in range(300):
        mask = noisy_mask(seed, defects=False)
        if mask.truth.name in POLYGONS:
            boundary = find_silhouettes(mask.image)[0].boundary
            xy, corners = corner_samples(boundary, CORNER_ANGLE)
            for v in mask.truth.outline:
                hits.append(len(corners) > 0 and np.linalg.norm(xy[corners] - v, axis=1).min() < 1)
    assert np.mean(hits) >= 0.8
