"""What is fixed on the wrist: the camera and the pads, measured in the tcp frame once.

`Wrist.from_model` measures, on the compiled model at its reference configuration, the
wrist camera's centre and the first pad's centre in the tcp frame and the direction in
which the jaws close; `camera_over` is the one answer to "where must the tcp be for the
camera to look straight down at this point".
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from symgrasp.controllers.scara import ScaraKinematics
from symgrasp.sim.names import name_to_id
from symgrasp.sim.robot import JAW_JOINTS, PAD_GEOMS, TCP_SITE, WRIST_CAMERA


@dataclass(frozen=True)
class Wrist:
    """The wrist camera and pads in the tcp frame.

    Attributes:
        p_tcp_cam: camera centre in the tcp frame [m], shape (3,).
        p_tcp_pad: centre of the first pad in the tcp frame [m], shape (3,).
        jaw_yaw_in_tcp: direction of the jaws' closing axis in the tcp's xy plane [rad].
    """

    p_tcp_cam: np.ndarray
    p_tcp_pad: np.ndarray
    jaw_yaw_in_tcp: float

    @staticmethod
    def from_model(model: mujoco.MjModel) -> Wrist:
        """Measure the wrist of a compiled robot model (kinematics at qpos0)."""
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        tcp = name_to_id(model, "site", TCP_SITE)
        R_world_tcp = data.site_xmat[tcp].reshape(3, 3)
        p_world_tcp = data.site_xpos[tcp]
        cam = name_to_id(model, "camera", WRIST_CAMERA)
        pad = name_to_id(model, "geom", PAD_GEOMS[0])
        jaw_axis = data.xaxis[name_to_id(model, "joint", JAW_JOINTS[0])]
        jaw_in_tcp = R_world_tcp.T @ jaw_axis
        return Wrist(
            p_tcp_cam=R_world_tcp.T @ (data.cam_xpos[cam] - p_world_tcp),
            p_tcp_pad=R_world_tcp.T @ (data.geom_xpos[pad] - p_world_tcp),
            jaw_yaw_in_tcp=float(np.arctan2(jaw_in_tcp[1], jaw_in_tcp[0])),
        )

    def camera_over(self, kinematics: ScaraKinematics, p_world: np.ndarray, yaw: float):
        """Tcp position putting the camera straight above `p_world` at tcp yaw `yaw`.

        Args:
            kinematics: the arm's closed-form kinematics (tcp orientation at a yaw).
            p_world: the point to look at [m], shape (2,) or (3,) (only x, y are used).
            yaw: tcp yaw [rad].

        Returns:
            The tcp position [m], shape (3,), with the quill raised (z = kinematics.z0).
        """
        offset = kinematics.rotation(yaw) @ self.p_tcp_cam
        xy = np.asarray(p_world, dtype=float)[:2] - offset[:2]
        return np.array([xy[0], xy[1], kinematics.z0])
