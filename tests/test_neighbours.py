"""Grasps among neighbours (symgrasp.planner.neighbours): the jaws' sweeps, polygon distances
against
a brute-force reference, and a grasp blocked by a neighbour."""

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.neighbours import (
    Neighbour,
    among_neighbours,
    jaw_sweeps,
    neighbour_distances,
    polygon_distance,
)
from symgrasp.planner.shapes import point_in_polygon

# the simulated jaws [m] (symgrasp.sim.robot.gripper_from_model)
JAWS = ParallelJawGripper(jaw_thickness=0.015, jaw_depth=0.025, max_opening=0.1, clearance=0.01)


def rectangle(cx, cy, hx, hy, n_side=40):
    """A rectangle's outline, counter-clockwise, densely sampled [m], shape (4 n_side, 2)."""
    t = np.linspace(0.0, 1.0, n_side, endpoint=False)[:, None]
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]) + np.array([cx, cy])
    pairs = zip(corners, np.roll(corners, -1, 0), strict=True)
    return np.concatenate([a + t * (b - a) for a, b in pairs])


def disc(cx, cy, r, n=64):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def brute_distance(a, b, n=1500):
    """Distance between two polygons' regions from dense samples of both boundaries and
    the even-odd test (0 when they overlap)."""

    def dense(p):
        q = np.roll(p, -1, axis=0)
        t = np.linspace(0, 1, n // len(p) + 2)[:, None, None]
        return (p[None] + t * (q - p)[None]).reshape(-1, 2)

    da, db = dense(a), dense(b)
    if point_in_polygon(b, da).any() or point_in_polygon(a, db).any():
        return 0.0
    d = np.linalg.norm(da[:, None] - db[None], axis=2)
    return float(d.min())


def test_polygon_distance_matches_brute_force_on_random_polygons():
    rng = np.random.default_rng(3)
    for _ in range(30):
        a = disc(0, 0, 1, 7) * rng.uniform(0.5, 1.5, (7, 1))
        b = disc(*rng.uniform(-3, 3, 2), 1, 5) * rng.uniform(0.5, 1.2, (5, 1))
        exact = polygon_distance(a, b)
        assert exact == pytest.approx(brute_distance(a, b), abs=2e-3)
        assert polygon_distance(b, a) == pytest.approx(exact, abs=1e-12)


def test_polygon_distance_of_crossing_and_nested_polygons_is_zero():
    square = rectangle(0, 0, 1, 1, 1)
    assert polygon_distance(square, rectangle(0, 0, 0.2, 0.2, 1)) == 0.0  # nested
    cross = rectangle(0, 0, 2, 0.1, 1)  # crosses it, no vertex inside the other
    assert polygon_distance(rectangle(0, 0, 0.1, 2, 1), cross) == 0.0
    assert polygon_distance(square, rectangle(3.5, 0, 1, 1, 1)) == pytest.approx(1.5)


def box_grasps():
    """A 60 x 30 mm box's grasps: one across its width (closing along y), one along."""
    contour = Contour.fit(rectangle(0.0, 0.0, 0.03, 0.015))
    grasps = [g for g in find_grasps(contour, JAWS, 1.0) if g.executable]
    across = next(g for g in grasps if abs(np.sin(g.angle)) > 0.99)
    along = next(g for g in grasps if abs(np.cos(g.angle)) > 0.99)
    return grasps, across, along


def test_jaw_sweeps_span_from_the_contacts_to_the_open_pads_backs():
    _, across, _ = box_grasps()
    sweeps = jaw_sweeps(across, JAWS)
    half_open = 0.5 * JAWS.opening(across.width)  # 25 mm for the 30 mm width
    for sweep in sweeps:
        y = np.sort(np.abs(sweep[:, 1]))
        assert y[0] == pytest.approx(0.015, abs=2e-4)  # the contact, on the side y = +-15 mm
        assert y[-1] == pytest.approx(half_open + JAWS.jaw_thickness, abs=2e-4)
        assert np.ptp(sweep[:, 0]) == pytest.approx(JAWS.jaw_depth, abs=1e-9)
    assert {np.sign(s[:, 1].mean()) for s in sweeps} == {-1.0, 1.0}


def test_a_neighbour_beside_the_box_blocks_the_grasp_across_it_and_is_named():
    grasps, across, along = box_grasps()
    # a 12 mm disc 50 mm off the box's long side: inside the y-closing jaw's sweep
    # (it reaches y = 40 mm), 36 mm from the x-closing jaws' (their sweep starts at x = 30 mm)
    neighbour = Neighbour("coin", disc(0.0, 0.05, 0.012))
    d_across, d_along = (neighbour_distances(g, JAWS, [neighbour])[0] for g in (across, along))
    assert d_across == 0.0
    assert d_along == pytest.approx(np.hypot(0.03, 0.0375) - 0.012, abs=1e-3)
    judged = among_neighbours(grasps, JAWS, [neighbour])
    best = next(g for g in judged if g.executable)
    assert abs(np.cos(best.angle)) > 0.99  # the only grasp that fits: along the box
    blocked = [g for g in judged if abs(np.sin(g.angle)) > 0.99]
    assert blocked and not any(g.executable for g in blocked)
    assert all(g.reason.startswith("blocked by neighbour coin") for g in blocked)


def test_grasps_passing_close_rank_after_those_passing_wide():
    _, across, along = box_grasps()
    # 4 mm beyond the x-closing jaws' backs (past clearance 3 mm, within preferred 6.25 mm)
    back = 0.5 * JAWS.opening(along.width) + JAWS.jaw_thickness
    near = Neighbour("near", rectangle(back + 0.004 + 0.005, 0.0, 0.005, 0.005))
    judged = among_neighbours([along, across], JAWS, [near])
    assert [abs(np.sin(g.angle)) > 0.99 for g in judged] == [True, False]
    assert all(g.executable for g in judged)
    assert among_neighbours([along, across], JAWS, []) == [along, across]


def test_a_bad_outline_is_a_one_line_error():
    with pytest.raises(PlannerError, match="outline is an"):
        Neighbour("x", np.zeros((2, 2)))
    with pytest.raises(PlannerError, match="non-finite"):
        Neighbour("x", np.array([[0, 0], [1, 0], [np.nan, 1]]))
