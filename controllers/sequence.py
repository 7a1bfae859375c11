"""The grasp sequence as an explicit state machine over a running MuJoCo scene.

Phases, in order, each with a simulated-time limit (`TIME_LIMITS`) and a typed failure
(`symgrasp.controllers.failures`): survey, inspect, parallax (`symgrasp.controllers.looking`), plan,
pre_grasp, descend, close, lift, hold, release (`symgrasp.controllers.grasping`). The table
`GraspSequence.phases` maps each name to the method that runs it. With
``SequenceSetup.vision == "rgbd"`` the parallax phase measures the heights from one depth
frame instead of two transverse views.

The robot's input/output on the scene is a `symgrasp.controllers.rig.Rig` (the control loop, the
health monitors and the frame callback). Images are taken only in the looking phases,
through the `capture` callable the caller supplies; the grasp planner is a callable too
(`GraspPlanner`), so the sequence runs any planner on the same contour.

The planned grasp reaches the robot in world coordinates: the inspection view's silhouette
is back-projected to the heights that parallax measured along it (the extremal contour),
the planner works on that contour in metres, and its contacts keep their heights.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import Failure, FailureKind
from symgrasp.controllers.grasping import HOLD_TIME, Grasping
from symgrasp.controllers.looking import Capture, CaptureDepth, Looking
from symgrasp.controllers.rig import Rig
from symgrasp.controllers.state import (
    GraspPlanner,
    PhaseLog,
    SequenceSetup,
    SequenceState,
    WorldGrasp,
)
from symgrasp.controllers.wrist import Wrist
from symgrasp.planner.errors import PlannerError, SymgraspError

__all__ = [
    "CREEP_FREE",
    "PHASES",
    "TIME_LIMITS",
    "GraspPlanner",
    "GraspSequence",
    "SequenceSetup",
    "WorldGrasp",
]

# Simulated-time limit of each phase [s], in the order the phases run.
TIME_LIMITS = {
    "survey": 8.0,  # views until one shows a region wholly inside it
    "inspect": 8.0,  # up to MAX_CANDIDATES survey regions looked at
    "parallax": 4.0,
    "plan": 0.5,
    "pre_grasp": 5.0,
    "descend": 3.0,
    "close": 2.0,
    "lift": 3.0,
    "hold": HOLD_TIME + 0.5,
    "release": 4.0,
}
PHASES = tuple(TIME_LIMITS)
# The phases in which a still object's creep changes nothing (`Rig.free_phases`): before
# the pads touch it (resting on a still table, nothing loads it sideways) and the release
# (the hold has been scored; the object is put down).
CREEP_FREE = (*PHASES[: PHASES.index("close")], "release")
LOOKING_PHASES = ("survey", "inspect", "parallax")


class GraspSequence:
    """Runs the phases in order on a `Rig`; the first failure ends the sequence.

    Args:
        rig: the robot on the scene.
        setup: workspace, table, friction and gripper.
        capture: takes a wrist-camera image and returns it with its camera model.
        planner: chooses the grasp on the extremal contour.
        object_body: body id of the object (pad contacts, slip).
        lowest_point: returns the object's lowest point z [m] (lift measurement).
        capture_depth: takes a colour and depth frame (``setup.vision == "rgbd"``), or None.

    Attributes:
        state: what the phases learned and measured.
        looking: the looking phases; grasping: the planning and grasping phases.
        phases: phase name -> the method running it, in `PHASES` order.
    """

    def __init__(
        self,
        rig: Rig,
        setup: SequenceSetup,
        capture: Capture,
        planner: GraspPlanner,
        object_body: int,
        lowest_point: Callable[[], float],
        capture_depth: CaptureDepth | None = None,
    ):
        self.rig = rig
        self.setup = setup
        self.planner = planner
        self.state = SequenceState()
        wrist = Wrist.from_model(rig.model)
        self.looking = Looking(rig, setup, self.state, wrist, capture, capture_depth)
        self.grasping = Grasping(
            rig,
            setup,
            self.state,
            wrist,
            planner,
            self.looking.world_contour,
            object_body,
            lowest_point,
        )
        look, grasp = self.looking, self.grasping
        self.phases: dict[str, Callable[[], None]] = {
            "survey": look.survey,
            "inspect": look.inspect,
            "parallax": look.parallax,
            "plan": grasp.plan,
            "pre_grasp": grasp.pre_grasp,
            "descend": grasp.descend,
            "close": grasp.close,
            "lift": grasp.lift,
            "hold": grasp.hold,
            "release": grasp.release,
        }
        assert tuple(self.phases) == PHASES

    def run(self) -> SequenceState:
        """Run every phase in order until one fails; returns the state."""
        for name in PHASES:
            if not self.run_phase(name).ok:
                break
        return self.state

    def run_phase(self, name: str) -> PhaseLog:
        """Run one phase under its time limit (`run_phase`); a failure is logged, never raised.

        Args:
            name: one of `PHASES`; the phases before it must have run.
        """
        return run_phase(self.rig, self.state, name, self.phases[name], TIME_LIMITS[name])


def run_phase(
    rig: Rig, state: SequenceState, name: str, method: Callable[[], None], limit: float
) -> PhaseLog:
    """Run one phase's method under a simulated-time limit; a failure is logged, never raised.

    Args:
        rig: the robot (its phase name and deadline are set while the phase runs).
        state: the sequence's state: the phase's log is appended to ``state.phases``, a
            failure (`classify`) sets ``state.failure``.
        name: the phase's name.
        method: runs the phase; raises a `SymgraspError` when it fails.
        limit: simulated-time limit [s].

    Returns:
        The phase's log.
    """
    rig.begin_phase(name, limit)
    t_sim, t_wall = rig.data.time, time.perf_counter()
    failure = None
    try:
        method()
    except SymgraspError as err:
        failure = classify(err, name)
    rig.deadline = np.inf
    log = PhaseLog(name, rig.data.time - t_sim, time.perf_counter() - t_wall, failure)
    state.phases.append(log)
    if failure is not None:
        state.failure = failure
    return log


def classify(err: SymgraspError, phase: str) -> Failure:
    """The failure an error means in `phase`: its own kind, else one by where it happened.

    A `ControlError` with a kind keeps it, one without is a refused command; a planner
    error is a vision failure in the looking phases and a planning failure elsewhere; any
    other error is a crash.
    """
    detail = str(err).splitlines()[0] if str(err) else type(err).__name__
    if isinstance(err, ControlError) and err.failure is not None:
        return err.failure.in_phase(phase)
    if isinstance(err, ControlError):
        return Failure(FailureKind.CONTROL, detail, phase=phase)
    if isinstance(err, PlannerError):
        kind = FailureKind.VISION if phase in LOOKING_PHASES else FailureKind.PLANNING
        return Failure(kind, detail, phase=phase)
    return Failure(FailureKind.CRASH, f"{type(err).__name__}: {detail}", phase=phase)
