"""Objects that move: a conveyor belt under the object, or a push during the approach.

`parse_motion` checks an episode's ``motion`` argument (one line of error otherwise):

- ``conveyor:VX,VY`` [m/s]: the table top's surface moves at that velocity (MuJoCo's geom
  ``surfacevel``: the table stays put, its contacts see a moving surface) from the moment
  the robot starts to look (`MotionDriver.start`). The object is carried by friction with
  the surface it rests on, never by setting its pose, and leaves the belt when lifted.
- ``push:DX,DY`` [m]: the object is pushed by that displacement, a force on its centre of
  mass following a smooth (cubic) path over `PUSH_DURATION`, held `PUSH_HOLD` at its end,
  then released; it starts `Motion.delay` after the plan (drawn from the seed in
  `PUSH_DELAY`, so that it happens during the approach, before the close).
- ``random``: drawn from the seed: a belt (speed 0 to `RANDOM_SPEED` in any direction) or
  a push (2 to 5 cm, `RANDOM_PUSH`, in any direction), each with probability 1/2.

`draw_motion(text, seed)` turns the argument into a `Motion` (every draw in it, recorded by
`Motion.to_dict`); `MotionDriver` applies it to a running scene: `start` when the robot
starts to look, `update` after every control period with the sequence's current phase.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from symgrasp.sim.errors import SimError
from symgrasp.sim.names import name_to_id
from symgrasp.sim.scene import Scene

TABLE_GEOM = "table_top"  # the surface the objects rest on (scene.xml)
MAX_BELT_SPEED = 0.5  # fastest belt accepted [m/s]
MAX_PUSH = 0.2  # longest push accepted [m]
RANDOM_SPEED = 0.1  # random: belt speeds drawn from [0, RANDOM_SPEED] [m/s]
RANDOM_PUSH = (0.02, 0.05)  # random: push lengths drawn from this range [m]
PUSH_DELAY = (0.1, 1.0)  # the push starts this long after the plan, drawn [s]
PUSH_DURATION = 0.25  # the push's smooth path [s]
PUSH_HOLD = 0.25  # the force holds the end of the path this long, then lets go [s]
PUSH_OMEGA = 60.0  # natural frequency of the push's position servo [rad/s]
PUSH_KI = 20000.0  # its integral gain (friction of the table) [1/s^3]
MOTION_STREAM = 20  # second seed word of the motion draws
# Phases after the plan and before the close (the push is scheduled from the first one).
APPROACH_PHASES = ("pre_grasp", "descend")


@dataclass(frozen=True)
class Motion:
    """One episode's motion of the object.

    Attributes:
        kind: ``"conveyor"`` or ``"push"``.
        vector: the belt's velocity [m/s] or the push's displacement [m], world (x, y).
        delay: push: its start after the plan [s]; conveyor: None.
        drawn: whether it was drawn (``random``) rather than given.
    """

    kind: str
    vector: tuple[float, float]
    delay: float | None = None
    drawn: bool = False

    def to_dict(self) -> dict:
        """JSON form: kind, velocity or displacement, delay, drawn."""
        key = "velocity" if self.kind == "conveyor" else "displacement"
        return {
            "kind": self.kind,
            key: [float(v) for v in self.vector],
            "delay": self.delay,
            "drawn": self.drawn,
        }


def _pair(text: str, what: str, limit: float, unit: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = (float(p) for p in parts)
    except ValueError:
        raise SimError(f"--motion {what}: needs two numbers X,Y [{unit}], got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)) or math.hypot(x, y) > limit:
        raise SimError(f"--motion {what}: needs finite X,Y of length <= {limit:g} {unit}")
    return x, y


def parse_motion(text: str) -> tuple[str, tuple[float, float] | None]:
    """Checks a ``--motion`` argument.

    Returns:
        (kind, vector): ``("conveyor", (vx, vy))``, ``("push", (dx, dy))`` or
        ``("random", None)``.

    Raises:
        SimError: one line saying what is wrong.
    """
    kind, sep, rest = str(text).partition(":")
    if kind == "random" and not sep:
        return "random", None
    if kind == "conveyor" and sep:
        return kind, _pair(rest, "conveyor:VX,VY", MAX_BELT_SPEED, "m/s")
    if kind == "push" and sep:
        return kind, _pair(rest, "push:DX,DY", MAX_PUSH, "m")
    raise SimError(f"--motion must be conveyor:VX,VY [m/s], push:DX,DY [m] or random, got {text!r}")


def draw_motion(text: str, seed: int) -> Motion:
    """The motion of one episode: the argument's, its random parts drawn from ``seed``.

    The draws come in a fixed order from ``default_rng([seed, MOTION_STREAM])`` (kind,
    speed or length, direction, push delay), so a push given explicitly and a random one
    of the same seed start at the same instant.
    """
    kind, vector = parse_motion(text)
    rng = np.random.default_rng([int(seed), MOTION_STREAM])
    is_belt, speed, length, heading, delay = (
        rng.random() < 0.5,
        rng.uniform(0.0, RANDOM_SPEED),
        rng.uniform(*RANDOM_PUSH),
        rng.uniform(0.0, 2 * np.pi),
        round(float(rng.uniform(*PUSH_DELAY)), 4),
    )
    if kind == "random":
        kind = "conveyor" if is_belt else "push"
        size = speed if is_belt else length
        vector = (round(float(size * np.cos(heading)), 5), round(float(size * np.sin(heading)), 5))
    return Motion(kind, vector, None if kind == "conveyor" else delay, text == "random")


class MotionDriver:
    """Applies a `Motion` to a running scene's object.

    Args:
        scene: the scene (its table top is the belt).
        body: the object's body id.
        motion: what to do.

    Attributes:
        push_start: simulated time the push started [s], or None.
        push_done: simulated time the push let go [s], or None.
        start_time: simulated time the belt started [s], or None.
    """

    def __init__(self, scene: Scene, body: int, motion: Motion):
        self.scene = scene
        self.body = body
        self.motion = motion
        self.table = name_to_id(scene.model, "geom", TABLE_GEOM)
        self.start_time: float | None = None
        self.plan_end: float | None = None
        self.push_start: float | None = None
        self.push_done: float | None = None
        self._from: np.ndarray | None = None
        self._integral = np.zeros(2)
        self._last = 0.0
        self.mass = float(scene.model.body_subtreemass[body])

    def start(self) -> None:
        """The robot starts to look: a belt starts moving."""
        self.start_time = float(self.scene.data.time)
        if self.motion.kind == "conveyor":
            model = self.scene.model
            model.geom_surfacevel[self.table, :2] = self.motion.vector
            model.flg_surfacevel = True  # the compiler sets it only for a moving geom

    def update(self, phase: str) -> None:
        """After a control period in ``phase``: schedules, drives and ends the push."""
        if self.motion.kind != "push" or self.push_done is not None:
            return
        data = self.scene.data
        t = float(data.time)
        if self.plan_end is None:
            if phase in APPROACH_PHASES:
                self.plan_end = t
            return
        if self.push_start is None:
            if t < self.plan_end + self.motion.delay - 1e-9:
                return
            self.push_start = t
            self._from = data.xipos[self.body][:2].copy()
            self._last = t
        s = t - self.push_start
        if s > PUSH_DURATION + PUSH_HOLD:
            data.xfrc_applied[self.body, :3] = 0.0
            self.push_done = t
            return
        p_des, v_des, a_des = push_path(np.asarray(self.motion.vector), s)
        p_des = p_des + self._from
        error = p_des - data.xipos[self.body][:2]
        # the body's linear velocity (world), from its free joint's qvel
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(
            self.scene.model, data, mujoco.mjtObj.mjOBJ_BODY, self.body, velocity, 0
        )
        self._integral += error * (t - self._last)
        self._last = t
        w = PUSH_OMEGA
        accel = a_des + w * w * error + 2 * w * (v_des - velocity[3:5]) + PUSH_KI * self._integral
        data.xfrc_applied[self.body, :2] = self.mass * accel

    def to_dict(self) -> dict:
        """The motion and when it acted (simulated times [s] from the robot's start)."""
        t0 = self.start_time or 0.0
        out = self.motion.to_dict()
        if self.motion.kind == "push":
            out["push_start"] = None if self.push_start is None else self.push_start - t0
            out["push_done"] = None if self.push_done is None else self.push_done - t0
        return out


def push_path(displacement: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The push's smooth path at time ``s`` [s] after its start: position [m], velocity
    [m/s] and acceleration [m/s^2] relative to the start, each (2,) (a cubic ease from 0
    to ``displacement`` over `PUSH_DURATION`, then at rest)."""
    T = PUSH_DURATION
    f = min(max(s / T, 0.0), 1.0)
    inside = 0.0 < s < T
    ease = f * f * (3 - 2 * f)
    rate = 6 * f * (1 - f) / T if inside else 0.0
    accel = (6 - 12 * f) / T**2 if inside else 0.0
    return ease * displacement, rate * displacement, accel * displacement
