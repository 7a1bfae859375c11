"""An episode's moving object and closed loop, attached to a started `GraspEpisode`.

`attach_dynamics(episode)` is called by `GraspEpisode.start` once the rig and the sequence
exist, before any phase runs (the moment the robot starts to look). With
``config.motion`` it draws the motion from the episode's adversity seed
(`symgrasp.sim.motion.draw_motion`), starts it (a belt moves from now on) and runs its
driver after every control period (a push during the approach). With ``config.loop ==
"closed"`` it replaces the sequence's parallax and approach phases by the closed loop's
(`symgrasp.controllers.servo.ClosedLoop`), giving it the wrist camera at `TRACK_SIZE`, a
colour and depth view of the same instant, and the ground truth of the object's motion
for the record. A still object with the open loop gets nothing (None): that episode is
today's, bit for bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from symgrasp.controllers.servo import ClosedLoop
from symgrasp.controllers.servo_look import FollowingLook
from symgrasp.sim.motion import MotionDriver, draw_motion
from symgrasp.sim.render import SceneRenderer, wrist_camera

TRACK_SIZE = (320, 240)  # (width, height) of the closed loop's live wrist images [px]


class Dynamics:
    """The motion driver and closed loop of one episode (see the module)."""

    def __init__(self, episode: Any):
        c = episode.config
        scene, rig, renderer = episode.scene, episode.sequence.rig, episode.renderer
        body = episode.body
        believed = (
            (lambda cam: cam) if episode.camera_error is None else episode.camera_error.believed
        )
        self.loop = c.loop
        self.motion = None
        if c.motion is not None:
            self.motion = MotionDriver(scene, body, draw_motion(c.motion, c.adversity_seed))
            monitor, driver = rig.monitor, self.motion

            def monitored() -> None:
                driver.update(rig.phase)
                monitor()

            rig.monitor = monitored
            self.motion.start()
        self.closed = None
        if c.loop == "closed":
            self._view_pose = (np.zeros(3), np.eye(3))

            live = SceneRenderer(scene, renderer.sensor, samples=0)

            def frame():
                return live.wrist_rgb(TRACK_SIZE), believed(wrist_camera(scene, TRACK_SIZE))

            def depth_view():
                d = scene.data
                self._view_pose = (d.xpos[body].copy(), d.xmat[body].reshape(3, 3).copy())
                image, depth = renderer.wrist_rgb(), episode.depth_frame()
                return image, depth, believed(wrist_camera(scene))

            def truth(p_world: np.ndarray) -> np.ndarray:
                d = scene.data
                x0, R0 = self._view_pose
                return d.xpos[body] + d.xmat[body].reshape(3, 3) @ (R0.T @ (p_world - x0))

            self.closed = ClosedLoop(episode.sequence, frame, depth_view, truth)
            episode.sequence.phases.update(self.closed.phases)
            episode.sequence.phases.update(FollowingLook(self.closed).phases)

    def to_dict(self) -> dict[str, Any]:
        """The record's keys: ``loop``, ``motion`` (the draws and when they acted) and
        ``tracking`` (`symgrasp.controllers.tracking_log.TrackingLog`, closed loop), or None."""
        return {
            "loop": self.loop,
            "motion": None if self.motion is None else self.motion.to_dict(),
            "tracking": None if self.closed is None else self.closed.log.to_dict(),
        }


def attach_dynamics(episode: Any) -> Dynamics | None:
    """The episode's `Dynamics`, or None for a still object and the open loop."""
    c = episode.config
    if c.motion is None and c.loop == "open":
        return None
    return Dynamics(episode)
