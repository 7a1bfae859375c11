"""Planner plug-ins by name (`--planner module:attr`) and the adapters that run them.

The plug-ins live outside the project's packages (`tests/plugin_planner.py`, and a module
written into a temporary folder for the spawned-worker test) and are run by name through
the command line and the Python API: the record names them and the episode executes the
very grasp they returned.
"""

from __future__ import annotations

import json
import multiprocessing
import sys

import numpy as np
import pytest

from symgrasp.controllers.failures import FailureKind
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError, SymgraspError
from symgrasp.planner.protocol import Observation, PlanarGrasp
from symgrasp.scripts.cli import main
from symgrasp.tasks import planners, plugins
from symgrasp.tasks.episode import EpisodeConfig, run_episode
from symgrasp.tasks.planners import check_planner, make_planner, protocol_planner
from symgrasp.tasks.plugins import ContourPlugin, ViewPlanner, plugin_kind
from tests import plugin_planner
from tests.test_protocol import GRIPPER, _scene

CENTROID = "tests.plugin_planner:Centroid"


def _undirected(a: float, b: float) -> float:
    return abs((a - b + np.pi / 2) % np.pi - np.pi / 2)


def test_an_image_level_plug_in_runs_an_episode_and_its_grasp_is_executed():
    # in this process (the API); `episode` runs it in its own process (the entry-point
    # test below, and tests/test_bad_inputs.py for plug-ins that exit or crash)
    plugin_planner.PLANNED.clear()
    record = run_episode(EpisodeConfig("box", planner=CENTROID)).to_dict()
    assert record["planner"] == CENTROID
    assert record["success"] is True, record["failure_reason"]
    (planned,) = plugin_planner.PLANNED  # called once, on the inspection view
    grasp = record["grasp"]
    assert grasp["kind"] == "centroid" and grasp["width"] == pytest.approx(planned.width)
    contacts = np.array(grasp["contacts_world"])[:, :2]
    expected = np.array([planned.p1_world, planned.p2_world])
    assert min(abs(contacts - expected).max(), abs(contacts[::-1] - expected).max()) < 1e-12
    assert _undirected(grasp["closing_yaw"], planned.closing_angle) < 1e-12


def test_a_contour_level_plug_in_class_gets_the_episode_seed():
    plugin_planner.PLANNED.clear()
    record = run_episode(EpisodeConfig("box", seed=3, planner="tests.plugin_planner:SeededPca"))
    assert record.success, record.failure_reason
    ((seed, grasp),) = plugin_planner.PLANNED
    assert seed == 3 and record.grasp.kind == "pca"
    np.testing.assert_allclose(record.grasp.p1_world[:2], grasp.p1)


def test_a_plug_in_that_raises_is_a_planner_error_the_plan_phase_records():
    # a PlannerError in the plan phase is the episode's "planning failed", never a
    # traceback (symgrasp.controllers.sequence.classify)
    from symgrasp.controllers.sequence import classify

    planner = make_planner("tests.plugin_planner:broken", seed=0)
    circle = Contour.fit(np.column_stack([np.cos(t := np.linspace(0, 6.28, 200)), np.sin(t)]))
    with pytest.raises(PlannerError) as err:
        planner(circle, GRIPPER, 1.0)
    failure = classify(err.value, "plan")
    assert failure.kind is FailureKind.PLANNING and failure.phase == "plan"
    assert "broken raised ValueError: the plug-in's own bug" in failure.text


def test_the_built_in_symmetry_planner_through_the_protocol_grasps_the_box():
    # the image-level planner on the inspection image (its outline back-projected onto
    # the table: no depth in an episode), executed by the same phases
    view = ViewPlanner(protocol_planner("symmetry"), "symmetry via the protocol")
    record = run_episode(EpisodeConfig("box", seed=1), planner=view)
    assert record.success, record.failure_reason
    # planned on the outline projected onto the table, it meets the parallax contour
    # close to normal (the verdict on that contour is the record's, whatever it is)
    assert record.grasp.kind == "1" and record.grasp.mu_required < 0.1
    assert record.grasp_accessible in (True, False)
    image, camera, table_height = view.view
    assert image.shape == (camera.height, camera.width, 3) and table_height == 0.5


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("magic", "unknown planner 'magic'; choose from symmetry, .* or give module:Class"),
        ("tests.no_such_module:X", "no module named 'tests.no_such_module'"),
        ("tests.plugin_planner:Nope", "tests.plugin_planner has no attribute 'Nope'"),
        ("tests.plugin_planner:NOT_A_PLANNER", "the int 42 is not a planner"),
        ("tests.plugin_planner:", "expected module:Class or module:function"),
    ],
)
def test_a_bad_planner_name_is_a_one_line_error(name, message, capsys):
    with pytest.raises(SymgraspError, match=message):
        check_planner(name)
    for command in (["episode"], ["video", "--object", "box"]):
        assert main([*command, "--planner", name]) == 2
        _, err = capsys.readouterr()
        assert err.count("\n") == 1 and "planner" in err
    out = "/nonexistent-dir/results.jsonl"  # never written: the plan is refused first
    assert main(["evaluate", "--objects", "box", "--planner", f"pca,{name}", "--out", out]) == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and err.startswith("symgrasp evaluate:")


def test_a_module_that_fails_to_import_is_a_one_line_error(tmp_path, monkeypatch):
    (tmp_path / "bad_plugin.py").write_text("import no_such_dependency\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", list(sys.path))
    with pytest.raises(SymgraspError, match="importing bad_plugin raised ModuleNotFoundError"):
        check_planner("bad_plugin:Plan")


class _Callable:
    def __call__(self, contour, gripper, mu):
        return None


@pytest.mark.parametrize(
    ("obj", "kind"),
    [
        (plugin_planner.Centroid, "planner"),
        (plugin_planner.Centroid(), "planner"),
        (plugin_planner.nothing, "observation"),
        (plugin_planner.broken, "contour"),
        (plugin_planner.SeededPca, "contour"),
        (_Callable(), "contour"),
        (lambda a, b: None, ""),
        (42, ""),
        (object, ""),
    ],
)
def test_what_counts_as_a_plug_in(obj, kind):
    assert plugin_kind(obj) == kind


def test_the_adapters_check_what_a_plug_in_returns():
    observation = _scene(depth=False)
    with pytest.raises(PlannerError, match="returned str in its list, not a PlanarGrasp"):
        ViewPlanner(plugin_planner.confused, "confused").plan(observation)
    with pytest.raises(PlannerError, match="no view shown"):
        ViewPlanner(plugin_planner.nothing, "nothing")(None, GRIPPER, 1.0)
    circle = Contour.fit(np.column_stack([np.cos(t := np.linspace(0, 6.28, 200)), np.sin(t)]))
    weird = ContourPlugin(lambda c, g, mu: 7, "seven")
    with pytest.raises(PlannerError, match="returned int, not a Grasp, a PlanarGrasp or None"):
        weird(circle, GRIPPER, 1.0)
    planar = ContourPlugin(lambda c, g, mu: PlanarGrasp([-1.0, 0.0], [1.0, 0.0], 2.0, 0.0), "p")
    grasp = planar(circle, None, 1.0)
    assert grasp.kind == "planar" and grasp.mu_required == pytest.approx(0.0, abs=0.02)
    view = ViewPlanner(plugin_planner.nothing, "nothing")
    view.show(observation.image, observation.camera, 0.0)
    assert view(circle, GRIPPER, 1.0) is None
    assert isinstance(view.observation(GRIPPER, None), Observation)


def test_make_planner_gives_a_fresh_plug_in_per_episode():
    a = make_planner("tests.plugin_planner:SeededPca", seed=1)
    b = make_planner("tests.plugin_planner:SeededPca", seed=2)
    assert isinstance(a, ContourPlugin) and (a.planner.seed, b.planner.seed) == (1, 2)
    assert isinstance(make_planner(CENTROID, 0), ViewPlanner)


def _resolve_in_a_worker(name: str) -> str:
    return type(make_planner(name, seed=0)).__name__


def test_a_plug_in_in_the_current_directory_resolves_in_a_spawned_worker(tmp_path, monkeypatch):
    # a user's own module beside them, not in any package: `symgrasp evaluate` checks the
    # name here and its spawned workers resolve it again from the string
    (tmp_path / "my_planner.py").write_text(
        "def plan(observation):\n    return []\n", encoding="utf-8"
    )
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    assert check_planner("my_planner:plan") == "my_planner:plan"
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        assert pool.apply(_resolve_in_a_worker, ("my_planner:plan",)) == "ViewPlanner"
    assert plugins.resolve("my_planner:plan").__module__ == "my_planner"


@pytest.mark.slow
def test_evaluate_runs_a_plug_in_beside_a_built_in_in_workers(tmp_path, capsys):
    out = tmp_path / "results.jsonl"
    argv = ["evaluate", "--objects", "box", "--trials", "1", "--planner", f"{CENTROID},pca"]
    assert main([*argv, "--jobs", "2", "--out", str(out)]) == 0
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert [r["planner"] for r in records] == [CENTROID, "pca"]
    assert records[0]["grasp"]["kind"] == "centroid" and all(r["success"] for r in records)
    assert CENTROID in capsys.readouterr().out  # the summary's planner row


def test_the_readme_example_plug_in_runs_as_written():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Your own planner", 1)[1].split("\n## ", 1)[0]
    code = next(b for b in section.split("```python\n")[1:] if "class Centroid" in b)
    namespace: dict = {}
    exec(code.split("```", 1)[0], namespace)
    observation = _scene(depth=False)
    (mine,) = namespace["Centroid"]().plan(observation)
    (tested,) = plugin_planner.Centroid().plan(observation)
    np.testing.assert_allclose([mine.p1_world, mine.p2_world], [tested.p1_world, tested.p2_world])
    assert (mine.width, mine.closing_angle, mine.kind) == (
        tested.width,
        tested.closing_angle,
        "centroid",
    )


def _install_entry_point(folder, name: str, target: str) -> None:
    """A distribution's metadata in ``folder`` (a dist-info on sys.path, as pip leaves it)
    declaring the planner ``name = target`` in the ``symgrasp.planners`` group."""
    info = folder / "symgrasp_test_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: symgrasp-test-plugin\nVersion: 0.1\n"
    )
    (info / "entry_points.txt").write_text(f"[{plugins.ENTRY_POINT_GROUP}]\n{name} = {target}\n")


@pytest.mark.slow  # 9 s; the current-directory plug-in test covers the resolution
def test_an_installed_distributions_planner_is_a_plain_name_everywhere(
    tmp_path, monkeypatch, capsys
):
    """A planner declared in the symgrasp.planners entry-point group: listed, checked, run
    by `episode` in this process and by `evaluate` in spawned workers, named in the
    record; a built-in's name cannot be taken over."""
    _install_entry_point(tmp_path, "centroid", CENTROID)
    monkeypatch.syspath_prepend(str(tmp_path))
    assert planners.installed_planners() == {"centroid": CENTROID}
    assert check_planner("centroid") == "centroid"
    plugin_planner.PLANNED.clear()
    assert main(["episode", "--object", "box", "--planner", "centroid", "--json"]) == 0
    out, err = capsys.readouterr()
    record = json.loads(out)
    assert record["planner"] == "centroid" and record["success"] is True
    assert "mu 1 centroid: success" in err
    assert record["grasp"]["kind"] == "centroid"  # planned in its own process
    out = tmp_path / "r.jsonl"
    args = ["evaluate", "--objects", "box", "--trials", "1", "--planner", "centroid"]
    assert main([*args, "--out", str(out)]) == 0  # in a spawned worker (isolated)
    (line,) = [json.loads(t) for t in out.read_text().splitlines()]
    assert line["planner"] == "centroid" and line["success"] is True
    with pytest.raises(SymgraspError, match=r"choose from symmetry, .*random, centroid"):
        check_planner("magic")


def test_an_entry_point_cannot_shadow_a_built_in_planner(tmp_path, monkeypatch):
    _install_entry_point(tmp_path, "symmetry", CENTROID)
    monkeypatch.syspath_prepend(str(tmp_path))
    assert planners.installed_planners() == {}
    assert make_planner("symmetry", 0) is not None
