"""The clear evaluation (symgrasp.running.clear_batch, evaluate --task clear)."""

import json

import pytest

from symgrasp.reporting.statistics import wilson_interval
from symgrasp.running.batch import EvaluationError, run_batch
from symgrasp.running.clear_batch import (
    ClearPlan,
    ClearSpec,
    clear_summary,
    load_clear_records,
    planner_rows,
)
from symgrasp.scripts.cli import main


def test_every_planner_clears_the_same_reproducible_tables():
    plan = ClearPlan(scenes=4, sizes=(5, 8), planners=("symmetry", "pca"), seed=3)
    specs = plan.specs()
    assert [s.index for s in specs] == list(range(8))
    for scene in range(4):
        pair = [s for s in specs if s.scene == scene]
        assert [s.planner for s in pair] == ["symmetry", "pca"]
        assert pair[0].objects == pair[1].objects and pair[0].seed == pair[1].seed
        assert 5 <= len(pair[0].objects) <= 8
    assert ClearPlan(scenes=4, sizes=(5, 8), planners=("symmetry", "pca"), seed=3).specs() == specs
    assert len({s.objects for s in specs}) > 1
    fixed = ClearPlan(scenes=2, objects=("egg", "box")).specs()
    assert all(s.objects == ("egg", "box") for s in fixed)


def test_bad_plans_are_one_line_errors():
    with pytest.raises(EvaluationError, match="at least 1"):
        ClearPlan(scenes=0)
    with pytest.raises(EvaluationError, match="LOW <= HIGH"):
        ClearPlan(scenes=1, sizes=(6, 3))


def fake_clear(spec: ClearSpec) -> dict:
    """A clear record without the simulator: scene k leaves its last object when k is odd;
    its first pick fails once on every table (a retried object)."""
    objects = list(spec.objects)
    left = objects[-1:] if spec.scene % 2 else []
    picks = [
        {
            "object": objects[0],
            "success": False,
            "failure": {"kind": "missed", "detail": "", "values": {}, "phase": "close"},
        }
    ]
    picks += [{"object": o, "success": True, "failure": None} for o in objects if o not in left]
    in_bin = [o for o in objects if o not in left]
    return {"config": {"objects": objects}, "success": not left, "failure": None,
            "picks": picks, "in_bin": in_bin, "left": left, "knocked_off": [],
            "picks_per_hour": 400.0 + 10 * spec.scene, **spec.keys(0.0)}  # fmt: skip


def test_summary_counts_tables_picks_and_rates(tmp_path):
    plan = ClearPlan(scenes=4, objects=("egg", "box", "ring"), planners=("symmetry",))
    records = run_batch(plan.specs(), tmp_path / "r.jsonl", runner=fake_clear)
    row = planner_rows(records)["symmetry"]
    assert (row["tables"], row["cleared"]) == (4, 2)
    assert (row["picks"], row["good"]) == (4 + 3 + 2 + 3 + 2, 3 + 2 + 3 + 2)
    assert row["left"] == 2 and row["kinds"] == {"missed": 4}
    text = clear_summary(records)
    low, high = wilson_interval(10, 14)
    assert f"71% [{100 * low:.0f}-{100 * high:.0f}] (10/14)" in text
    assert "| 415 [" in text  # mean of 400, 410, 420, 430 picks/h
    # a rerun resumes: nothing runs again
    calls = []
    again = run_batch(
        plan.specs(), tmp_path / "r.jsonl", runner=lambda s: calls.append(s) or fake_clear(s)
    )
    assert calls == [] and again == records
    assert load_clear_records(tmp_path / "r.jsonl") == records


@pytest.mark.slow  # 8 s: three clear episodes; test_clearing runs the episode itself
def test_evaluate_task_clear_runs_and_summarises(tmp_path, capsys):
    out = tmp_path / "clear.jsonl"
    args = ["evaluate", "--task", "clear", "--scenes", "1", "--objects", "box", "--out", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "| symmetry | 100% [21-100] (1/1) | 100% [21-100] (1/1) |" in text
    record = json.loads(out.read_text().splitlines()[0])
    assert record["task"] == "clear" and record["in_bin"] == ["box"]
    assert (tmp_path / "clear.summary.md").is_file()
    assert main(["evaluate", "--summary-of", str(out)]) == 0
    assert "Clearing tables: 1 scenes" in capsys.readouterr().out
    assert main(["evaluate", "--task", "clear", "--mu", "0.5,1", "--out", str(out)]) == 2
    assert "one --mu value" in capsys.readouterr().err
