"""Evaluation: the JSON lines of a batch and the summary computed from them, workers, crashed
episodes, bad results files, and a tiny real evaluation."""

from __future__ import annotations

import hashlib
import io
import json
import re
import types

import numpy as np
import pytest

from symgrasp.planner.errors import SymgraspError
from symgrasp.reporting.report import summary_text, write_summary
from symgrasp.running.batch import load_records, run_batch
from symgrasp.running.plan import EvaluationPlan
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.spec import run_spec
from tests.batch_fakes import count, fake_runner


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
    returned = run_batch(plan.episodes(), out, progress=progress, runner=fake_runner)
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
            k, n = count(parsed, object=name, planner=planner)
            assert f"({k}/{n})" in row
    # Concave section, per planner and mu: only the smile and the bell count.
    concave_section = text.split("## Concave objects")[1].split("##")[0]
    for planner in ("symmetry", "pca"):
        row = next(line for line in concave_section.splitlines() if line.startswith(f"| {planner}"))
        cells = re.findall(r"\((\d+)/(\d+)\)", row)
        expected = [
            count([r for r in parsed if r["concave"]], planner=planner, mu=mu) for mu in (0.5, 1.0)
        ]
        expected.append(count([r for r in parsed if r["concave"]], planner=planner))
        assert [(int(a), int(b)) for a, b in cells] == expected
    # Failures are counted by kind per planner.
    k, n = count(parsed, planner="pca")
    assert re.search(rf"\| pca\s+\| slip\s+\| {n - k}\s+\|", text)
    per_object = text.split("## Failures per object")[1]
    for name in ("egg", "smile", "bell"):
        for planner in ("symmetry", "pca"):
            k, n = count(parsed, object=name, planner=planner)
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
        plan.episodes(), tmp_path / "one.jsonl", progress=io.StringIO(), runner=fake_runner
    )
    two = run_batch(
        plan.episodes(), tmp_path / "two.jsonl", jobs=2, progress=io.StringIO(), runner=fake_runner
    )
    assert one == two
    assert (tmp_path / "one.jsonl").read_text() == (tmp_path / "two.jsonl").read_text()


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


def test_load_records_skips_and_names_the_bad_lines(tmp_path):
    path = tmp_path / "r.jsonl"
    path.write_text('{"success": true}\n\nnot json\n')
    log = io.StringIO()
    assert load_records(path, log=log) == []
    assert "skipped 2 malformed lines: line 1 (object: missing); line 3 (not JSON" in log.getvalue()
    with pytest.raises(SymgraspError, match="no such file"):
        load_records(tmp_path / "missing.jsonl")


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
    k, n = count(lines, planner="symmetry")
    assert f"({k}/{n})" in text.split("## All objects")[1].splitlines()[4]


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
        assert cells == [count(records, planner=planner, mass=m) for m in (0.1, 0.3, 0.5)]
    assert paths["mass_plot"].read_bytes()[:4] == b"\x89PNG"
    assert "grip force" not in text and "grip_force_plot" not in paths  # constant: left out
