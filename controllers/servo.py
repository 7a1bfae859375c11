"""The closed loop: the grasp tracked on live wrist images while the jaws approach.

`ClosedLoop.phases` replaces four phases of the sequence (`symgrasp.controllers.sequence`):

- parallax: one colour and depth image from the inspection pose, taken together; the
  silhouette is found again in it and its heights come from the depth through the RGB-D
  path (`symgrasp.controllers.looking.Looking.depth_heights`), since parallax needs an
  object that keeps still.
  The plan (unchanged) is made on that contour, whose instant is the tracking's origin.
- pre_grasp (track): the jaws open; every control period mink servoes the tcp
  (`ArmIK.servo`, the setpoint's speed limited to `SERVO_SPEED` beyond the object's own)
  to put the camera over the tracked outline at the raised height, predicted `LEAD`
  ahead (the servos' lag), for `MIN_TRACK` and until the motion is steady and the camera
  over it; at once when the tracked grasp leaves the arm's reach within `HURRY_TIME`.
- descend (strike): the same servo onto the tracked grasp while the setpoint goes down
  at `STRIKE_SPEED`, then at the approach speed from the open loop's fast-approach
  height (in a hurry at `STRIKE_SPEED` all the way); it ends when the jaws straddle the
  tracked contacts (the grasp centre within the clearance along the closing axis and
  `STRADDLE_ACROSS` across it, the yaw within `YAW_TOL`) at the grasp height. A tcp no
  nearer the grasp for `BLOCKED_TIME` is held by something (the object pushed while the
  strike was blind: the jaws land on it or press on it): the camera goes back over the
  object to track it again, as after a surprise.
- close: the squeeze of `Grasping.close` with the servo still following the prediction;
  jaws closed without both pads on the object open, track again and strike again.

The wrist camera renders at `TRACK_RATE` of simulated time (the caller's small image),
each frame measured by `symgrasp.controllers.servo_frames.LiveFrames`. A constant-velocity
filter over `FILTER_WINDOW` predicts the pose. Failures: no tracked frame for `LOST_TIME`
before the jaws go down, the camera over the prediction (LOST_OBJECT), a tracked speed
over `MAX_TRACK_SPEED` for `TOO_FAST_TIME` (TOO_FAST), a target out of reach
(UNREACHABLE), the jaws held after `MAX_RETRACKS` trackings again (BLOCKED).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.grasping import APPROACH_SPEED, FAST_APPROACH_MARGIN, TABLE_CLEARANCE
from symgrasp.controllers.rig import CONTROL_DT
from symgrasp.controllers.servo_frames import MAX_RETRACKS, LiveFrames
from symgrasp.controllers.servo_geometry import Sightings, leaving_time, moved_grasp, sightings_at
from symgrasp.controllers.state import WorldGrasp
from symgrasp.controllers.tracking_log import TrackingLog
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.periodic import wrap_angle
from symgrasp.planner.silhouette import find_silhouettes
from symgrasp.planner.tracking import ConstantVelocityFilter, OutlineTracker, Pose2D

TRACK_RATE = 30.0  # wrist frames per second of simulated time while approaching [Hz]
FILTER_WINDOW = 0.3  # constant-velocity fit over this much of the past [s]
LEAD = 0.05  # the servo aims this far ahead of now (the position servos' lag) [s]
SERVO_SPEED = 0.35  # the setpoint's speed beyond the object's own [m/s]
# The strike goes down at STRIKE_SPEED to the open loop's fast-approach height (the pad
# bottoms `FAST_APPROACH_MARGIN` above the pad tops at the grasp), then at the approach
# speed: a shorter blind end of the strike, and a belt carries the object less far.
STRIKE_SPEED = SERVO_SPEED  # [m/s]
APPROACH_TOL = 0.004  # tcp to tracked grasp before descending [m]
YAW_TOL = 0.03  # [rad]
STRADDLE_ACROSS = 0.002  # grasp centre off the jaws' closing line, at most [m]
Z_TOL = 0.0015  # tcp within this of the grasp height [m]
MAX_TRACK_SPEED = 0.2  # fastest object the loop follows [m/s]
TOO_FAST_TIME = 0.5  # faster than that for this long (not a push's moment): too fast [s]
LOST_TIME = 0.5  # longest time without a tracked frame before the descent [s]
MIN_TRACK = 0.6  # shortest tracking with the camera over the object [s]
# The strike starts without MIN_TRACK and the camera over the object when the predicted
# grasp leaves the reach (REACH_MARGIN short of it) sooner than HURRY_TIME (a fast belt).
# In a hurry the whole strike goes at STRIKE_SPEED, and a target out of reach while the
# jaws are down keeps the setpoint (then the tcp no nearer the grasp: held, `BLOCKED_TIME`).
HURRY_TIME = 2.0  # [s]
REACH_MARGIN = 0.01  # [m]
MIN_FRAMES = 8  # frames in the filter's window before the strike
STEADY_TOL = 0.002  # the strike waits until every tracked centroid of the window lies this
# near the filter's line (a push going on, or just ended, is not a constant velocity) [m]
HOVER = 0.03  # the strike stays this high above the grasp until over it [m]
# The tcp no nearer the grasp by STALL_STEP for BLOCKED_TIME in the strike: the jaws are held
# by something; they go back to track again (at most MAX_RETRACKS times), then blocked.
BLOCKED_TIME = 0.4  # [s]
STALL_STEP = 0.001  # [m]
RESTRIKE_TIME = 3.0  # the close's time limit is extended by this for a strike again [s]

# A camera: () -> the small live RGB image (H, W, 3) uint8 and its camera model.
Frame = Callable[[], tuple[np.ndarray, PinholeCamera]]
# () -> (RGB image, depth [m] (H, W), camera) taken at the same instant.
DepthView = Callable[[], tuple[np.ndarray, np.ndarray, PinholeCamera]]
# (point of the plan's contour, world (3,) [m]) -> where that point of the object truly is
# now (ground truth from the simulation, for the record only).
Truth = Callable[[np.ndarray], np.ndarray]


class ClosedLoop(LiveFrames):
    """The closed-loop phases on a grasp sequence (`phases`: name -> method).

    Args:
        sequence: the `GraspSequence` whose phases these replace.
        frame: the small live wrist image and its camera.
        depth_view: a colour and depth image taken together, with its camera.
        truth: ground truth of a planned point now (recorded, never used to steer).
    """

    def __init__(self, sequence, frame: Frame, depth_view: DepthView, truth: Truth):
        self.seq = sequence
        self.rig, self.state, self.setup = sequence.rig, sequence.state, sequence.setup
        self.looking, self.grasping = sequence.looking, sequence.grasping
        self.frame, self.depth_view, self.truth = frame, depth_view, truth
        self.log = TrackingLog()
        self.live: tuple[np.ndarray, PinholeCamera] | None = None  # last tracked frame
        # the object seen before the plan (the following inspection's, `symgrasp.controllers
        # .servo_look`): the tracking starts from the velocity of its centroid
        self.prior: Sightings = []
        self.phases = {
            "parallax": self.parallax,
            "pre_grasp": self.pre_grasp,
            "descend": self.descend,
            "close": self.close,
        }

    # ------------------------------------------------------------------ the phases

    def parallax(self) -> None:
        st, looking = self.state, self.looking
        image, depth, camera = self.depth_view()
        try:
            silhouettes = find_silhouettes(image, looking.silhouette_config)
        except PlannerError:
            silhouettes = []
        if not silhouettes:
            raise ControlError("in the depth view", FailureKind.LOST_OBJECT)
        sil = looking.nearest(silhouettes, camera)
        if sil.touches_border:
            raise ControlError("in the depth view", FailureKind.OUT_OF_VIEW)
        looking.view_silhouettes = silhouettes
        st.object_xy = looking.table_xy(camera, sil.centroid)
        looking.depth_heights(image, depth, camera, sil.centroid)
        self.t_plan = self.rig.data.time

    def pre_grasp(self) -> None:
        """Track: the camera servoed over the tracked object, until the filter has a
        window of frames and the camera is over it."""
        self._start_tracking()
        rig = self.rig
        rig.gripper.open_to(rig.data, self.grasping.open_width())
        self.track()

    def track(self) -> None:
        """The camera over the tracked object at the raised height until the filter has
        `MIN_FRAMES` in its window (at least `MIN_TRACK`), the motion in it is steady
        (`STEADY_TOL`) and the camera is over it."""
        self.descending = self.surprise = False
        self.misfits = 0
        t0 = self.rig.data.time
        while True:
            self.servo_step(self.grasping.top_z, camera_over=True)
            if len(self.filter) < MIN_FRAMES:
                continue
            if self.rig.data.time - t0 < MIN_TRACK and self._leaving() >= HURRY_TIME:
                continue
            e_xy, e_yaw = self._tcp_error(camera_over=True)
            steady = bool(np.all(self.filter.residual()[1:] < STEADY_TOL))
            over = np.hypot(*e_xy) < APPROACH_TOL and abs(e_yaw) < YAW_TOL
            if self.slow and steady and (over or self._leaving() < HURRY_TIME):
                return

    def descend(self) -> None:
        """Strike: the tcp servoed onto the tracked grasp, going down at the approach
        speed (held `HOVER` above the grasp height until it is over it), until the jaws
        straddle the tracked contacts at the grasp height. A frame showing the object far
        from its prediction (a push) sends the camera back over it to track again."""
        st, rig = self.state, self.rig
        self.descending = True
        z = rig.tcp[0][2]
        # the pad bottoms FAST_APPROACH_MARGIN above the pad tops at the grasp (the open loop's)
        z_fast = st.grasp_z + self.setup.pad_height + FAST_APPROACH_MARGIN
        best, since = np.inf, rig.data.time  # the tcp's nearest to the grasp yet [m], when [s]
        while True:
            if self.surprise:  # track again (the phase's time limit extended by it)
                self.log.retracks += 1
                t0 = rig.data.time
                self.track()
                rig.deadline += rig.data.time - t0
                self.descending, z = True, rig.tcp[0][2]
                best, since = np.inf, rig.data.time
            floor = st.grasp_z
            e_xy = float(np.hypot(*self._tcp_error()[0]))
            if e_xy > APPROACH_TOL:
                floor += HOVER
            hurry = self._leaving() < HURRY_TIME
            rate = STRIKE_SPEED if z > z_fast or hurry else APPROACH_SPEED
            z = max(floor, z - rate * CONTROL_DT)
            self.servo_step(z, hold_unreachable=hurry)
            short = rig.tcp[0][2] - z
            if z <= st.grasp_z and short < Z_TOL and self.straddles():
                break
            gap = float(np.hypot(e_xy, rig.tcp[0][2] - st.grasp_z))
            if gap < best - STALL_STEP:
                best, since = gap, rig.data.time
            if rig.data.time - since <= BLOCKED_TIME:
                continue
            if self.out_of_reach:  # held there (in a hurry): the grasp has left the reach
                raise ControlError(self.out_of_reach, FailureKind.UNREACHABLE)
            # no nearer for a while: the jaws landed on something or press on it (the object
            # is not where it was predicted: a push while the strike was blind)
            if self.log.retracks < MAX_RETRACKS:
                self.surprise, self.last_tracked = True, rig.data.time
                continue
            raise ControlError(
                f"the jaws stopped {short * 1e3:.0f} mm above the grasp height"
                if short >= Z_TOL
                else f"the jaws held {e_xy * 1e3:.0f} mm off the grasp",
                FailureKind.BLOCKED,
                short=short,
                off=e_xy,
            )
        log = self.log
        log.close_time = float(rig.data.time - self.t_plan)
        grasp = self._predicted(rig.data.time)
        log.servo_mm = float(np.hypot(*self._tcp_error()[0]) * 1e3)
        truth = self.truth(self.planned.centre)
        log.error_mm = float(np.linalg.norm(grasp.centre[:2] - truth[:2]) * 1e3)
        log.speed = float(np.linalg.norm(self.filter.velocity()[1:]))

    def close(self) -> None:
        """The squeeze, the servo on the prediction; no frames (from the grasp height the
        camera sees the object too aslant to measure, and no surprise can be acted on).
        Jaws that close without both pads on the object (a push during the close, or
        while the strike was blind) open and go back to track it again, then strike and
        close once more (the phase's time limit extended by `RESTRIKE_TIME` and the
        tracking's time; at most `MAX_RETRACKS` trackings again in all)."""
        rig, z = self.rig, self.state.grasp_z
        while True:
            self.next_frame = np.inf
            try:
                self.grasping.close(step=lambda: self.servo_step(z, hold_unreachable=True))
                return
            except ControlError as err:
                missed = err.failure is not None and err.failure.kind is FailureKind.MISSED
                if not missed or self.log.retracks >= MAX_RETRACKS:
                    raise
            t0 = rig.data.time
            rig.gripper.open_to(rig.data, self.grasping.open_width())
            self.next_frame = t0
            self.surprise, self.last_tracked = True, t0
            rig.deadline += RESTRIKE_TIME
            self.descend()

    # ------------------------------------------------------------------ the loop

    def _start_tracking(self) -> None:
        st = self.state
        self.planned: WorldGrasp = st.grasp
        self.yaw0 = float(st.yaw)
        self.height = float(st.parallax.height)
        self.tracker = OutlineTracker(self.looking.world_contour()[:, :2])
        self.filter = ConstantVelocityFilter(FILTER_WINDOW)
        if len(self.prior) >= 2:  # the centroid's path before the plan, moved onto the outline's
            path = sightings_at(self.prior, self.height, self.setup.table_height)
            fit = ConstantVelocityFilter(FILTER_WINDOW, dim=2)
            for t, xy in path:
                fit.update(t, xy)
            shift = self.tracker.centroid - fit.predict(self.t_plan)
            for t, xy in path:
                self.filter.update(t, np.array([0.0, *(xy + shift)]))
        self.filter.update(self.t_plan, np.array([0.0, *self.tracker.centroid]))
        self.last_tracked = self.t_plan
        self.next_frame = self.rig.data.time
        self.descending = False
        self.surprise = False
        self.misfits = 0
        self.slow_since = self.rig.data.time  # last time the object was slow enough [s]
        self.slow = True
        self.rig.ik.start_servo(self.rig.q_command)
        self.setpoint = np.asarray(self.rig.ik.kinematics.forward(self.rig.q_command)[0])
        self.yaw_setpoint = self.rig.tcp[1]
        self.out_of_reach = ""  # why the last target was out of reach and held, or ""

    def _pose(self, t: float) -> Pose2D:
        """The outline's pose predicted at time ``t`` (the filter's state is the rotation
        and the centroid's position, whose velocity is the object's)."""
        theta, cx, cy = self.filter.predict(t)
        pose = Pose2D(float(theta), np.zeros(2))
        return Pose2D(pose.theta, np.array([cx, cy]) - pose.apply(self.tracker.centroid))

    def _predicted(self, t: float) -> WorldGrasp:
        """The planned grasp moved by the filter's pose at time ``t``."""
        return moved_grasp(self.planned, self._pose(t))

    def _target_xy(self, t: float, camera_over: bool) -> tuple[np.ndarray, float]:
        """Where the tcp goes at time ``t``: over the tracked grasp centre, or (tracking)
        where it puts the camera over the tracked outline's centroid; and its yaw."""
        pose = self._pose(t)
        yaw = self.yaw0 + pose.theta
        if camera_over:
            centroid = pose.apply(self.tracker.centroid)
            return self.grasping.wrist.camera_over(self.rig.ik.kinematics, centroid, yaw)[:2], yaw
        return moved_grasp(self.planned, pose).centre[:2], yaw

    def _tcp_error(self, camera_over: bool = False) -> tuple[np.ndarray, float]:
        """Target (now) minus measured tcp: xy [m] and yaw [rad]."""
        xy, yaw_target = self._target_xy(self.rig.data.time, camera_over)
        p, yaw = self.rig.tcp
        return xy - p[:2], wrap_angle(yaw_target - yaw)

    def straddles(self) -> bool:
        """Whether the open jaws straddle the tracked contacts now (see the module)."""
        e_xy, e_yaw = self._tcp_error()
        grasp = self._predicted(self.rig.data.time)
        u = np.array([np.cos(grasp.closing), np.sin(grasp.closing)])
        along, across = float(e_xy @ u), float(e_xy @ np.array([-u[1], u[0]]))
        clearance = float(self.setup.gripper.clearance)
        return (
            abs(along) < 0.8 * clearance and abs(across) < STRADDLE_ACROSS and abs(e_yaw) < YAW_TOL
        )

    def _leaving(self) -> float:
        """How long until the predicted grasp centre is `REACH_MARGIN` short of the arm's
        outer reach [s] (`leaving_time`)."""
        kin = self.rig.ik.kinematics
        centre = self._predicted(self.rig.data.time).centre[:2] - kin.p_world_shoulder
        radius = kin.wrist_reach[1] - REACH_MARGIN
        return leaving_time(centre, np.asarray(self.filter.velocity()[1:]), radius)

    def servo_step(
        self, z: float, camera_over: bool = False, hold_unreachable: bool = False
    ) -> None:
        """One control period: a frame when due, the prediction, one IK step, physics.
        With ``hold_unreachable`` (the close: the pads hold the object; a strike in a
        hurry) a prediction out of reach keeps the last setpoint instead of failing
        (``out_of_reach`` says why; a strike held there fails as UNREACHABLE)."""
        rig, t = self.rig, self.rig.data.time
        if t >= self.next_frame - 1e-9:
            self.look(t)
            self.next_frame += 1.0 / TRACK_RATE
        if not self.descending and t - self.last_tracked > LOST_TIME:
            raise ControlError(
                f"no tracked frame for {t - self.last_tracked:.2f} s", FailureKind.LOST_OBJECT
            )
        speed = float(np.linalg.norm(self.filter.velocity()[1:]))
        self.slow = speed <= MAX_TRACK_SPEED
        if self.slow:
            self.slow_since = t
        elif t - self.slow_since > TOO_FAST_TIME:
            raise ControlError(
                f"tracked at {speed:.3f} m/s, the loop follows {MAX_TRACK_SPEED} m/s",
                FailureKind.TOO_FAST,
                speed=speed,
            )
        self.state.grasp = self._predicted(t)
        xy, yaw = self._target_xy(t + LEAD, camera_over)
        target = np.array([*xy, z])
        z_min = self.setup.table_height + TABLE_CLEARANCE + 0.5 * self.setup.pad_height
        z_min -= float(self.grasping.wrist.p_tcp_pad[2])
        try:
            rig.ik.kinematics.inverse(target, yaw, rig.q_command, z_min=z_min - 1e-6)
        except ControlError as err:
            if not hold_unreachable:
                raise ControlError(str(err), FailureKind.UNREACHABLE) from None
            self.out_of_reach = str(err)
            target, yaw = self.setpoint, self.yaw_setpoint
        else:
            self.out_of_reach = ""
        self.yaw_setpoint = yaw
        step = self.setpoint - target
        limit = (SERVO_SPEED + speed) * CONTROL_DT
        norm = float(np.linalg.norm(step))
        self.setpoint = target + (step * (1 - limit / norm) if norm > limit else 0.0)
        rig.command(rig.ik.servo(self.setpoint, yaw))
        rig.step()
