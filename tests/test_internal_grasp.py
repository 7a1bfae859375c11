"""Internal grasps: the washer's hole takes the closed jaws, the ring's does not (planner, with
the gripper measured in the model), and an episode grasps the washer from inside: the
closed jaws go down into the hole, spread against its boundary, lift, hold and release;
the outward push holds exactly when Coulomb's law says (the finger boxes' friction is the
episode's mu)."""

import mujoco
import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.holes import find_hole_grasps
from symgrasp.planner.shapes import WASHER_INNER
from symgrasp.sim import robot
from symgrasp.sim.objects import load_object


@pytest.fixture(scope="module")
def jaws():
    return robot.gripper_from_model(mujoco.MjModel.from_xml_path(str(robot.MODEL_PATH)))


def _hole_grasps(name, jaws):
    obj = load_object(name)
    (hole,) = obj.holes
    radius = float(np.mean(np.linalg.norm(hole - hole.mean(axis=0), axis=1)))
    return find_hole_grasps(Contour.fit(hole), jaws, mu=1.0), radius


def test_the_washers_hole_takes_the_closed_jaws_and_the_rings_does_not(jaws):
    # the closed jaws: outer faces 2 x 15 mm apart plus 10 mm clearance each side, 25 mm deep
    closed = 2 * (jaws.jaw_thickness + jaws.clearance)
    assert closed == pytest.approx(0.050, abs=1e-9)
    assert jaws.jaw_depth == pytest.approx(0.025, abs=1e-9)
    corner = np.hypot(0.5 * closed, 0.5 * jaws.jaw_depth)  # 27.95 mm from the jaws' centre

    washer, r_washer = _hole_grasps("washer", jaws)
    assert r_washer == pytest.approx(WASHER_INNER * 0.039, rel=1e-3)  # 31.2 mm
    assert r_washer > corner  # the closed jaws' rectangle fits, 3.2 mm to spare
    assert len(washer) >= 8
    for g in washer:
        assert not g.compressive
        assert g.width == pytest.approx(2 * r_washer, abs=2e-4)  # a diameter, 62.4 mm
        # a flat 25 mm face in a 31.2 mm round hole rests on its two edges (sagitta 2.5 mm
        # > the 0.5 mm contact tolerance): executable on the bridge, not as planned
        assert g.executable and g.bridging, g.reason
        for ends in g.pad_contacts:
            np.testing.assert_allclose(
                np.linalg.norm(ends - np.mean(ends, axis=0), axis=1),
                0.5 * jaws.jaw_depth,
                atol=5e-4,
            )

    ring, r_ring = _hole_grasps("ring", jaws)
    assert r_ring == pytest.approx(0.021, rel=1e-3)  # 42 mm across, < 50 mm closed jaws
    assert ring and not any(g.executable for g in ring)
    assert all(g.reason.startswith("hole too narrow") for g in ring), {g.reason for g in ring}


@pytest.mark.slow
def test_an_episode_grasps_the_washer_from_inside():
    from symgrasp.tasks.episode import EpisodeConfig, run_episode

    record = run_episode(EpisodeConfig(object="washer", seed=0, grasp_mode="internal"))
    assert record.success, record.failure_reason
    assert record.grasp.expansive and record.grasp.kind == "1"
    lifted, held = record.criteria["is_lifted"], record.criteria["is_held"]
    assert lifted.value >= 0.05 and held.value < 0.005
    assert record.phases[-1]["name"] == "release" and record.phases[-1]["ok"]
    # both jaws push outwards on the hole at about the force limit / cos(theta): the flat
    # face rests on its two edges, whose normals lean theta off the closing line
    contacts = record.measured_contacts
    sin_theta = 0.0125 / (WASHER_INNER * 0.039)
    for side in ("left_force", "right_force"):
        assert contacts[side] == pytest.approx(30.0 / np.sqrt(1 - sin_theta**2), rel=0.05)
    # the edges' mean points lie sqrt(R^2 - (depth/2)^2) from the hole's centre: 57.2 mm
    # apart (measured 58.7: the pad class's soft contact lets the edges sink 0.7 mm)
    separation = np.linalg.norm(np.subtract(contacts["left_point"], contacts["right_point"])[:2])
    assert 0.0565 < separation < 0.0600


@pytest.mark.slow
@pytest.mark.parametrize(("ratio", "holds"), [(0.9, False), (1.1, True)])
def test_the_outward_push_holds_the_washer_exactly_at_the_coulomb_limit(ratio, holds):
    """0.2 kg hang on two jaws, each pushing with N = 30 N / cos(theta) on the hole's
    boundary: they hold it when 2 mu N > m g (measured: mu 0.027 drops it, 0.033 holds)."""
    from symgrasp.tasks.episode import EpisodeConfig, run_episode

    mass = 0.2
    sin_theta = 0.0125 / (WASHER_INNER * 0.039)
    normal = 30.0 / np.sqrt(1 - sin_theta**2)
    mu_limit = mass * 9.81 / (2 * normal)  # 0.0300
    config = EpisodeConfig(
        object="washer", seed=0, mu=ratio * mu_limit, mass=mass, grasp_mode="internal"
    )
    record = run_episode(config)
    assert record.grasp is not None and record.grasp.expansive
    assert record.success is holds, record.failure_reason


def _ring_png(tmp_path, outer=150.0, hole=90.0):
    import cv2

    from symgrasp.sim import synthetic as syn

    outlines = [syn.ellipse_outline((320.0, 240.0), (r, r), 0.0) for r in (outer, hole)]
    image = syn.render(outlines, [(30, 30, 200), syn.SceneStyle().table_rgb])
    path = tmp_path / "ring.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path


@pytest.mark.parametrize(
    ("mode", "outer", "holes"),
    [("external", True, False), ("internal", False, True), ("any", True, True)],
)
def test_plan_grasp_mode_picks_the_outline_the_holes_or_both(tmp_path, capsys, mode, outer, holes):
    import json

    from symgrasp.scripts.cli import main

    argv = ["plan", str(_ring_png(tmp_path)), "--json", "--jaw-depth", "8", "--grasp-mode", mode]
    assert main(argv) == 0
    (obj,) = json.loads(capsys.readouterr().out)["objects"]
    assert bool(obj["grasps"]) is outer
    assert all(g["compressive"] for g in obj["grasps"])
    assert len(obj["holes"]) == (1 if holes else 0)
    for hole in obj["holes"]:  # the 180 px hole's diameters, the jaws opening inside
        assert hole["grasps"] and all(not g["compressive"] for g in hole["grasps"])
        assert all(g["width"] == pytest.approx(180.0, abs=0.3) for g in hole["grasps"])


def test_plan_internal_grasps_are_for_flat_pads_only(tmp_path, capsys):
    from symgrasp.scripts.cli import main

    argv = ["plan", str(_ring_png(tmp_path)), "--gripper", "fingers", "--grasp-mode", "internal"]
    assert main(argv) == 2
    assert "flat pads only" in capsys.readouterr().err


def test_evaluation_plan_carries_the_gripper_and_grasp_mode_to_each_record(monkeypatch):
    import types

    from symgrasp.running.plan import EvaluationPlan
    from symgrasp.tasks import spec as one
    from symgrasp.tasks.errors import EvaluationError

    configs = []

    def run_episode(config):
        configs.append(config)
        return types.SimpleNamespace(to_dict=lambda: {"success": True, "failure_reason": None})

    monkeypatch.setattr(one, "run_episode", run_episode)
    default = EvaluationPlan(("washer",), (True,), 1, (1.0,), ("symmetry",))
    kinds = {}
    for fields in (
        {"grasp_mode": "internal"},
        {"grasp_mode": "any"},
        {"gripper": "fingers", "finger_radius": 0.004},
    ):
        plan = EvaluationPlan(("washer",), (True,), 1, (1.0,), ("symmetry",), **fields)
        (spec,) = plan.episodes()
        record = one.run_spec(spec)
        for name, value in fields.items():
            assert getattr(configs[-1], name) == value
        assert record["spec_key"] != one.spec_key(default.episodes()[0])
        kinds[record["spec_key"]] = fields
    assert len(kinds) == 3  # each setting its own key: a results file resumes the right ones
    # the defaults keep the keys of results files written before these options
    seed = one.trial_seed(0, 0)
    assert one.spec_key(default.episodes()[0]) == f"0|washer|0|{seed}|1.0|symmetry|None|None"
    with pytest.raises(EvaluationError, match="jaws only"):
        EvaluationPlan(
            ("washer",), (True,), 1, (1.0,), ("symmetry",), gripper="fingers", grasp_mode="any"
        )


def test_evaluate_command_takes_the_gripper_options(tmp_path, capsys):
    from symgrasp.scripts.cli import main

    out = str(tmp_path / "r.jsonl")
    argv = ["evaluate", "--objects", "washer", "--trials", "1", "--out", out]
    assert main([*argv, "--gripper", "fingers", "--grasp-mode", "internal"]) == 2
    assert "jaws only" in capsys.readouterr().err
    assert main([*argv, "--finger-radius", "0.05", "--gripper", "fingers"]) == 2
    assert "finger radius must be in" in capsys.readouterr().err


@pytest.mark.slow
def test_evaluate_grasps_the_washer_from_inside(tmp_path, capsys):
    import json

    from symgrasp.scripts.cli import main

    out = tmp_path / "r.jsonl"
    argv = ["evaluate", "--objects", "washer", "--trials", "1", "--grasp-mode", "internal"]
    assert main([*argv, "--out", str(out)]) == 0
    (record,) = [json.loads(line) for line in out.read_text().splitlines()]
    assert record["grasp_mode"] == "internal" and record["gripper"] == "jaws"
    assert record["grasp"]["expansive"] and record["success"], record["failure_reason"]
