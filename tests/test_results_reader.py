"""The one reader of results files (issue 22): each line checked against its record's
schema, a malformed line skipped with its number, never a traceback; report,
``--summary-of`` and a resumed evaluation all read through it."""

from __future__ import annotations

import io
import json
import os

import pytest

from symgrasp.reporting.results_reader import parse_results, read_results
from symgrasp.running.batch import run_batch
from symgrasp.running.plan import EvaluationPlan
from symgrasp.scripts.cli import main
from symgrasp.sim.paths import PathError
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.record_schema import record_problem
from tests.batch_fakes import fake_runner

GOOD = {"object": "box", "planner": "pca", "mu": 1.0, "success": True, "seed": 0}


@pytest.mark.parametrize(
    ("change", "problem"),
    [
        ({"mu": "1.0"}, "mu: expected a positive number, got '1.0'"),
        ({"mu": None}, "mu: expected a positive number, got None"),
        ({"mu": True}, "mu: expected a positive number, got True"),
        ({"planner": ["pca"]}, "planner: expected a string, got ['pca']"),
        ({"success": "yes"}, "success: expected true or false, got 'yes'"),
        ({"failure": "oops"}, "failure: expected an object, got 'oops'"),
        ({"failure": {"kind": 3}}, "failure.kind: expected a string, got 3"),
        ({"camera_error": {"size": [1]}}, "camera_error.size: expected a list of two numbers"),
        ({"ratio": -1, "mu_required_reference": 0.3}, "ratio: expected a positive number"),
        ({"task": "clear"}, "scene: missing"),
    ],
)
def test_a_line_of_the_wrong_types_names_its_first_problem(change, problem):
    assert record_problem(GOOD) is None
    assert record_problem({**GOOD, **change}).startswith(problem)
    assert record_problem([GOOD]) == "not a JSON object but a list"


def test_malformed_lines_are_skipped_with_their_numbers():
    lines = [GOOD, {**GOOD, "mu": "x"}, "not json", GOOD, {**GOOD, "object": None}]
    data = "\n".join(x if isinstance(x, str) else json.dumps(x) for x in lines) + "\n\n"
    read = parse_results(data.encode() + b'{"object": "bo', "r.jsonl")
    assert [r["object"] for r in read.records] == ["box", "box"] and read.lines == 6
    assert [(s.number, s.problem[:12]) for s in read.skipped] == [
        (2, "mu: expected"),
        (3, "not JSON: Ex"),
        (5, "object: expe"),
        (7, "a truncated "),
    ]
    assert read.cut_tail == len(b'{"object": "bo') and read.ours
    notice = read.notice()
    assert notice.startswith("r.jsonl: skipped 4 malformed lines: line 2 (mu: expected")
    assert notice.endswith("; and 1 more") and "\n" not in notice
    with pytest.raises(EvaluationError, match="binary data"):
        parse_results(b'{"a": 1}\n\x00\x01', "r.jsonl")
    assert not parse_results(b"my notes\n", "notes.txt").ours


def test_a_fifo_or_a_folder_is_refused_unopened(tmp_path, capsys):
    fifo = tmp_path / "fifo.jsonl"
    os.mkfifo(fifo)  # opening it to read would block until a writer came
    with pytest.raises(PathError, match="is a FIFO, not a regular file"):
        read_results(fifo)
    with pytest.raises(PathError, match="is a directory"):
        read_results(tmp_path)
    for argv in (
        ["report", str(fifo)],
        ["evaluate", "--summary-of", str(fifo)],
        ["evaluate", "--objects", "box", "--trials", "1", "--out", str(fifo)],
        ["evaluate", "--objects", "box", "--trials", "1", "--out", str(tmp_path)],
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and ("FIFO" in err or "directory" in err), err


def test_a_resume_skips_the_malformed_lines_and_keeps_them(tmp_path):
    plan = EvaluationPlan(("box", "egg"), (False, False), 2, (1.0,), ("pca",), 0)
    out = tmp_path / "r.jsonl"
    records = run_batch(plan.episodes(), out, progress=io.StringIO(), runner=fake_runner)
    lines = out.read_text().splitlines()
    spoilt = [*lines[:1], json.dumps({**json.loads(lines[1]), "mu": "one"}), *lines[2:]]
    out.write_text("\n".join(spoilt) + "\n")
    log = io.StringIO()
    again = run_batch(plan.episodes(), out, progress=log, runner=fake_runner)
    assert "skipped 1 malformed line: line 2 (mu: expected a positive number" in log.getvalue()
    assert "1 episodes already there" not in log.getvalue() and "3 of 4 episodes" in log.getvalue()
    assert again == records  # episode 1 ran again ...
    kept = out.read_text().splitlines()
    assert kept[:4] == spoilt and json.loads(kept[4])["index"] == 1  # ... the bad line kept
