"""Parallel-jaw gripper control: open to a width, close at the force limit, sense the pads.

The pads are the model's flat boxes or, with thin fingers (`symgrasp.sim.robot.fit_fingers`),
cylinders under the same geom names: everything here works for both. The jaw opening is
measured geometrically, as the distance between the facing sides of the two pads along the
closing axis, so it never depends on how the actuator is geared.
The map from opening to actuator command is calibrated once from the compiled model
(opening and actuator length at two jaw positions; the position actuator's ctrl is its
length target). Closing commands the fully closed opening: the actuator's force range then
limits the squeeze.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from mink.utils import get_subtree_geom_ids

from symgrasp.controllers.errors import ControlError
from symgrasp.sim.names import name_to_id, names_to_ids
from symgrasp.sim.robot import GRIPPER_ACTUATOR, JAW_BODIES, JAW_JOINTS, PAD_GEOMS, pad_half_extent


@dataclass(frozen=True)
class PadContacts:
    """Contacts between each pad and one body's subtree.

    Attributes:
        left_count: number of contacts on the left pad.
        right_count: number of contacts on the right pad.
        left_force: summed normal force on the left pad [N].
        right_force: summed normal force on the right pad [N].
        left_point: force-weighted mean contact point on the left pad, world [m], (3,),
            or None without contact.
        right_point: the same on the right pad.
    """

    left_count: int
    right_count: int
    left_force: float
    right_force: float
    left_point: np.ndarray | None
    right_point: np.ndarray | None

    @property
    def both(self) -> bool:
        """Whether both pads touch the body."""
        return self.left_count > 0 and self.right_count > 0


class GripperControl:
    """Commands and senses the parallel-jaw gripper of a compiled model."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.actuator = name_to_id(model, "actuator", GRIPPER_ACTUATOR)
        self.pads = tuple(name_to_id(model, "geom", n) for n in PAD_GEOMS)
        jaw_bodies = names_to_ids(model, "body", JAW_BODIES)
        self.jaw_geoms = tuple(
            {
                g
                for g in range(model.ngeom)
                if model.geom_bodyid[g] == b
                and (model.geom_contype[g] or model.geom_conaffinity[g])
            }
            for b in jaw_bodies
        )
        # geom id -> whether it is the left (right) pad's, either jaw's collision geoms
        self.pad_masks = tuple(_geom_mask(model, {pad}) for pad in self.pads)
        self.jaw_masks = tuple(_geom_mask(model, geoms) for geoms in self.jaw_geoms)
        self._subtrees: dict[int, np.ndarray] = {}  # body id -> its subtree's geom mask
        joints = names_to_ids(model, "joint", JAW_JOINTS)
        self._jaw_qadr = [int(model.jnt_qposadr[j]) for j in joints]
        self.ctrl_range = model.actuator_ctrlrange[self.actuator].copy()
        self.force_limit = float(np.max(np.abs(model.actuator_forcerange[self.actuator])))
        # Calibrate opening -> ctrl (actuator length target) at two jaw positions.
        data = mujoco.MjData(model)
        lo, hi = (float(v) for v in model.jnt_range[joints[0]])
        samples = []
        for q in (lo + 0.25 * (hi - lo), lo + 0.75 * (hi - lo)):
            data.qpos[self._jaw_qadr] = q
            # the positions, the jaw tendon and the actuator lengths, no collision: every
            # object of a fresh MjData sits at the origin, and colliding them all overflowed
            # the arena of a cluttered scene (mjWARN_CNSTRFULL)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_tendon(model, data)
            mujoco.mj_transmission(model, data)
            samples.append((self.width(data), float(data.actuator_length[self.actuator])))
        (w0, l0), (w1, l1) = samples
        self._ctrl_per_width = (l1 - l0) / (w1 - w0)
        self._ctrl_at_zero = l0 - self._ctrl_per_width * w0
        self.max_opening = float(
            max(self.ctrl_to_width(self.ctrl_range[0]), self.ctrl_to_width(self.ctrl_range[1]))
        )

    def width(self, data: mujoco.MjData) -> float:
        """Opening between the inner pad faces along the closing axis [m]."""
        left, right = self.pads
        R_left = data.geom_xmat[left].reshape(3, 3)
        axis = R_left[:, 1]  # the jaws close along the pads' local y (boxes or cylinders)
        gap = abs(float(axis @ (data.geom_xpos[left] - data.geom_xpos[right])))
        y = np.array([0.0, 1.0, 0.0])
        return gap - sum(pad_half_extent(self.model, pad, y) for pad in self.pads)

    def ctrl_to_width(self, ctrl: float) -> float:
        """Opening [m] that an actuator command holds."""
        return (float(ctrl) - self._ctrl_at_zero) / self._ctrl_per_width

    def width_to_ctrl(self, width: float) -> float:
        """Actuator command for an opening [m], clipped to the control range."""
        ctrl = self._ctrl_at_zero + self._ctrl_per_width * float(width)
        return float(np.clip(ctrl, *self.ctrl_range))

    def open_to(self, data: mujoco.MjData, width: float) -> None:
        """Command an opening [m]; raises ControlError beyond the maximum opening."""
        if width > self.max_opening + 1e-9:
            raise ControlError(
                f"cannot open the jaws to {width * 1e3:.1f} mm: they open at most "
                f"{self.max_opening * 1e3:.1f} mm (a command guard; planning decides too wide)"
            )
        data.ctrl[self.actuator] = self.width_to_ctrl(width)

    def close(self, data: mujoco.MjData) -> None:
        """Command the fully closed position: the actuator's force range limits the grip."""
        data.ctrl[self.actuator] = self.width_to_ctrl(0.0)

    def spread(self, data: mujoco.MjData) -> None:
        """Command the fully open position: inside a hole the actuator's force range limits
        the outward push of each pad (an expansive grasp)."""
        data.ctrl[self.actuator] = self.width_to_ctrl(self.max_opening)

    def grip_force(self, data: mujoco.MjData) -> float:
        """Squeeze force of the actuator [N] (positive when closing)."""
        return float(-data.actuator_force[self.actuator] * np.sign(self._ctrl_per_width))

    def _subtree_mask(self, body: int) -> np.ndarray:
        """Geom id -> whether it belongs to the subtree rooted at `body`, shape (ngeom,)."""
        mask = self._subtrees.get(body)
        if mask is None:
            mask = self._subtrees[body] = _geom_mask(
                self.model, get_subtree_geom_ids(self.model, body)
            )
        return mask

    def contacts(self, data: mujoco.MjData, body: int, whole_jaws: bool = False) -> PadContacts:
        """Contacts between each pad and the subtree rooted at `body` (a body id).

        Args:
            data: the running state.
            body: the object's body id.
            whole_jaws: count every collision geom of each jaw (pad and finger), as an
                internal grasp pushes outwards with the jaws' backs; else the pads only.
        """
        model = self.model
        objects = self._subtree_mask(body)
        sides = self.jaw_masks if whole_jaws else self.pad_masks
        pos = data.contact.pos
        counts, forces, points = [0, 0], [0.0, 0.0], [np.zeros(3), np.zeros(3)]
        wrench = np.zeros(6)
        for side, jaw in enumerate(sides):
            for i in _touching(data, jaw, objects):
                mujoco.mj_contactForce(model, data, int(i), wrench)
                counts[side] += 1
                forces[side] += float(wrench[0])
                points[side] += float(wrench[0]) * pos[i]
        mean = [p / f if f > 0 else None for p, f in zip(points, forces, strict=True)]
        return PadContacts(counts[0], counts[1], forces[0], forces[1], mean[0], mean[1])

    def both_touch(self, data: mujoco.MjData, body: int) -> bool:
        """Whether both pads touch the subtree rooted at `body`: ``contacts(data,
        body).both`` without the contact forces (the grip probe asks every control period
        of the lift and the hold)."""
        objects = self._subtree_mask(body)
        return all(_touching(data, pad, objects).size for pad in self.pad_masks)


def _touching(data: mujoco.MjData, jaw: np.ndarray, objects: np.ndarray) -> np.ndarray:
    """Indices of the contacts between a jaw's geoms and the object's (geom id -> bool
    masks, (ngeom,)), in contact order: a contact whose one geom is the jaw's and whose
    other (geom2 when geom1 is the jaw's) is the object's."""
    ncon = data.ncon
    g1, g2 = data.contact.geom1[:ncon], data.contact.geom2[:ncon]
    on_jaw1 = jaw[g1]
    return np.flatnonzero((on_jaw1 | jaw[g2]) & objects[np.where(on_jaw1, g2, g1)])


def _geom_mask(model: mujoco.MjModel, geoms) -> np.ndarray:
    """Geom id -> whether it is among `geoms` (ids), shape (ngeom,) bool."""
    mask = np.zeros(model.ngeom, dtype=bool)
    mask[list(geoms)] = True
    return mask
