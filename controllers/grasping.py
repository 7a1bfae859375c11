"""The planning and grasping phases of the grasp sequence: plan the grasp, take it, hold it.

4. plan: the world contour (`symgrasp.controllers.looking`) fitted with a B-spline in metres, a
   grasp
   from the planner for the gripper measured in the compiled model (flat pads or thin
   fingers: `closing_line` says where its axis goes), lifted to the contour's heights
   (`WorldGrasp`); with ``grasp_mode`` "internal" (or "any" when the planner has none) an
   expansive grasp of a hole of the silhouette (`symgrasp.planner.holes`).
5. pre_grasp: tcp above the grasp centre at the raised height, the jaws' closing axis
   along the grasp's closing direction, jaws open to the planned width plus clearance
   (closed, for an internal grasp: they go down into the hole).
6. descend: straight down until the pad tops are just above the contacts' height, the
   pad bottoms clear of the table.
7. close: squeeze at the actuator's force limit until the jaws stop (or `CLOSE_MAX_TIME`);
   both pads must then touch the object. An internal grasp spreads the jaws instead, and
   its contacts are those of the whole jaws (their backs push on the hole).
8. lift: straight up by `LIFT_HEIGHT`; fails as "not lifted" when the object did not rise
   with the jaws (`LIFT_CHECK`).
9. hold: `HOLD_TIME` still, measuring the object's slip relative to the pads (the largest
   displacement and its rate); fails as "dropped" when a pad lost the object.
10. release: put the object down, open, retract.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.gripper import PadContacts
from symgrasp.controllers.rig import CONTROL_DT, MOVE_SPEED, SETTLE_TOL, Rig
from symgrasp.controllers.state import GraspPlanner, SequenceSetup, SequenceState, WorldGrasp
from symgrasp.controllers.wrist import Wrist
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import Grasp, _rank_key
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.holes import find_hole_grasps
from symgrasp.planner.periodic import wrap_angle
from symgrasp.planner.spline_fit import SMOOTHING_WORLD

APPROACH_SPEED = 0.15  # vertical approach speed [m/s]
LIFT_SPEED = 0.075  # lift speed [m/s]: its ease's peak acceleration 0.15 m/s^2 (see below)
# The descent and the put-down come at the free move's speed (`MOVE_SPEED`, bounded by the
# quill's `JOINT_SPEED`) to FAST_APPROACH_MARGIN above where something can touch, then at
# APPROACH_SPEED: the descent until the pad bottoms are the margin above where the pad tops
# will be (just above the contour at the contacts: where the pads land when they are not
# beside the object; the clearing task's picks descend the same way), the put-down until
# the object's bottom is the margin above the table. Measured (docs/RESULTS.md, "Episode
# speed"): the descent 1.67 -> 1.01 s, the release 1.96 -> 1.29 s of simulated time
# (medians of 10 episodes), nothing that succeeded in the default suite failed.
FAST_APPROACH_MARGIN = 0.02  # [m]
# After the put-down the jaws open this much wider than they held the object before the
# arm leaves (at most RELEASE_WAIT): the pads then stand clear of it (they open at about
# 0.1 m/s: 0.1 s instead of the fixed 0.3 s).
RELEASE_OPENING = 0.01  # [m]
RELEASE_WAIT = 0.3  # [s]
LIFT_HEIGHT = 0.10  # [m]
# The lift's cubic ease peaks at 2.67 LIFT_SPEED^2 / LIFT_HEIGHT of acceleration: at 0.15
# m/s the pads carried m (g + 0.6 m/s^2), 6 % over the weight, which near the friction
# limit is the difference between held and lost. At 0.075 m/s (1.5 %, the lift 2 s instead
# of 1 of simulated time) the limit suite's tuning episodes (`--objects all,novel3d:0..29
# --seed 7`) held 43 and 39 of 57 with symmetry and pca instead of 40 and 37, none lost;
# at 0.05 m/s the longer loaded lift let the ring creep out of the hold (docs/RESULTS.md,
# "Near the friction limit").
HOLD_TIME = 1.0  # [s]
# Lowest pad bottom above the table [m]: low enough that the pads cover most of the side of
# a flat piece 6 mm thick (at 3 mm the pads squeezed only its top half, and it tipped out
# of the jaws: novel objects 2 and 49 of the tuning range), above the arm's 1 mm settling
# tolerance.
TABLE_CLEARANCE = 0.0015
PAD_TOP_ABOVE_CONTOUR = 0.004  # the pad top this far above the extremal contour [m]
# The lift fails (NOT_LIFTED, in the lift phase) when the object's lowest point rose less
# than this fraction of LIFT_HEIGHT: it stayed on the table, or slid out of the jaws.
LIFT_CHECK = 0.5
CLOSE_MIN_TIME = 0.25  # shortest squeeze before the jaws count as stopped [s]
CLOSE_MAX_TIME = 1.5  # longest squeeze: then the pad contacts decide, stopped or not [s]
# The jaws count as stopped when the opening moved less than CLOSE_STOP_MOTION [m] over
# the last CLOSE_STOP_WINDOW [s] (a window, because the pads chatter by ~0.1 mm).
CLOSE_STOP_MOTION = 5e-4
CLOSE_STOP_WINDOW = 0.1


class Grasping:
    """The planning and grasping phases on a rig; each fills in the shared state.

    Args:
        rig: the robot on the scene.
        setup: workspace, table, friction and gripper.
        state: the sequence's state, written in place.
        wrist: the camera and pads in the tcp frame.
        planner: chooses the grasp on the world contour.
        world_contour: () -> the extremal contour in the world [m], shape (N, 3).
        object_body: body id of the object (pad contacts, slip).
        lowest_point: () -> the object's lowest point z [m] (lift measurement).
    """

    def __init__(
        self,
        rig: Rig,
        setup: SequenceSetup,
        state: SequenceState,
        wrist: Wrist,
        planner: GraspPlanner,
        world_contour: Callable[[], np.ndarray],
        object_body: int,
        lowest_point: Callable[[], float],
    ):
        self.rig = rig
        self.setup = setup
        self.state = state
        self.wrist = wrist
        self.planner = planner
        self.world_contour = world_contour
        self.object_body = object_body
        self.lowest_point = lowest_point
        self.settled_low = lowest_point()
        self.top_z = rig.ik.kinematics.z0  # tcp height with the quill raised [m]

    # ------------------------------------------------------------------ planning

    def plan(self) -> None:
        st, setup = self.state, self.setup
        points = self.world_contour()
        contour = Contour.fit(points[:, :2], smoothing=SMOOTHING_WORLD)
        grasp = None
        if setup.grasp_mode in ("external", "any"):
            try:
                grasp = self.planner(contour, setup.gripper, setup.mu)
            except ControlError as err:
                if setup.grasp_mode == "external" or err.failure is None:
                    raise
                if err.failure.kind is not FailureKind.NO_ACCESSIBLE_GRASP:
                    raise
        if grasp is None and setup.grasp_mode in ("internal", "any"):
            grasp, points, contour = self.plan_internal()
        if grasp is None:
            raise ControlError("the planner returned none", FailureKind.NO_ACCESSIBLE_GRASP)

        def lift(p: np.ndarray) -> np.ndarray:
            nearest = np.argmin(np.linalg.norm(points[:, :2] - p, axis=1))
            return np.array([p[0], p[1], points[nearest, 2]])

        line = setup.gripper.closing_line(contour, grasp)
        st.grasp = WorldGrasp(
            grasp.kind,
            lift(grasp.p1),
            lift(grasp.p2),
            float(line.width),
            float(grasp.mu_required),
            grasp.stability,
            float(line.angle),
            axis_xy=np.asarray(line.centre, dtype=float),
            expansive=not grasp.compressive,
        )
        opening = setup.gripper.opening(st.grasp.width)
        if not st.grasp.expansive and setup.gripper.too_wide(st.grasp.width):
            raise ControlError(
                f"grasp width {st.grasp.width * 1e3:.1f} mm needs an opening of "
                f"{opening * 1e3:.1f} mm, the jaws open {setup.gripper.max_opening * 1e3:.1f} mm",
                FailureKind.TOO_WIDE,
                width=st.grasp.width,
                opening=opening,
                max_opening=setup.gripper.max_opening,
            )
        st.yaw = self.grasp_yaw(st.grasp)
        # Pad centre: its top just above the extremal contour, its bottom clear of the table.
        half = 0.5 * setup.pad_height
        contact_z = max(st.grasp.p1_world[2], st.grasp.p2_world[2])
        pad_centre = max(
            float(contact_z) + PAD_TOP_ABOVE_CONTOUR - half,
            setup.table_height + TABLE_CLEARANCE + half,
        )
        st.grasp_z = pad_centre - float(self.wrist.p_tcp_pad[2])

    def plan_internal(self) -> tuple[Grasp | None, np.ndarray, Contour]:
        """The best executable expansive grasp of the silhouette's holes (`world_holes`),
        with that hole's world points (N, 3) and contour; (None, ...) when there is none.

        Raises:
            ControlError: NO_ACCESSIBLE_GRASP when the silhouette has no hole (or the
                gripper is not flat pads: the hole planner models pads back to back).
        """
        setup = self.setup
        if not isinstance(setup.gripper, ParallelJawGripper):
            raise ControlError(
                "internal grasps are planned for flat pads only", FailureKind.NO_ACCESSIBLE_GRASP
            )
        holes = self.world_holes()
        if not holes:
            raise ControlError(
                "the silhouette has no hole for an internal grasp", FailureKind.NO_ACCESSIBLE_GRASP
            )
        best = None
        for points in holes:
            contour = Contour.fit(points[:, :2], smoothing=SMOOTHING_WORLD)
            grasps = [g for g in find_hole_grasps(contour, setup.gripper, setup.mu) if g.executable]
            if grasps and (best is None or _rank_key(grasps[0]) < _rank_key(best[0])):
                best = (grasps[0], points, contour)
        if best is None:
            raise ControlError(
                f"no executable internal grasp in {len(holes)} hole(s)",
                FailureKind.NO_ACCESSIBLE_GRASP,
            )
        return best

    def world_holes(self) -> list[np.ndarray]:
        """The inspection view's holes in the world, at the extremal contour's mean height
        (a washer's rim is level with its outline's top) [m], each (M, 3)."""
        silhouette, camera = self.state.view
        z = float(self.state.parallax.height)
        return [camera.intersect_plane(h, z) for h in silhouette.holes]

    def grasp_yaw(self, grasp: WorldGrasp) -> float:
        """Tcp yaw putting the jaw closing axis along the grasp's closing direction [rad].

        Of the two (the jaws are symmetric), the one nearer the current tcp yaw.
        """
        line = grasp.closing - self.wrist.jaw_yaw_in_tcp
        _, yaw_now = self.rig.tcp
        return min((line, line + np.pi), key=lambda y: abs(wrap_angle(y - yaw_now)))

    def open_width(self) -> float:
        """The opening of the approach: the grasp width plus the clearance on each side; for
        an internal grasp 0, the jaws closed to go into the hole [m]."""
        if self.state.grasp.expansive:
            return 0.0
        return self.setup.gripper.opening(self.state.grasp.width)

    # ------------------------------------------------------------------ grasping

    def pre_grasp(self) -> None:
        st, rig = self.state, self.rig
        rig.gripper.open_to(rig.data, self.open_width())
        rig.move_to(np.array([*st.grasp.centre[:2], self.top_z]), st.yaw)

    def descend(self) -> None:
        st, setup, rig = self.state, self.setup, self.rig
        z_min = setup.table_height + TABLE_CLEARANCE + 0.5 * setup.pad_height
        z_min -= float(self.wrist.p_tcp_pad[2])
        target = np.array([*st.grasp.centre[:2], st.grasp_z])
        # the pad bottoms FAST_APPROACH_MARGIN above the pad tops at the grasp
        z_fast = st.grasp_z + setup.pad_height + FAST_APPROACH_MARGIN
        above = target[2] < z_fast < rig.tcp[0][2]
        fast = ((np.array([*target[:2], z_fast]), MOVE_SPEED),) if above else ()
        try:
            rig.move_to(target, st.yaw, APPROACH_SPEED, z_min=z_min, via=fast)
        except ControlError as err:
            short = rig.tcp[0][2] - st.grasp_z
            not_settled = (
                err.failure is not None and err.failure.kind is FailureKind.ARM_NOT_SETTLED
            )
            if not not_settled or short < SETTLE_TOL:
                raise
            raise ControlError(
                f"the jaws stopped {short * 1e3:.0f} mm above the grasp height (they landed "
                "on something)",
                FailureKind.BLOCKED,
                short=short,
            ) from None

    def close(self, step: Callable[[], None] | None = None) -> None:
        """Squeeze (or, for an internal grasp, spread the jaws against the hole) at the
        force limit until the jaws stop; both jaws must then touch the object. ``step``
        runs one control period (default ``rig.step``: the arm holds still)."""
        st, rig = self.state, self.rig
        step = rig.step if step is None else step
        if st.grasp.expansive:
            rig.gripper.spread(rig.data)
        else:
            rig.gripper.close(rig.data)
        window = round(CLOSE_STOP_WINDOW / CONTROL_DT)
        widths = [rig.gripper.width(rig.data)]
        t_end = rig.data.time + CLOSE_MAX_TIME
        while rig.data.time < t_end:
            step()
            widths.append(rig.gripper.width(rig.data))
            long_enough = len(widths) * CONTROL_DT >= CLOSE_MIN_TIME and len(widths) > window
            if long_enough and abs(widths[-1] - widths[-1 - window]) < CLOSE_STOP_MOTION:
                break
        st.close_width = widths[-1]
        st.close_contacts = c = self.contacts()
        if not c.both:
            raise ControlError(
                f"pads touch the object {c.left_count} and {c.right_count} times, jaws "
                f"closed to {widths[-1] * 1e3:.1f} mm",
                FailureKind.MISSED,
                contacts=[c.left_count, c.right_count],
                width=widths[-1],
            )

    def lift(self) -> None:
        rig = self.rig
        p, _ = rig.tcp
        rig.move_to(p + np.array([0.0, 0.0, LIFT_HEIGHT]), self.state.yaw, LIFT_SPEED)
        self.check_lifted()

    def check_lifted(self) -> None:
        """Raises NOT_LIFTED when the object rose less than LIFT_CHECK x LIFT_HEIGHT."""
        rise = self.lowest_point() - self.settled_low
        if rise < LIFT_CHECK * LIFT_HEIGHT:
            contacts = self.contacts()
            raise ControlError(
                f"the object rose {rise * 1e3:.1f} mm of the jaws' {LIFT_HEIGHT * 1e3:.0f} mm "
                f"(pads touch it {contacts.left_count} and {contacts.right_count} times)",
                FailureKind.NOT_LIFTED,
                rise=rise,
                contacts=[contacts.left_count, contacts.right_count],
            )

    def contacts(self) -> PadContacts:
        """The jaws' contacts with the object: the pads' for a squeeze; for an internal
        grasp every collision geom of each jaw (the outward push rests on the jaws' backs)."""
        rig = self.rig
        return rig.gripper.contacts(
            rig.data, self.object_body, whole_jaws=self.state.grasp.expansive
        )

    def object_in_tcp(self) -> np.ndarray:
        """The object's position in the tcp frame [m], shape (3,)."""
        T = self.rig.T_world_tcp
        return T[:3, :3].T @ (self.rig.data.xpos[self.object_body] - T[:3, 3])

    def hold(self) -> None:
        st, rig = self.state, self.rig
        p0 = self.object_in_tcp()
        t0 = rig.data.time
        times, offsets = [0.0], [0.0]
        end = t0 + HOLD_TIME - 1e-9
        while rig.data.time < end:
            rig.step()
            times.append(rig.data.time - t0)
            offsets.append(float(np.linalg.norm(self.object_in_tcp() - p0)))
        st.slip = max(offsets)
        # least-squares slope of the displacement over the hold [m/s]
        st.slip_rate = float(np.polyfit(times, offsets, 1)[0]) if len(times) > 2 else 0.0
        st.hold_contacts = c = self.contacts()
        st.lift_height = self.lowest_point() - self.settled_low
        if not c.both:
            raise ControlError(
                f"pads touch the object {c.left_count} and {c.right_count} times at the end "
                "of the hold",
                FailureKind.DROPPED,
                contacts=[c.left_count, c.right_count],
            )

    def release(self) -> None:
        rig = self.rig
        p, _ = rig.tcp
        fast = ((p - np.array([0.0, 0.0, LIFT_HEIGHT - FAST_APPROACH_MARGIN]), MOVE_SPEED),)
        rig.move_to(p - np.array([0.0, 0.0, LIFT_HEIGHT]), self.state.yaw, APPROACH_SPEED, via=fast)
        opened = rig.gripper.width(rig.data) + RELEASE_OPENING
        rig.gripper.open_to(rig.data, self.open_width())
        end = rig.data.time + RELEASE_WAIT - 1e-9
        while rig.data.time < end and rig.gripper.width(rig.data) < opened:
            rig.step()
        rig.move_to(np.array([*p[:2], self.top_z]), self.state.yaw)
