"""The plan of an evaluation (`symgrasp.running.plan.EvaluationPlan`): the episodes' order,
paired seeds, bad settings refused, and a mu range drawn once per object and trial."""

from __future__ import annotations

import pytest

from symgrasp.running.plan import EvaluationPlan
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.spec import trial_seed


def test_trial_seed_is_deterministic_and_distinct():
    seeds = [trial_seed(7, t) for t in range(50)]
    assert seeds == [trial_seed(7, t) for t in range(50)]
    assert len(set(seeds)) == 50
    assert trial_seed(8, 0) != trial_seed(7, 0)


def test_plan_order_and_paired_seeds():
    plan = EvaluationPlan(
        objects=("egg", "smile"),
        concave=(False, True),
        trials=3,
        mus=(0.5, 1.0),
        planners=("symmetry", "pca"),
        seed=4,
    )
    specs = plan.episodes()
    assert len(specs) == 2 * 3 * 2 * 2
    assert [s.index for s in specs] == list(range(len(specs)))
    # Every planner and mu of one (object, trial) shares the pose seed; trials differ.
    for s in specs:
        assert s.seed == trial_seed(4, s.trial)
    assert specs[0].object == "egg" and specs[-1].object == "smile"
    assert specs[-1].concave and not specs[0].concave


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"trials": 0}, "trials"),
        ({"mus": (1.0, -0.1)}, "mu"),
        ({"mus": (float("nan"),)}, "mu"),
        ({"planners": ("symmetry", "magic")}, "magic"),
        ({"objects": (), "concave": ()}, "no objects"),
    ],
)
def test_plan_rejects_bad_settings(kwargs, message):
    settings = {
        "objects": ("egg",),
        "concave": (False,),
        "trials": 1,
        "mus": (1.0,),
        "planners": ("symmetry",),
    }
    settings.update(kwargs)
    with pytest.raises(EvaluationError, match=message):
        EvaluationPlan(**settings)


def test_mu_range_draws_one_mu_per_object_and_trial_shared_by_its_planners_and_masses():
    plan = EvaluationPlan(
        ("egg", "box"),
        (False, False),
        4,
        (),
        ("symmetry", "pca"),
        seed=5,
        masses=(0.1, 0.4),
        grip_forces=(10.0,),
        mu_range=(0.3, 0.8),
    )
    specs = plan.episodes()
    assert len(specs) == 2 * 4 * 2 * 1 * 2
    by_trial = {}
    for s in specs:
        by_trial.setdefault((s.object, s.trial), set()).add(s.mu)
        assert s.grip_force == 10.0 and s.mass in (0.1, 0.4)
    # one mu per object and trial (shared by its planners and masses), its own per object
    assert all(len(mus) == 1 for mus in by_trial.values())
    mus = [by_trial[("egg", t)].pop() for t in range(4)]
    assert all(m != by_trial[("box", t)].pop() for t, m in enumerate(mus))
    assert all(0.3 <= mu <= 0.8 for mu in mus) and len(set(mus)) == 4
    assert [s.mu for s in plan.episodes()] == [s.mu for s in specs]  # deterministic
    with pytest.raises(EvaluationError, match="mu range"):
        EvaluationPlan(("egg",), (False,), 1, (), ("symmetry",), mu_range=(0.8, 0.3))
    with pytest.raises(EvaluationError, match="mass"):
        EvaluationPlan(("egg",), (False,), 1, (1.0,), ("symmetry",), masses=(0.0,))
