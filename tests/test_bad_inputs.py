"""The issue 22 probe's examples, each refused at once with one line (exit 2) or carried
to a result (exit 0), and nothing of the user's lost: bounded planning on any outline,
plug-ins that die, every option checked before the first episode, render or plan."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.spline_fit import MAX_CORNERS, MAX_FIT_POINTS, resample_closed
from symgrasp.running.clear_batch import ClearPlan
from symgrasp.running.plan import MAX_EPISODES, EvaluationPlan
from symgrasp.scripts.cli import main
from symgrasp.sim.errors import SimError
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.plugin_process import IsolatedPlugin
from tests import dying_planners


def _one_line(capsys, *fragments: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("symgrasp "), err
    for fragment in fragments:
        assert fragment in err, err
    return err


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["clear", "--seed", "-1"], "--seed: a seed is an integer from 0"),
        (["contact-sheet", "--seed", "-1"], "--seed: a seed is an integer from 0"),
        (["evaluate", "--trials", "1000000000000"], "--trials must be from 1 to 1000000"),
        (["evaluate", "--task", "clear", "--touching", "-1"], "--touching: must be a probab"),
        (["video", "--object", "box", "--resolution", "4000x3000"], "from 320x240 to 1280x960"),
        (["evaluate", "--objects", "novel:0..1000000000"], "names over 10,000 objects"),
        (["evaluate", "--jobs", "100000"], "--jobs must be from 1 to 4096"),
    ],
)
def test_an_impossible_option_is_one_line_before_any_work(argv, fragment, tmp_path, capsys):
    assert main([*argv, "--out" if argv[0] != "clear" else "--record", str(tmp_path / "o")]) == 2
    _one_line(capsys, fragment)
    assert list(tmp_path.iterdir()) == []


def test_plans_too_large_are_refused_before_they_are_built():
    with pytest.raises(EvaluationError, match="over the limit of 1,000,000"):
        EvaluationPlan(("box",) * 10, (False,) * 10, MAX_EPISODES // 10 + 1, (1.0,), ("pca",))
    with pytest.raises(EvaluationError, match="--touching must be a probability"):
        ClearPlan(1, touching=-1.0)
    with pytest.raises(EvaluationError, match="seed must be a non-negative integer"):
        ClearPlan(1, seed=-1)


def test_an_existing_video_is_kept_when_the_render_is_refused(tmp_path, capsys):
    user = tmp_path / "user.mp4"
    user.write_bytes(b"the user's video")
    argv = ["video", "--object", "box", "--out", str(user), "--resolution", "100000x100000"]
    assert main(argv) == 2
    _one_line(capsys, "video size must be even, from 320x240")
    assert user.read_bytes() == b"the user's video" and len(list(tmp_path.iterdir())) == 1


def _staircase(n: int, scale: int) -> np.ndarray:
    """The boundary of an ellipse drawn at n x n px and scaled up `scale` times without
    smoothing: a pixel staircase of steps `scale` px long."""
    img = np.zeros((n, n), np.uint8)
    cv2.ellipse(img, (n // 2, n // 2), (int(0.3 * n), int(0.18 * n)), 20, 0, 360, 255, -1)
    img = cv2.resize(img, (n * scale, n * scale), interpolation=cv2.INTER_NEAREST)
    contours, _ = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(contours, key=len)[:, 0, :].astype(float)


def test_a_pixel_staircase_is_fitted_smooth_not_with_hundreds_of_corners():
    stairs = _staircase(200, 10)  # 2000 px: 232 "corners": ~1,600 spans before the bound
    contour = Contour.fit(stairs, smoothing=1e-2)
    assert contour.n_spans == 64  # the smooth ring fit (`default_n_spans`)
    assert MAX_CORNERS < 232
    assert resample_closed(stairs, MAX_FIT_POINTS).shape == (MAX_FIT_POINTS, 2)
    length = np.linalg.norm(np.diff(np.vstack([stairs, stairs[:1]]), axis=0), axis=1).sum()
    chords = np.linalg.norm(np.diff(resample_closed(stairs, 500), axis=0), axis=1)
    assert chords.max() <= length / 500 + 1e-9  # even along the length (corners cut)


def test_the_snake_refuses_an_object_cut_by_the_border_as_the_default_does(tmp_path, capsys):
    image = np.full((240, 320, 3), 40, np.uint8)
    cv2.ellipse(image, (300, 120), (70, 40), 0, 0, 360, (230, 230, 230), -1)
    path = tmp_path / "cut.png"
    cv2.imwrite(str(path), image)
    for method in ([], ["--snake"]):
        assert main(["plan", str(path), *method]) == 2
        _one_line(capsys, "touches the image border")


def test_an_image_over_max_pixels_is_refused_from_its_header(tmp_path, capsys):
    path = tmp_path / "big.png"
    cv2.imwrite(str(path), np.zeros((1200, 1000, 3), np.uint8))
    assert main(["plan", str(path), "--max-pixels", "1000000"]) == 2
    _one_line(capsys, "1000x1200 = 1,200,000 pixels, over --max-pixels 1,000,000")


@pytest.mark.parametrize(
    ("planner", "message"),
    [
        (dying_planners.exits, "called sys.exit(3)"),
        (dying_planners.hard_exit, r"killed its process (exit status 7)"),
        (dying_planners.segfault, "killed its process (signal SIGSEGV)"),
        (dying_planners.raises, "raised RuntimeError: the plug-in's own bug"),
    ],
)
def test_a_plug_in_that_dies_in_its_process_is_a_planner_error(planner, message):
    plugin = IsolatedPlugin(lambda: planner, "dying")
    with pytest.raises(PlannerError) as err:
        plugin(None, None, 1.0)
    assert message in str(err.value)
    plugin.close()


def test_a_plug_in_keeps_its_state_in_its_process_and_a_bad_build_is_a_sim_error():
    counting = IsolatedPlugin(lambda: dying_planners.Counting(seed=10), "counting")
    assert [counting(None, None, 1.0) for _ in range(3)] == [11, 12, 13]
    counting.close()
    with pytest.raises(SimError, match=r"building it failed: planner exits called sys\.exit\(1\)"):
        IsolatedPlugin(dying_planners.ExitsWhenBuilt, "exits")


def test_the_huge_mesh_message_names_an_option_episode_has(tmp_path):
    import trimesh

    from symgrasp.sim.objects import load_object

    path = tmp_path / "mm.stl"
    trimesh.creation.box((10.0, 5.0, 4.0)).export(path)
    with pytest.raises(SimError, match=r"give --size 0\.01 \(its largest extent in metres"):
        load_object(path)


@pytest.mark.slow
def test_episode_with_a_segfaulting_plug_in_records_the_planning_failure(tmp_path, capsys):
    record = tmp_path / "r.json"
    argv = ["episode", "--object", "box", "--planner", "tests.dying_planners:segfault"]
    assert main([*argv, "--record", str(record)]) == 0
    failure = json.loads(record.read_text())["failure"]
    assert failure["kind"] == "planning failed" and failure["phase"] == "plan"
    assert "killed its process (signal SIGSEGV)" in failure["detail"]
    assert "failed in plan: planning failed" in capsys.readouterr().out
