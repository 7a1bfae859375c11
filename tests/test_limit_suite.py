"""The limit suite's draw, its plan, and the paired differences of planners."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from symgrasp.reporting.paired import episode_key, paired_differences
from symgrasp.reporting.statistics import bootstrap_interval
from symgrasp.running.limit_draw import GRIP_RANGE, MU_RANGE, G, limit_conditions
from symgrasp.running.plan import EvaluationPlan
from symgrasp.tasks.grip_probe import TURN_EVENT, _rotation_vector, classify_event, pad_normal


def test_limit_draw_is_near_the_limit_and_seeded():
    draws = [limit_conditions(seed, name) for seed in range(200) for name in ("box", "novel3d:1")]
    for c in draws:
        assert 1.3 <= c.ratio <= 2.0 + 1e-3
        assert c.ratio == pytest.approx(2 * c.mu * c.grip_force / (c.mass * G))
        assert MU_RANGE[0] <= c.mu <= MU_RANGE[1] and GRIP_RANGE[0] <= c.grip_force <= GRIP_RANGE[1]
    assert limit_conditions(3, "box") == limit_conditions(3, "box")
    assert limit_conditions(3, "box") != limit_conditions(3, "egg")


def test_limit_plan_gives_every_planner_the_same_draw():
    plan = EvaluationPlan(
        objects=("box", "egg"), concave=(False, False), trials=2, mus=(),
        planners=("symmetry", "pca", "random"), limit_ratio=(1.3, 2.0),
    )  # fmt: skip
    specs = plan.episodes()
    assert len(specs) == 2 * 2 * 3
    by_trial = {}
    for s in specs:
        by_trial.setdefault((s.object, s.trial), set()).add((s.mu, s.mass, s.grip_force))
    assert all(len(v) == 1 for v in by_trial.values())
    assert len({next(iter(v)) for v in by_trial.values()}) == 4


def test_bootstrap_interval_of_a_known_mean():
    assert bootstrap_interval([1, 1, 1]) == (1.0, 1.0)
    x = np.r_[np.ones(60), np.zeros(40)]
    low, high = bootstrap_interval(x, seed=1)
    se = np.sqrt(0.6 * 0.4 / 100)  # the normal approximation's standard error
    assert low == pytest.approx(0.6 - 1.96 * se, abs=0.02)
    assert high == pytest.approx(0.6 + 1.96 * se, abs=0.02)


def _record(index, obj, trial, planner, success):
    key = f"{index}|{obj}|{trial}|{trial}|0.3|{planner}|0.4|10.0"
    return {"planner": planner, "success": success, "spec_key": key, "object": obj}


def test_paired_differences_pair_the_same_episodes():
    records = []
    outcomes = {"symmetry": [1, 1, 1, 0], "pca": [1, 0, 0, 0]}
    for trial in range(4):
        for k, planner in enumerate(outcomes):
            records.append(
                _record(2 * trial + k, "box", trial, planner, bool(outcomes[planner][trial]))
            )
    records.append(_record(99, "egg", 0, "pca", True))  # no partner: not paired
    assert episode_key(records[0]) == episode_key(records[1])
    (d,) = paired_differences(records)
    assert (d.other, d.n, d.wins, d.losses) == ("pca", 4, 2, 0)
    assert d.difference == pytest.approx(0.5)
    assert d.low <= 0.5 <= d.high


@pytest.mark.parametrize(
    ("lost", "turn", "tip", "dz", "slip", "kind"),
    [
        (False, 0.0, 0.0, 0.0, 0.001, "held"),
        (True, TURN_EVENT, 0.0, 0.0, 0.01, "turned"),
        (True, 0.0, TURN_EVENT, -0.01, 0.01, "tipped"),
        (True, 0.0, 0.0, -0.004, 0.004, "slid down"),
        (True, 0.0, 0.0, 0.004, 0.004, "squeezed up"),
        (True, 0.0, 0.0, 0.0, 0.001, "squeezed out"),
        (False, 0.0, 0.0, -0.001, 0.006, "slid down"),
    ],
)
def test_grip_events_are_classified_by_the_relative_motion(lost, turn, tip, dz, slip, kind):
    assert classify_event(lost, turn, tip, dz, slip) == kind


def test_pad_normal_tilt_and_elevation_of_a_known_normal():
    e = np.deg2rad(20.0)
    p = pad_normal(
        np.array([np.cos(e), 0.0, np.sin(e)]) * 3.0, np.array([1.0, 0.0, 0.0]), 0.51, 9.0
    )
    assert p.tilt == pytest.approx(e) and p.elevation == pytest.approx(e)
    assert np.linalg.norm(p.normal) == pytest.approx(1.0)


@pytest.mark.parametrize("angle", [1e-3, 0.5, 2.0, np.pi - 1e-7])
def test_rotation_vector_matches_scipy(angle):
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    R = Rotation.from_rotvec(angle * axis).as_matrix()
    v = _rotation_vector(R)
    assert np.linalg.norm(v) == pytest.approx(angle, abs=1e-6)
    assert abs(v @ axis) == pytest.approx(angle, abs=1e-5)


def _gripped(arm, dz, lateral=0.0, success=False):
    """A record of a grasp 50 mm wide along x at 0.4 kg, 10 N, mu 0.3 (ratio 1.53)."""
    return {
        "success": success, "mu": 0.3, "mass": 0.4, "grip_force": 10.0,
        "grasp": {"closing_yaw": 0.0, "width": 0.05, "mu_required": 0.0},
        "measured_contacts": {
            "left_point": [0.0, 0.0, 0.51],
            "right_point": [0.05, lateral, 0.51 + dz],
        },
        "grip": {"arm_true": arm, "pads": [{}, {}]},
    }  # fmt: skip


def test_failure_causes_from_the_measured_grasp():
    from symgrasp.reporting.grip_report import CAUSES, failure_cause

    # at ratio 1.53 an arm up to 1.16 torsion lengths (5.8 mm) holds, tan b up to about 0.1
    assert failure_cause(_gripped(0.0, 0.0, success=True)) is None
    assert failure_cause(_gripped(0.003, 0.001)) == CAUSES[4]
    assert failure_cause(_gripped(0.010, 0.0)) == CAUSES[1]
    assert failure_cause(_gripped(0.0, 0.008)) == CAUSES[2]
    assert failure_cause(_gripped(0.005, 0.004)) == CAUSES[3]
    assert failure_cause({"success": False, "mu": 0.3}) == CAUSES[0]
