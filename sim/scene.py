"""A compiled scene: the raw ``mujoco.MjModel`` / ``mujoco.MjData`` (what mink and the
renderers use), its ids and the objects' initial poses; reset, stepping and settling.

`symgrasp.sim.compose.build_scene` composes and compiles one. World frame: z up, the robot
base at the origin; the table top is the plane z = `TABLE_HEIGHT`
(`symgrasp.sim.workspace`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np

from symgrasp.sim import robot
from symgrasp.sim.drop_bin import DropBin
from symgrasp.sim.names import name_to_id
from symgrasp.sim.scene_ids import SceneIds
from symgrasp.sim.workspace import TABLE_HEIGHT, TABLE_TOP

# An object is at rest when, over SETTLE_WINDOW, it moved less than REST_DRIFT and turned
# less than REST_TURN (0.4 mm/s, 0.02 rad/s on average). Its pose, not its speed: a resting
# mesh with a finely faceted bottom (a superquadric, the banana's pieces) chatters in place
# at 0.03 to 0.06 rad/s with its contact set changing every step, and goes nowhere.
REST_DRIFT = 1e-4  # [m]
REST_TURN = 5e-3  # [rad]
SETTLE_WINDOW = 0.25  # [s]


@dataclass(frozen=True)
class SettleReport:
    """Outcome of `Scene.settle`.

    Attributes:
        at_rest: over the last SETTLE_WINDOW every object moved less than REST_DRIFT and
            turned less than REST_TURN.
        time: simulated time spent settling [s].
        off_table: names of objects whose centre is no longer above the table top.
    """

    at_rest: bool
    time: float
    off_table: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """At rest and nothing fell off the table."""
        return self.at_rest and not self.off_table


class Scene:
    """A compiled scene: raw MuJoCo model and data, ids, and the objects' initial poses.

    Attributes:
        model: the compiled model (``mujoco.MjModel``).
        data: its state (``mujoco.MjData``).
        ids: ids resolved once after compiling.
        names: the objects' names in scene order (their MuJoCo name prefixes).
        mu: pad-object sliding friction coefficient.
        seed: the seed the initial object poses were drawn from.
        initial_poses: each object's free-joint qpos (position, quaternion), shape (K, 7).
        drop_bin: the bin beside the workspace, or None.
        assets_key: the digest of what its renderer uploads
            (`symgrasp.sim.render.render_assets_key`) when its compiled model's cache
            knows it, else None (the renderer computes it: 10 ms).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        ids: SceneIds,
        names: tuple[str, ...],
        mu: float,
        seed: int,
        initial_poses: np.ndarray,
    ):
        self.model = model
        self.data = mujoco.MjData(model)
        self.ids = ids
        self.names = names
        self.mu = mu
        self.seed = seed
        self.initial_poses = initial_poses
        self.drop_bin: DropBin | None = None  # set by build_scene
        self.assets_key: bytes | None = None  # set by symgrasp.sim.scene_cache
        self.home_key = name_to_id(model, "key", robot.HOME_KEY)
        self.reset()

    def reset(self) -> None:
        """Robot at the home keyframe (qpos and ctrl), objects at their initial poses."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.home_key)
        for adr, pose in zip(self.ids.object_qpos, self.initial_poses, strict=True):
            self.data.qpos[adr : adr + 7] = pose
        mujoco.mj_forward(self.model, self.data)

    def place(self, k: int, pos: np.ndarray, quat: np.ndarray) -> None:
        """Give object k a new initial pose and reset the scene to it.

        Args:
            k: object index in scene order.
            pos: body position in the world, shape (3,) [m].
            quat: orientation (w, x, y, z), shape (4,).
        """
        self.initial_poses[k, :3] = pos
        self.initial_poses[k, 3:] = np.asarray(quat) / np.linalg.norm(quat)
        self.reset()

    @property
    def home_ctrl(self) -> np.ndarray:
        """The home keyframe's controls, shape (nu,)."""
        return self.model.key_ctrl[self.home_key].copy()

    def step(self, n: int = 1) -> None:
        """Advance the physics by `n` timesteps with the current controls."""
        mujoco.mj_step(self.model, self.data, nstep=n)

    def object_position(self, k: int) -> np.ndarray:
        """World position of object k's body frame, shape (3,) [m]."""
        return self.data.xpos[self.ids.object_bodies[k]].copy()

    def off_table(self) -> tuple[str, ...]:
        """Names of the objects whose centre is not above the table top."""
        return tuple(
            name
            for k, name in enumerate(self.names)
            if not TABLE_TOP.contains(self.object_position(k)[:2])
            or self.object_position(k)[2] < TABLE_HEIGHT
        )

    def settle(self, max_time: float = 2.0, no_slip: bool = True) -> SettleReport:
        """Step with the robot holding home until the objects are at rest.

        Args:
            max_time: longest simulated time to wait [s].
            no_slip: run MuJoCo's no-slip post-solver at the model's iterations; False:
                without it (restored after), for objects on a still table: it stops a
                held object's creep and costs 10 times the rest of a step on an object
                of many pieces (`symgrasp.controllers.rig.Rig.begin_phase`). Objects
                still moving after ``max_time`` without it settle again, with it, for up
                to ``max_time`` more (a lobed solid, novel3d:1018, rocks on its lobes
                without it and never comes to rest).

        Returns:
            Whether everything came to rest, how long it took, and what fell off.
        """
        self.data.ctrl[:] = self.home_ctrl
        window = max(1, round(SETTLE_WINDOW / self.model.opt.timestep))
        t0 = self.data.time
        at_rest = False
        before = self._object_poses()
        iterations = self.model.opt.noslip_iterations
        if not no_slip:
            self.model.opt.noslip_iterations = 0
        try:
            while not at_rest and self.data.time - t0 < max_time - 1e-9:
                self.step(window)
                now = self._object_poses()
                at_rest = _at_rest(before, now)
                before = now
        finally:
            self.model.opt.noslip_iterations = iterations
        if not at_rest and not no_slip:
            again = self.settle(max_time, no_slip=True)
            return replace(again, time=float(self.data.time - t0))
        return SettleReport(
            at_rest=at_rest, time=float(self.data.time - t0), off_table=self.off_table()
        )

    def _object_poses(self) -> np.ndarray:
        """Free-joint qpos (position, quaternion) of every object, shape (K, 7)."""
        return np.array([self.data.qpos[a : a + 7] for a in self.ids.object_qpos]).reshape(-1, 7)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name (empty when there were none)."""
        numbers = self.data.warning.number  # one array read: the episode asks every step
        if not numbers.any():  # the common case, without naming all of MuJoCo's warnings
            return {}
        return {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(numbers) if n}


def _at_rest(before: np.ndarray, now: np.ndarray) -> bool:
    """Whether poses (K, 7) moved less than REST_DRIFT and turned less than REST_TURN."""
    moved = np.linalg.norm(now[:, :3] - before[:, :3], axis=1)
    dot = np.abs(np.sum(now[:, 3:] * before[:, 3:], axis=1)) / (
        np.linalg.norm(now[:, 3:], axis=1) * np.linalg.norm(before[:, 3:], axis=1)
    )
    turned = 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))
    return bool(np.all(moved < REST_DRIFT) and np.all(turned < REST_TURN))
