"""Grasps sampled along A: the fallback when every optimal grasp is blocked."""

from __future__ import annotations

import numpy as np

from symgrasp.planner.a_samples import sampled_a_grasps
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasp_map import frame_pair
from symgrasp.planner.grasps import default_antisymmetry, find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.spline_fit import SMOOTHING_WORLD
from symgrasp.sim.novel import novel_outline, novel_spec

MU = 0.36


def _union_30() -> Contour:
    # novel tuning object 30 (a union of discs and bars) at its size [m]; seen by the robot
    # its every optimal grasp had a jaw meeting another lobe before its contact
    spec = novel_spec(30)
    points = novel_outline(spec).points
    points = points * spec["size"] / np.ptp(points, axis=0).max()
    return Contour.fit(points, smoothing=SMOOTHING_WORLD)


def test_sampled_grasps_are_on_a_in_force_closure_and_executable():
    contour = _union_30()
    gripper = ParallelJawGripper(0.015, 0.025, 0.1, 0.01)
    sampled = sampled_a_grasps(contour, default_antisymmetry(contour), gripper, MU)
    assert sampled and all(g.executable and g.kind == "A" for g in sampled)
    u = np.array([[g.u1, g.u2] for g in sampled])
    f1, f2 = frame_pair(contour, u)
    # on A: the tangents are parallel (n1 . t2 = 0), the normals opposed (compressive)
    assert np.max(np.abs(np.sum(f1.normal * f2.tangent, axis=1))) < 1e-6
    assert np.all(np.sum(f1.normal * f2.normal, axis=1) < 0)
    assert all(g.mu_required < MU for g in sampled)
    np.testing.assert_allclose([g.p1 for g in sampled], contour.position(u[:, 0]), atol=1e-12)


def test_no_sample_passes_without_friction_to_spare():
    contour = _union_30()
    gripper = ParallelJawGripper(0.015, 0.025, 0.1, 0.01)
    anti = default_antisymmetry(contour)
    many = sampled_a_grasps(contour, anti, gripper, MU)
    few = sampled_a_grasps(contour, anti, gripper, 0.05)
    assert len(few) < len(many) and all(g.mu_required < 0.05 for g in few)


def test_the_symmetry_planner_falls_back_to_samples_only_when_no_optimal_grasp_is_executable():
    from dataclasses import replace

    from symgrasp.tasks.planners import for_lifting

    contour = _union_30()
    gripper = ParallelJawGripper(0.015, 0.025, 0.1, 0.01)
    optimal = find_grasps(contour, gripper, MU)
    assert any(g.executable for g in optimal)
    assert all(g.kind != "A" for g in for_lifting(contour, optimal, gripper, MU))
    blocked = [replace(g, accessible=False, pad_contacts=None) for g in optimal]
    ranked = for_lifting(contour, blocked, gripper, MU)
    assert ranked[0].kind == "A" and ranked[0].executable
    assert ranked[-len(blocked) :] == sorted(ranked[-len(blocked) :], key=lambda g: g.executable)
    assert sum(g.kind != "A" for g in ranked) == len(blocked)
