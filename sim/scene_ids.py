"""The ids of everything in a compiled scene the rest of the product looks up, resolved
once after compiling (`SceneIds.resolve`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mink.utils import get_subtree_geom_ids

from symgrasp.sim import robot
from symgrasp.sim.names import name_to_id, names_to_ids

TABLE_GEOM = "table_top"  # in scene.xml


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
