"""The closed loop's live wrist frames (`symgrasp.controllers.servo`): each finds the object
again, registers the planned outline onto it and updates the constant-velocity filter, or
tells a push.

A frame is rendered only when the loop can use it: with the camera over the prediction
while tracking (within `MAX_VIEW_ANGLE`: a solid's silhouette shifts seen aslant), or up
to `BLIND_ANGLE` aslant in the strike, where it only counts as a surprise. The frame's
silhouette nearest the predicted outline has its points on the image border dropped and
the rest dropped onto the plane of the extremal contour; the planned outline is registered
onto them (`symgrasp.planner.tracking.OutlineTracker`: the same contact pair, moved). A
registration within `MAX_RMS` and `GATE` of the prediction updates the filter; a well
fitted one farther away is a push (the filter starts again from it).
"""

from __future__ import annotations

import time

import numpy as np

from symgrasp.controllers.servo_geometry import far_side
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.silhouette import find_silhouettes
from symgrasp.planner.tracking import Pose2D

MAX_RMS = 0.0025  # largest registration residual of an accepted frame [m]
BORDER_PX = 2.0  # outline points this near the image border are the border's [px]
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


class LiveFrames:
    """The frame measurement of `symgrasp.controllers.servo.ClosedLoop` (its base: the
    loop's rig, filter, tracker, log and flags are the loop's own)."""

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
