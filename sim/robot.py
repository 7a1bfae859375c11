"""The simulated ADEPT-1: the names in its MJCF model and its gripper read from the model.

Every joint, actuator, site and camera name of ``assets/adept1/adept1.xml`` is written here
once. The gripper's dimensions are never copied as constants: `gripper_geometry` measures
them in the compiled model (geom sizes and poses, joint ranges, actuator force limit), so
the planner always sees the gripper the physics simulates.
"""

from __future__ import annotations

import functools
import importlib.resources
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from dm_control import mjcf

from symgrasp.sim.errors import SimError
from symgrasp.sim.names import name_to_id

# The package data of `symgrasp.assets` (in a wheel, beside the code in site-packages; in
# an editable install, the checkout's assets/ folder): MuJoCo reads the files by path.
ASSETS = Path(str(importlib.resources.files("symgrasp.assets")))
ASSET_DIR = ASSETS / "adept1"
MODEL_PATH = ASSET_DIR / "adept1.xml"  # the robot alone
SCENE_PATH = ASSET_DIR / "scene.xml"  # robot, table, floor, lights, scene camera

# Arm joints in kinematic order: shoulder and elbow hinges (vertical axes), the quill
# (prismatic, positive = extended downwards [m]) and the wrist roll.
ARM_JOINTS = ("joint1", "joint2", "joint3", "joint4")
# Position actuators of the arm joints, same order; ctrl is the joint target [rad or m].
ARM_ACTUATORS = ("actuator1", "actuator2", "actuator3", "actuator4")
# The two jaw slides (0 = pad face on the quill axis, positive opens) and their coupling.
JAW_JOINTS = ("left_jaw_joint", "right_jaw_joint")
JAW_BODIES = ("left_jaw", "right_jaw")
JAW_TENDON = "jaws"  # length = opening between the pad faces [m]
GRIPPER_ACTUATOR = "gripper"  # ctrl = commanded opening [m], force limited
PAD_GEOMS = ("left_pad", "right_pad")
FINGER_GEOMS = ("left_finger_col", "right_finger_col")  # the jaws' boxes behind the pads
# Every jaw geom that touches objects, all of the model's "pad" class (priority 1): their
# sliding friction is the episode's mu (symgrasp.sim.compose), the pads' faces for a squeeze and the
# finger boxes' outer faces for an internal grasp.
JAW_CONTACT_GEOMS = PAD_GEOMS + FINGER_GEOMS
WRIST_BODY = "wrist"
TCP_SITE = "tcp"
WRIST_CAMERA = "wrist_cam"
SCENE_CAMERA = "scene_cam"  # in scene.xml only
HOME_KEY = "home"
# Stand-off of each open pad from its contact before closing [m], handed to the planner.
GRIPPER_CLEARANCE = 0.01
# The grippers a scene can carry (`fit_fingers`): the model's flat pads, or thin fingers.
GRIPPERS = ("jaws", "fingers")
FINGER_RADIUS = 0.003  # default radius of the thin fingers [m]
FINGER_RADIUS_RANGE = (0.0005, 0.0125)  # a finger radius outside it is refused [m]
# Torsional friction of a finger contact per unit mu [m], per metre of finger radius: the
# planner's default (`symgrasp.planner.fingers.TORSION_OF_RADIUS`), a contact strip about r / 3
# wide.
FINGER_TORSION_OF_RADIUS = 0.1


@functools.lru_cache(maxsize=1)
def _scene_options() -> tuple[tuple[str, object], ...]:
    return tuple(mjcf.from_path(str(SCENE_PATH)).option.get_attributes().items())


def physics_options() -> dict[str, object]:
    """The ``<option>`` attributes of the ADEPT-1 scene, as written in its XML.

    The XML (``adept1.xml``) is the one place they are written; a scratch model that must
    step like the scene (the rest-pose check of `symgrasp.sim.poses`) sets these on its own
    ``<option>``. The scene sets no ``<flag>``, so none is returned.

    Returns:
        Attribute name -> value (e.g. ``timestep``, ``integrator``, ``cone``, ``impratio``).
    """
    return dict(_scene_options())


@dataclass(frozen=True)
class GripperGeometry:
    """The parallel-jaw gripper as measured in a compiled model.

    Attributes:
        jaw_thickness: extent of a jaw along the closing axis, pad face to the back of the
            finger [m].
        jaw_depth: width of the pad face, horizontal and across the closing axis [m].
        pad_height: vertical extent of the pad face [m].
        max_opening: distance between the pad faces with the jaws fully open [m].
        grip_force: limit of the squeeze force of each pad on the object [N].
    """

    jaw_thickness: float
    jaw_depth: float
    pad_height: float
    max_opening: float
    grip_force: float


def fit_fingers(root: mjcf.RootElement, radius: float) -> float:
    """Replace the flat pads of the ADEPT-1 in an MJCF model by thin cylindrical fingers.

    Each jaw's pad becomes a vertical cylinder of ``radius`` with the pad's height and
    contact class (priority, condim, solver parameters: the same friction semantics), its
    surface touching the pad's face plane, so the tendon length stays the opening between
    the fingers' facing sides; the finger box above the pad becomes a cylinder of the same
    radius over the same height range above the pad (no second geom beside the finger's
    contact). Visual geoms follow.

    Args:
        root: the scene or robot MJCF (names of ``adept1.xml``), changed in place.
        radius: finger radius [m], within `FINGER_RADIUS_RANGE`.

    Returns:
        The fingers' torsional friction per unit mu [m] (`FINGER_TORSION_OF_RADIUS` x r),
        for the caller that sets the pads' friction.

    Raises:
        SimError: a radius outside `FINGER_RADIUS_RANGE`.
    """
    lo, hi = FINGER_RADIUS_RANGE
    if not (np.isfinite(radius) and lo <= radius <= hi):
        raise SimError(f"finger radius must be in [{lo}, {hi}] m, got {radius}")
    for pad_name, sign in zip(PAD_GEOMS, (1.0, -1.0), strict=True):
        side = pad_name.split("_")[0]
        pad = root.find("geom", pad_name)
        finger = root.find("geom", FINGER_GEOMS[PAD_GEOMS.index(pad_name)])
        pad_z, pad_half = float(pad.pos[2]), float(pad.size[2])
        finger_top = float(finger.pos[2] + finger.size[2])
        finger_half = 0.5 * (finger_top - (pad_z + pad_half))
        shapes = (
            (pad, pad_half, pad_z),
            (root.find("geom", f"{side}_pad_visual"), pad_half, pad_z),
            (finger, finger_half, finger_top - finger_half),
            (root.find("geom", f"{side}_finger_visual"), finger_half, finger_top - finger_half),
        )
        for geom, half, z in shapes:
            geom.type = "cylinder"
            geom.size = [radius, half]
            geom.pos = [0.0, sign * radius, z]
    return FINGER_TORSION_OF_RADIUS * radius


def _box_interval(model: mujoco.MjModel, data: mujoco.MjData, geom: int, axis: np.ndarray):
    """Interval (lo, hi) [m] covered by box or cylinder `geom` along the world unit vector
    `axis` (3,) (a cylinder's axis is its local z)."""
    R = data.geom_xmat[geom].reshape(3, 3)
    centre = float(data.geom_xpos[geom] @ axis)
    half = pad_half_extent(model, geom, R.T @ axis)
    return centre - half, centre + half


def pad_half_extent(model: mujoco.MjModel, geom: int, axis_local: np.ndarray) -> float:
    """Half extent [m] of box or cylinder ``geom`` along a unit vector in its own frame (3,).

    Raises:
        SimError: the geom is neither a box nor a cylinder.
    """
    size = model.geom_size[geom]
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX:
        return float(np.abs(axis_local) @ size)
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CYLINDER:
        along = abs(float(axis_local[2]))
        return float(size[0] * np.sqrt(max(0.0, 1.0 - along**2)) + size[1] * along)
    raise SimError(f"jaw geom {model.geom(geom).name!r} is neither a box nor a cylinder")


def gripper_geometry(model: mujoco.MjModel) -> GripperGeometry:
    """Measure the parallel-jaw gripper of the ADEPT-1 in a compiled model.

    The jaws are posed at their upper joint limits (fully open) in a scratch `MjData`;
    the pad faces and finger extents are then read from the box (or, with thin fingers,
    cylinder) geoms of each jaw body.

    Args:
        model: a compiled model containing the ADEPT-1 (the robot alone or a scene).

    Returns:
        The gripper's dimensions [m] and grip force limit [N].

    Raises:
        SimError: a name is missing or a jaw geom is neither a box nor a cylinder.
    """
    data = mujoco.MjData(model)
    joints = [name_to_id(model, "joint", n) for n in JAW_JOINTS]
    for j in joints:
        data.qpos[model.jnt_qposadr[j]] = model.jnt_range[j, 1]
    mujoco.mj_kinematics(model, data)

    pads = [name_to_id(model, "geom", n) for n in PAD_GEOMS]
    closing = data.xaxis[joints[0]]  # world direction in which the left jaw opens
    vertical = data.xmat[name_to_id(model, "body", WRIST_BODY)].reshape(3, 3)[:, 2]
    across = np.cross(vertical, closing)

    faces, backs = [], []
    for side, (pad, body_name) in enumerate(zip(pads, JAW_BODIES, strict=True)):
        sign = 1.0 if side == 0 else -1.0  # outward direction of this jaw along `closing`
        body = name_to_id(model, "body", body_name)
        coll = [
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] == body and (model.geom_contype[g] or model.geom_conaffinity[g])
        ]
        outward = sign * closing
        faces.append(_box_interval(model, data, pad, outward)[0])
        backs.append(max(_box_interval(model, data, g, outward)[1] for g in coll))

    jaw_thickness = min(b - f for b, f in zip(backs, faces, strict=True))
    depth = _box_interval(model, data, pads[0], across)
    height = _box_interval(model, data, pads[0], vertical)
    return GripperGeometry(
        jaw_thickness=jaw_thickness,
        jaw_depth=depth[1] - depth[0],
        pad_height=height[1] - height[0],
        max_opening=faces[0] + faces[1],
        grip_force=grip_force_limit(model),
    )


def grip_force_limit(model: mujoco.MjModel) -> float:
    """Squeeze force limit of each pad [N]: actuator force limit x gear x tendon coefficient.

    Raises:
        SimError: the gripper actuator is missing, not force limited, or the tendon does
            not couple the two jaws with equal coefficients.
    """
    act = name_to_id(model, "actuator", GRIPPER_ACTUATOR)
    if not model.actuator_forcelimited[act]:
        raise SimError(f"actuator {GRIPPER_ACTUATOR!r} has no force limit")
    tendon = name_to_id(model, "tendon", JAW_TENDON)
    adr, num = model.tendon_adr[tendon], model.tendon_num[tendon]
    coefs = model.wrap_prm[adr : adr + num]
    if num != 2 or not np.isclose(coefs[0], coefs[1]):
        raise SimError(f"tendon {JAW_TENDON!r} must couple the two jaws with equal coefficients")
    force = -model.actuator_forcerange[act, 0]  # closing is the negative direction
    return float(force * model.actuator_gear[act, 0] * coefs[0])


def gripper_from_model(model: mujoco.MjModel, clearance: float = GRIPPER_CLEARANCE):
    """The planner's description of the gripper, measured in a compiled model.

    Args:
        model: a compiled model containing the ADEPT-1.
        clearance: stand-off of each open pad from its contact before closing [m].

    Returns:
        symgrasp.planner.gripper.ParallelJawGripper in metres, or
        symgrasp.planner.fingers.ThinFingerGripper
        when the pads are cylinders (`fit_fingers`: radius and torsional friction per mu
        read from the pad geom).
    """
    from symgrasp.planner.fingers import ThinFingerGripper
    from symgrasp.planner.gripper import ParallelJawGripper

    g = gripper_geometry(model)
    pad = name_to_id(model, "geom", PAD_GEOMS[0])
    if model.geom_type[pad] == mujoco.mjtGeom.mjGEOM_CYLINDER:
        friction = model.geom_friction[pad]
        return ThinFingerGripper(
            finger_radius=float(model.geom_size[pad, 0]),
            max_opening=g.max_opening,
            clearance=clearance,
            torsion_length=float(friction[1] / friction[0]) if friction[0] > 0 else None,
        )
    return ParallelJawGripper(
        jaw_thickness=g.jaw_thickness,
        jaw_depth=g.jaw_depth,
        max_opening=g.max_opening,
        clearance=clearance,
    )
