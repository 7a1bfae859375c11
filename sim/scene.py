"""The simulated world: the ADEPT-1 scene plus objects, composed with dm_control.mjcf.

`build_scene` parses ``assets/adept1/scene.xml`` (robot, table, floor, lights, scene
camera), attaches every object's MJCF model with a free joint, sets the pad friction to the
episode's mu and compiles. The pads have ``priority="1"`` and the objects the default 0,
so MuJoCo takes every pad-object contact's friction from the pad alone: the sliding
friction between pad and object is exactly mu. The result is a `Scene` holding the raw
``mujoco.MjModel`` / ``mujoco.MjData`` (what mink and the renderers use) and the ids of
everything the rest of the product looks up, resolved once.

World frame: z up, the robot base at the origin; the table top is the plane
z = TABLE_HEIGHT and objects are placed in the `WORKSPACE` rectangle on it.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf
from mink.utils import get_subtree_geom_ids

from symgrasp.sim import robot
from symgrasp.sim.drop_bin import DropBin
from symgrasp.sim.errors import SimError
from symgrasp.sim.names import name_to_id, names_to_ids
from symgrasp.sim.objects import SimObject
from symgrasp.sim.poses import sample_pose
from symgrasp.sim.visual import VisualSpec

# Height of the table top above the floor [m] (table_top geom in scene.xml).
TABLE_HEIGHT = 0.5
TABLE_GEOM = "table_top"  # in scene.xml
# Torsional friction of the pads per unit mu [m]: a contact patch radius of about 5 mm, so
# that with mu = 0 the pads hold nothing at all.
PAD_TORSION_PER_MU = 0.005
PAD_ROLLING = 1e-4
# An object is at rest when, over SETTLE_WINDOW, it moved less than REST_DRIFT and turned
# less than REST_TURN (0.4 mm/s, 0.02 rad/s on average). Its pose, not its speed: a resting
# mesh with a finely faceted bottom (a superquadric, the banana's pieces) chatters in place
# at 0.03 to 0.06 rad/s with its contact set changing every step, and goes nowhere.
REST_DRIFT = 1e-4  # [m]
REST_TURN = 5e-3  # [rad]
SETTLE_WINDOW = 0.25  # [s]
# MuJoCo arena (constraints and contacts) of a scene: a base plus so much per object [MB].
ARENA_MB_BASE = 16
ARENA_MB_PER_OBJECT = 8
# Attempts at drawing non-overlapping poses for several objects before giving up.
PLACEMENT_ATTEMPTS = 200


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned rectangle on the table top where objects are placed (world frame) [m].

    The default `WORKSPACE` lies well inside the arm's reach (0.232 .. 0.800 m from the
    joint-1 axis) with room for the wrist camera's 0.08 m offset: its corners are between
    0.40 m and 0.67 m from the base.
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @property
    def x_range(self) -> tuple[float, float]:
        """(x_min, x_max) [m]."""
        return (self.x_min, self.x_max)

    @property
    def y_range(self) -> tuple[float, float]:
        """(y_min, y_max) [m]."""
        return (self.y_min, self.y_max)

    @property
    def table_height(self) -> float:
        """Height of the table top the rectangle lies on [m]."""
        return TABLE_HEIGHT

    def contains(self, xy: np.ndarray) -> bool:
        """Whether the point xy, shape (2,) [m], lies in the rectangle."""
        return bool(self.x_min <= xy[0] <= self.x_max and self.y_min <= xy[1] <= self.y_max)


WORKSPACE = Workspace(x_min=0.40, x_max=0.62, y_min=-0.25, y_max=0.25)
# The table top's extent (table_top geom in scene.xml) [m]: an object outside it has fallen.
TABLE_TOP = Workspace(x_min=0.175, x_max=0.975, y_min=-0.6, y_max=0.6)


@dataclass(frozen=True)
class SceneIds:
    """Ids in the compiled scene, resolved once (names in sim/robot.py).

    Attributes:
        arm_qpos: qpos addresses of joints 1..4, shape (4,).
        arm_dof: dof addresses of joints 1..4, shape (4,).
        arm_actuators: actuator ids of joints 1..4, shape (4,).
        gripper_actuator: actuator id of the jaw tendon servo.
        jaw_tendon: tendon id whose length is the opening [m].
        pad_geoms: geom ids of the left and right pads, shape (2,).
        tcp_site: site id of the tool centre point.
        wrist_cam: camera id of the wrist camera.
        scene_cam: camera id of the scene camera.
        table_geom: geom id of the table top.
        object_bodies: body id of each object (the body carrying its free joint), shape (K,).
        object_qpos: first qpos address of each object's free joint, shape (K,).
        object_dof: first dof address of each object's free joint, shape (K,).
        object_geoms: geom ids of each object, one array per object.
    """

    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    arm_actuators: np.ndarray
    gripper_actuator: int
    jaw_tendon: int
    pad_geoms: np.ndarray
    tcp_site: int
    wrist_cam: int
    scene_cam: int
    table_geom: int
    object_bodies: np.ndarray
    object_qpos: np.ndarray
    object_dof: np.ndarray
    object_geoms: tuple[np.ndarray, ...]

    @staticmethod
    def resolve(model: mujoco.MjModel, object_bodies: Sequence[int]) -> SceneIds:
        """Look every name up once (`symgrasp.sim.names`: an unknown name is a `SimError`).

        Args:
            model: the compiled scene.
            object_bodies: body id of each object, in scene order.
        """
        joints = names_to_ids(model, "joint", robot.ARM_JOINTS)
        bodies = np.asarray(object_bodies, dtype=int)
        free = [model.body_jntadr[b] for b in bodies]
        return SceneIds(
            arm_qpos=model.jnt_qposadr[joints].copy(),
            arm_dof=model.jnt_dofadr[joints].copy(),
            arm_actuators=names_to_ids(model, "actuator", robot.ARM_ACTUATORS),
            gripper_actuator=name_to_id(model, "actuator", robot.GRIPPER_ACTUATOR),
            jaw_tendon=name_to_id(model, "tendon", robot.JAW_TENDON),
            pad_geoms=names_to_ids(model, "geom", robot.PAD_GEOMS),
            tcp_site=name_to_id(model, "site", robot.TCP_SITE),
            wrist_cam=name_to_id(model, "camera", robot.WRIST_CAMERA),
            scene_cam=name_to_id(model, "camera", robot.SCENE_CAMERA),
            table_geom=name_to_id(model, "geom", TABLE_GEOM),
            object_bodies=bodies,
            object_qpos=model.jnt_qposadr[free].copy(),
            object_dof=model.jnt_dofadr[free].copy(),
            object_geoms=tuple(
                np.array(sorted(get_subtree_geom_ids(model, b)), dtype=int) for b in bodies
            ),
        )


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

    def settle(self, max_time: float = 2.0) -> SettleReport:
        """Step with the robot holding home until the objects are at rest.

        Args:
            max_time: longest simulated time to wait [s].

        Returns:
            Whether everything came to rest, how long it took, and what fell off.
        """
        self.data.ctrl[:] = self.home_ctrl
        window = max(1, round(SETTLE_WINDOW / self.model.opt.timestep))
        t0 = self.data.time
        at_rest = False
        before = self._object_poses()
        while not at_rest and self.data.time - t0 < max_time - 1e-9:
            for _ in range(window):
                self.step()
            now = self._object_poses()
            at_rest = _at_rest(before, now)
            before = now
        return SettleReport(
            at_rest=at_rest, time=float(self.data.time - t0), off_table=self.off_table()
        )

    def _object_poses(self) -> np.ndarray:
        """Free-joint qpos (position, quaternion) of every object, shape (K, 7)."""
        return np.array([self.data.qpos[a : a + 7] for a in self.ids.object_qpos]).reshape(-1, 7)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name (empty when there were none)."""
        numbers = self.data.warning.number  # one array read: the episode asks every step
        return {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(numbers) if n}


def _horizontal_radius(model: mujoco.MjModel, body: int, geoms: np.ndarray) -> float:
    """Radius [m] of a vertical cylinder about `body`'s origin holding all its geoms."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    offsets = data.geom_xpos[geoms] - data.xpos[body]
    return float(np.max(np.linalg.norm(offsets[:, :2], axis=1) + model.geom_rbound[geoms]))


def _unique_names(objects: Sequence[SimObject]) -> tuple[str, ...]:
    names, seen = [], {}
    for obj in objects:
        count = seen.get(obj.name, 0)
        seen[obj.name] = count + 1
        names.append(obj.name if count == 0 else f"{obj.name}_{count}")
    return tuple(names)


def _at_rest(before: np.ndarray, now: np.ndarray) -> bool:
    """Whether poses (K, 7) moved less than REST_DRIFT and turned less than REST_TURN."""
    moved = np.linalg.norm(now[:, :3] - before[:, :3], axis=1)
    dot = np.abs(np.sum(now[:, 3:] * before[:, 3:], axis=1)) / (
        np.linalg.norm(now[:, 3:], axis=1) * np.linalg.norm(before[:, 3:], axis=1)
    )
    turned = 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))
    return bool(np.all(moved < REST_DRIFT) and np.all(turned < REST_TURN))


def build_scene(
    objects: Sequence[SimObject],
    mu: float,
    seed: int,
    grip_force: float | None = None,
    visual: VisualSpec | None = None,
    drop_bin: DropBin | None = None,
    gripper: str = "jaws",
    finger_radius: float = robot.FINGER_RADIUS,
) -> Scene:
    """Compose the ADEPT-1 scene with `objects` and compile it.

    Each object gets a free joint and a rest pose in `WORKSPACE` drawn by
    `symgrasp.sim.poses.sample_pose` from one generator seeded with `seed`; several objects are
    redrawn until their bounding cylinders do not overlap. The pads' sliding friction is
    mu (torsional friction mu * PAD_TORSION_PER_MU); the objects keep their own friction,
    which decides their contact with the table.

    Args:
        objects: the objects to place (may be empty).
        mu: pad-object friction coefficient, >= 0.
        seed: seed of the pose draws.
        grip_force: squeeze force limit of each pad [N] (`robot.grip_force_limit`), or
            None for the model's own (30 N).
        visual: lights, table and object colours written into the MJCF before compiling
            (`symgrasp.sim.visual`), or None for the look of scene.xml.
        drop_bin: a bin beside the workspace (`symgrasp.sim.drop_bin`, clearing a table), or None.
        gripper: ``"jaws"`` (the model's flat pads) or ``"fingers"`` (thin cylinders of
            ``finger_radius`` [m] in their place, `robot.fit_fingers`, torsional friction
            mu x `robot.FINGER_TORSION_OF_RADIUS` x r).

    Returns:
        The compiled scene, reset (robot at home, objects at their drawn poses) but not
        settled: call `Scene.settle` before anything looks at it.

    Raises:
        SimError: mu is negative or not finite, the model does not compile, or the
            objects cannot be placed without overlapping, or grip_force is not positive.
    """
    if grip_force is not None and not (np.isfinite(grip_force) and grip_force > 0):
        raise SimError(f"grip force must be a positive force [N], got {grip_force}")
    if not np.isfinite(mu) or mu < 0:
        raise SimError(f"friction coefficient mu must be finite and >= 0, got {mu}")
    if gripper not in robot.GRIPPERS:
        raise SimError(f"gripper must be one of {', '.join(robot.GRIPPERS)}, got {gripper!r}")
    root = mjcf.from_path(str(robot.SCENE_PATH))
    torsion = PAD_TORSION_PER_MU
    if gripper == "fingers":
        torsion = robot.fit_fingers(root, finger_radius)
    for pad in robot.JAW_CONTACT_GEOMS:
        root.find("geom", pad).friction = [mu, mu * torsion, PAD_ROLLING]

    names = _unique_names(objects)
    children = []
    for obj, name in zip(objects, names, strict=True):
        child = copy.copy(obj.mjcf_model)
        child.model = name
        root.attach(child).add("freejoint")
        children.append(child)
    if visual is not None:
        visual.apply(root, children)
    if drop_bin is not None:
        drop_bin.add_to(root, TABLE_HEIGHT)
    # Several decomposed meshes resting against each other make thousands of contact
    # constraints: MuJoCo's default arena overflowed at six objects (mjWARN_CNSTRFULL).
    root.size.memory = f"{ARENA_MB_PER_OBJECT * max(1, len(objects)) + ARENA_MB_BASE}M"

    try:
        model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    except ValueError as err:
        raise SimError(f"the scene does not compile: {err}") from None
    if grip_force is not None:
        act = name_to_id(model, "actuator", robot.GRIPPER_ACTUATOR)
        model.actuator_forcerange[act] *= grip_force / robot.grip_force_limit(model)
    bodies = [name_to_id(model, "body", f"{name}/") for name in names]
    ids = SceneIds.resolve(model, bodies)

    rng = np.random.default_rng(seed)
    radii = [_horizontal_radius(model, b, g) for b, g in zip(bodies, ids.object_geoms, strict=True)]
    poses = _place(objects, radii, rng)
    scene = Scene(model, ids, names, float(mu), seed, poses)
    scene.drop_bin = drop_bin
    return scene


def _place(
    objects: Sequence[SimObject], radii: Sequence[float], rng: np.random.Generator
) -> np.ndarray:
    """Draw each object's pose in turn, redrawing one that overlaps an earlier one.

    Returns:
        Free-joint qpos (position, quaternion) of each object, shape (K, 7).
    """
    poses = np.zeros((len(objects), 7))
    for k, obj in enumerate(objects):
        for _ in range(PLACEMENT_ATTEMPTS):
            pos, quat = sample_pose(obj, rng, WORKSPACE)
            clear = all(
                np.linalg.norm(pos[:2] - poses[j, :2]) > radii[j] + radii[k] for j in range(k)
            )
            if clear:
                break
        else:
            raise SimError(
                f"cannot place {obj.name!r} without overlapping the other objects in "
                f"{PLACEMENT_ATTEMPTS} draws: the workspace is too small for {len(objects)}"
            )
        poses[k, :3] = pos
        poses[k, 3:] = np.asarray(quat) / np.linalg.norm(quat)
    return poses
