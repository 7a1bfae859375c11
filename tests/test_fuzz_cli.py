"""Fuzzing the command lines and the results records (issue 22).

Hypothesis draws command lines with at least one bad value (a negative seed or count, a
probability outside [0, 1], NaN, a huge number, a word where a number goes, an output path
that is a FIFO, a folder, a file where a folder goes or a user's non-results file) and
results files of lines of the wrong types and shapes. Every run is in-process
(`symgrasp.scripts.cli.main`) and must: return (never raise, so no traceback), exit 2 for
a bad command line (one line on stderr, before any episode, render or plan) and 0 or 2
for a results file, and leave every file that was there before byte for byte as it was.
The fast suite draws a few examples (each command line is refused in milliseconds); the
`slow` variants draw many.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symgrasp.reporting.friction_report import report_text
from symgrasp.reporting.html_report import conditions_text
from symgrasp.reporting.report import summary_text
from symgrasp.reporting.results_reader import parse_results
from symgrasp.reporting.statistics import failure_kind
from symgrasp.running.clear_batch import clear_summary
from symgrasp.scripts.cli import main
from symgrasp.tasks.errors import EvaluationError

USER_FILES = {  # pre-existing files a run must never change
    "notes.txt": "my notes, not results\n",
    "user.mp4": "a user's video\n",
    "user.png": "a user's thumbnail\n",
    "user.json": '{"mine": true}\n',
    "results.summary.md": "# my own summary\n",
    "report/index.html": "<p>my page</p>\n",
    "report/gallery/00001_wrist.jpg": "my picture\n",
}


def _make_folder(root: Path) -> Path:
    for name, text in USER_FILES.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text, encoding="utf-8")
    os.mkfifo(root / "fifo")
    (root / "folder.mp4").mkdir()
    (root / "folder.json").mkdir()
    return root


def _digests(root: Path) -> dict[str, str]:
    """SHA-256 of every regular file under ``root`` (the FIFO is listed, never opened)."""
    out = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        if path.is_fifo():
            out[key] = "fifo"
        elif path.is_file():
            out[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def run_cli(argv: list[str]) -> tuple[int, str]:
    """(exit status, stderr) of ``symgrasp ARGV`` run here; a traceback fails the test."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = main(argv)
    return status, err.getvalue()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return _make_folder(tmp_path_factory.mktemp("fuzz"))


# values that must be refused, per kind of option
BAD_NUMBERS = ["-1", "0", "nan", "inf", "-inf", "1e400", "abc", "", "1,2", "--"]
BAD_COUNTS = ["-1", "0", "1e12", "1000000000000", "2.5", "x", "99999999999999999999999"]
BAD_SEEDS = ["-1", "-5", "1.5", "nan", str(2**64), "seed"]
BAD_PROBABILITIES = ["-1", "1.5", "nan", "2", "-0.1", "p"]


def _bad_paths(root: Path) -> list[str]:
    return [
        str(root / "fifo"),
        str(root / "folder.mp4"),
        str(root / "notes.txt" / "x.mp4"),  # a file where a folder goes
    ]


def _commands(root: Path) -> st.SearchStrategy[list[str]]:
    """Command lines of each command with one bad option (and some good ones)."""
    paths = st.sampled_from(_bad_paths(root))
    out_mp4 = st.sampled_from([*_bad_paths(root), str(root / "x.avi")])
    numbers, counts = st.sampled_from(BAD_NUMBERS), st.sampled_from(BAD_COUNTS)
    seeds, probabilities = st.sampled_from(BAD_SEEDS), st.sampled_from(BAD_PROBABILITIES)
    episode = st.one_of(
        st.tuples(st.sampled_from(["--mu", "--size", "--mass", "--grip-force"]), numbers),
        st.tuples(st.just("--seed"), seeds),
        st.tuples(st.just("--video"), out_mp4),
        st.tuples(st.just("--record"), st.sampled_from([*_bad_paths(root), str(root / "fifo")])),
        st.tuples(st.just("--finger-radius"), numbers),
        st.tuples(st.just("--gripper"), st.just("claws")),
    )
    video = st.one_of(
        st.tuples(st.sampled_from(["--mu", "--size", "--fps"]), numbers),
        st.tuples(st.just("--seed"), seeds),
        st.tuples(st.just("--out"), out_mp4),
        st.tuples(
            st.just("--resolution"),
            st.sampled_from(["4000x3000", "321x240", "0x0", "x", "-640x480", "100x100"]),
        ),
    )
    clear = st.one_of(
        st.tuples(st.sampled_from(["--mu", "--size"]), numbers),
        st.tuples(st.just("--seed"), seeds),
        st.tuples(st.just("--touching"), probabilities),
        st.tuples(st.sampled_from(["--random", "--max-picks"]), counts),
        st.tuples(st.just("--video"), out_mp4),
        st.tuples(st.just("--record"), paths),
    )
    evaluate = st.one_of(
        st.tuples(st.sampled_from(["--trials", "--scenes", "--jobs"]), counts),
        st.tuples(st.just("--seed"), seeds),
        st.tuples(st.just("--touching"), probabilities),
        st.tuples(st.just("--timeout"), numbers),
        st.tuples(st.just("--mu"), st.sampled_from(["-1", "0", "nan", "a,b", "0.8:0.3", ""])),
        st.tuples(st.just("--mass"), st.sampled_from(["-1", "0", "x", ""])),
        st.tuples(st.just("--ratios"), st.sampled_from(["-1", "0", "x", ""])),
        st.tuples(st.just("--objects-per-table"), st.sampled_from(["0", "5:2", "1:99", "x"])),
        st.tuples(st.just("--out"), st.sampled_from([*_bad_paths(root), str(root / "notes.txt")])),
        st.tuples(
            st.just("--summary-of"),
            st.sampled_from([str(root / "fifo"), str(root / "notes.txt"), str(root / "nope")]),
        ),
    )
    plan = st.one_of(
        st.tuples(st.sampled_from(["--jaw-thickness", "--jaw-depth", "--max-opening"]), numbers),
        st.tuples(st.just("--max-pixels"), counts),
        st.tuples(st.sampled_from(["--overlay", "--cspace"]), paths),
    )
    sheet = st.one_of(st.tuples(st.just("--seed"), seeds), st.tuples(st.just("--out"), paths))
    pick = {
        "episode": (episode, ["episode", "--object", "box"]),
        "video": (video, ["video", "--object", "box"]),
        "clear": (clear, ["clear", "--objects", "box"]),
        "evaluate": (evaluate, ["evaluate", "--objects", "box", "--trials", "1"]),
        "plan": (plan, ["plan", str(root / "user.png")]),
        "contact-sheet": (sheet, ["contact-sheet"]),
    }

    def build(name: str) -> st.SearchStrategy[list[str]]:
        bad, head = pick[name]
        if name == "evaluate":
            head = [*head, "--out", str(root / "out" / "r.jsonl")]
        return bad.map(lambda t, head=head: [*head, *t])  # last: it wins over the head's

    return st.sampled_from(sorted(pick)).flatmap(build)


def _check_refused(root: Path, argv: list[str]) -> None:
    before = _digests(root)
    status, err = run_cli(argv)
    assert status == 2, (argv, err)
    assert err.count("\n") == 1 and err.startswith("symgrasp"), (argv, err)
    assert "Traceback" not in err
    assert _digests(root) == before, argv  # nothing written, nothing changed


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_a_bad_command_line_is_one_line_and_changes_nothing(folder, data):
    argv = data.draw(_commands(folder))
    _check_refused(folder, argv)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_a_bad_command_line_is_one_line_and_changes_nothing_many(folder, data):
    _check_refused(folder, data.draw(_commands(folder)))


# ------------------------------------------------------------------ results files

GOOD = {
    "object": "box",
    "planner": "pca",
    "mu": 1.0,
    "success": False,
    "seed": 0,
    "index": 0,
    "trial": 0,
    "concave": False,
    "failure": {"kind": "slip", "detail": "2 mm", "phase": "hold", "values": {}},
}
KEYS = [
    "object",
    "planner",
    "mu",
    "success",
    "seed",
    "concave",
    "failure",
    "mass",
    "grip_force",
    "camera_error",
    "visual",
    "gallery",
    "criteria",
    "ratio",
    "task",
    "index",
]
JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=6,
)


@st.composite
def _records(draw) -> dict:
    """A results line: a good record with some fields of the wrong type or shape."""
    record = dict(GOOD)
    for key in draw(st.lists(st.sampled_from(KEYS), max_size=4, unique=True)):
        if draw(st.booleans()):
            record.pop(key, None)
        else:
            record[key] = draw(JSON_VALUES)
    return record


@st.composite
def _results_text(draw) -> bytes:
    lines = [json.dumps(r) for r in draw(st.lists(_records(), min_size=1, max_size=6))]
    if draw(st.booleans()):
        lines.insert(draw(st.integers(0, len(lines))), json.dumps(GOOD))  # one good line
    junk = st.sampled_from(["not json", "[1, 2]", "null", '"text"', "{", "\u00e9\u00e8"])
    for _ in range(draw(st.integers(0, 2))):
        lines.insert(draw(st.integers(0, len(lines))), draw(junk))
    data = ("\n".join(lines) + "\n").encode("utf-8")
    if draw(st.booleans()):
        data = data[: draw(st.integers(1, len(data)))]  # cut mid-line: an interrupted run
    return data


def _check_results(root: Path, data: bytes, commands: list[list[str]]) -> None:
    results = root / "results.jsonl"
    results.write_bytes(data)
    for argv in commands:
        before = _digests(root)
        status, err = run_cli([a.format(results=results, root=root) for a in argv])
        assert status in (0, 2), (argv, err)
        assert "Traceback" not in err
        if status == 2:
            assert err.count("\n") == 1, (argv, err)
        after = _digests(root)
        for name in (*USER_FILES, "results.jsonl"):
            assert after.get(name) == before.get(name), (argv, name, err)


@settings(max_examples=40, deadline=None)
@given(data=_results_text())
def test_the_reader_and_the_summaries_take_any_results_lines(data):
    # every line that passes the reader can be summarised (no plots here: cheap); the rest
    # are skipped with their numbers, or the whole file refused with one line
    try:
        read = parse_results(data, "r.jsonl")
    except EvaluationError as err:
        assert "\n" not in str(err)
        return
    assert len(read.records) + len(read.skipped) == read.lines
    assert all(s.number >= 1 for s in read.skipped) and "\n" not in (read.notice() or "")
    records = list(read.records)
    clear = [r for r in records if r.get("task") == "clear"]
    grasp = [r for r in records if r.get("task") != "clear"]
    if clear:
        clear_summary(clear)
    if grasp:
        text = report_text(grasp) if all("ratio" in r for r in grasp) else summary_text(grasp)
        assert text.startswith("# ")
        for record in grasp:
            conditions_text(record)
            failure_kind(record)


def _no_plots(monkeypatch: pytest.MonkeyPatch) -> None:
    """The plots drawn as empty files: matplotlib's time is not what the fast test is
    about (the slow variant draws them)."""
    from symgrasp.reporting import html_report, report

    def empty(*args):
        Path(args[-1]).write_bytes(b"")

    for module in (report, html_report):
        for name in ("plot_success_vs_mu", "plot_per_object", "plot_success_vs"):
            monkeypatch.setattr(module, name, empty)


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=_results_text())
def test_a_results_file_of_wrong_types_is_read_and_summarised_or_refused(tmp_path_factory, data):
    root = _make_folder(tmp_path_factory.mktemp("results"))
    with pytest.MonkeyPatch.context() as patch:
        _no_plots(patch)
        _check_results(
            root,
            data,
            [
                ["report", "{results}", "--out", "{root}/report"],  # the user's index: refused
                ["report", "{results}", "--out", "{root}/fresh"],
                ["evaluate", "--summary-of", "{results}"],
            ],
        )


@pytest.mark.slow
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=_results_text())
def test_a_results_file_of_wrong_types_is_read_and_summarised_or_refused_many(
    tmp_path_factory, data
):
    root = _make_folder(tmp_path_factory.mktemp("results"))
    _check_results(
        root,
        data,
        [
            ["report", "{results}", "--out", "{root}/fresh"],
            ["evaluate", "--summary-of", "{results}"],
            ["evaluate", "--task", "clear", "--summary-of", "{results}"],
        ],
    )
