"""The Ray backend on a local Ray runtime started here (2 CPUs, no dashboard): the records
of the local pool, crash isolation, resume; without Ray, a one-line error."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys

import pytest

from symgrasp.running.batch import load_records, run_batch
from symgrasp.running.plan import EvaluationPlan
from symgrasp.tasks.errors import EvaluationError
from tests.batch_fakes import fake_runner, misbehaving_runner

# One Ray runtime (the module fixture) in one test worker: every test here in one xdist group.
pytestmark = pytest.mark.xdist_group("ray")


@pytest.fixture(scope="module")
def ray_runtime():
    """A local Ray runtime for this module's tests; `ray_map` uses it and leaves it up."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="WARNING")
    yield ray
    ray.shutdown()


def test_without_ray_the_backend_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    from symgrasp.scripts.cli import main

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    plan = EvaluationPlan(("egg",), (False,), 2, (1.0,), ("symmetry",))
    with pytest.raises(EvaluationError, match=r"pip install 'symgrasp\[ray\]'"):
        run_batch(plan.episodes(), tmp_path / "r.jsonl", runner=fake_runner, backend="ray")
    assert not (tmp_path / "r.jsonl").exists()  # refused before any file is touched
    args = ["evaluate", "--objects", "box", "--trials", "1", "--backend", "ray"]
    assert main([*args, "--out", str(tmp_path / "c.jsonl")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["symgrasp evaluate: --backend ray needs Ray: pip install 'symgrasp[ray]'"]


def test_address_needs_the_ray_backend(tmp_path, capsys):
    from symgrasp.scripts.cli import main

    args = ["evaluate", "--objects", "box", "--trials", "1", "--address", "auto"]
    assert main([*args, "--out", str(tmp_path / "c.jsonl")]) == 2
    assert capsys.readouterr().err.strip() == "symgrasp evaluate: --address needs --backend ray"


# Starting a Ray runtime costs about 20 s of CPU on this 2-core machine, a sixth of the
# fast suite: every test that needs one runs in `make test-all` (the batch semantics they
# check on Ray are checked fast on the local pool; the refusals above stay fast).
@pytest.mark.slow
def test_ray_tasks_give_the_records_and_the_file_of_the_pool(tmp_path, ray_runtime):
    plan = EvaluationPlan(("egg", "smile"), (False, True), 1, (0.5, 1.0), ("symmetry", "pca"))
    kwargs = {"jobs": 2, "progress": io.StringIO(), "runner": fake_runner}
    pool = run_batch(plan.episodes(), tmp_path / "p.jsonl", **kwargs)
    on_ray = run_batch(plan.episodes(), tmp_path / "r.jsonl", backend="ray", **kwargs)
    assert on_ray == pool and len(pool) == 8
    assert (tmp_path / "r.jsonl").read_text() == (tmp_path / "p.jsonl").read_text()
    assert ray_runtime.is_initialized()  # a runtime the caller started is left up


@pytest.mark.slow  # the fast suite checks crash records on the pool (test_batch_robustness)
def test_dead_hanging_and_raising_tasks_are_crash_records_and_the_batch_goes_on(
    tmp_path, ray_runtime
):
    names = ("ok", "segfault", "ok", "sigkill", "hang", "raise", "ok")
    plan = EvaluationPlan(names, (False,) * len(names), 1, (1.0,), ("symmetry",))
    out = tmp_path / "r.jsonl"
    records = run_batch(
        plan.episodes(),
        out,
        jobs=2,
        progress=io.StringIO(),
        runner=misbehaving_runner,
        timeout=2,
        backend="ray",
    )
    assert load_records(out) == records and [r["object"] for r in records] == list(names)
    reasons = [r.get("failure_reason") for r in records]
    died = "crash: WorkerDied: the Ray worker process died (WorkerCrashedError)"
    assert reasons[1] == reasons[3] == died
    assert reasons[4] == "crash: EpisodeTimeout: over the 2 s wall-time limit"
    assert 2.0 <= records[4]["episode_wall_s"] < 5.0  # counted from the task's start
    assert reasons[5] == "crash: ValueError: bad episode"
    ok = [r for r, name in zip(records, names, strict=True) if name == "ok"]
    assert [r["success"] for r in ok] == [i % 3 != 0 for i in (0, 2, 6)]
    assert all(r["pid"] != os.getpid() for r in ok)  # ran in Ray workers


@pytest.mark.slow  # the fast suite checks resume on the pool (test_evaluation)
def test_a_ray_rerun_resumes_the_pools_file(tmp_path, ray_runtime):
    """The pool's first 3 lines are kept (their worker pids), Ray runs the other 3."""
    plan = EvaluationPlan(("ok",), (False,), 6, (1.0,), ("symmetry",))
    out = tmp_path / "r.jsonl"
    kwargs = {"jobs": 2, "progress": io.StringIO(), "runner": misbehaving_runner}
    run_batch(plan.episodes(), out, **kwargs)
    first = out.read_text().splitlines(keepends=True)[:3]
    out.write_text("".join(first))
    progress = io.StringIO()
    records = run_batch(plan.episodes(), out, backend="ray", **{**kwargs, "progress": progress})
    assert "3 of 6 episodes already there, 3 to run" in progress.getvalue()
    assert [json.loads(line) for line in first] == records[:3]
    assert [r["index"] for r in load_records(out)] == list(range(6))
    pool_pids = {r["pid"] for r in records[:3]}
    assert not pool_pids & {r["pid"] for r in records[3:]}


def _without_wall_times(record: dict) -> dict:
    """A record without its wall times (the only fields that differ between runs)."""
    record = {k: v for k, v in record.items() if k not in ("wall_time", "episode_wall_s")}
    record["phases"] = [{k: v for k, v in p.items() if k != "wall_s"} for p in record["phases"]]
    return record


@pytest.mark.slow
def test_real_episodes_on_ray_are_those_of_the_pool(tmp_path, ray_runtime):
    """A real episode: every record field but the wall times is identical (the seeds come
    from the base seed, object, trial, condition and planner alone)."""
    plan = EvaluationPlan(("smile",), (True,), 1, (0.5,), ("symmetry",), seed=3)
    kwargs = {"jobs": 2, "progress": io.StringIO(), "timeout": 300}
    pool = run_batch(plan.episodes(), tmp_path / "p.jsonl", **kwargs)
    on_ray = run_batch(plan.episodes(), tmp_path / "r.jsonl", backend="ray", **kwargs)
    assert [r["object"] for r in pool] == ["smile"]
    assert all("crash" not in str(r.get("failure_reason")) for r in pool)
    assert [_without_wall_times(r) for r in on_ray] == [_without_wall_times(r) for r in pool]


@pytest.mark.slow
def test_sigterm_stops_a_ray_evaluation_cleanly(tmp_path):
    """SIGTERM to the command's process group (driver, local runtime, workers): exit 143,
    one line on stderr (no Ray stack dump: Ray's own handler is replaced), every line
    intact, and no worker left running."""
    pytest.importorskip("ray")
    from tests.test_batch_robustness import ROOT, _check_stopped, _wait_for_lines

    out = tmp_path / "r.jsonl"
    args = ["evaluate", "--objects", "slow", "--trials", "40", "--jobs", "2", "--backend", "ray"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "tests.batch_fakes", *args, "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    _wait_for_lines(out, 3)
    os.killpg(proc.pid, signal.SIGTERM)
    records = _check_stopped(proc, out, 128 + signal.SIGTERM)
    assert 3 <= len(records) < 40
