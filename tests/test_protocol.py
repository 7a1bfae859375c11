"""symgrasp.planner.protocol: observations, planar grasps, the built-in planners behind the
protocol.

The image-level tests look straight down from 0.3 m at a synthetic ellipse whose outline
lies 20 mm above the table (a flat-topped extrusion seen from above), with and without
a depth image: with depth the outline is placed at its height and the grasp has the
ellipse's width; without, it is back-projected onto the table and comes out scaled by
the perspective ratio 0.3 / 0.28, exactly as the module says.
"""

from __future__ import annotations

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera, look_at
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.protocol import (
    ContourPlanner,
    Observation,
    PlanarGrasp,
    Planner,
    contour_height,
    grasp_on_contour,
    largest_visible,
    observation_contour,
)
from symgrasp.sim import synthetic as syn
from symgrasp.tasks.planners import PLANNERS, protocol_planner

GRIPPER = ParallelJawGripper(jaw_thickness=0.015, jaw_depth=0.025, max_opening=0.1, clearance=0.01)
TABLE = 0.0
TOP = 0.02  # the ellipse outline's height above the table [m]
CAMERA_Z = 0.3
CENTRE, AXES, ANGLE = np.array([0.012, -0.006]), (0.03, 0.018), 0.4
CAMERA = PinholeCamera.from_fovy(
    640, 480, 60.0, look_at((*CENTRE, CAMERA_Z), (*CENTRE, TABLE), up=(0.0, 1.0, 0.0))
)


def _ellipse_contour(a=AXES[0], b=AXES[1]) -> Contour:
    return Contour.fit(syn.ellipse_outline((0.0, 0.0), (a, b), 0.0, n=2000))


def _scene(depth: bool, centre=CENTRE) -> Observation:
    """The ellipse seen from above: RGB image, and its depth (downward camera: 0.3 - z)."""
    outline = syn.ellipse_outline(centre, AXES, ANGLE, n=3000)
    world = np.column_stack([outline, np.full(len(outline), TOP)])
    pixels = CAMERA.project(world)
    image = syn.render([pixels], [(210, 190, 40)], syn.SceneStyle(noise_sigma=2))
    depth_map = None
    if depth:
        inside = syn.coverage(pixels, CAMERA.width, CAMERA.height) > 0.5
        depth_map = np.where(inside, CAMERA_Z - TOP, CAMERA_Z - TABLE).astype(np.float32)
    return Observation(image, CAMERA, GRIPPER, TABLE, mu=0.8, depth=depth_map)


def _minor_axis_yaw() -> float:
    return ANGLE + np.pi / 2


def _same_line(yaw: float, expected: float) -> float:
    """Angle between two undirected lines [rad]."""
    return abs((yaw - expected + np.pi / 2) % np.pi - np.pi / 2)


# ---------------------------------------------------------------------- values


def test_a_planar_grasp_from_its_pose_and_back():
    g = PlanarGrasp.from_pose(0.5, -0.1, 3.5, 0.04, score=2.0, kind="mine")
    np.testing.assert_allclose(g.p1_world, [0.5 - 0.02 * np.cos(3.5), -0.1 - 0.02 * np.sin(3.5)])
    np.testing.assert_allclose(g.p2_world - g.p1_world, 0.04 * np.array([np.cos(3.5), np.sin(3.5)]))
    np.testing.assert_allclose(g.centre, [0.5, -0.1])
    np.testing.assert_allclose(g.pose, [0.5, -0.1, 3.5 - 2 * np.pi, 0.04])  # yaw in [-pi, pi)
    again = PlanarGrasp.from_pose(*g.pose)
    np.testing.assert_allclose([again.p1_world, again.p2_world], [g.p1_world, g.p2_world])
    assert (g.score, g.kind) == (2.0, "mine")
    assert not g.p1_world.flags.writeable


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        (dict(p1_world=[0.0, 0.0, 0.0]), "p1_world must be a finite"),
        (dict(p2_world=[np.nan, 0.0]), "p2_world must be a finite"),
        (dict(width=-0.01), "width must be a length"),
        (dict(closing_angle=np.inf), "closing angle must be finite"),
        (dict(score=np.nan), "score must be a number"),
    ],
)
def test_a_bad_planar_grasp_is_a_clear_error(fields, message):
    good = dict(p1_world=[0.0, 0.0], p2_world=[0.04, 0.0], width=0.04, closing_angle=0.0)
    with pytest.raises(PlannerError, match=message):
        PlanarGrasp(**{**good, **fields})


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (dict(image=np.zeros((240, 320, 3), np.uint8)), "must be a 640x480 RGB uint8"),
        (dict(image=np.zeros((480, 640, 3), np.float32)), "must be a 640x480 RGB uint8"),
        (dict(depth=np.ones((480, 641))), "depth must have shape"),
        (dict(mu=0.0), "mu must be a positive number or None"),
        (dict(table_height=np.nan), "table height must be a number"),
    ],
)
def test_a_bad_observation_is_a_clear_error(change, message):
    good = dict(image=np.zeros((480, 640, 3), np.uint8), camera=CAMERA, gripper=GRIPPER)
    with pytest.raises(PlannerError, match=message):
        Observation(**{"table_height": 0.0, **good, **change})


# ---------------------------------------------------------------------- grasp_on_contour


def test_a_grasp_across_the_minor_axis_needs_no_friction():
    b = AXES[1]
    g = grasp_on_contour(
        PlanarGrasp([0.0, -b], [0.0, b], 2 * b, np.pi / 2), _ellipse_contour(), GRIPPER
    )
    assert g.compressive and g.mu_required == pytest.approx(0.0, abs=2e-3)
    assert g.accessible and g.reason == "" and g.s1 < g.s2
    # the contour runs counter-clockwise from (a, 0): (0, b) comes first and becomes p1,
    # and the closing direction turns with the swap, still from p1 towards p2
    np.testing.assert_allclose([g.p1, g.p2], [[0.0, b], [0.0, -b]])
    assert g.angle == pytest.approx(-np.pi / 2)
    assert (g.width, g.kind, g.stability) == (2 * b, "planar", None)


def test_contacts_off_the_contour_are_judged_where_the_jaws_meet_it():
    # planned on an outline 2 mm larger: the jaws still close across the minor axis
    b = AXES[1]
    off = PlanarGrasp([0.0, -b - 0.002], [0.0, b + 0.002], 2 * b + 0.004, np.pi / 2)
    g = grasp_on_contour(off, _ellipse_contour(), GRIPPER)
    assert g.accessible and g.compressive and g.mu_required == pytest.approx(0.0, abs=2e-3)
    np.testing.assert_allclose(sorted([g.p1[1], g.p2[1]]), [-b - 0.002, b + 0.002])  # kept
    assert g.width == 2 * b + 0.004
    # a line that misses the contour: judged at the nearest points, never an error
    beside = PlanarGrasp.from_pose(0.1, 0.0, np.pi / 2, 0.02)
    assert grasp_on_contour(beside, _ellipse_contour(), GRIPPER).kind == "planar"


@pytest.mark.parametrize("tilt", [0.1, 0.3, 0.6])
def test_mu_required_is_the_tangent_of_the_closing_lines_tilt(tilt):
    # the inward normals at (0, -b) and (0, b) are +y and -y: closing at pi/2 + tilt
    # meets each at the angle tilt
    b = AXES[1]
    g = grasp_on_contour(
        PlanarGrasp([0.0, -b], [0.0, b], 2 * b, np.pi / 2 + tilt), _ellipse_contour()
    )
    assert g.compressive and g.mu_required == pytest.approx(np.tan(tilt), rel=0.02)


def test_jaws_closing_the_wrong_way_would_pull():
    b = AXES[1]
    g = grasp_on_contour(
        PlanarGrasp([0.0, -b], [0.0, b], 2 * b, -np.pi / 2), _ellipse_contour(), GRIPPER
    )
    assert not g.compressive and g.mu_required == np.inf
    assert not g.accessible and g.reason.startswith("expansive")


def test_contacts_given_in_reverse_order_are_swapped_with_the_closing_direction():
    b = AXES[1]
    contour = _ellipse_contour()
    forward = grasp_on_contour(PlanarGrasp([0.0, -b], [0.0, b], 2 * b, np.pi / 2), contour)
    reverse = grasp_on_contour(PlanarGrasp([0.0, b], [0.0, -b], 2 * b, -np.pi / 2), contour)
    assert reverse.s1 < reverse.s2
    np.testing.assert_allclose([reverse.p1, reverse.p2], [forward.p1, forward.p2])
    assert reverse.angle == pytest.approx(forward.angle)
    assert reverse.mu_required == pytest.approx(forward.mu_required, abs=1e-12)


def test_a_grasp_wider_than_the_jaws_is_inaccessible():
    a = 0.06  # across the major axis of a 120 mm ellipse: 140 mm opening > 100 mm
    g = grasp_on_contour(
        PlanarGrasp([-a, 0.0], [a, 0.0], 2 * a, 0.0), _ellipse_contour(a=a), GRIPPER
    )
    assert g.compressive and not g.accessible and g.reason.startswith("too wide")


# ---------------------------------------------------------------------- image level


def test_the_outline_height_comes_from_the_depth_image():
    with_depth, without = _scene(depth=True), _scene(depth=False)
    assert contour_height(with_depth, largest_visible(with_depth)) == pytest.approx(TOP, abs=1e-4)
    assert contour_height(without, largest_visible(without)) == TABLE


@pytest.mark.parametrize("depth", [True, False])
def test_the_symmetry_planner_grasps_the_ellipse_across_its_minor_axis(depth):
    observation = _scene(depth)
    planner = protocol_planner("symmetry")
    assert isinstance(planner, Planner)
    grasps = planner.plan(observation)
    assert grasps and all(isinstance(g, PlanarGrasp) for g in grasps)
    best = grasps[0]
    assert best.kind == "1" and [g.score for g in grasps] == [-k for k in range(len(grasps))]
    assert _same_line(best.closing_angle, _minor_axis_yaw()) < 0.01
    scale = 1.0 if depth else CAMERA_Z / (CAMERA_Z - TOP)  # perspective onto the table
    assert best.width == pytest.approx(2 * AXES[1] * scale, abs=3e-4)
    np.testing.assert_allclose(best.centre, CENTRE, atol=3e-4)


@pytest.mark.parametrize("name", PLANNERS)
def test_every_built_in_planner_speaks_the_protocol(name):
    observation = _scene(depth=True)
    grasps = protocol_planner(name, seed=3).plan(observation)
    assert grasps, name
    contour = observation_contour(observation)
    for g in grasps:
        on = grasp_on_contour(g, contour, GRIPPER)
        assert on.compressive and on.mu_required < 0.8  # force closure at the observation's mu
    if name in ("symmetry", "paper", "brute", "pca"):  # the ellipse's minor axis
        assert _same_line(grasps[0].closing_angle, _minor_axis_yaw()) < 0.02


def test_random_planner_without_mu_assumes_one():
    observation = Observation(_scene(False).image, CAMERA, GRIPPER, TABLE, mu=None)
    grasps = protocol_planner("random", seed=0).plan(observation)
    assert len(grasps) == 1


def test_a_contour_planner_passes_the_observation_on():
    seen = []

    def ranking(contour, gripper, mu):
        seen.append((contour, gripper, mu))
        return []

    assert ContourPlanner(ranking).plan(_scene(depth=True)) == []
    ((contour, gripper, mu),) = seen
    assert gripper is GRIPPER and mu == 0.8
    _, points = contour.sample(400)
    np.testing.assert_allclose(points.mean(axis=0), CENTRE, atol=3e-4)


def test_an_object_cut_by_the_image_border_is_not_planned_on():
    corner = CAMERA.intersect_plane(np.array([[5.0, 5.0]]), TOP)[0, :2]
    observation = _scene(depth=False, centre=corner)
    with pytest.raises(PlannerError, match="touches the image border"):
        protocol_planner("symmetry").plan(observation)
