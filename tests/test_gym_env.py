"""The Gymnasium environment symgrasp/Grasp-v0: one look, one grasp, reward 1 if it holds."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest

from symgrasp.planner.errors import SymgraspError
from symgrasp.planner.protocol import contour_height, largest_visible
from symgrasp.sim.workspace import TABLE_HEIGHT, WORKSPACE
from symgrasp.tasks import ENV_ID, gym_env
from symgrasp.tasks.gym_env import GraspEnv
from symgrasp.tasks.planners import protocol_planner


def test_importing_the_module_registers_the_environment():
    env = gymnasium.make(ENV_ID, object="cylinder_standing", mu=0.6, mass=0.2, grip_force=12.0)
    try:
        assert isinstance(env.unwrapped, GraspEnv)
        c = env.unwrapped.config
        assert (c.object, c.mu, c.mass, c.grip_force) == ("cylinder_standing", 0.6, 0.2, 12.0)
        assert gymnasium.spec(ENV_ID).entry_point == "symgrasp.tasks.gym_env:GraspEnv"
    finally:
        env.close()
    # the module:id form imports the module on the way
    assert isinstance(gymnasium.make(f"{gym_env.__name__}:{ENV_ID}").unwrapped, GraspEnv)


@pytest.mark.parametrize(
    "code",
    [
        "import gymnasium\nenv = gymnasium.make('symgrasp:symgrasp/Grasp-v0', object='box')",
        pytest.param(
            "import gymnasium, symgrasp\ngymnasium.register_envs(symgrasp)\n"
            "env = gymnasium.make('symgrasp/Grasp-v0', object='box')",
            marks=pytest.mark.slow,
        ),
        pytest.param(
            "import symgrasp, gymnasium\nsymgrasp.register_envs()\n"
            "env = gymnasium.make('symgrasp/Grasp-v0', object='box')",
            marks=pytest.mark.slow,
        ),
    ],
)
def test_a_fresh_interpreter_makes_the_env_the_gymnasium_way(code):
    """Gymnasium 1.x's conventions, each in a new process: ``make("symgrasp:...")``
    imports symgrasp on the way, ``register_envs(symgrasp)`` after importing both, or
    `symgrasp.register_envs` when symgrasp was imported first."""
    import subprocess
    import sys

    check = "\nassert type(env.unwrapped).__name__ == 'GraspEnv'\nprint(env.spec.id)"
    out = subprocess.run(
        [sys.executable, "-c", code + check], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "symgrasp/Grasp-v0"


def test_spaces_are_the_wrist_view_and_a_grasp_in_the_workspace():
    env = GraspEnv(depth=True)
    obs_space, act = env.observation_space, env.action_space
    assert obs_space["image"].shape == (480, 640, 3) and obs_space["image"].dtype == np.uint8
    assert obs_space["depth"].shape == (480, 640) and set(obs_space) == {
        "image",
        "depth",
        "intrinsics",
        "T_world_cam",
    }
    np.testing.assert_allclose(act.low[:2], [WORKSPACE.x_min, WORKSPACE.y_min], rtol=1e-6)
    np.testing.assert_allclose(act.high[:2], [WORKSPACE.x_max, WORKSPACE.y_max], rtol=1e-6)
    widest = env.gripper.max_opening - 2 * env.gripper.clearance
    assert act.high[3] == pytest.approx(widest) and act.low[3] == 0.0
    assert "depth" not in GraspEnv().observation_space.spaces


def test_a_bad_configuration_is_a_clear_error():
    with pytest.raises(SymgraspError, match="mu must be a positive number"):
        GraspEnv(mu=-1.0)


def test_the_symmetry_planner_as_a_policy_is_rewarded_and_reset_is_deterministic():
    env = GraspEnv(object="box", depth=True)
    obs, info = env.reset(seed=4)
    assert info == {"seed": 4, "failure": None, "failure_reason": None, "phase": None}
    assert obs in env.observation_space
    again, _ = env.reset(seed=4)
    for key in obs:
        np.testing.assert_array_equal(obs[key], again[key])
    observation = env.planner_observation(obs)
    assert observation.mu == 1.0 and observation.table_height == TABLE_HEIGHT
    action = protocol_planner("symmetry").plan(observation)[0].pose
    after, reward, terminated, truncated, info = env.step(action)
    assert (reward, terminated, truncated) == (1.0, True, False), info["failure_reason"]
    assert info["success"] and all(info["criteria"].values())
    np.testing.assert_array_equal(after["image"], obs["image"])
    record = env.record
    assert record.config.seed == 4 and record.grasp.kind == "action"
    np.testing.assert_allclose(record.grasp.centre[:2], action[:2], atol=1e-6)
    assert record.grasp.width == pytest.approx(action[3], abs=1e-6)
    assert [p["name"] for p in record.phases][-1] == "release"
    # the depth image puts the outline where parallax measured it (the box's top)
    height = contour_height(observation, largest_visible(observation))
    assert height == pytest.approx(record.contour_height, abs=0.002)
    assert height > TABLE_HEIGHT + 0.02
    env.close()


def test_a_grasp_beside_the_object_scores_zero_and_bad_actions_are_refused():
    env = GraspEnv(object="box")
    with pytest.raises(SymgraspError, match="call reset"):
        env.step(env.action_space.sample())
    env.reset(seed=0)
    with pytest.raises(SymgraspError, match=r"action must be \(x, y, yaw, opening\)"):
        env.step(np.array([0.0, 0.0, 0.0, 0.02]))  # outside the workspace
    with pytest.raises(SymgraspError, match="action must be"):
        env.step(np.array([0.5, 0.0, 0.0]))
    # the object is near y = -0.11 on seed 0: close the jaws on the far side of the table
    far = np.array([WORKSPACE.x_max, WORKSPACE.y_max, 0.0, 0.03], np.float32)
    _, reward, terminated, _, info = env.step(far)
    assert reward == 0.0 and terminated and not info["success"]
    assert info["failure"] == "missed" and info["phase"] == "close"
    assert env.record.gallery is not None and env.record.gallery.frame_phase == "close"
    with pytest.raises(SymgraspError, match="call reset"):
        env.step(far)  # one step per episode
    env.close()


def _angle_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    cos_angle = (np.trace(R_a.T @ R_b) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(cos_angle, -1, 1))))


def test_camera_error_and_visual_are_keyword_arguments():
    from symgrasp.sim.render import wrist_camera

    env = GraspEnv(object="box", camera_error=(0.002, np.deg2rad(1.0)), visual="random")
    assert env.config.camera_error == (0.002, np.deg2rad(1.0))
    assert env.config.visual == "random"
    obs, info = env.reset(seed=4)
    assert info["failure"] is None, info["failure_reason"]
    plain_env = GraspEnv(object="box")
    plain, _ = plain_env.reset(seed=4)
    # Every looking view has the same camera orientation (quill raised, one yaw): without
    # an error the observed orientation is the camera's now; with one it is 1 degree off.
    now = wrist_camera(plain_env._episode.scene).T_world_cam[:3, :3]
    assert _angle_deg(plain["T_world_cam"][:3, :3], now) < 0.02
    now = wrist_camera(env._episode.scene).T_world_cam[:3, :3]
    assert _angle_deg(obs["T_world_cam"][:3, :3], now) == pytest.approx(1.0, abs=0.02)
    # The random look: the image differs from the default look's under the same seed.
    assert np.abs(obs["image"].astype(int) - plain["image"]).mean() > 5
    env.close()
    plain_env.close()


@pytest.mark.slow
def test_gymnasiums_environment_checker_passes():
    # every warning of the checker is an error here ("obs not within the observation
    # space", "observations share an object", ...) but one: the action is a grasp in
    # workspace metres and radians by design, not a normalised [-1, 1] box
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(ENV_ID, object="box", depth=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space")
        check_env(env.unwrapped)
    env.close()


def test_a_moving_object_in_the_env():
    """``motion`` reaches the episode: on a belt the object has moved by the time the
    inspection view is handed to the agent; a bad motion is the config's one-line error."""
    env = GraspEnv(object="box", motion="conveyor:0.05,0")
    env.reset(seed=0)
    episode = env._episode
    assert episode.dynamics is not None and episode.dynamics.motion.motion.kind == "conveyor"
    assert episode.scene.model.geom_surfacevel[episode.dynamics.motion.table, 0] == 0.05
    with pytest.raises(SymgraspError, match="--motion must be"):
        GraspEnv(motion="spin")


@pytest.mark.slow
def test_the_closed_loop_in_the_env_grasps_on_a_belt():
    """``loop="closed"``: the symmetry planner's grasp on the observed view is tracked on the
    box the belt carries (rewarded); the observation is the depth frame's view, its depth
    taken at the same instant (the box's top where the loop measured the contour)."""
    env = GraspEnv(object="box", motion="conveyor:0.04,0.02", loop="closed", depth=True)
    obs, info = env.reset(seed=0)
    assert info["failure"] is None and obs in env.observation_space
    observation = env.planner_observation(obs)
    height = contour_height(observation, largest_visible(observation))
    assert height > TABLE_HEIGHT + 0.02
    action = protocol_planner("symmetry").plan(observation)[0].pose
    _, reward, _, _, info = env.step(action)
    assert reward == 1.0, info["failure_reason"]
    assert env.record.to_dict()["tracking"]["error_mm"] < 3.0
    env.close()
