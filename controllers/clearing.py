"""Clearing a table: one pick at a time into a bin, looking again after each.

A pick is the grasp sequence's looking and grasping phases (`symgrasp.controllers.looking`,
`symgrasp.controllers.grasping`) with two changes for a table holding several objects:

- plan among neighbours: every other silhouette of the inspection view, back-projected to
  the table plane (a tall neighbour's top edge lands outside its footprint: the outline
  errs on the safe side), is a `symgrasp.planner.neighbours.Neighbour`; the chooser judges the
  planner's grasps against them (the open jaws must fit between) and takes the best that
  fits. An object no grasp can reach (or any failed pick) is deferred: the next picks try
  the other objects first, and it is tried again after a neighbour has gone; one that no
  grasp can take with no neighbour around (too wide for the jaws) is abandoned.
- look again, cheaply: the next pick inspects the last survey's other regions straight
  away (the inspection is a fresh look at each); only when none is left, or nothing is
  where one was seen, does it survey again; a survey that sees nothing ends the clearing.
- after the lift, instead of hold and release: ``transport`` (the object carried over the
  bin at the travelling height) and ``drop`` (the jaws opened, the object left to fall in).

Phases and their simulated-time limits: `PICK_LIMITS`. Which object the jaws are going for
is the simulator's bookkeeping (`identify`, used only to measure the lift and the pad
contacts, as the single-object sequence uses its object's body); the robot's choice comes
from the images alone.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import Failure, FailureKind
from symgrasp.controllers.grasping import APPROACH_SPEED, Grasping
from symgrasp.controllers.looking import Capture, Looking
from symgrasp.controllers.rig import Rig
from symgrasp.controllers.sequence import TIME_LIMITS, run_phase
from symgrasp.controllers.servo import ClosedLoop
from symgrasp.controllers.servo_look import FollowingLook
from symgrasp.controllers.state import SequenceSetup, SequenceState, WorldGrasp
from symgrasp.controllers.wrist import Wrist
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasps import Grasp
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.neighbours import Neighbour
from symgrasp.planner.silhouette import Silhouette

PICK_LIMITS = {
    **{name: TIME_LIMITS[name] for name in ("survey", "inspect", "parallax", "plan")},
    **{name: TIME_LIMITS[name] for name in ("pre_grasp", "descend", "close", "lift")},
    "transport": 6.0,
    "drop": 3.0,
}
PICK_PHASES = tuple(PICK_LIMITS)
# The quill carries an object this far below its top stop: at the stop itself the loaded
# quill did not settle (tracking error 2.5 mm with the box).
TRAVEL_BELOW_TOP = 0.02  # [m]
DROP_WAIT = 0.25  # jaws open over the bin before the arm leaves [s]
LIFT_SPEED = 0.25  # lifting to the travelling height [m/s]
GRASP_BAND = 0.002  # half width of the band along a grasp that identifies its object [m]
DEFER_RADIUS = 0.02  # a survey region this near a deferred object is that object [m]
# Plan failures that say no grasp of the jaws takes the object: with no neighbour in the
# way, nothing can change that, and the object is abandoned.
UNGRASPABLE = (FailureKind.NO_ACCESSIBLE_GRASP, FailureKind.TOO_WIDE)

# (contour [m], gripper, mu, neighbours) -> the grasp to execute, or None.
ClearPlanner = Callable[
    [Contour, ParallelJawGripper, float | None, Sequence[Neighbour]], Grasp | None
]


@dataclass
class PickState:
    """One pick: the sequence state of its phases, and what it went for.

    Attributes:
        sequence: the looking and grasping phases' state (grasp, contacts, lift, failure).
        body: body id of the object the jaws went for (simulator bookkeeping), or None
            before the inspection found one.
        neighbours: the neighbours the plan was judged among.
        table_clear: True when the survey saw nothing (the table looks clear).
        given_up: True when every region the survey saw is an object already found
            ungraspable with no neighbour that could move away (nothing left to try).
    """

    sequence: SequenceState = field(default_factory=SequenceState)
    body: int | None = None
    neighbours: tuple[Neighbour, ...] = ()
    table_clear: bool = False
    given_up: bool = False

    @property
    def failure(self) -> Failure | None:
        """The pick's first failure, or None."""
        return self.sequence.failure


def _grasp_band(grasp: WorldGrasp) -> np.ndarray:
    """A thin quadrilateral along the inner 70 % of the grasp's chord, world (4, 3) [m]:
    inside the object the jaws close on."""
    p1, p2 = np.asarray(grasp.p1_world, dtype=float), np.asarray(grasp.p2_world, dtype=float)
    centre, half = 0.5 * (p1 + p2), 0.35 * (p2 - p1)
    across = np.array([-half[1], half[0], 0.0])
    across *= GRASP_BAND / max(float(np.linalg.norm(across)), 1e-9)
    return np.array([centre - half - across, centre + half - across,
                     centre + half + across, centre - half + across])  # fmt: skip


class Picker:
    """Picks one object after another off the table into the bin.

    Args:
        rig: the robot on the scene.
        setup: workspace, table, friction and gripper.
        capture: takes a wrist-camera image with its (believed) camera model.
        choose: the grasp among neighbours (`ClearPlanner`).
        identify: a closed world polygon (N, 3) [m] -> body id of the object seen inside
            it (the inspected contour; then a band along the planned grasp), or None
            (bookkeeping: which object's contacts and lift to measure).
        lowest_point: body id -> its lowest point z [m].
        drop_spots: where the arm lets go over the bin, in turn, shape (K, 2) [m] (spots
            spread over the bin, so the drops do not pile up in one place).
        drop_low: lowest the carried object's lowest point comes down to over the bin
            before the jaws open, z [m] (just above the walls).
        closed: (a pick's state, its looking) -> the pick's `ClosedLoop` (objects on a
            belt: its following survey and inspection, parallax, approach and close replace
            the open loop's, every pick surveys afresh); None: open-loop picks.
    """

    def __init__(
        self,
        rig: Rig,
        setup: SequenceSetup,
        capture: Capture,
        choose: ClearPlanner,
        identify: Callable[[np.ndarray], int | None],
        lowest_point: Callable[[int], float],
        drop_spots: np.ndarray,
        drop_low: float,
        closed: Callable[[SequenceState, Looking], ClosedLoop] | None = None,
    ):
        self.rig = rig
        self.setup = setup
        self.capture = capture
        self.choose = choose
        self.identify = identify
        self.lowest_point = lowest_point
        self.drop_spots = np.asarray(drop_spots, dtype=float).reshape(-1, 2)
        self.drops = 0
        self.drop_low = float(drop_low)
        self.closed = closed
        self.wrist = Wrist.from_model(rig.model)
        self.deferred: list[np.ndarray] = []
        # objects no grasp can take, alone (no neighbour to wait for): never tried again
        self.abandoned: list[np.ndarray] = []
        self.pending: list[np.ndarray] = []  # the last survey's regions not yet picked
        self.top_z = rig.ik.kinematics.z0 - TRAVEL_BELOW_TOP  # travelling tcp height [m]

    def pick(self) -> PickState:
        """Look, choose an object and a grasp among its neighbours, take it to the bin.

        Returns:
            The pick's state; ``table_clear`` when the survey saw nothing, a failure
            otherwise when a phase failed (the object is then deferred).
        """
        pick = PickState()
        st = pick.sequence
        looking = Looking(self.rig, self.setup_from_here(), st, self.wrist, self.capture)
        looking.deferred = self._deferred
        loop = None if self.closed is None else self.closed(st, looking)
        look = {"survey": looking.survey, "inspect": looking.inspect, "parallax": looking.parallax}
        if loop is not None:  # on a belt what was seen is gone: no pending regions
            look.update(FollowingLook(loop).phases, parallax=loop.parallax)
            self.pending = []
        pending = self._order(self.pending)
        self.pending = []
        from_pending = bool(pending) and not self._deferred(pending[0])
        if from_pending:
            # the last survey's other regions: inspect them without surveying again
            st.candidates = pending
        elif not self._survey(st, look["survey"], pick):
            return pick
        st.candidates = [c for c in st.candidates if not self._near(c, self.abandoned)]
        if not st.candidates:
            pick.given_up = True
            return pick
        if not self._run(st, "inspect", look["inspect"]) and from_pending:
            # nothing where the last survey saw it (moved, or gone): survey afresh
            st.failure = None
            if not self._survey(st, look["survey"], pick) or not self._run(
                st, "inspect", look["inspect"]
            ):
                self._defer(st)
                return pick
        elif st.failure is not None:
            self._defer(st)  # what it lost there, the next picks try after the others
            return pick
        if not self._run(st, "parallax", look["parallax"]):
            self._defer(st)
            return pick
        chosen = self._inspected_region(st)
        self.pending = [c for c in st.candidates if c is not chosen]
        pick.neighbours = self._neighbours(st, looking.view_silhouettes)
        pick.body = self.identify(looking.world_contour())
        if pick.body is None:
            self._run(st, "plan", self._nothing_there)
            return pick

        def grasping_of(body: int) -> Grasping:
            return Grasping(
                self.rig,
                self.setup,
                st,
                self.wrist,
                lambda contour, gripper, mu: self.choose(contour, gripper, mu, pick.neighbours),
                looking.world_contour,
                body,
                lambda: self.lowest_point(body),
            )

        grasping = grasping_of(pick.body)
        if not self._run(st, "plan", grasping.plan):
            self._defer(st)
            if st.failure.kind in UNGRASPABLE and not pick.neighbours:
                self._abandon(st)
            return pick
        # the object the jaws close on: where the grasp is (a silhouette of two touching
        # objects outlines both; the grasp is on one of them)
        pick.body = self.identify(_grasp_band(st.grasp)) or pick.body
        if pick.body != grasping.object_body:
            grasping = grasping_of(pick.body)
        body = pick.body
        approach = (
            ("pre_grasp", grasping.pre_grasp),
            ("descend", grasping.descend),
            ("close", grasping.close),
        )
        if loop is not None:
            loop.grasping = grasping
            approach = (("pre_grasp", loop.pre_grasp), ("descend", loop.descend),
                        ("close", loop.close))  # fmt: skip
        phases = (
            *approach,
            ("lift", lambda: self._lift(grasping, st)),
            ("transport", lambda: self._transport(st, body)),
            ("drop", lambda: self._drop(st)),
        )
        for name, method in phases:
            if not self._run(st, name, method):
                self._defer(st)  # tried after the others: no same grasp again at once
                self._open_and_raise(st)
                break
        return pick

    # ------------------------------------------------------------------ steps

    def setup_from_here(self) -> SequenceSetup:
        """The setup with the survey views nearest the tcp first (after a drop the arm is
        over the bin: the nearer view saves a move across the workspace)."""
        p, _ = self.rig.tcp
        views = np.asarray(self.setup.survey_xy, dtype=float)
        order = np.argsort(np.linalg.norm(views - p[:2], axis=1), kind="stable")
        return dataclasses.replace(self.setup, survey_xy=views[order])

    def _run(self, st: SequenceState, name: str, method: Callable[[], None]) -> bool:
        return run_phase(self.rig, st, name, method, PICK_LIMITS[name]).ok

    def _survey(self, st: SequenceState, survey: Callable[[], None], pick: PickState) -> bool:
        """Run the survey; False (``table_clear`` when it saw nothing) if it failed."""
        if not self._run(st, "survey", survey):
            pick.table_clear = st.failure.kind is FailureKind.NO_OBJECT_IN_VIEW
            return False
        st.candidates = self._order(st.candidates)
        return True

    def _deferred(self, xy: np.ndarray) -> bool:
        return self._near(xy, self.deferred)

    @staticmethod
    def _near(xy: np.ndarray, places: list[np.ndarray]) -> bool:
        return any(np.linalg.norm(xy - d) < DEFER_RADIUS for d in places)

    def _abandon(self, st: SequenceState) -> None:
        """Never try this object again (where it was found, and its survey region)."""
        self.abandoned.append(np.asarray(st.object_xy, dtype=float))
        chosen = self._inspected_region(st)
        if chosen is not None:
            self.abandoned.append(chosen)

    def _defer(self, st: SequenceState) -> None:
        """Put off the object this pick went for: where inspection found it and the survey
        region it was inspected from."""
        if st.object_xy is not None:
            self.deferred.append(np.asarray(st.object_xy, dtype=float))
            chosen = self._inspected_region(st)
            if chosen is not None:
                self.deferred.append(chosen)

    @staticmethod
    def _inspected_region(st: SequenceState) -> np.ndarray | None:
        """The survey region the inspection went to: the candidate nearest the object."""
        if not st.candidates or st.object_xy is None:
            return None
        return min(st.candidates, key=lambda c: float(np.linalg.norm(c - st.object_xy)))

    def _order(self, candidates: list[np.ndarray]) -> list[np.ndarray]:
        """Survey regions, those near a deferred object last (in the survey's order)."""

        first = [c for c in candidates if not self._deferred(c)]
        return first + [c for c in candidates if self._deferred(c)]

    def _neighbours(
        self, st: SequenceState, silhouettes: list[Silhouette]
    ) -> tuple[Neighbour, ...]:
        """The inspection view's other silhouettes on the table plane (world xy [m])."""
        sil, camera = st.view
        out = []
        for k, other in enumerate(silhouettes):
            if np.linalg.norm(other.centroid - sil.centroid) < 1.0:  # the target itself
                continue
            try:
                xy = camera.intersect_plane(other.boundary, self.setup.table_height)[:, :2]
                centre = camera.intersect_plane(other.centroid[None], self.setup.table_height)
                name = f"{k} at ({centre[0, 0]:.3f}, {centre[0, 1]:.3f}) m"
                out.append(Neighbour(name, xy))
            except PlannerError:  # a silhouette the table plane cannot hold: no neighbour
                continue
        return tuple(out)

    def _nothing_there(self) -> None:
        raise ControlError("no object lies where the inspection saw one", FailureKind.LOST_OBJECT)

    def _lift(self, grasping: Grasping, st: SequenceState) -> None:
        """Straight up to the travelling height at `LIFT_SPEED` (one move instead of the
        single-object lift and a second move up), failing as the sequence's lift does when
        the object rose less than LIFT_CHECK x LIFT_HEIGHT."""
        p, _ = self.rig.tcp
        self.rig.move_to(np.array([*p[:2], self.top_z]), st.yaw, LIFT_SPEED)
        grasping.check_lifted()

    def _transport(self, st: SequenceState, body: int) -> None:
        """Carry the object over the bin at the travelling height, then lower it until its
        lowest point is at ``drop_low`` (dropped from the travelling height, round objects
        bounced out of the bin). The objects already in the bin may stand above its walls:
        a descent they stop (the arm does not settle) ends here, the object on the pile."""
        rig = self.rig
        spot = self.drop_spots[self.drops % len(self.drop_spots)]
        self.drops += 1
        rig.move_to(np.array([*spot, self.top_z]), st.yaw)
        lower = self.lowest_point(body) - self.drop_low
        if lower <= 0:
            return
        try:
            rig.move_to(np.array([*spot, self.top_z - lower]), st.yaw, APPROACH_SPEED)
        except ControlError as err:
            if err.failure is None or err.failure.kind is not FailureKind.ARM_NOT_SETTLED:
                raise

    def _drop(self, st: SequenceState) -> None:
        """Open the jaws over the bin, wait, raise the quill straight up (a move across from
        the lowered drop pose swept the pile's top object out of the bin)."""
        rig = self.rig
        rig.gripper.open_to(rig.data, self.setup.gripper.max_opening)
        rig.wait(DROP_WAIT)
        p, _ = rig.tcp
        if p[2] < self.top_z - 1e-3:
            rig.move_to(np.array([*p[:2], self.top_z]), st.yaw)

    def _open_and_raise(self, st: SequenceState) -> None:
        """After a failed phase: open the jaws and raise the quill, so the next pick starts
        clear of the table (a failure here is not the pick's: it stays as it was)."""
        rig = self.rig
        try:
            rig.deadline = rig.data.time + PICK_LIMITS["drop"]
            rig.gripper.open_to(rig.data, self.setup.gripper.max_opening)
            p, _ = rig.tcp
            yaw = st.yaw if st.yaw is not None else rig.tcp[1]
            rig.move_to(np.array([*p[:2], self.top_z]), yaw)
        except (ControlError, PlannerError):
            pass
        finally:
            rig.deadline = np.inf
