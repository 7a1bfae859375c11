"""Whole episodes: success on a box, determinism, and each failure reason on purpose."""

import json

import numpy as np
import pytest

from symgrasp.controllers.failures import FailureKind
from symgrasp.planner.errors import SymgraspError
from symgrasp.planner.flat_stretch import FLAT_SIN
from symgrasp.sim.objects import load_object
from symgrasp.tasks.episode import LIFT_SUCCESS, SLIP_SUCCESS, EpisodeConfig, run_episode

BOX = EpisodeConfig(object="box", seed=0, mu=1.0)


@pytest.fixture(scope="module")
def box_run():
    """The box episode, its frames (time, phase, grasp planned) and the settled box pose."""
    frames, poses = [], []

    def on_frame(scene, phase, grasp):
        frames.append((scene.data.time, phase, grasp is not None))
        body = scene.ids.object_bodies[0]
        poses.append((scene.data.xpos[body].copy(), scene.data.xmat[body].reshape(3, 3).copy()))

    return run_episode(BOX, on_frame=on_frame), frames, poses[0]


def _without_wall_times(record: dict) -> dict:
    out = {k: v for k, v in record.items() if k != "wall_time"}
    out["phases"] = [{k: v for k, v in p.items() if k != "wall_s"} for p in record["phases"]]
    return out


def test_box_episode_succeeds_on_every_criterion(box_run):
    record = box_run[0]
    assert record.failure_reason is None
    assert record.success
    grasped, lifted, held = (record.criteria[k] for k in ("is_grasped", "is_lifted", "is_held"))
    assert grasped.ok and min(grasped.value) > 0
    assert lifted.ok and lifted.value >= LIFT_SUCCESS
    assert held.ok and held.value < SLIP_SUCCESS
    assert [p["name"] for p in record.phases] == [
        "survey", "inspect", "parallax", "plan", "pre_grasp", "descend", "close", "lift",
        "hold", "release",
    ]  # fmt: skip


def test_box_grasp_matches_the_box(box_run):
    """The planned width is the box's true extent along the grasp line (a type 1 grasp
    across a flat pair of faces, centred on them, so needing at most the faces' ripple of
    friction), and the pads touched the planned faces."""
    record, _, (p_world_box, R_world_box) = box_run
    g = record.grasp
    assert g.kind == "1" and g.mu_required < np.tan(np.arcsin(FLAT_SIN))
    corners = load_object("box").vertices @ R_world_box.T + p_world_box
    line = (g.p2_world - g.p1_world)[:2] / np.linalg.norm((g.p2_world - g.p1_world)[:2])
    along = corners[:, :2] @ line
    assert g.width == pytest.approx(along.max() - along.min(), abs=1e-3)
    # ... and it is the narrower of the box's two horizontal extents (the stable one).
    horizontal = sorted(
        np.ptp(corners[:, :2] @ axis[:2]) for axis in R_world_box.T if abs(axis[2]) < 0.5
    )
    assert g.width == pytest.approx(horizontal[0], abs=1e-3)
    contacts = record.measured_contacts
    measured = np.array([contacts["left_point"], contacts["right_point"]])[:, :2]
    # Along the grasp line the pads touched at the planned contacts (within 1 mm); across
    # it within half a pad (a flat face touches the whole pad, not one point).
    centre = g.centre[:2]
    along = np.sort((measured - centre) @ line)
    np.testing.assert_allclose(along, [-g.width / 2, g.width / 2], atol=1e-3)
    across = (measured - centre) @ np.array([-line[1], line[0]])
    assert np.all(np.abs(across) < 0.0125)
    assert contacts["left_force"] > 10 and contacts["right_force"] > 10


def test_frames_arrive_at_30_hz_through_every_phase(box_run):
    record, frames, _ = box_run
    times = np.array([t for t, _, _ in frames])
    assert np.allclose(np.diff(times), 1 / 30, atol=0.011)  # within one control period
    assert {p for _, p, _ in frames} == {p["name"] for p in record.phases} - {"plan"}
    assert not frames[0][2] and frames[-1][2]  # the grasp appears once planned


def test_record_is_json_and_deterministic(box_run):
    record = box_run[0]
    first = record.to_dict()
    again = json.loads(json.dumps(run_episode(BOX).to_dict()))
    assert _without_wall_times(again) == _without_wall_times(json.loads(json.dumps(first)))
    for key in ("object", "seed", "mu", "planner", "grasp", "measured_contacts", "success"):
        assert key in first
    assert set(first["grasp"]) >= {"kind", "mu_required", "stability", "contacts_world", "width"}


def test_object_too_wide_for_the_jaws():
    # A 90 mm sphere: 90 mm + 2 x 10 mm clearance does not fit the 100 mm opening.
    symmetry = run_episode(EpisodeConfig("sphere", size=0.09, seed=0, planner="symmetry"))
    assert not symmetry.success
    assert symmetry.failure.kind is FailureKind.NO_ACCESSIBLE_GRASP
    assert symmetry.failure.detail.startswith("best (type 1): too wide")
    pca = run_episode(EpisodeConfig("sphere", size=0.09, seed=0, planner="pca"))
    assert not pca.success
    assert pca.failure.kind is FailureKind.TOO_WIDE and pca.failure.phase == "plan"
    assert pca.failure.values["opening"] > pca.failure.values["max_opening"]
    assert [p["name"] for p in pca.phases][-1] == "plan"


def test_jaws_landing_on_the_object_are_named():
    """The principal-minor-axis baseline on the T: its outer contacts put a jaw over the
    T's bar, so the jaws come down on the object instead of beside it (on the pose of the
    evaluation's first trial)."""
    from symgrasp.tasks.spec import trial_seed

    record = run_episode(EpisodeConfig("t_shape", seed=trial_seed(0, 0), planner="pca"))
    assert not record.success
    assert record.grasp_accessible is False
    assert record.failure.kind is FailureKind.BLOCKED
    assert record.phases[-1]["name"] == "descend"


def test_physics_blow_up_is_a_failure_not_a_crash():
    def inject(scene, phase, grasp):
        if phase == "lift":
            scene.data.qvel[scene.ids.arm_dof[0]] = 1e12  # a huge shoulder velocity

    record = run_episode(BOX, on_frame=inject)
    assert not record.success
    assert record.failure.kind is FailureKind.BLOW_UP
    assert record.phases[-1]["name"] == "lift"


def test_object_off_the_table_is_a_failure():
    def push_off(scene, phase, grasp):
        if phase == "descend":
            adr = scene.ids.object_qpos[0]
            scene.data.qpos[adr : adr + 3] = (1.5, 0.0, 0.6)  # beyond the table's edge

    record = run_episode(BOX, on_frame=push_off)
    assert not record.success
    assert record.failure.kind is FailureKind.OFF_TABLE
    assert record.phases[-1]["name"] == "descend"


@pytest.mark.parametrize(
    ("config", "message"),
    [
        (dict(object="box", mu=-1.0), "mu must be a positive number"),
        (dict(object="box", planner="magic"), "unknown planner"),
        (dict(object="box", size=0.0), "size must be a positive length"),
    ],
)
def test_bad_configuration_is_a_clear_error(config, message):
    with pytest.raises(SymgraspError, match=message):
        EpisodeConfig(**config)


def test_unknown_object_is_a_clear_error():
    with pytest.raises(SymgraspError, match="unknown object"):
        run_episode(EpisodeConfig(object="no_such_thing"))


def test_command_line_prints_the_record_and_exits_0(capsys):
    from symgrasp.scripts.cli import main

    assert main(["episode", "--object", "box", "--seed", "0", "--json"]) == 0
    out, err = capsys.readouterr()
    record = json.loads(out)
    assert record["object"] == "box" and record["success"] is True
    assert "box seed 0 mu 1 symmetry: success" in err
    # A failed episode is a result: exit 0 with its record.
    assert main(["episode", "--object", "sphere", "--size", "0.09", "--json"]) == 0
    out, _ = capsys.readouterr()
    assert json.loads(out)["failure"]["kind"] == "no accessible grasp"
    # A bad argument is an error: one line, exit 2.
    assert main(["episode", "--object", "no_such_thing"]) == 2
    _, err = capsys.readouterr()
    assert err.startswith("symgrasp episode: unknown object") and err.count("\n") == 1


def test_coulomb_limit_of_the_lift_decides_drop_or_hold():
    """Two pads squeezing with F = 30 N hold a box of weight m g while 2 mu F > m g: the
    default box (60 x 45 x 35 mm at 500 kg/m^3, 47 g) needs mu > m g / (2 F) = 0.0077. At
    0.95 of that limit it stays on the table, and the record says so: the lift phase fails,
    which saw the jaws rise without it; at 1.05 it is lifted and held: the pad friction is
    the episode's mu, and the no-slip solver leaves no creep to drop it below the limit
    (measured: left behind at 0.97, held at 1.03)."""
    import mujoco

    from symgrasp.sim.robot import SCENE_PATH, grip_force_limit

    squeeze = grip_force_limit(mujoco.MjModel.from_xml_path(str(SCENE_PATH)))
    assert squeeze == pytest.approx(30.0)
    box = load_object("box")
    mu_limit = box.mass * 9.81 / (2 * squeeze)
    assert 0.005 < mu_limit < 0.01
    dropped = run_episode(EpisodeConfig(object="box", size=None, seed=0, mu=0.95 * mu_limit))
    assert not dropped.success
    # the jaws rise without it: the lift phase reports itself
    assert dropped.failure.kind is FailureKind.NOT_LIFTED and dropped.failure.phase == "lift"
    assert dropped.failure.values["rise"] < 0.01
    held = run_episode(EpisodeConfig(object="box", size=None, seed=0, mu=1.05 * mu_limit))
    assert held.success, held.failure_reason


def test_an_object_that_never_settled_is_not_scored(monkeypatch):
    # Scene.settle reports the object still moving: the robot must not start, and the
    # record fails with its own kind instead of scoring a grasp on a moving object.
    import dataclasses

    from symgrasp.sim import scene as sim_scene

    settle = sim_scene.Scene.settle
    monkeypatch.setattr(
        sim_scene.Scene,
        "settle",
        lambda self, max_time=2.0, **kw: dataclasses.replace(
            settle(self, max_time, **kw), at_rest=False
        ),
    )
    record = run_episode(EpisodeConfig(object="box", seed=0))
    assert not record.success and not record.settled
    assert record.failure.kind is FailureKind.NOT_SETTLED
    assert record.phases == ()
    assert record.to_dict()["failure"]["kind"] == "object did not settle"


def test_mass_and_grip_force_reach_the_simulation_and_the_record():
    record = run_episode(EpisodeConfig(object="box", seed=0, mu=0.5, mass=0.3, grip_force=12.0))
    d = record.to_dict()
    assert d["mass"] == pytest.approx(0.3, rel=1e-9) and d["grip_force"] == pytest.approx(12.0)
    assert record.success, record.failure_reason  # 2 mu F = 12 N > m g = 2.9 N
    with pytest.raises(SymgraspError, match="mass"):
        EpisodeConfig(object="box", mass=-1.0)


def test_a_release_that_goes_wrong_after_the_hold_does_not_fail_the_grasp(monkeypatch):
    """The box held through the hold, then the arm does not settle while putting it down:
    the episode succeeds (every criterion measured at the hold is met) and the release's
    failure stays in its phase's log; a failure before the hold still fails it."""
    from symgrasp.controllers.errors import ControlError
    from symgrasp.controllers.grasping import Grasping

    def release(self):
        raise ControlError("tracking error 7 mm after the release", FailureKind.ARM_NOT_SETTLED)

    monkeypatch.setattr(Grasping, "release", release)
    record = run_episode(BOX)
    assert record.success and record.failure is None
    assert all(c.ok for c in record.criteria.values())
    last = record.phases[-1]
    assert last["name"] == "release" and not last["ok"]
    assert last["kind"] == FailureKind.ARM_NOT_SETTLED.value
    monkeypatch.setattr(Grasping, "lift", release)
    record = run_episode(BOX)
    assert not record.success and record.failure.kind is FailureKind.ARM_NOT_SETTLED
