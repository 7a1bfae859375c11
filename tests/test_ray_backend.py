"""The Ray backend: a one-line error without Ray; with Ray, the pool's records exactly."""

from __future__ import annotations

import importlib.util
import io

import pytest

from scripts.experiments.batch import EvaluationPlan, run_batch
from scripts.experiments.errors import EvaluationError
from tests.test_evaluation import _fake_runner

HAVE_RAY = importlib.util.find_spec("ray") is not None


@pytest.mark.skipif(HAVE_RAY, reason="Ray is installed")
def test_without_ray_the_backend_says_how_to_install_it(tmp_path, capsys):
    from scripts.cli import main

    plan = EvaluationPlan(("egg",), (False,), 2, (1.0,), ("symmetry",))
    with pytest.raises(EvaluationError, match=r"pip install 'symgrasp\[ray\]'"):
        run_batch(plan.episodes(), tmp_path / "r.jsonl", runner=_fake_runner, backend="ray")
    assert not (tmp_path / "r.jsonl").exists()  # refused before any file is touched
    args = ["evaluate", "--objects", "box", "--trials", "1", "--backend", "ray"]
    assert main([*args, "--out", str(tmp_path / "c.jsonl")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["symgrasp evaluate: --backend ray needs Ray: pip install 'symgrasp[ray]'"]


def test_address_needs_the_ray_backend(tmp_path, capsys):
    from scripts.cli import main

    args = ["evaluate", "--objects", "box", "--trials", "1", "--address", "auto"]
    assert main([*args, "--out", str(tmp_path / "c.jsonl")]) == 2
    assert capsys.readouterr().err.strip() == "symgrasp evaluate: --address needs --backend ray"


def test_ray_tasks_give_the_records_of_the_pool(tmp_path):
    ray = pytest.importorskip("ray")
    plan = EvaluationPlan(("egg", "smile"), (False, True), 3, (0.5, 1.0), ("symmetry", "pca"))
    pool = run_batch(
        plan.episodes(), tmp_path / "p.jsonl", jobs=2, progress=io.StringIO(), runner=_fake_runner
    )
    try:
        on_ray = run_batch(
            plan.episodes(),
            tmp_path / "r.jsonl",
            jobs=2,
            progress=io.StringIO(),
            runner=_fake_runner,
            backend="ray",
        )
    finally:
        ray.shutdown()
    assert on_ray == pool
    assert (tmp_path / "r.jsonl").read_text() == (tmp_path / "p.jsonl").read_text()
