"""What the pads touched in 3-D and how a grasp let go: measured, for the record.

`GripProbe.sample` runs after every control period (the episode's monitor). At the first
period of the lift (the jaws have just closed) it keeps, for each pad, the contact's
outward normal of the object (force-weighted over the pad's contacts, MuJoCo's contact
frame turned to point from the object into the pad) and

- ``tilt``: its angle from the closing line (the horizontal direction from the object to
  that pad) in 3-D [rad], 0 for a vertical face squarely under the pad;
- ``elevation``: asin of its z component [rad]: > 0 the surface faces up (the squeeze
  pushes the object down), < 0 it faces down (the squeeze pushes it up);
- ``z``: the contact's height [m] (force-weighted), and the normal force [N].

with the pads' band (bottom and top z [m]), the perceived height of the extremal contour
at the two planned contacts, each pad's contact spread (the largest distance between its
contact points [m]: a face held over a patch, or a point) and the weight's moment arm
about the contacts' line: the true centre of mass's horizontal distance from it (the
simulation's, for the diagnosis only) and the planner's estimate (the area centroid of
the contour it planned on) [m]. During the lift and the hold it follows the
object's pose in the tcp frame and ends at the first period either pad lost the object
for good (for `LOST_PERIODS` periods running: a contact that flickers is not a loss), or
at the end of the hold: the `GripEvent`, classified (`EVENT_KINDS`) by how the object had
moved relative to the pads since the close, when the loss began.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from mink.utils import get_subtree_geom_ids

from symgrasp.controllers.grasping import HOLD_TIME
from symgrasp.controllers.rig import CONTROL_DT, Rig
from symgrasp.controllers.state import SequenceState
from symgrasp.planner.shapes import polygon_centroid

# How a grasp let go (or did not), in the order `classify_event` tests them.
EVENT_KINDS = (
    "held",  # both pads on the object to the end of the hold, slip under SLIP_EVENT
    "turned",  # rotated about the closing line by more than TURN_EVENT (weight's moment)
    "tipped",  # rotated about the other axes by more than TURN_EVENT (contacts at two heights)
    "slid down",  # moved down relative to the pads by more than SLIP_EVENT (weight > friction)
    "squeezed up",  # moved up relative to the pads by more than SLIP_EVENT (a down-facing slope)
    "squeezed out",  # lost without either: pushed out along the pad faces
)
TURN_EVENT = np.deg2rad(15.0)  # [rad]
LOST_PERIODS = 10  # control periods without both pads' contact that make a loss
SLIP_EVENT = 0.003  # [m]


@dataclass(frozen=True)
class PadNormal:
    """One pad's contact at the close (module doc): outward normal (3,), tilt and elevation
    [rad], height [m], normal force [N]."""

    normal: np.ndarray
    tilt: float
    elevation: float
    z: float
    force: float

    def to_dict(self) -> dict:
        return {
            "normal": [float(v) for v in self.normal],
            "tilt": float(self.tilt),
            "elevation": float(self.elevation),
            "z": float(self.z),
            "force": float(self.force),
        }


@dataclass(frozen=True)
class GripEvent:
    """How the grasp ended (`EVENT_KINDS`) and the motion relative to the pads then.

    Attributes:
        kind: one of `EVENT_KINDS`.
        phase: the phase it happened in ("lift" or "hold").
        time: simulated time since the lift began [s].
        rise: the tcp's rise since the close [m].
        dz: the object's vertical displacement relative to the pads [m].
        turn: its rotation about the closing line [rad]; tip: about the other axes [rad].
    """

    kind: str
    phase: str
    time: float
    rise: float
    dz: float
    turn: float
    tip: float

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "phase": self.phase,
            "time": float(self.time),
            "rise": float(self.rise),
            "dz": float(self.dz),
            "turn": float(self.turn),
            "tip": float(self.tip),
        }


def classify_event(lost: bool, turn: float, tip: float, dz: float, slip: float) -> str:
    """The `EVENT_KINDS` name of a relative motion: turn and tip [rad], the vertical
    displacement dz and the largest displacement slip [m] relative to the pads."""
    if not lost and slip < SLIP_EVENT and max(turn, tip) < TURN_EVENT:
        return "held"
    if turn >= TURN_EVENT:
        return "turned"
    if tip >= TURN_EVENT:
        return "tipped"
    if dz <= -SLIP_EVENT:
        return "slid down"
    if dz >= SLIP_EVENT:
        return "squeezed up"
    return "squeezed out" if lost else "slid down"


def pad_normal(outward: np.ndarray, towards_pad: np.ndarray, z: float, force: float) -> PadNormal:
    """A contact's `PadNormal` from its outward normal (3,) and the horizontal unit
    direction from the object to the pad (3,)."""
    n = np.asarray(outward, float) / np.linalg.norm(outward)
    tilt = float(np.arccos(np.clip(n @ np.asarray(towards_pad, float), -1.0, 1.0)))
    return PadNormal(n, tilt, float(np.arcsin(np.clip(n[2], -1.0, 1.0))), z, force)


class GripProbe:
    """Follows one grasp from the close to the end of the hold (module doc).

    Args:
        rig: the robot on the scene (its phase, tcp and gripper).
        state: the sequence's state (the planned grasp, the tcp height of the grasp).
        body: the object's body id.
        pad_height: the pads' vertical extent [m].
    """

    def __init__(
        self,
        rig: Rig,
        state: SequenceState,
        body: int,
        pad_height: float,
        planned_centroid: Callable[[], np.ndarray],
    ):
        self.rig, self.state, self.body = rig, state, body
        self.planned_centroid = planned_centroid
        self.pad_height = pad_height
        model = rig.model
        self.object_geoms = set(get_subtree_geom_ids(model, body))
        self.pads: list[PadNormal | None] | None = None
        self.pad_band: tuple[float, float] | None = None
        self.spread: list[float] = [0.0, 0.0]
        self.arms: tuple[float, float] | None = None  # (true, planned) moment arm [m]
        self.event: GripEvent | None = None
        self._start: tuple | None = None
        self._hold_start: float | None = None
        self._lost: tuple[GripEvent, int] | None = None  # the loss begun, periods since
        self._slip = 0.0

    @classmethod
    def of_episode(cls, episode, rig: Rig) -> GripProbe:
        """The probe of a `symgrasp.tasks.episode.GraspEpisode` on its rig (the planner's
        centre of mass: the area centroid of its world contour)."""
        state = episode.sequence.state
        centroid = lambda: polygon_centroid(episode.sequence.looking.world_contour()[:, :2])  # noqa: E731
        return cls(rig, state, episode.body, episode.sequence.setup.pad_height, centroid)

    def _relative(self) -> tuple[np.ndarray, np.ndarray]:
        T = self.rig.T_world_tcp
        R = T[:3, :3].T @ self.rig.data.xmat[self.body].reshape(3, 3)
        return T[:3, :3].T @ (self.rig.data.xpos[self.body] - T[:3, 3]), R

    def _closing_line(self) -> np.ndarray:
        """Unit horizontal direction from the left pad to the right pad (world)."""
        left, right = self.rig.gripper.pads
        d = self.rig.data.geom_xpos[right] - self.rig.data.geom_xpos[left]
        d[2] = 0.0
        return d / np.linalg.norm(d)

    def _contacts(self) -> list[PadNormal | None]:
        data, model = self.rig.data, self.rig.model
        line = self._closing_line()
        sums = [np.zeros(3), np.zeros(3)]
        zs, forces = [0.0, 0.0], [0.0, 0.0]
        points: list[list[np.ndarray]] = [[], []]
        wrench = np.zeros(6)
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            for side, pad in enumerate(self.rig.gripper.pads):
                if pad not in (g1, g2) or (g2 if g1 == pad else g1) not in self.object_geoms:
                    continue
                mujoco.mj_contactForce(model, data, i, wrench)
                frame_normal = np.asarray(c.frame[:3])  # from geom1 to geom2
                outward = frame_normal if g1 != pad else -frame_normal
                sums[side] += wrench[0] * outward
                zs[side] += wrench[0] * float(c.pos[2])
                forces[side] += float(wrench[0])
                points[side].append(np.array(c.pos))
        self.spread = [_spread(p) for p in points]
        out = []
        for side, sign in ((0, -1.0), (1, 1.0)):
            if forces[side] <= 0 or np.linalg.norm(sums[side]) == 0:
                out.append(None)
                continue
            out.append(pad_normal(sums[side], sign * line, zs[side] / forces[side], forces[side]))
        return out

    def sample(self) -> None:
        """One control period (module doc); does nothing outside the lift and the hold."""
        phase = self.rig.phase
        if phase not in ("lift", "hold") or self.event is not None:
            return
        if self._start is None:
            self.pads = self._contacts()
            self.arms = self._arms()
            z = float(self.rig.data.geom_xpos[self.rig.gripper.pads[0]][2])
            self.pad_band = (z - 0.5 * self.pad_height, z + 0.5 * self.pad_height)
            p, R = self._relative()
            self._start = (self.rig.data.time, self.rig.tcp[0][2], p, R, self._closing_line())
            return
        t0, z0, p0, R0, line = self._start
        p, R = self._relative()
        self._slip = max(self._slip, float(np.linalg.norm(p - p0)))
        both = self.rig.gripper.both_touch(self.rig.data, self.body)
        now = self.rig.data.time
        if phase == "hold" and self._hold_start is None:
            self._hold_start = now
        end = phase == "hold" and now >= self._hold_start + HOLD_TIME - 1.5 * CONTROL_DT
        if both:
            self._lost = None
        elif self._lost is None:
            self._lost = (self._event(phase, t0, z0, p, p0, R @ R0.T, line, lost=True), 0)
        else:
            self._lost = (self._lost[0], self._lost[1] + 1)
        if self._lost is not None and (self._lost[1] + 1 >= LOST_PERIODS or end):
            self.event = self._lost[0]
        elif end:
            self.event = self._event(phase, t0, z0, p, p0, R @ R0.T, line, lost=False)

    def _arms(self) -> tuple[float, float] | None:
        """(true, planned) horizontal distance of the centre of mass from the line through
        the two pads' contacts [m], or None without both contacts."""
        if self.pads is None or any(p is None for p in self.pads):
            return None
        c = self.rig.gripper.contacts(self.rig.data, self.body)
        if c.left_point is None or c.right_point is None:
            return None
        a, b = c.left_point[:2], c.right_point[:2]
        true = _line_distance(self.rig.data.xipos[self.body][:2], a, b)
        return true, _line_distance(self.planned_centroid(), a, b)

    def _event(self, phase, t0, z0, p, p0, dR, line, lost: bool) -> GripEvent:
        T = self.rig.T_world_tcp
        dz = float((T[:3, :3] @ (p - p0))[2])
        rotvec = _rotation_vector(T[:3, :3] @ dR @ T[:3, :3].T)
        turn = abs(float(rotvec @ line))
        tip = float(np.linalg.norm(rotvec - (rotvec @ line) * line))
        kind = classify_event(lost, turn, tip, dz, self._slip)
        rise = float(self.rig.tcp[0][2] - z0)
        return GripEvent(kind, phase, float(self.rig.data.time - t0), rise, dz, turn, tip)

    def to_dict(self) -> dict | None:
        """The record's ``grip`` entry, or None when the jaws never closed."""
        if self.pads is None:
            return None
        st = self.state
        event = self.event or (None if self._lost is None else self._lost[0])
        contour_z = None if st.grasp is None else [float(st.grasp.p1_world[2]),
                                                   float(st.grasp.p2_world[2])]  # fmt: skip
        return {
            "pads": [None if p is None else p.to_dict() for p in self.pads],
            "pad_band": [float(v) for v in self.pad_band],
            "spread": [float(v) for v in self.spread],
            "arm_true": None if self.arms is None else float(self.arms[0]),
            "arm_planned": None if self.arms is None else float(self.arms[1]),
            "contour_z": contour_z,
            "event": None if event is None else event.to_dict(),
        }


def _spread(points: list[np.ndarray]) -> float:
    """Largest distance between any two of the points [m] (0 for fewer than two)."""
    if len(points) < 2:
        return 0.0
    p = np.asarray(points)
    return float(np.max(np.linalg.norm(p[:, None] - p[None], axis=-1)))


def _line_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance of the point p from the line through a and b (all (2,)) [units]."""
    d = np.asarray(b, float) - np.asarray(a, float)
    r = np.asarray(p, float)[:2] - np.asarray(a, float)
    return float(abs(d[0] * r[1] - d[1] * r[0]) / np.linalg.norm(d))


def _rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis x angle [rad]) of a rotation matrix (3, 3)."""
    angle = float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))
    if angle < 1e-9:
        return np.zeros(3)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    norm = np.linalg.norm(axis)
    if norm < 1e-12:  # angle near pi: the axis from the symmetric part
        w, v = np.linalg.eigh(0.5 * (R + R.T))
        return angle * v[:, np.argmax(w)]
    return angle * axis / norm
