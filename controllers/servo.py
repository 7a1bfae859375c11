"""The closed loop: the grasp tracked on live wrist images while the jaws approach.

`ClosedLoop.phases` replaces four phases of the sequence (`symgrasp.controllers.sequence`):

- parallax: one colour and depth image from the inspection pose, taken together; the
  silhouette is found again in it and its heights come from the depth through the RGB-D
  path (`symgrasp.controllers.looking.Looking.depth_heights`), since parallax needs an
  object that keeps still.
  The plan (unchanged) is made on that contour, whose instant is the tracking's origin.
- pre_grasp: the jaws open; every control period mink servoes the tcp (`ArmIK.servo`,
  the setpoint's speed limited to `SERVO_SPEED` beyond the object's own) to the tracked
  grasp at the raised height, predicted `LEAD` ahead (the servos' lag); it ends when the
  tcp is within `APPROACH_TOL` and `YAW_TOL` of it.
- descend: the same servo while the setpoint goes down at the approach speed; it ends
  when the jaws straddle the tracked contacts (the grasp centre within the clearance
  along the closing axis and `STRADDLE_ACROSS` across it, the yaw within `YAW_TOL`) at
  the grasp height. A tcp no nearer the grasp for `BLOCKED_TIME` is held by something
  (the object pushed while the strike was blind: the jaws land on it or press on it): the
  camera goes back over the object to track it again, as after a surprise.
- close: the squeeze of `Grasping.close` with the servo still following the prediction.

The wrist camera renders at `TRACK_RATE` of simulated time (the caller's small image);
each frame finds the silhouettes, takes the one nearest the predicted outline, drops its
points on the image border, drops the rest on the plane of the extremal contour and
registers the planned outline onto them (`symgrasp.planner.tracking.OutlineTracker`: the
same contact pair, moved). A constant-velocity filter over `FILTER_WINDOW` predicts the
pose. Failures: no tracked frame for `LOST_TIME` before the jaws go down, the camera
over the prediction (LOST_OBJECT),
a tracked speed over `MAX_TRACK_SPEED` for `TOO_FAST_TIME` (TOO_FAST), a target out of
reach (UNREACHABLE), the jaws held after `MAX_RETRACKS` trackings again (BLOCKED).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.grasping import APPROACH_SPEED, TABLE_CLEARANCE
from symgrasp.controllers.rig import CONTROL_DT
from symgrasp.controllers.servo_geometry import Sightings, far_side, moved_grasp, sightings_at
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
APPROACH_TOL = 0.004  # tcp to tracked grasp before descending [m]
YAW_TOL = 0.03  # [rad]
STRADDLE_ACROSS = 0.002  # grasp centre off the jaws' closing line, at most [m]
Z_TOL = 0.0015  # tcp within this of the grasp height [m]
MAX_TRACK_SPEED = 0.2  # fastest object the loop follows [m/s]
TOO_FAST_TIME = 0.5  # faster than that for this long (not a push's moment): too fast [s]
LOST_TIME = 0.5  # longest time without a tracked frame before the descent [s]
MAX_RMS = 0.0025  # largest registration residual of an accepted frame [m]
BORDER_PX = 2.0  # outline points this near the image border are the border's [px]
MIN_TRACK = 0.6  # shortest tracking with the camera over the object [s]
MIN_FRAMES = 8  # frames in the filter's window before the strike
STEADY_TOL = 0.002  # the strike waits until every tracked centroid of the window lies this
# near the filter's line (a push going on, or just ended, is not a constant velocity) [m]
HOVER = 0.03  # the strike stays this high above the grasp until over it [m]
MAX_VIEW_ANGLE = np.deg2rad(4.0)  # frames seeing the object more aslant are not used
BLIND_ANGLE = np.deg2rad(28.0)  # past this the strike's frames see too little to tell a push
GATE = 0.01  # a registration this far from the prediction is refused [m]
# While tracking, a frame fitted within SURPRISE_RMS on SURPRISE_POINTS points but farther
# than GATE from the prediction is a push: the filter starts again from it. During the
# strike (aslant views, their outlines shifted by up to 10 mm on a 4 cm tall ellipse)
# SURPRISE_FRAMES frames in a row fitted farther than SURPRISE_JUMP are one: the camera
# goes back over the object to track it again (at most MAX_RETRACKS times).
SURPRISE_RMS = 0.002  # [m]
SURPRISE_POINTS = 40
SURPRISE_JUMP = 0.015  # [m]
SURPRISE_FRAMES = 3
MAX_RETRACKS = 2
# The tcp no nearer the grasp by STALL_STEP for BLOCKED_TIME in the strike: the jaws are held
# by something; they go back to track again (at most MAX_RETRACKS times), then blocked.
BLOCKED_TIME = 0.4  # [s]
STALL_STEP = 0.001  # [m]

# A camera: () -> the small live RGB image (H, W, 3) uint8 and its camera model.
Frame = Callable[[], tuple[np.ndarray, PinholeCamera]]
# () -> (RGB image, depth [m] (H, W), camera) taken at the same instant.
DepthView = Callable[[], tuple[np.ndarray, np.ndarray, PinholeCamera]]
# (point of the plan's contour, world (3,) [m]) -> where that point of the object truly is
# now (ground truth from the simulation, for the record only).
Truth = Callable[[np.ndarray], np.ndarray]


class ClosedLoop:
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
            if self.rig.data.time - t0 < MIN_TRACK or len(self.filter) < MIN_FRAMES:
                continue
            e_xy, e_yaw = self._tcp_error(camera_over=True)
            steady = bool(np.all(self.filter.residual()[1:] < STEADY_TOL))
            if self.slow and steady and np.hypot(*e_xy) < APPROACH_TOL and abs(e_yaw) < YAW_TOL:
                return

    def descend(self) -> None:
        """Strike: the tcp servoed onto the tracked grasp, going down at the approach
        speed (held `HOVER` above the grasp height until it is over it), until the jaws
        straddle the tracked contacts at the grasp height. A frame showing the object far
        from its prediction (a push) sends the camera back over it to track again."""
        st, rig = self.state, self.rig
        self.descending = True
        z = rig.tcp[0][2]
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
            z = max(floor, z - APPROACH_SPEED * CONTROL_DT)
            self.servo_step(z)
            short = rig.tcp[0][2] - z
            if z <= st.grasp_z and short < Z_TOL and self.straddles():
                break
            gap = float(np.hypot(e_xy, rig.tcp[0][2] - st.grasp_z))
            if gap < best - STALL_STEP:
                best, since = gap, rig.data.time
            if rig.data.time - since <= BLOCKED_TIME:
                continue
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
        camera sees the object too aslant to measure, and no surprise can be acted on)."""
        z = self.state.grasp_z
        self.next_frame = np.inf
        self.grasping.close(step=lambda: self.servo_step(z))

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

    def servo_step(self, z: float, camera_over: bool = False) -> None:
        """One control period: a frame when due, the prediction, one IK step, physics."""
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
            raise ControlError(str(err), FailureKind.UNREACHABLE) from None
        step = self.setpoint - target
        limit = (SERVO_SPEED + speed) * CONTROL_DT
        norm = float(np.linalg.norm(step))
        self.setpoint = target + (step * (1 - limit / norm) if norm > limit else 0.0)
        rig.command(rig.ik.servo(self.setpoint, yaw))
        rig.step()

    def look(self, t: float) -> None:
        """One wrist frame: find the object, register the outline, update the filter. A
        frame that could not be used (aslant while tracking, past `BLIND_ANGLE` in the
        strike: where the camera, by the arm's kinematics, would see the prediction) is not
        rendered."""
        guess = self._pose(t)
        centre = np.array([*guess.apply(self.tracker.centroid), self.height])
        p_tcp, yaw = self.rig.tcp
        offset = self.rig.ik.kinematics.rotation(yaw) @ self.grasping.wrist.p_tcp_cam
        ray = centre - (p_tcp + offset)
        oblique = np.arccos(-ray[2] / np.linalg.norm(ray))  # the camera looks straight down
        aslant = oblique > MAX_VIEW_ANGLE  # the silhouette of a solid shifts seen aslant
        if aslant and not self.descending:  # the camera not over the prediction yet: the
            self.last_tracked = t  # object is not looked for (not lost) until it is
            return
        if oblique > BLIND_ANGLE:
            return
        image, camera = self.frame()
        t_wall = time.perf_counter()
        self.log.frames += 1
        misfit = False  # aslant: a surprise (see the module)
        try:
            points, inside, start = self._seen(image, camera, guess)
            result = self.tracker.track(points[inside], start)
            jump = float(np.linalg.norm(result.pose.apply(self.tracker.centroid) - centre[:2]))
            if aslant and jump > SURPRISE_JUMP and result.n_points >= SURPRISE_POINTS:
                # unless the far side, true seen aslant, stayed where predicted
                misfit = not self._far_side_stayed(points, inside, camera, guess, centre[:2])
        except PlannerError:
            result = None
        self.log.frame_ms.append((time.perf_counter() - t_wall) * 1e3)
        if result is None:
            return
        measured = np.array([result.pose.theta, *result.pose.apply(self.tracker.centroid)])
        if aslant:  # during the strike only a surprise counts: misfits in a row
            self.misfits = self.misfits + 1 if misfit else 0
            if self.misfits >= SURPRISE_FRAMES and self.log.retracks < MAX_RETRACKS:
                self.surprise, self.last_tracked = True, t
            return
        if result.rms > MAX_RMS:
            return
        if jump > GATE:  # far from the prediction, well fitted: the object was pushed
            if result.n_points >= SURPRISE_POINTS and result.rms < SURPRISE_RMS:
                self.filter.reset(t, measured)
                self.last_tracked = t
            return
        self.filter.update(t, measured)
        self.last_tracked = t
        self.log.tracked += 1
        self.log.last_rms_mm = result.rms * 1e3
        self.live = (image, camera)
        self.state.view_image = image  # the live view (videos, gallery) with its camera
        self.state.view = (self.state.view[0], camera)

    def _seen(self, image: np.ndarray, camera: PinholeCamera, guess: Pose2D):
        """The frame's silhouette nearest the guess on the extremal contour's plane: its
        outline points (N, 2) [m], which of them are off the image border (N,) bool, and
        the registration's start (the guess moved onto a whole silhouette's centroid, for
        a push)."""
        silhouettes = find_silhouettes(image, self.looking.silhouette_config)
        centre = guess.apply(self.tracker.centroid)
        target = camera.project(np.array([[*centre, self.height]]))[0]
        sil = min(silhouettes, key=lambda s: float(np.linalg.norm(s.centroid - target)))
        uv = sil.boundary
        w, h = sil.image_size
        inside = (
            (uv[:, 0] > BORDER_PX)
            & (uv[:, 0] < w - BORDER_PX)
            & (uv[:, 1] > BORDER_PX)
            & (uv[:, 1] < h - BORDER_PX)
        )
        points = camera.intersect_plane(uv, self.height)[:, :2]
        if not sil.touches_border:  # a whole view: start from its centroid (a push)
            seen = camera.intersect_plane(sil.centroid[None], self.height)[0, :2]
            guess = Pose2D(guess.theta, guess.t + seen - guess.apply(self.tracker.centroid))
        return points, inside, guess

    def _far_side_stayed(self, points, inside, camera, guess: Pose2D, centre) -> bool:
        """Whether the outline's far side from the camera (`far_side`: a solid's top edge,
        where seen aslant its near side is its bottom edge) registers within
        `SURPRISE_JUMP` / 2 of the prediction on at least `SURPRISE_POINTS` / 2 points."""
        far = inside & far_side(points, camera.position[:2])
        if far.sum() < SURPRISE_POINTS // 2:
            return False
        result = self.tracker.track(points[far], guess)
        jump = np.linalg.norm(result.pose.apply(self.tracker.centroid) - centre)
        return bool(jump < 0.5 * SURPRISE_JUMP)
