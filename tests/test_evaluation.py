"""Evaluation: Wilson intervals, seeds, the JSON lines and the summary computed from them."""

from __future__ import annotations

import hashlib
import io
import json
import math
import re
import types

import numpy as np
import pytest
from scipy.optimize import brentq

from symgrasp.reporting.report import summary_text, write_summary
from symgrasp.reporting.statistics import success_rates, wilson_interval
from symgrasp.running.batch import load_records, run_batch
from symgrasp.running.plan import EvaluationPlan
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.spec import EpisodeSpec, evaluation_keys, run_spec, trial_seed


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        # Computed by hand from the count form of the interval,
        # (k + z^2/2 -+ z sqrt(k (n - k) / n + z^2 / 4)) / (n + z^2), z = 1.959964;
        # 0/10 -> 0.2775 and 95/100 -> 0.8882 are also the textbook values.
        (8, 10, 0.490162, 0.943318),
        (5, 10, 0.236593, 0.763407),
        (0, 10, 0.0, 0.277533),
        (10, 10, 0.722467, 1.0),
        (1, 1, 0.206549, 1.0),
        (95, 100, 0.888250, 0.978456),
    ],
)
def test_wilson_interval_against_hand_computed_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=2e-6)
    assert hi == pytest.approx(high, abs=2e-6)


@pytest.mark.parametrize(("k", "n"), [(3, 7), (1, 20), (19, 20), (250, 400)])
def test_wilson_endpoints_invert_the_score_test(k, n):
    # The Wilson interval is {p : |k/n - p| <= z sqrt(p (1 - p) / n)}; find its ends by root
    # finding on the score statistic, independently of the closed form.
    z = 1.959963984540054
    p_hat = k / n

    def score(p):
        return abs(p_hat - p) - z * math.sqrt(p * (1 - p) / n)

    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(brentq(score, 1e-12, p_hat), abs=1e-9)
    assert hi == pytest.approx(brentq(score, p_hat, 1 - 1e-12), abs=1e-9)


def test_wilson_rejects_impossible_counts():
    with pytest.raises(EvaluationError, match="successes"):
        wilson_interval(11, 10)
    assert wilson_interval(0, 0) == (0.0, 1.0)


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


def _fake_runner(spec: EpisodeSpec) -> dict:
    """A deterministic stand-in for an episode: success depends on the spec's fields."""
    rng = np.random.default_rng([spec.seed, spec.index])
    p = {"symmetry": 0.9, "pca": 0.5}[spec.planner] * min(1.0, spec.mu)
    success = bool(rng.random() < p)
    return {
        **evaluation_keys(spec, 0.0),
        "success": success,
        "failure": None if success else {"kind": "slip", "values": {"slip": rng.random() / 100}},
    }


def _count(records, **where):
    n = k = 0
    for r in records:
        if all(r[key] == value for key, value in where.items()):
            n += 1
            k += r["success"]
    return k, n


def test_batch_lines_parse_and_summary_matches_them(tmp_path):
    plan = EvaluationPlan(
        objects=("egg", "smile", "bell"),
        concave=(False, True, True),
        trials=5,
        mus=(0.5, 1.0),
        planners=("symmetry", "pca"),
        seed=1,
    )
    out = tmp_path / "results.jsonl"
    progress = io.StringIO()
    returned = run_batch(plan.episodes(), out, progress=progress, runner=_fake_runner)
    lines = out.read_text().splitlines()
    assert len(lines) == len(plan.episodes()) == 60
    parsed = [json.loads(line) for line in lines]
    assert parsed == returned == load_records(out)
    assert [r["index"] for r in parsed] == list(range(60))
    assert progress.getvalue().count("\n") == 60 and "60/60" in progress.getvalue()

    text = summary_text(parsed)
    # Per object x planner cells, counted here by hand from the lines.
    for name in ("egg", "smile", "bell"):
        row = next(line for line in text.splitlines() if line.startswith(f"| {name}"))
        for planner in ("symmetry", "pca"):
            k, n = _count(parsed, object=name, planner=planner)
            assert f"({k}/{n})" in row
    # Concave section, per planner and mu: only the smile and the bell count.
    concave_section = text.split("## Concave objects")[1].split("##")[0]
    for planner in ("symmetry", "pca"):
        row = next(line for line in concave_section.splitlines() if line.startswith(f"| {planner}"))
        cells = re.findall(r"\((\d+)/(\d+)\)", row)
        expected = [
            _count([r for r in parsed if r["concave"]], planner=planner, mu=mu) for mu in (0.5, 1.0)
        ]
        expected.append(_count([r for r in parsed if r["concave"]], planner=planner))
        assert [(int(a), int(b)) for a, b in cells] == expected
    # Failures are counted by kind per planner.
    k, n = _count(parsed, planner="pca")
    assert re.search(rf"\| pca\s+\| slip\s+\| {n - k}\s+\|", text)
    per_object = text.split("## Failures per object")[1]
    for name in ("egg", "smile", "bell"):
        for planner in ("symmetry", "pca"):
            k, n = _count(parsed, object=name, planner=planner)
            if k < n:
                pattern = rf"\| {name}\s+\| {planner}\s+\| {n - k}\s+\| slip x{n - k}\s+\|"
                assert re.search(pattern, per_object)

    paths = write_summary(parsed, out)
    digest = hashlib.sha256(out.read_bytes()).hexdigest()[:16]
    head, rest = text.split("\n", 1)
    provenance = f"Results: `results.jsonl`, 60 lines, sha256 {digest}."
    assert paths["summary"].read_text() == f"{head}\n\n{provenance}\n{rest}"
    with pytest.raises(EvaluationError, match="has 60 results but the summary has 59"):
        write_summary(parsed[:-1], out)  # a summary never describes other lines than the file's
    assert paths["summary"].read_text().count("60 lines") == 1
    assert not list(tmp_path.glob(".*tmp*"))  # no temporary file left
    for key in ("mu_plot", "object_plot"):
        assert paths[key].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_two_workers_write_the_same_lines_in_the_same_order(tmp_path):
    plan = EvaluationPlan(("egg", "smile"), (False, True), 3, (0.5, 1.0), ("symmetry",), seed=5)
    one = run_batch(
        plan.episodes(), tmp_path / "one.jsonl", progress=io.StringIO(), runner=_fake_runner
    )
    two = run_batch(
        plan.episodes(), tmp_path / "two.jsonl", jobs=2, progress=io.StringIO(), runner=_fake_runner
    )
    assert one == two
    assert (tmp_path / "one.jsonl").read_text() == (tmp_path / "two.jsonl").read_text()


def test_success_rates_groups_and_intervals():
    records = [{"success": s, "planner": p} for s, p in [(1, "a"), (0, "a"), (1, "a"), (0, "b")]]
    rates = success_rates(records, lambda r: (r["planner"],))
    assert (rates[("a",)].successes, rates[("a",)].n) == (2, 3)
    assert (rates[("a",)].low, rates[("a",)].high) == wilson_interval(2, 3)
    assert rates[("b",)].rate == 0.0


def test_crashing_episode_is_a_failure_and_the_batch_goes_on(tmp_path, monkeypatch):
    calls = []

    class Config:
        def __init__(self, **kwargs):
            self.kwargs = kwargs

    def run_episode(config):
        calls.append(config.kwargs)
        if config.kwargs["object"] == "bad":
            raise RuntimeError("physics exploded\nsecond line")
        return types.SimpleNamespace(to_dict=lambda: {"success": True, "failure_reason": None})

    from symgrasp.tasks import spec

    monkeypatch.setattr(spec, "EpisodeConfig", Config)
    monkeypatch.setattr(spec, "run_episode", run_episode)
    plan = EvaluationPlan(("bad", "good"), (False, False), 1, (1.0,), ("symmetry",), 0)
    records = run_batch(plan.episodes(), tmp_path / "r.jsonl", progress=io.StringIO())
    assert [r["success"] for r in records] == [False, True]
    assert records[0]["failure_reason"] == "crash: RuntimeError: physics exploded"
    assert records[0]["failure"]["kind"] == "crash"
    assert records[0]["failure"]["values"] == {"type": "RuntimeError"}
    assert records[0]["object"] == "bad" and records[1]["object"] == "good"
    assert len(calls) == 2
    assert run_spec(plan.episodes()[1])["trial"] == 0


def test_load_records_names_the_bad_line(tmp_path):
    path = tmp_path / "r.jsonl"
    path.write_text('{"success": true}\n\nnot json\n')
    with pytest.raises(EvaluationError, match=r"r\.jsonl:3"):
        load_records(path)
    with pytest.raises(EvaluationError, match="cannot read"):
        load_records(tmp_path / "missing.jsonl")


# ---------------------------------------------------------------- the friction experiment


def test_sweep_specs_set_mu_to_ratio_times_the_reference(monkeypatch):
    from symgrasp.running import friction_sweep as sweep
    from symgrasp.tasks import friction as fx

    reference = types.SimpleNamespace(mu_required=0.25)
    monkeypatch.setattr(fx, "reference_grasp", lambda name: reference)
    monkeypatch.setattr(sweep, "load_object", lambda name: types.SimpleNamespace(concave=True))
    specs = sweep.sweep_specs(["smile", "bell"], (0.5, 1.0, 2.0), trials=2, seed=3)
    assert len(specs) == 2 * 2 * 3
    assert [s.mu for s in specs[:3]] == [0.125, 0.25, 0.5]
    assert all(s.seed == trial_seed(3, s.trial) for s in specs)
    assert {s.planner for s in specs} == {"type2a"}
    with pytest.raises(EvaluationError, match="ratio"):
        sweep.sweep_specs(["smile"], (1.0, 0.0), trials=1, seed=0)


def test_register_outline_recovers_a_known_rigid_motion():
    from symgrasp.planner.bspline import Contour
    from symgrasp.planner.registration import register_outline
    from symgrasp.planner.shapes import get_outline

    outline = 0.035 * get_outline("smile").points
    rng = np.random.default_rng(4)
    for theta in (0.3, 2.5, -2.0):
        R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        t = np.array([0.45, 0.2])
        seen = outline @ R.T + t + rng.normal(0, 2e-4, outline.shape)  # 0.2 mm noise
        R_est, t_est, rms = register_outline(outline, Contour.fit(seen))
        assert np.arctan2(R_est[1, 0], R_est[0, 0]) == pytest.approx(theta, abs=5e-3)
        np.testing.assert_allclose(t_est, t, atol=3e-4)
        assert rms < 4e-4


def test_friction_episode_executes_the_registered_reference_grasp(monkeypatch):
    # A stand-in for run_episode that plans like the real one: it applies the planner it is
    # handed to the smile as seen at a known pose.
    from symgrasp.planner.bspline import Contour
    from symgrasp.planner.gripper import ParallelJawGripper
    from symgrasp.planner.shapes import get_outline
    from symgrasp.tasks import friction as fx

    outline = 0.035 * get_outline("smile").points
    gripper = ParallelJawGripper(0.015, 0.025, 0.1, 0.01)
    reference = fx.best_type2(Contour.fit(outline), gripper)
    assert reference.kind == "2a" and reference.accessible and reference.mu_required > 0
    monkeypatch.setattr(fx, "reference_grasp", lambda name: reference)
    monkeypatch.setattr(fx, "load_object", lambda name: types.SimpleNamespace(outline=outline))
    theta, t = 1.1, np.array([0.4, 0.25])
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    seen = Contour.fit(outline @ R.T + t)
    executed = []

    def fake_run_episode(config, planner):
        grasp = planner(seen, gripper, config.mu)
        executed.append(grasp)
        return types.SimpleNamespace(to_dict=lambda: {"success": True, "failure_reason": None})

    monkeypatch.setattr(fx, "run_episode", fake_run_episode)
    record = fx.run_friction_spec(EpisodeSpec(0, "smile", 0, 1, 0.1, "type2a", True))
    assert record["ratio"] == pytest.approx(0.1 / reference.mu_required, abs=1e-4)
    assert record["registration_rms"] < 1e-4 and record["registered"]
    np.testing.assert_allclose(
        record["contacts_planned"], [R @ reference.p1 + t, R @ reference.p2 + t], atol=2e-4
    )
    # the sequence got the reference grasp carried by the rigid motion: its contacts and
    # its closing direction (the common normal, along which the jaws close)
    jaw = executed[0]
    np.testing.assert_allclose([jaw.p1, jaw.p2], record["contacts_planned"], atol=1e-12)
    closing = R @ np.array([np.cos(reference.angle), np.sin(reference.angle)])
    assert np.array([np.cos(jaw.angle), np.sin(jaw.angle)]) @ closing == pytest.approx(1.0)
    assert jaw.width == reference.width
    assert jaw.mu_required == reference.mu_required


def test_friction_report_matches_the_lines(tmp_path):
    from symgrasp.reporting.friction_report import report_text, write_report

    rng = np.random.default_rng(2)
    records = []
    for name, mu_ref in (("smile", 0.2), ("bell", 0.3)):
        for ratio in (0.5, 1.0, 2.0):
            for trial in range(4):
                ok = bool(rng.random() < 0.9)
                as_planned = ok and bool(rng.random() < ratio / 2)
                records.append(
                    {
                        "held_as_planned": as_planned,
                        "contact_offset": 1e-3 * (1 + trial) if as_planned else 0.02,
                        "object": name,
                        "ratio": ratio,
                        "mu": ratio * mu_ref,
                        "success": ok,
                        "failure": None if ok else {"kind": "slip"},
                        "mu_required_reference": mu_ref,
                        "registration_rms": 1e-4 * (trial + 1),
                        "registered": True,
                        "trial": trial,
                    }
                )
    # an episode without a registered grasp is left out of the tables and counted apart
    lost = {**records[0], "registered": False, "success": False}
    lost["failure"] = {"kind": "lost the object"}
    text = report_text([*records, lost])
    assert "Left out (no registered grasp): 1 episodes: lost the object x1." in text
    closed_section, rest = text.split("## Held at the planned contacts")
    held_section, success_section = rest.split("## Lifted and held")
    closed_records = [{**r, "success": r["contact_offset"] < 0.003} for r in records]
    held_records = [{**r, "success": r["held_as_planned"]} for r in records]
    for section, scored in (
        (closed_section, closed_records),
        (held_section, held_records),
        (success_section, records),
    ):
        for name in ("smile", "bell", "all"):
            row = next(line for line in section.splitlines() if line.startswith(f"| {name}"))
            cells = [(int(a), int(b)) for a, b in re.findall(r"\((\d+)/(\d+)\)", row)]
            where = {} if name == "all" else {"object": name}
            assert cells == [_count(scored, ratio=x, **where) for x in (0.5, 1.0, 2.0)]
    assert "0.25 (max 0.40)" in text  # registration residual [mm]: median, max of 0.1..0.4
    for name in ("smile", "bell"):
        row = next(line for line in text.splitlines() if "contact offset" in line and name in line)
        mine = [r for r in records if r["object"] == name]
        expected = [
            f"{1e3 * np.median([r['contact_offset'] for r in mine if r['ratio'] == x]):.1f}"
            for x in (0.5, 1.0, 2.0)
        ]
        assert re.findall(r"\| ([\d.]+)\s", row) == expected
    paths = write_report(records, tmp_path / "fr.jsonl")
    assert paths["plot"].read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_a_tiny_real_evaluation(tmp_path):
    # Two real episodes (one object, two planners) through the whole path: lines, summary.
    plan = EvaluationPlan(("egg",), (False,), 1, (1.0,), ("symmetry", "pca"), seed=0)
    out = tmp_path / "real.jsonl"
    records = run_batch(plan.episodes(), out, progress=io.StringIO())
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert lines == records and [r["planner"] for r in lines] == ["symmetry", "pca"]
    for r in lines:
        assert isinstance(r["success"], bool)
        assert set(r["criteria"]) == {"is_grasped", "is_lifted", "is_held"}
        assert r["success"] == (all(c["ok"] for c in r["criteria"].values()) and not r["failure"])
    text = summary_text(lines)
    k, n = _count(lines, planner="symmetry")
    assert f"({k}/{n})" in text.split("## All objects")[1].splitlines()[4]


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


def test_summary_tabulates_and_plots_a_varied_mass_and_leaves_constant_ones_out(tmp_path):
    rng = np.random.default_rng(9)
    records = []
    for i in range(48):
        mass = (0.1, 0.3, 0.5)[i % 3]
        planner = ("symmetry", "pca")[(i // 3) % 2]
        records.append(
            {"object": "egg", "planner": planner, "mu": 0.5, "mass": mass, "grip_force": 10.0,
             "success": bool(rng.random() < 1.0 - mass), "concave": False, "index": i}
        )  # fmt: skip
    out = tmp_path / "m.jsonl"
    out.write_text("".join(json.dumps(r) + "\n" for r in records))
    paths = write_summary(records, out)
    text = paths["summary"].read_text()
    table = text.split("## By object mass [kg]")[1].split("##")[0]
    for planner in ("symmetry", "pca"):
        row = next(line for line in table.splitlines() if line.startswith(f"| {planner}"))
        cells = [(int(a), int(b)) for a, b in re.findall(r"\((\d+)/(\d+)\)", row)]
        assert cells == [_count(records, planner=planner, mass=m) for m in (0.1, 0.3, 0.5)]
    assert paths["mass_plot"].read_bytes()[:4] == b"\x89PNG"
    assert "grip force" not in text and "grip_force_plot" not in paths  # constant: left out
