"""Evaluations lose nothing: resume, the lock, truncated lines, dead workers, signals."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from symgrasp.running.batch import load_records, run_batch
from symgrasp.running.plan import EvaluationPlan
from symgrasp.running.results_file import ResultsFile
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.spec import evaluation_keys
from tests.batch_fakes import misbehaving_runner, paced_runner

ROOT = Path(__file__).resolve().parents[1]


def _plan(n: int, name: str = "ok", seed: int = 0) -> EvaluationPlan:
    return EvaluationPlan((name,), (False,), n, (1.0,), ("symmetry",), seed=seed)


class _Runner:
    """Counts the episodes it runs; raises KeyboardInterrupt at episode ``stop_at``."""

    def __init__(self, stop_at: int | None = None):
        self.ran: list[int] = []
        self.stop_at = stop_at

    def __call__(self, spec):
        if spec.index == self.stop_at:
            raise KeyboardInterrupt
        self.ran.append(spec.index)
        return {**evaluation_keys(spec, 0.0), "success": spec.index % 2 == 0}


def _indices(path: Path) -> list[int]:
    return [json.loads(line)["index"] for line in path.read_text().splitlines()]


def test_a_rerun_resumes_drops_a_truncated_last_line_and_restart_starts_over(tmp_path):
    specs = _plan(10).episodes()
    out = tmp_path / "r.jsonl"
    first = _Runner(stop_at=4)
    with pytest.raises(KeyboardInterrupt):
        run_batch(specs, out, progress=io.StringIO(), runner=first)
    assert first.ran == [0, 1, 2, 3] and _indices(out) == [0, 1, 2, 3]
    with out.open("a") as f:  # a writer killed in the middle of line 5
        f.write('{"index": 4, "object": "ok", "succ')

    log = io.StringIO()
    second = _Runner()
    records = run_batch(specs, out, progress=log, runner=second)
    assert second.ran == [4, 5, 6, 7, 8, 9]  # only the missing episodes ran
    assert "dropped a truncated last line (34 bytes" in log.getvalue()
    assert "4 of 10 episodes already there, 6 to run" in log.getvalue()
    assert _indices(out) == list(range(10))  # each episode exactly once
    assert records == load_records(out)
    assert [r["success"] for r in records] == [i % 2 == 0 for i in range(10)]

    third = _Runner()
    assert run_batch(specs, out, progress=io.StringIO(), runner=third) == records
    assert third.ran == []  # complete: nothing to run, nothing appended
    assert _indices(out) == list(range(10))

    fourth = _Runner()
    run_batch(specs[:3], out, progress=io.StringIO(), runner=fourth, restart=True)
    assert fourth.ran == [0, 1, 2] and _indices(out) == [0, 1, 2]


def test_lines_of_another_evaluation_are_refused_and_kept(tmp_path):
    out = tmp_path / "r.jsonl"
    run_batch(_plan(3, seed=1).episodes(), out, progress=io.StringIO(), runner=_Runner())
    before = out.read_bytes()
    with pytest.raises(EvaluationError, match=r"line 1 \(index 0, ok, symmetry\).*--restart"):
        run_batch(_plan(3, seed=2).episodes(), out, progress=io.StringIO(), runner=_Runner())
    assert out.read_bytes() == before
    out.write_text(before.decode() + "not json\n" + before.decode())
    log, runner = io.StringIO(), _Runner()
    run_batch(_plan(3, seed=1).episodes(), out, progress=log, runner=runner)
    assert "skipped 1 malformed line: line 4 (not JSON" in log.getvalue()  # named, kept
    assert runner.ran == [] and out.read_bytes() == before + b"not json\n" + before


def test_a_second_evaluation_on_the_same_file_is_refused_at_once(tmp_path, capsys):
    from symgrasp.scripts.cli import main

    out = tmp_path / "r.jsonl"
    runner = _Runner()
    with ResultsFile(out):  # another evaluation holds the file
        t0 = time.perf_counter()
        with pytest.raises(EvaluationError, match=r"in use by another evaluation"):
            run_batch(_plan(2).episodes(), out, progress=io.StringIO(), runner=runner)
        args = ["evaluate", "--objects", "box", "--trials", "1", "--out", str(out)]
        assert main(args) == 2
        assert time.perf_counter() - t0 < 5.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("symgrasp evaluate: ") and "r.jsonl.lock" in err[0]
    assert runner.ran == [] and out.read_text() == ""
    run_batch(_plan(2).episodes(), out, progress=io.StringIO(), runner=runner)  # released
    assert runner.ran == [0, 1]


def test_dead_hanging_and_raising_episodes_are_crash_records_and_the_batch_goes_on(tmp_path):
    names = ("ok", "segfault", "ok", "sigkill", "hang", "raise", "ok")
    plan = EvaluationPlan(names, (False,) * len(names), 1, (1.0,), ("symmetry",))
    out = tmp_path / "r.jsonl"
    records = run_batch(
        plan.episodes(), out, jobs=2, progress=io.StringIO(), runner=misbehaving_runner, timeout=1
    )
    assert load_records(out) == records and [r["object"] for r in records] == list(names)
    reasons = [r.get("failure_reason") for r in records]
    assert reasons[1] == "crash: WorkerDied: the worker process died (signal SIGSEGV)"
    assert reasons[3] == "crash: WorkerDied: the worker process died (signal SIGKILL)"
    assert reasons[4] == "crash: EpisodeTimeout: over the 1 s wall-time limit"
    assert 1.0 <= records[4]["episode_wall_s"] < 3.0
    assert reasons[5] == "crash: ValueError: bad episode"
    assert [r["failure"]["values"]["type"] for r in records if r.get("failure")] == [
        "WorkerDied",
        "WorkerDied",
        "EpisodeTimeout",
        "ValueError",
    ]
    assert [r["success"] for i, r in enumerate(records) if names[i] == "ok"] == [
        i % 3 != 0 for i in (0, 2, 6)
    ]
    assert all(r["pid"] != os.getpid() for r in records if "pid" in r)  # ran in workers


def _start(out: Path, trials: int) -> subprocess.Popen:
    args = ["evaluate", "--objects", "slow", "--trials", str(trials), "--jobs", "2"]
    return subprocess.Popen(
        [sys.executable, "-m", "tests.batch_fakes", *args, "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a shell job
    )


def _wait_for_lines(out: Path, n: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if out.exists() and out.read_text().count("\n") >= n:
            return
        time.sleep(0.05)
    raise AssertionError(f"{out} never reached {n} lines")


def _check_stopped(proc: subprocess.Popen, out: Path, code: int | None) -> list[dict]:
    _, err = proc.communicate(timeout=30)
    if code is not None:
        assert proc.returncode == code, err
        assert err.strip().splitlines()[-1].startswith("symgrasp evaluate: ")
    assert "Traceback" not in err and "leaked" not in err and "BrokenPipe" not in err
    data = out.read_text()
    records = [json.loads(line) for line in data.splitlines()]  # every line intact
    assert data.endswith("\n")
    assert [r["index"] for r in records] == list(range(len(records)))
    time.sleep(0.3)
    alive = [pid for pid in {r["pid"] for r in records} if _alive(pid)]
    assert alive == []  # no worker outlives its evaluation
    return records


def _alive(pid: int) -> bool:
    """Whether a process runs (a zombie waiting for a parent that never reaps is dead)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


@pytest.mark.slow
def test_sigterm_exits_143_with_the_lines_intact_and_a_rerun_completes(tmp_path):
    # (a stale summary symgrasp wrote is removed at the start: tests/test_atomic_outputs.py;
    # one it did not write is refused, never removed)
    out = tmp_path / "r.jsonl"
    proc = _start(out, trials=40)
    _wait_for_lines(out, 4)
    proc.send_signal(signal.SIGTERM)
    done = _check_stopped(proc, out, 128 + signal.SIGTERM)
    assert 4 <= len(done) < 40

    proc = _start(out, trials=40)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert f"{len(done)} of 40 episodes already there, {40 - len(done)} to run" in err
    records = load_records(out)
    assert [r["index"] for r in records] == list(range(40))
    assert records[: len(done)] == done
    summary = (tmp_path / "r.summary.md").read_text()
    assert summary.startswith("# Grasp-success evaluation: 40 episodes\n\nResults: `r.jsonl`, 40")


@pytest.mark.slow
def test_ctrl_c_exits_130_and_sigkill_loses_only_the_running_episodes(tmp_path):
    # 120 episodes of 0.25 s on 2 workers (15 s): a starved test process on a loaded machine
    # still signals the run before it ends (with 40, a load of 7 once let it finish first)
    out = tmp_path / "r.jsonl"
    proc = _start(out, trials=120)
    _wait_for_lines(out, 3)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
    n_int = len(_check_stopped(proc, out, 128 + signal.SIGINT))
    proc = _start(out, trials=120)
    _wait_for_lines(out, n_int + 3)
    proc.kill()  # the parent alone: its workers die with it
    n_kill = len(_check_stopped(proc, out, None))
    assert n_int + 3 <= n_kill < 120
    proc = _start(out, trials=120)
    proc.communicate(timeout=60)
    assert proc.returncode == 0 and _indices(out) == list(range(120))


@pytest.mark.slow  # seconds of worker start-ups / curves; make test-all
def test_a_second_imap_on_a_pool_runs_on_its_warm_workers():
    """The pool's workers stay for the next `imap` (the benchmark warms them first): the
    second call's items run on the same two processes, in order."""
    from symgrasp.running.workers import WorkerPool

    specs = _plan(6).episodes()
    with WorkerPool(misbehaving_runner, 2, timeout=30) as pool:
        first = list(pool.imap(specs[:2]))
        second = list(pool.imap(specs[2:]))
    assert [r["index"] for r in first + second] == list(range(6))
    assert {r["pid"] for r in second} <= {r["pid"] for r in first}
    assert len({r["pid"] for r in first}) == 2


@pytest.mark.slow  # seconds of worker start-ups / curves; make test-all
def test_a_pool_with_affinity_keeps_each_objects_episodes_on_one_worker():
    """Two objects x 3 trials of equal duration on 2 warm workers: the second worker starts
    on the other object (not the first object's second trial), each object's episodes run
    in one process, and the results come in input order."""
    from symgrasp.running.workers import WorkerPool
    from symgrasp.tasks.spec import scene_affinity

    specs = EvaluationPlan(("a", "b"), (False, False), 3, (1.0,), ("symmetry",)).episodes()
    assert [s.object for s in specs] == ["a"] * 3 + ["b"] * 3
    with WorkerPool(paced_runner, 2, timeout=30, affinity=scene_affinity) as pool:
        warm = list(pool.imap(_plan(2, "warm").episodes()))
        records = list(pool.imap(specs))
    assert len({r["pid"] for r in warm}) == 2
    assert [r["index"] for r in records] == list(range(6))
    pids = {name: {r["pid"] for r in records if r["object"] == name} for name in ("a", "b")}
    assert len(pids["a"]) == 1 and len(pids["b"]) == 1 and pids["a"] != pids["b"]
