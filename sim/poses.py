"""Rest poses of objects: which stable orientations MuJoCo holds, and drawing a pose.

`rest_poses.stable_quats` finds the statically stable orientations from the convex hull;
`settling_quats` keeps those that MuJoCo's soft contacts actually hold, checked in a
scratch world stepped with the ADEPT-1 scene's physics options
(`symgrasp.sim.robot.physics_options`,
read from the XML). `sample_pose` draws a pose in a workspace region from a seed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np
from dm_control import mjcf

from symgrasp.sim import robot
from symgrasp.sim.frames import lowest_offset, quat_axis_angle, rotation_matrix
from symgrasp.sim.object_geometry import (
    DEFAULT_DENSITY,
    OBJECT_FRICTION,
    ObjectGeometry,
    object_mjcf,
)

if TYPE_CHECKING:
    from symgrasp.sim.objects import SimObject

DROP_CLEARANCE = 0.0001  # gap below the lowest point of a freshly placed object [m]
SETTLE_CHECK_TIME = 0.4  # simulated time a candidate rest pose must hold [s]
SETTLE_CHECK_TILT = 2.0  # largest tilt of a pose that holds [deg]


def settling_quats(geom: ObjectGeometry, quats: np.ndarray) -> np.ndarray:
    """The rest orientations among ``quats`` (K, 4) that MuJoCo's soft contacts hold.

    A tall body on a small facet can be statically stable and still tip over on compliant
    contacts (an apple on its side). Each candidate is simulated for `SETTLE_CHECK_TIME`,
    placed `DROP_CLEARANCE` above a table of its own, with the physics options of the
    ADEPT-1 scene, and kept when it tilts less than `SETTLE_CHECK_TILT`; if none holds,
    the first is kept.

    Args:
        geom: the object's geometry.
        quats: candidate orientations (w, x, y, z), shape (K, 4), most probable first.

    Returns:
        The candidates that hold, in the same order, shape (K', 4), K' >= 1.
    """
    root = mjcf.RootElement(model="settle_check")
    for key, value in robot.physics_options().items():
        setattr(root.option, key, value)
    frames = []
    for k, quat in enumerate(quats):
        x = 0.5 * k  # copies side by side, each on its own table
        root.worldbody.add("geom", type="box", size=[0.2, 0.2, 0.01], pos=[x, 0, -0.01],
                           friction=OBJECT_FRICTION)  # fmt: skip
        frame = root.worldbody.attach(object_mjcf(f"copy{k}", geom, DEFAULT_DENSITY, (1, 1, 1, 1)))
        frame.add("freejoint")
        frames.append((x, quat))
    model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    data = mujoco.MjData(model)
    for k, (x, quat) in enumerate(frames):
        z = DROP_CLEARANCE - lowest_offset(geom.vertices, rotation_matrix(quat))
        data.qpos[7 * k : 7 * k + 7] = [x, 0.0, z, *quat]
    mujoco.mj_step(model, data, nstep=int(SETTLE_CHECK_TIME / model.opt.timestep))
    keep = []
    for k, (_, quat) in enumerate(frames):
        up_before = rotation_matrix(quat)[2]
        up_after = rotation_matrix(data.qpos[7 * k + 3 : 7 * k + 7])[2]
        keep.append(float(up_before @ up_after) > np.cos(np.radians(SETTLE_CHECK_TILT)))
    return quats[np.array(keep)] if any(keep) else quats[:1]


def sample_pose(
    obj: SimObject, rng_or_seed: int | np.random.Generator, region
) -> tuple[np.ndarray, np.ndarray]:
    """A random rest pose in a workspace region, just above the table.

    Position uniform in the region's rectangle, yaw uniform, and a resting orientation
    chosen uniformly among ``obj.rest_quats``; the lowest point of the object is
    `DROP_CLEARANCE` above the table top, so the object settles quickly.

    Args:
        obj: the object.
        rng_or_seed: a seed or a NumPy generator (the only source of randomness).
        region: the workspace region (`symgrasp.sim.workspace.WORKSPACE`): ``x_range`` and
            ``y_range`` [m] and ``table_height`` [m].

    Returns:
        pos: body position in the world, shape (3,) [m]; quat: (w, x, y, z), shape (4,).
    """
    rng = np.random.default_rng(rng_or_seed)
    x = rng.uniform(*region.x_range)
    y = rng.uniform(*region.y_range)
    yaw = rng.uniform(0.0, 2 * np.pi)
    rest = obj.rest_quats[rng.integers(len(obj.rest_quats))]
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, quat_axis_angle((0, 0, 1), yaw), rest)
    lowest = lowest_offset(obj.vertices, rotation_matrix(quat))
    return np.array([x, y, region.table_height - lowest + DROP_CLEARANCE]), quat
