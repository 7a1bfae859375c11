"""A Gymnasium environment of one grasp: the robot looks, the agent chooses the grasp.

`GraspEnv` is registered as ``symgrasp/Grasp-v0`` by ``import symgrasp`` (after gymnasium,
Gymnasium 1.x's convention) and by importing this module::

    import gymnasium, symgrasp
    gymnasium.register_envs(symgrasp)

    env = gymnasium.make("symgrasp/Grasp-v0", object="box", mu=0.5, depth=True)
    # or, importing symgrasp on the way: gymnasium.make("symgrasp:symgrasp/Grasp-v0")
    observation, info = env.reset(seed=0)
    observation, reward, terminated, truncated, info = env.step(env.action_space.sample())

Keyword arguments: the `EpisodeConfig` fields ``object``, ``size``, ``mu``, ``mass``,
``grip_force``, ``camera_error`` ((translation [m], rotation [rad]) of the wrist camera's
hand-eye error: the observation's ``T_world_cam`` is then the believed pose, not the true
one) and ``visual`` (``"random"``: a random look and a noisy, blurred wrist sensor),
defaults as in ``symgrasp episode``, and ``depth`` (add the depth image). Both adversities
are drawn per episode from the pose seed (`EpisodeConfig.adversity_seed`).

`reset` (seed s: the object on the pose of seed s, deterministic; without a seed the next
pose seed is drawn from the environment's generator) builds the scene, lets the object
settle and runs the looking phases of the grasp sequence (survey, inspect, parallax).
The observation (a Dict) is the inspection view: ``image`` the wrist camera's RGB image
(H, W, 3) uint8, ``depth`` (with ``depth=True``) its depth along the optical axis (H, W)
[m], ``intrinsics`` the camera's K (3, 3) and ``T_world_cam`` its pose (4, 4); the table
top is the plane z = `TABLE_HEIGHT`. `GraspEnv.planner_observation` makes it the
`symgrasp.planner.protocol.Observation` a `Planner` takes.

The action is a planar grasp in the table frame, Box (x, y, yaw, opening): the grasp
centre (x, y) [m] inside the workspace where objects are placed, the yaw [rad] of the
direction the jaws close in, and the opening at the contacts [m] (the grasp width: the
jaws open to it plus the gripper's clearance on each side). `step` executes it with the
controllers as an episode executes a planned grasp: the phases plan (the contacts lifted
to the heights parallax measured), pre_grasp, descend, close, lift, hold, release. Reward
1 when the episode's success criteria hold (`symgrasp.tasks.episode`: grasped,
lifted, held), else 0; the episode terminates after its one step. The observation
returned by `step` is the one `reset` returned (nothing new is rendered). When the
looking phases failed (``info["failure"]`` after `reset`), the observation is the wrist
image where the robot stopped and the step scores 0 without moving.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces

from symgrasp.controllers.sequence import LOOKING_PHASES, PHASES
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.protocol import Observation, PlanarGrasp, grasp_on_contour
from symgrasp.sim.errors import SimError
from symgrasp.sim.objects import DEFAULT_OBJECT
from symgrasp.sim.render import wrist_camera, wrist_resolution
from symgrasp.sim.robot import SCENE_PATH, gripper_from_model
from symgrasp.sim.workspace import TABLE_HEIGHT, WORKSPACE
from symgrasp.tasks import register_env
from symgrasp.tasks.episode import EpisodeConfig, EpisodeRecord, GraspEpisode

GRASP_PHASES = PHASES[PHASES.index("plan") :]
POSE_RANGE = 2.0  # bound of the camera position's coordinates in the observation [m]
FOCAL_RANGE = 100.0  # bound of the intrinsics' entries, in image sizes [px / px]


class GraspEnv(gymnasium.Env):
    """One grasp per episode (module doc).

    Args:
        object: built-in object name, ``novel:K`` or mesh path (default the box).
        size: the object's largest extent [m], or None.
        mu: pad friction, known to the planner (`planner_observation` passes it on).
        mass: the object's mass [kg], or None.
        grip_force: the pads' squeeze force limit [N], or None (30).
        camera_error: (translation [m], rotation [rad]) sizes of the wrist camera's
            hand-eye error, or None for a perfect calibration.
        visual: ``"default"`` or ``"random"`` (`EpisodeConfig.visual`).
        depth: whether the observation holds the depth image.
        motion: how the object moves (`EpisodeConfig.motion`: a belt from the reset, a push
            after the action), or None: still.
        loop: ``"open"``: the agent's grasp is executed blind; ``"closed"``: the looking
            follows the object and the grasp is tracked on the moving object as the
            episode's closed loop tracks a planned one (`symgrasp.controllers.servo`; the
            observation is then the view of the depth frame the loop measured).

    Attributes:
        gripper: the gripper in metres, measured in the compiled model.
        record: the last finished episode's `EpisodeRecord` (after `step`), else None.

    Raises:
        SimError: a bad configuration (as `EpisodeConfig`); an unknown object at `reset`.
    """

    metadata = {"render_modes": []}  # noqa: RUF012 (gymnasium's class attribute)

    def __init__(
        self,
        object: str = DEFAULT_OBJECT,
        size: float | None = None,
        mu: float = 1.0,
        mass: float | None = None,
        grip_force: float | None = None,
        camera_error: tuple[float, float] | None = None,
        visual: str = "default",
        depth: bool = False,
        motion: str | None = None,
        loop: str = "open",
    ):
        self.config = EpisodeConfig(
            object=object,
            size=size,
            mu=mu,
            mass=mass,
            grip_force=grip_force,
            camera_error=None if camera_error is None else tuple(map(float, camera_error)),
            visual=visual,
            motion=motion,
            loop=loop,
        )
        self.depth = bool(depth)
        model = mujoco.MjModel.from_xml_path(str(SCENE_PATH))
        self.gripper = gripper_from_model(model)
        width, height = wrist_resolution(model)
        # pose bounds: a rotation and the last row (entries within rounding of 1), a
        # position within POSE_RANGE of the world origin
        pose_high = np.full((4, 4), 1.0 + 1e-6)
        pose_high[:3, 3] = POSE_RANGE
        pose_low = -pose_high
        observation = {
            "image": spaces.Box(0, 255, (height, width, 3), np.uint8),
            "intrinsics": spaces.Box(0.0, FOCAL_RANGE * max(width, height), (3, 3), np.float64),
            "T_world_cam": spaces.Box(pose_low, pose_high, dtype=np.float64),
        }
        if self.depth:  # MuJoCo's depth ends at the far clipping plane
            far = float(model.vis.map.zfar * model.stat.extent)
            observation["depth"] = spaces.Box(0.0, far, (height, width), np.float32)
        self.observation_space = spaces.Dict(observation)
        widest = self.gripper.max_opening - 2 * self.gripper.clearance
        self.action_space = spaces.Box(
            low=np.array([WORKSPACE.x_min, WORKSPACE.y_min, -np.pi, 0.0], np.float32),
            high=np.array([WORKSPACE.x_max, WORKSPACE.y_max, np.pi, widest], np.float32),
            dtype=np.float32,
        )
        self.record: EpisodeRecord | None = None
        self._episode: GraspEpisode | None = None
        self._ready = False
        self._grasp: PlanarGrasp | None = None
        self._observation: dict[str, np.ndarray] | None = None

    # ------------------------------------------------------------------ gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self._close_episode()
        pose_seed = int(self.np_random.integers(2**31 - 1)) if seed is None else int(seed)
        config = dataclasses.replace(self.config, seed=pose_seed)
        self._episode = episode = GraspEpisode(config, planner=self._plan)
        self._ready = episode.start()
        sequence = episode.sequence
        depth = None
        # the observed view: the inspection's, or (closed loop) the depth frame's, at once
        view_phase = "parallax" if config.loop == "closed" else "inspect"
        for name in LOOKING_PHASES if self._ready else ():
            self._ready = sequence.run_phase(name).ok
            if name == view_phase and self._ready and self.depth:
                depth = episode.renderer.wrist_depth()  # at the view's pose
            if not self._ready:
                break
        state = sequence.state
        if state.view is not None:
            image, camera = state.view_image, state.view[1]
        else:  # the robot never saw the object whole: show where it stopped
            image, camera = episode.renderer.wrist_rgb(), wrist_camera(episode.scene)
        if self.depth and depth is None:
            depth = episode.renderer.wrist_depth()
        self._observation = {
            "image": np.ascontiguousarray(image, dtype=np.uint8),
            "intrinsics": np.array(camera.K, dtype=np.float64),
            "T_world_cam": np.array(camera.T_world_cam, dtype=np.float64),
        }
        if self.depth:
            self._observation["depth"] = np.asarray(depth, dtype=np.float32)
        self._grasp = None
        return {k: v.copy() for k, v in self._observation.items()}, self._info(
            state.failure, pose_seed
        )

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self._episode is None:
            raise SimError("call reset() before step(): one step per episode")
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (4,) or not self.action_space.contains(a):
            low, high = self.action_space.low, self.action_space.high
            raise SimError(
                f"action must be (x, y, yaw, opening) within {np.round(low, 3).tolist()} .. "
                f"{np.round(high, 3).tolist()}, got {np.asarray(action).tolist()}"
            )
        self._grasp = PlanarGrasp.from_pose(*a.astype(float), kind="action")
        episode = self._episode
        if self._ready:
            episode.run_phases(GRASP_PHASES)
        self.record = record = episode.finish()
        self._episode = None
        info = self._info(record.failure, record.config.seed)
        info["criteria"] = {name: bool(c.ok) for name, c in record.criteria.items()}
        info["success"] = bool(record.success)
        observation = {k: v.copy() for k, v in self._observation.items()}
        return observation, float(record.success), True, False, info

    def close(self) -> None:
        self._close_episode()

    # ------------------------------------------------------------------ helpers

    def planner_observation(self, observation: dict[str, np.ndarray]) -> Observation:
        """An observation of this environment as a `symgrasp.planner.protocol.Observation`
        (with this gripper, the table height and mu), for a `Planner` as the policy."""
        image = observation["image"]
        camera = PinholeCamera(
            image.shape[1], image.shape[0], observation["intrinsics"], observation["T_world_cam"]
        )
        depth = observation.get("depth")
        return Observation(image, camera, self.gripper, TABLE_HEIGHT, self.config.mu, depth)

    def _plan(self, contour, gripper, mu):
        """The episode's planner: the action's grasp on the world contour."""
        return grasp_on_contour(self._grasp, contour, gripper)

    def _info(self, failure, seed: int) -> dict[str, Any]:
        return {
            "seed": seed,
            "failure": None if failure is None else failure.kind.value,
            "failure_reason": None if failure is None else failure.text,
            "phase": None if failure is None else failure.phase,
        }

    def _close_episode(self) -> None:
        if self._episode is not None:
            self._episode.renderer.close()
            self._episode = None


register_env()
