"""Grasp quality under the weight: each term against an independent statics check."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from symgrasp.planner import shapes
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.quality import (
    MU_UNKNOWN,
    WIDTH_PREFERENCE,
    centre_of_mass,
    contour_size,
    grasp_quality,
    instability_factor,
    rank_by_weight,
)

A_T = 0.005  # torsion length [m]


def _least_grip(d: float, tan_a: float, mu: float, weight: float = 1.0) -> float:
    """Smallest pad force N for which each pad's load lies in the elliptic soft-finger cone:
    in-plane squeeze friction N tan a and half the weight (vertical) as sliding load, half
    the weight's moment about the grasp axis as torsion; found by bisection on the cone
    inequality itself, not by its closed form."""

    def margin(n: float) -> float:
        sliding = np.hypot(n * tan_a, weight / 2)
        torsion = weight * d / 2
        return n**2 - (sliding / mu) ** 2 - (torsion / (mu * A_T)) ** 2

    return brentq(margin, 1e-9, 1e6)


@pytest.mark.parametrize("d", [0.0, 0.002, 0.005, 0.02])
def test_moment_term_is_the_weight_moment_about_the_grasp_axis(d):
    # axis along y through the origin; the centre of mass d to the side of it
    q = grasp_quality(
        np.array([0.0, -0.03]),
        np.array([0.0, 0.03]),
        0.0,
        (0.0, 0.0),
        np.array([d, 0.01]),
        A_T,
        0.4,
    )
    assert q.moment_arm == pytest.approx(d, abs=1e-15)
    assert q.moment == pytest.approx(np.sqrt(1 + (d / A_T) ** 2))
    assert q.friction == 1.0
    assert q.grip_per_weight == pytest.approx(_least_grip(d, 0.0, 0.4), rel=1e-9)


@pytest.mark.parametrize("mu_required", [0.0, 0.1, 0.25, 0.39])
def test_friction_term_is_the_friction_the_squeeze_already_uses(mu_required):
    q = grasp_quality(
        np.array([0.0, 0.0]), np.array([0.05, 0.0]), mu_required, (0.0, 0.0),
        np.array([0.02, 0.0]), A_T, 0.4,
    )  # fmt: skip
    assert q.moment == 1.0  # the centre of mass on the axis
    assert q.friction == pytest.approx(1 / np.sqrt(1 - (mu_required / 0.4) ** 2))
    assert q.grip_per_weight == pytest.approx(_least_grip(0.0, mu_required, 0.4), rel=1e-9)


def test_no_grip_holds_a_grasp_that_needs_more_friction_than_there_is():
    q = grasp_quality(
        np.array([0.0, 0.0]), np.array([0.05, 0.0]), 0.5, (0.0, 0.0), np.zeros(2), A_T, 0.4
    )
    assert q.friction == np.inf and q.robust_grip_per_weight == np.inf
    unknown = grasp_quality(
        np.array([0.0, 0.0]), np.array([0.05, 0.0]), 0.0, (0.0, 0.0), np.zeros(2), A_T
    )
    assert unknown.grip_per_weight == pytest.approx(1 / (2 * MU_UNKNOWN))


def test_pose_term_penalises_curved_contacts_and_the_axis_moving_off_the_centre():
    args = (np.array([0.0, -0.03]), np.array([0.0, 0.03]), 0.1)
    com = np.array([0.001, 0.0])
    flat = grasp_quality(*args, (0.0, 0.0), com, A_T, 0.4, pose_error=0.002)
    curved = grasp_quality(*args, (50.0, -20.0), com, A_T, 0.4, pose_error=0.002)
    # flat contacts: only the axis moves, by the pose error
    assert flat.robust_grip_per_weight == pytest.approx(_least_grip(0.003, 0.1, 0.4), rel=1e-9)
    # curved: the normal also turns by |kappa| e = 0.1 rad at the sharper contact
    tan_worst = np.tan(np.arctan(0.1) + 50.0 * 0.002)
    assert curved.robust_grip_per_weight == pytest.approx(
        _least_grip(0.003, tan_worst, 0.4), rel=1e-9
    )
    assert curved.grip_per_weight == flat.grip_per_weight


def test_centre_of_mass_of_a_contour_is_its_area_centroid():
    out = shapes.get_outline("egg", 400)
    shifted = out.points * 0.03 + np.array([0.4, -0.1])
    exact = shapes.polygon_centroid(shifted)
    assert np.linalg.norm(centre_of_mass(Contour.fit(shifted)) - exact) < 1e-5  # 0.03 m egg


def test_rank_by_weight_puts_the_least_grip_first_among_executable_grasps():
    points = shapes.get_outline("smile", 400).points
    contour = Contour.fit(0.07 / np.ptp(points, axis=0).max() * points)
    gripper = ParallelJawGripper(0.015, 0.025, 0.1, 0.01)
    ranked = rank_by_weight(contour, find_grasps(contour, gripper, 0.3), gripper, 0.3)
    assert ranked and all(g.quality is not None for g in ranked)
    executable = [g for g in ranked if g.executable]
    size = contour_size(contour)
    keys = [
        instability_factor(g) * (1 + WIDTH_PREFERENCE * g.width / size)
        * g.quality.robust_grip_per_weight
        for g in executable
    ]  # fmt: skip
    assert len(executable) >= 2 and keys == sorted(keys)
    assert ranked[: len(executable)] == executable  # the blocked ones last
    stable = [g for g in executable if instability_factor(g) == 1.0]
    # the smile at 70 mm: its accessible 2a grasps lie 4 to 18 mm off the centre of mass and
    # use 0.22 of mu 0.3 in the squeeze; the axis grasp bridging the concavity passes through
    # the centre of mass and needs about half their grip
    assert ranked[0].kind == "1" and ranked[0].bridging
    assert ranked[0].quality.moment_arm < 1e-3
    best_2a = min(g.quality.grip_per_weight for g in stable if g.kind == "2a")
    assert ranked[0].quality.grip_per_weight < 0.6 * best_2a


def test_of_a_boxs_two_full_face_grasps_the_narrower_ranks_first_whatever_the_noise():
    """A 60 x 35 mm box: both full-face grasps pass through the centre of mass on flat
    sides and need the same grip; with noise on the outline either could come out ahead by
    a hair, so the width preference decides: the 35 mm grasp, on every noisy outline."""
    rng = np.random.default_rng(4)
    gripper = ParallelJawGripper(0.015, 0.025, 0.1, 0.01)
    t = np.linspace(0, 1, 60, endpoint=False)[:, None]
    corners = np.array([[-0.03, -0.0175], [0.03, -0.0175], [0.03, 0.0175], [-0.03, 0.0175]])
    box = np.concatenate(
        [a + t * (b - a) for a, b in zip(corners, np.roll(corners, -1, 0), strict=True)]
    )
    for _ in range(5):
        contour = Contour.fit(box + rng.normal(0, 5e-5, box.shape), smoothing=1e-2)
        ranked = rank_by_weight(contour, find_grasps(contour, gripper, 1.0), gripper, 1.0)
        full = [g for g in ranked if g.executable and g.quality.moment_arm < 1e-3]
        widths = sorted(round(g.width * 1e3) for g in full)
        assert 35 in widths and 60 in widths  # both are there, through the centre
        assert ranked[0].width == pytest.approx(0.035, abs=1e-3)


def test_instability_factor_is_one_minus_the_stability_of_unstable_type_1_grasps():
    from types import SimpleNamespace

    def grasp(kind, stability, bridging=False):
        return SimpleNamespace(kind=kind, stability=stability, bridging=bridging)

    assert instability_factor(grasp("1", -0.4)) == pytest.approx(1.4)
    assert instability_factor(grasp("1", 0.7)) == 1.0
    assert instability_factor(grasp("1", -0.4, bridging=True)) == 1.0
    assert instability_factor(grasp("2a", None)) == 1.0
