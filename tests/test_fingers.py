"""Thin fingers (symgrasp.planner.fingers): the disc geometry against brute force, the closing line
of a symmetric grasp against its closed form, and a type 2s grasp of the Gaussian bell
that the fingers take and flat pads cannot."""

import itertools

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.fingers import ThinFingerGripper, find_finger_grasps
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.shapes import gaussian_bell

SIZE = 0.035  # half-extent of the test outlines [m]
FINGERS = ThinFingerGripper(finger_radius=0.003, max_opening=0.1, clearance=0.01)
JAWS = ParallelJawGripper(jaw_thickness=0.015, jaw_depth=0.025, max_opening=0.1, clearance=0.01)


@pytest.fixture(scope="module")
def bell():
    return Contour.fit(gaussian_bell(1000) * SIZE)


def test_finger_centres_lie_one_radius_from_the_contour_brute_force(bell):
    grasps = [g for g in find_finger_grasps(bell, FINGERS) if g.accessible]
    assert grasps
    _, dense = bell.sample(20000)
    for g in grasps:
        n = bell.normal(np.array([g.u1, g.u2]))
        for c in FINGERS.centres(np.array([g.p1, g.p2]), 0, n, 0)[0]:
            # the accessible finger touches the contour and does not cut into it
            assert np.min(np.linalg.norm(dense - c, axis=1)) == pytest.approx(
                FINGERS.finger_radius, abs=FINGERS.contact_tolerance
            )


def test_a_symmetric_grasp_closes_along_the_chord_with_the_closed_form_gap(bell):
    sym = [g for g in find_finger_grasps(bell, FINGERS) if g.kind == "2s" and g.accessible]
    assert sym
    r = FINGERS.finger_radius
    for g in sym:
        chord = g.p2 - g.p1
        angle = np.arctan2(chord[1], chord[0])
        assert np.cos(g.angle - angle) == pytest.approx(1.0, abs=1e-6)
        # |c2 - c1| = |p2 - p1| + 2 r cos a, so the gap is |p2 - p1| - 2 r (1 - cos a)
        cos_a = 1.0 / np.sqrt(1.0 + g.mu_required**2)
        assert g.width == pytest.approx(np.linalg.norm(chord) - 2 * r * (1 - cos_a), abs=1e-6)


def test_the_bell_flank_grasp_is_for_fingers_not_for_pads(bell):
    """The 2s grasp between the bell's flanks (mu = sigma e^(1/2), horizontal chord)."""
    mu_flanks = 0.35 * np.exp(0.5)

    def flanks(grasps):
        return [g for g in grasps if g.kind == "2s" and abs(g.mu_required - mu_flanks) < 0.01]

    fingers = flanks(find_finger_grasps(bell, FINGERS))
    jaws = flanks(find_grasps(bell, JAWS, include_symmetric=True))
    assert len(fingers) == 1 and fingers[0].accessible
    assert len(jaws) == 1 and not jaws[0].accessible
    assert all(
        not g.accessible for g in find_grasps(bell, JAWS, include_symmetric=True) if g.kind == "2s"
    )


def _dense(polygon, n=4000):
    """Points evenly spaced along a closed polygon, with their arc lengths."""
    closed = np.vstack([polygon, polygon[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    s = np.linspace(0, seg.sum(), n, endpoint=False)
    cum = np.r_[0, np.cumsum(seg)]
    k = np.searchsorted(cum, s, side="right") - 1
    t = (s - cum[k]) / seg[k]
    return closed[k] + t[:, None] * (closed[k + 1] - closed[k]), s


@pytest.mark.parametrize(("radius", "accessible"), [(0.02, True), (0.2, False)])
def test_a_finger_wider_than_its_gap_to_an_inner_corner_is_blocked(radius, accessible):
    """An L's inner corner at (1, 1): a contact 0.05 from it on the upper step. The disc
    centre stands r above the step, 0.05 from the L's other wall: a finger of r = 0.2
    cuts into that wall, one of 0.02 touches the step only."""
    L = np.array([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], dtype=float)
    outline, s = _dense(L)
    p1, p2 = np.array([[1.05, 1.0]]), np.array([[1.05, 0.0]])
    n1, n2 = np.array([[0.0, -1.0]]), np.array([[0.0, 1.0]])
    fingers = ThinFingerGripper(radius, max_opening=3.0, clearance=0.1)
    verdict = fingers.access(outline, s, p1, p2, n1, normals=(n1, n2))[0]
    assert verdict.accessible is accessible, verdict.reason
    if not accessible:
        assert verdict.reason.startswith("blocked: finger 1")


def test_scaled_fingers_scale_every_length():
    px = FINGERS.scaled(1000.0)
    assert px.finger_radius == pytest.approx(3.0) and px.torsion_length == pytest.approx(0.3)


@pytest.mark.slow
def test_thin_fingers_execute_a_type_2s_grasp_of_the_gaussian_bell():
    from symgrasp.planner.quality import rank_by_weight
    from symgrasp.tasks.episode import EpisodeConfig, run_episode

    planned = []

    def best_2s(contour, gripper, mu):
        assert isinstance(gripper, ThinFingerGripper)
        grasps = [g for g in find_finger_grasps(contour, gripper, mu) if g.kind == "2s"]
        grasps = rank_by_weight(contour, [g for g in grasps if g.accessible], gripper, mu)
        # the jaws cannot take any 2s grasp of the same contour
        assert not any(
            g.accessible
            for g in find_grasps(contour, JAWS, mu, include_symmetric=True)
            if g.kind == "2s"
        )
        planned.append(grasps[0])
        return grasps[0]

    config = EpisodeConfig(object="gaussian_bell", seed=0, mu=1.0, gripper="fingers")
    record = run_episode(config, planner=best_2s)
    assert planned and planned[0].kind == "2s"
    assert record.success, record.failure_reason
    assert record.grasp.kind == "2s"
    contacts = record.measured_contacts
    assert contacts["left_force"] > 5 and contacts["right_force"] > 5


def test_plan_command_plans_type_2s_grasps_for_fingers_only(tmp_path, capsys):
    import json

    import cv2

    from symgrasp.scripts.cli import main
    from symgrasp.sim import synthetic as syn

    outline = gaussian_bell(1000) * [100.0, -100.0] + [320.0, 240.0]  # y down in the image
    image = syn.render([outline[::-1]], [(30, 30, 200)])
    path = tmp_path / "bell.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    kinds = {}
    for gripper in ("jaws", "fingers"):
        assert main(["plan", str(path), "--json", "--gripper", gripper, "--mu", "1"]) == 0
        doc = json.loads(capsys.readouterr().out)
        (obj,) = doc["objects"]
        kinds[gripper] = {g["kind"] for g in obj["grasps"] if g["accessible"]}
        if gripper == "fingers":
            assert doc["gripper"] == {
                "type": "fingers",
                "finger_radius": 6.6,
                "max_opening": 640.0,
                "clearance": 3.0,
            }
            assert any(g["kind"] == "2s" for g in obj["grasps"] if g["accessible"])
    assert "2s" in kinds["fingers"] and "2s" not in kinds["jaws"]


def test_friction_reference_for_fingers_is_the_2s_grasp_nearest_the_centre_of_mass():
    from symgrasp.planner.quality import centre_of_mass
    from symgrasp.sim.objects import load_object
    from symgrasp.tasks.friction import best_type2

    contour = Contour.fit(load_object("gaussian_bell").outline)  # the simulated one, 256 points
    chosen = best_type2(contour, FINGERS)
    grasps = [g for g in find_finger_grasps(contour, FINGERS) if g.kind == "2s" and g.accessible]
    com = centre_of_mass(contour)
    chords, offsets = [g.p2 - g.p1 for g in grasps], [com - g.p1 for g in grasps]
    arms = [
        abs(c[0] * o[1] - c[1] * o[0]) / np.linalg.norm(c)
        for c, o in zip(chords, offsets, strict=True)
    ]
    assert chosen.kind == "2s" and chosen.s1 == grasps[int(np.argmin(arms))].s1
    # the bell's bump, squeezed across its mirror axis (mu_required 0.57), not the tail's 2s
    # grasp 1 mm from a corner and 34 mm from the centre of mass (0.09)
    np.testing.assert_allclose(chosen.p1 * [-1, 1], chosen.p2, atol=1e-4)
    assert chosen.mu_required == pytest.approx(0.57, abs=0.01)
    assert min(arms) < 0.015 < 0.03 < max(arms)  # measured 12.8 mm and 34.6 mm


def test_the_bells_exact_outline_registers_onto_its_seen_copy_within_0_1_mm():
    """The friction sweep's registration failed at 2.16 mm rms on the bell (over its 2 mm
    limit): the corner fit of the exact outline cut the bump's apex by 1.25 mm (24 spans);
    with the curved pieces at the smooth fit's span density (33 spans) it follows the
    outline within 0.07 mm and the seen contours register at 0.23 to 0.32 mm."""
    from symgrasp.planner.registration import register_outline
    from symgrasp.planner.spline_fit import SMOOTHING_WORLD
    from symgrasp.sim.objects import load_object

    outline = load_object("gaussian_bell").outline
    theta, t = 0.7, np.array([0.4, 0.2])
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    edges = np.vstack([outline, outline[:1]])
    dense = np.vstack(
        [
            a + np.linspace(0, 1, 20, endpoint=False)[:, None] * (b - a)
            for a, b in itertools.pairwise(edges)
        ]
    )
    seen = Contour.fit(dense @ R.T + t, smoothing=SMOOTHING_WORLD)
    R_found, t_found, rms = register_outline(outline, seen)
    assert rms < 1e-4
    np.testing.assert_allclose(R_found, R, atol=2e-3)
    np.testing.assert_allclose(t_found, t, atol=2e-4)
