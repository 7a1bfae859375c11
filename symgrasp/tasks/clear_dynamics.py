"""A clear on a belt: the table top moves (`symgrasp.sim.motion`) and every pick is the
closed loop's (`symgrasp.controllers.servo.ClosedLoop` with the following survey and
inspection of `symgrasp.controllers.servo_look`), as `symgrasp.tasks.dynamics` wires it for
one object.

`BeltPicks(episode, rig)` starts the belt (the moment the robot starts to look) and gives
the `symgrasp.controllers.clearing.Picker` its ``closed`` factory: per pick, a `ClosedLoop`
on the pick's state and looking, with the live wrist frames at
`symgrasp.tasks.dynamics.TRACK_SIZE`, a colour and depth view of one instant (the depth with
the sensor's noise, `symgrasp.tasks.setup.noisy_depth`) and the ground truth of the picked
object's motion since that view (for the tracking record only); its survey, looking on the
way, does not take what lies in the bin for an object (`over_bin`). `left_workspace` names
the objects the belt carried out of the workspace unpicked.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from symgrasp.controllers.looking import Looking
from symgrasp.controllers.rig import Rig
from symgrasp.controllers.servo import ClosedLoop
from symgrasp.controllers.state import SequenceState
from symgrasp.sim.drop_bin import DEFAULT_BIN
from symgrasp.sim.motion import MotionDriver, draw_motion
from symgrasp.sim.render import wrist_camera
from symgrasp.sim.workspace import WORKSPACE
from symgrasp.tasks.dynamics import TRACK_SIZE
from symgrasp.tasks.setup import noisy_depth

BIN_MARGIN = 0.03  # a region this near the bin's walls is the bin's (its walls, its rim) [m]


class BeltPicks:
    """The belt of a clear episode and its closed-loop picks (see the module).

    Args:
        episode: the `symgrasp.tasks.clearing.ClearEpisode` (its scene, its renderer while
            the picks run, ``config.motion`` a conveyor).
        rig: the robot on its scene.
    """

    def __init__(self, episode: Any, rig: Rig):
        self.episode, self.rig = episode, rig
        scene = episode.scene
        first = int(scene.ids.object_bodies[0])  # a belt moves the table, not one body
        motion = draw_motion(episode.config.motion, episode.config.seed)
        self.belt = MotionDriver(scene, first, motion)
        self.belt.start()

    def loop(self, state: SequenceState, looking: Looking) -> ClosedLoop:
        """The closed loop of one pick (its ``grasping`` is set by the picker once the
        object is identified)."""
        episode, scene = self.episode, self.episode.scene
        renderer = episode.renderer
        deferred = looking.deferred  # the picker's; the survey looks over the bin on its way
        looking.deferred = lambda xy: deferred(xy) or self.over_bin(xy)
        at_view: dict[str, np.ndarray] = {}
        sequence = SimpleNamespace(
            rig=self.rig, state=state, setup=looking.setup, looking=looking, grasping=None
        )

        def frame():
            return renderer.wrist_rgb(TRACK_SIZE), wrist_camera(scene, TRACK_SIZE)

        def depth_view():
            d = scene.data
            at_view["xpos"], at_view["xmat"] = d.xpos.copy(), d.xmat.copy()
            depth = noisy_depth(renderer, episode.config.seed)
            return renderer.wrist_rgb(), depth, wrist_camera(scene)

        def truth(p_world: np.ndarray) -> np.ndarray:
            body = loop.grasping.object_body
            d = scene.data
            x0, R0 = at_view["xpos"][body], at_view["xmat"][body].reshape(3, 3)
            return d.xpos[body] + d.xmat[body].reshape(3, 3) @ (R0.T @ (p_world - x0))

        loop = ClosedLoop(sequence, frame, depth_view, truth)
        return loop

    @staticmethod
    def over_bin(xy: np.ndarray) -> bool:
        """Whether a table point [m] lies over the bin (its walls with `BIN_MARGIN`)."""
        d = np.abs(np.asarray(xy, dtype=float) - np.asarray(DEFAULT_BIN.centre))
        return bool(np.all(d <= np.asarray(DEFAULT_BIN.inner_half) + BIN_MARGIN))

    def left_workspace(self, names: list[str], where: list[str]) -> tuple[str, ...]:
        """The objects not in the bin whose centre is outside the workspace."""
        scene = self.episode.scene
        return tuple(
            name
            for k, (name, w) in enumerate(zip(names, where, strict=True))
            if w != "bin" and not WORKSPACE.contains(scene.object_position(k)[:2])
        )
