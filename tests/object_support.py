"""Test support for the objects: a minimal world of our own (a table and one object) and
the workspace region that `sample_pose` reads."""

from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf

from symgrasp.sim import robot


@dataclass(frozen=True)
class Region:
    """A workspace rectangle on a table top at z = 0 (the interface `sample_pose` reads)."""

    x_range: tuple[float, float] = (-0.05, 0.05)
    y_range: tuple[float, float] = (-0.04, 0.04)
    table_height: float = 0.0


REGION = Region()


def world(obj, pos=None, quat=None, extra=None):
    """A table (box, top at z = 0) and the object: free, or fixed at (pos, quat)."""
    root = mjcf.RootElement(model="test")
    for key, value in robot.physics_options().items():  # step like the ADEPT-1 scene
        setattr(root.option, key, value)
    root.worldbody.add(
        "geom", name="table", type="box", size=[0.3, 0.3, 0.025], pos=[0, 0, -0.025],
        friction=[0.5, 0.005, 0.0001],
    )  # fmt: skip
    frame = root.worldbody.attach(obj.mjcf_model)
    if pos is None:
        frame.add("freejoint")
    else:
        frame.pos, frame.quat = pos, quat
    if extra is not None:
        extra(root)
    model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{obj.mjcf_model.model}/object")
    assert body >= 0
    return model, mujoco.MjData(model), body


def rotation(quat):
    """The rotation matrix (3, 3) of a unit quaternion (w, x, y, z)."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    return R.reshape(3, 3)
