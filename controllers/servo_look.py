"""The closed loop's looking: a survey that keeps looking on its way and an inspection that
follows the object, so that a belt cannot carry it out of view before the plan.

`FollowingLook.phases` replaces the survey and inspect phases of the sequence
(`symgrasp.controllers.looking`) when the loop is closed (`symgrasp.controllers.servo`):

- survey: the camera travels to the survey views as the open loop's does (the same
  speed-limited joint path, quill raised), but renders a live wrist frame at
  `SURVEY_RATE` on the way and at each view. The survey ends at the
  first region seen again in the next frame at nearly the same place on the table, wholly
  inside it (its centroid within `CONFIRM_DIST` of the last frame's, or that centroid
  inside it), or cut by the border over `CUT_FRAMES` frames in a row (an object moves a
  few millimetres in a frame period, the arm's own shadow moves with the arm), or at the
  first view whose last frame shows only regions cut by the border (the candidates; when
  the inspection loses every one of them, shadows, the survey goes on to the next view);
  after the last view, the last region seen cut on the way is the candidate; with none,
  the survey goes on once over the views `OUTER_STEP` beyond them along x (a belt may
  have carried the object out of the views' footprints before they were taken), those
  nearer the arm's shoulder first.
  Only regions within `BELT_MARGIN` of the views' footprints count, and none the caller
  put off (`Looking.deferred`: the clearing's failed picks and its bin).
- inspect (follow): mink servoes the camera over the region's predicted centroid on the
  table (a constant-velocity fit over `FOLLOW_WINDOW` of its whole sightings; a sighting
  cut by the image border re-centres the prediction on it); it ends when the region is
  seen whole, the camera is within `FOLLOW_TOL` of it and the fit has `FOLLOW_FRAMES`
  sightings. The inspection view is that instant's: the closed loop's parallax takes its
  depth frame at once, and its tracking starts from the measured velocity (``prior``).

Failures: nothing seen at all (NO_OBJECT_IN_VIEW, as the open loop's), the region not
seen again for `symgrasp.controllers.servo.LOST_TIME` (the next candidate, then LOST_OBJECT),
a camera target out of reach (UNREACHABLE).
"""

from __future__ import annotations

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.looking import MAX_CANDIDATES, VISION_YAW
from symgrasp.controllers.rig import CONTROL_DT, MOVE_SPEED
from symgrasp.controllers.servo import LEAD, LOST_TIME, MAX_TRACK_SPEED, SERVO_SPEED, TRACK_RATE
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.silhouette import Silhouette, find_silhouettes
from symgrasp.planner.tracking import ConstantVelocityFilter

SURVEY_RATE = 15.0  # live frames per second of simulated time on the way to the views [Hz]
CONFIRM_DIST = 0.012  # a region in two successive frames within this on the table [m]
OUTER_STEP = 0.2  # the views beyond: each survey view moved this far along x, both ways [m]
BELT_MARGIN = 0.08  # regions this far beyond the survey views' footprints count [m]
CUT_FRAMES = 3  # a region cut by the border seen in this many frames in a row is followed
VIEW_SETTLE = 0.2  # frames taken this long at each survey view after the path [s]
FOLLOW_WINDOW = 0.3  # the follow's constant-velocity fit over this much of the past [s]
FOLLOW_TOL = 0.006  # camera to the predicted centroid before the inspection view [m]
FOLLOW_FRAMES = 4  # whole sightings in the fit before the inspection view
FOLLOW_GATE = 0.04  # a sighting farther than this from the prediction is another region [m]


class FollowingLook:
    """The closed loop's survey and inspect phases (see the module).

    Args:
        loop: the `ClosedLoop` of the episode (its rig, sequence state, live frames); its
            ``prior`` is set to the follow's last `FOLLOW_WINDOW` of whole sightings when
            the inspection view is taken (`symgrasp.controllers.servo_geometry.Sightings`).
    """

    def __init__(self, loop):
        self.loop = loop
        self.rig, self.state, self.looking = loop.rig, loop.state, loop.looking
        self.kinematics = self.rig.ik.kinematics
        self.fit = ConstantVelocityFilter(FOLLOW_WINDOW, dim=2)
        self.views: list[np.ndarray] = []  # survey views not yet travelled to
        self.last_cut: list[np.ndarray] = []  # the last region seen cut by the border, if any
        self.outer: list[np.ndarray] | None = None  # views beyond the survey's, not yet used
        self.phases = {"survey": self.survey, "inspect": self.inspect}

    # ------------------------------------------------------------------ survey

    def survey(self) -> None:
        """Travel to the survey views looking all the way (see the module)."""
        views = np.asarray(self.looking.setup.survey_xy, dtype=float)
        p, _ = self.rig.tcp  # the nearest view first, as the clearing does
        self.views = list(views[np.argsort(np.linalg.norm(views - p[:2], axis=1), kind="stable")])
        step = np.array([OUTER_STEP, 0.0])
        outer = np.concatenate([views + step, views - step])
        # beyond: the nearest to the arm's shoulder first (an object carried there stays in
        # reach longer; the far side is near the edge of the reach), then to the last view
        shoulder = np.linalg.norm(outer - self.kinematics.p_world_shoulder, axis=1)
        order = np.lexsort((np.linalg.norm(outer - self.views[-1], axis=1), shoulder.round(6)))
        self.outer = list(outer[order])
        self.all_views = np.concatenate([views, outer])
        self._survey_on()

    def _survey_on(self) -> None:
        """The survey from its next view on: ends at a region confirmed whole, or at a view
        that showed only regions cut by the border (its candidates, the nearest first)."""
        rig = self.rig
        previous: list[tuple[np.ndarray, int]] = []
        while self.views:
            cam_xy = self.views.pop(0)
            p_tcp = self.looking.wrist.camera_over(self.kinematics, cam_xy, VISION_YAW)
            q_cmd = rig.q_command
            try:
                q_goal = self.kinematics.inverse(p_tcp, VISION_YAW, q_cmd)
            except ControlError as err:
                raise ControlError(str(err), FailureKind.UNREACHABLE) from None
            path = rig.ik.path(q_cmd, q_goal, MOVE_SPEED)
            settle = [path.q[-1]] * round(VIEW_SETTLE / CONTROL_DT)
            next_frame = rig.data.time
            cut: list[np.ndarray] = []
            for q in [*path.q, *settle]:
                rig.command(q)
                rig.step()
                if rig.data.time < next_frame - 1e-9:
                    continue
                next_frame = rig.data.time + 1.0 / SURVEY_RATE
                silhouettes, camera = self._frame()
                regions = [(self.looking.table_xy(camera, s.centroid), s) for s in silhouettes]
                regions = [(xy, sil) for xy, sil in regions if self._counts(xy, camera)]
                cut = [xy for xy, sil in regions if sil.touches_border]
                self.last_cut = cut[:1] or self.last_cut
                seen = []  # (table point, frames in a row it was seen) of this frame's regions
                for xy, sil in regions:
                    runs = [n for p, n in previous if self._again(p, xy, sil, camera)]
                    seen.append((xy, 1 + max(runs, default=0)))
                    if runs and (not sil.touches_border or seen[-1][1] >= CUT_FRAMES):
                        self._found([xy, *[q for q, _ in regions if q is not xy]])
                        return
                previous = seen
            if cut:  # the view's last frame cuts a region: follow it (an object, or a shadow)
                self._found(cut)
                return
        if self.last_cut:  # the last region seen cut on the way (a belt carried it off)
            self._found(self.last_cut)
            self.last_cut = []
            return
        if self.outer is not None:  # nothing anywhere: look beyond the views, once
            self.views, self.outer = self.outer, None
            self._survey_on()
            return
        raise ControlError(
            f"{len(self.looking.setup.survey_xy)} survey views show nothing (an empty table, "
            "or an object larger than the wrist camera's view)",
            FailureKind.NO_OBJECT_IN_VIEW,
            views=len(self.looking.setup.survey_xy),
        )

    def _found(self, candidates: list[np.ndarray]) -> None:
        self.state.candidates = candidates
        self.state.object_xy = candidates[0]

    def _counts(self, xy: np.ndarray, camera) -> bool:
        """Whether a region seen at a table point [m] is the survey's: within `BELT_MARGIN`
        of a survey view's footprint, or one beyond (where a belt may have carried an
        object), and not put off by the caller (`Looking.deferred`: the clearing's bin)."""
        K, height = camera.K, camera.position[2] - self.looking.setup.table_height
        half_u = K[0, 2] / K[0, 0] * height + BELT_MARGIN  # [m], image columns along y
        half_v = K[1, 2] / K[1, 1] * height + BELT_MARGIN
        d = np.abs(self.all_views - xy)
        inside = bool(np.any((d[:, 1] < half_u) & (d[:, 0] < half_v)))
        return inside and not self.looking.deferred(xy)

    def _again(self, p: np.ndarray, xy: np.ndarray, sil: Silhouette, camera) -> bool:
        """Whether this frame's region at ``xy`` [m] is one seen at ``p`` in the last frame:
        both whole and their centroids within `CONFIRM_DIST`, or ``p`` inside it."""
        if not sil.touches_border and np.linalg.norm(xy - p) < CONFIRM_DIST:
            return True
        return self._distance(sil, camera, p) == 0.0

    def _frame(self) -> tuple[list[Silhouette], object]:
        image, camera = self.loop.frame()
        self.loop.log.frames += 1
        self.image = image
        try:
            return find_silhouettes(image, self.looking.silhouette_config), camera
        except PlannerError:
            return [], camera

    # ------------------------------------------------------------------ follow

    def inspect(self) -> None:
        """Follow each survey candidate in turn until one is seen whole from over it; when
        every one is lost (shadows), survey on from the next view."""
        st = self.state
        failure = None
        while True:
            for xy in list(st.candidates or [st.object_xy])[:MAX_CANDIDATES]:
                self.fit.reset(float(self.rig.data.time), np.asarray(xy, dtype=float))
                try:
                    self._follow()
                    return
                except ControlError as err:
                    if err.failure is None or err.failure.kind is not FailureKind.LOST_OBJECT:
                        raise
                    failure = err
            if not self.views:
                raise failure
            self._survey_on()

    def _follow(self) -> None:
        rig, st, fit = self.rig, self.state, self.fit
        rig.ik.start_servo(rig.q_command)
        setpoint = np.asarray(self.kinematics.forward(rig.q_command)[0], dtype=float)
        last_seen = float(rig.data.time)
        next_frame = rig.data.time
        whole = None  # the last frame's silhouette of the region when whole, and its camera
        rays: list[tuple[float, np.ndarray, np.ndarray]] = []  # whole sightings (`Sightings`)
        while True:
            t = float(rig.data.time)
            if t >= next_frame - 1e-9:
                next_frame = t + 1.0 / TRACK_RATE
                whole = None
                sighting = self._sighting(fit.predict(t))
                if sighting is not None:
                    sil, camera, xy = sighting
                    last_seen = t
                    if sil.touches_border:
                        fit.reset(t, xy)  # re-centre on the part in view
                        rays = []
                    else:
                        fit.update(t, xy)
                        rays.append((t, camera.position.copy(), xy))
                        whole = (sil, camera)
            if t - last_seen > LOST_TIME:
                raise ControlError(
                    f"the survey's region not seen for {t - last_seen:.2f} s",
                    FailureKind.LOST_OBJECT,
                )
            xy_now, xy_now_t = fit.predict(t), t
            camera_xy = self._camera_xy()
            if (
                whole is not None
                and len(fit) >= FOLLOW_FRAMES
                and np.linalg.norm(camera_xy - xy_now) < FOLLOW_TOL
            ):
                break
            ahead = fit.predict(t + LEAD)
            target = self.looking.wrist.camera_over(self.kinematics, ahead, VISION_YAW)
            try:
                self.kinematics.inverse(target, VISION_YAW, rig.q_command)
            except ControlError as err:
                raise ControlError(str(err), FailureKind.UNREACHABLE) from None
            speed = min(float(np.linalg.norm(fit.velocity())), MAX_TRACK_SPEED)
            step = setpoint - target
            limit = (SERVO_SPEED + speed) * CONTROL_DT
            norm = float(np.linalg.norm(step))
            setpoint = target + (step * (1 - limit / norm) if norm > limit else 0.0)
            rig.command(rig.ik.servo(setpoint, VISION_YAW))
            rig.step()
        sil, camera = whole
        st.object_xy = xy_now
        st.view, st.view_image = (sil, camera), self.image
        self.looking.view_silhouettes = [sil]
        self.looking.image = self.image
        self.loop.prior = [ray for ray in rays if ray[0] >= xy_now_t - FOLLOW_WINDOW - 1e-9]

    def _camera_xy(self) -> np.ndarray:
        """Where the camera is now over the table (x, y) [m]."""
        p, yaw = self.rig.tcp
        offset = self.kinematics.rotation(yaw) @ self.looking.wrist.p_tcp_cam
        return (p + offset)[:2]

    def _sighting(self, xy_predicted: np.ndarray):
        """The live frame's region nearest the prediction (its distance to the region's
        outline on the table, 0 inside it): (silhouette, camera, its centroid on the table
        [m]), or None when no region lies within `FOLLOW_GATE`."""
        silhouettes, camera = self._frame()
        best = None
        for sil in silhouettes:
            d = self._distance(sil, camera, xy_predicted)
            if d < FOLLOW_GATE and (best is None or d < best[0]):
                best = (d, sil, camera, self.looking.table_xy(camera, sil.centroid))
        return None if best is None else best[1:]

    def _distance(self, sil: Silhouette, camera, xy: np.ndarray) -> float:
        """From a table point to a silhouette's region on the table [m] (0 inside it)."""
        table_z = self.looking.setup.table_height
        try:
            uv = camera.project(np.array([[*xy, table_z]]))[0]
            outline = camera.intersect_plane(sil.boundary, table_z)[:, :2]
        except PlannerError:
            return np.inf
        u0, v0, u1, v1 = sil.box
        iu, iv = int(np.floor(uv[0])), int(np.floor(uv[1]))
        if u0 <= iu < u1 and v0 <= iv < v1 and sil.box_mask[iv - v0, iu - u0]:
            return 0.0
        return float(np.min(np.linalg.norm(outline - xy, axis=1)))
