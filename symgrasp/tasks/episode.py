"""One headless grasp episode as a task object: setup, monitors, success, record.

`GraspEpisode` has the shape of dm_control's `composer.Task` (and robosuite's
`_check_success`): `initialize_episode` builds the scene (robot, table, one object on a
random pose from the seed) and lets it settle; `monitor` is called after every control
period and aborts on a physics blow-up or the object off the table; `run` drives
`symgrasp.controllers.sequence.GraspSequence` with the chosen planner; `check_success` scores the
outcome as named sub-criteria, each with its measured value, ANDed into ``success``:

- ``is_grasped``: both pads touch the object at the end of the hold (robosuite's
  `_check_grasp`); value: contacts on the left and right pad.
- ``is_lifted``: the object's lowest point at least `LIFT_SUCCESS` above its settled
  height at the end of the hold (dm_control's lift); value: that rise [m].
- ``is_held``: held for `symgrasp.controllers.grasping.HOLD_TIME` (1 s) with less than
  `SLIP_SUCCESS` displacement relative to the pads; value: the largest displacement [m].

Two kinds of adversity act on what the robot sees, both drawn from the seed: a hand-eye
error of the wrist camera (``camera_error``: every image is rendered from the true camera
pose, and the planner is given the pose it believes, `symgrasp.sim.calibration`) and a random look
(``visual="random"``: lights, shadows, table and object colours, and a noisy, blurred
wrist sensor, `symgrasp.sim.visual` and `symgrasp.sim.render.Sensor`).

Failures end the episode as a typed `symgrasp.controllers.failures.Failure`, success false,
and never an exception: a physics blow-up (a MuJoCo instability warning or a non-finite
acceleration), the object off the table or never at rest before the robot moves, an
unreachable grasp, no accessible grasp, an object too wide for the jaws; a criterion that
fails after every phase ran is a failure of its own ("dropped", "not lifted", "slip").

A failed episode's record keeps its failure gallery (`symgrasp.tasks.gallery`): the
inspection view with the planned grasp, downsampled, and one close view of the object
rendered when the failure happened (at the end of the hold for a failed criterion, else at
the end of the failed phase). Nothing is rendered for it in a successful episode."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable

import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import Failure, FailureKind
from symgrasp.controllers.rig import Rig
from symgrasp.controllers.sequence import (
    CREEP_FREE,
    PHASES,
    GraspPlanner,
    GraspSequence,
    WorldGrasp,
)
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import Grasp
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.sim.calibration import CameraError
from symgrasp.sim.frames import lowest_point
from symgrasp.sim.objects import load_object
from symgrasp.sim.render import PLANNER_SAMPLES, SceneRenderer, Sensor, wrist_camera
from symgrasp.sim.robot import grip_force_limit
from symgrasp.sim.scene import Scene, SettleReport
from symgrasp.sim.scene_cache import SCENES, episode_scene, scene_key
from symgrasp.sim.visual import VisualSpec, random_visual
from symgrasp.sim.workspace import TABLE_HEIGHT, TABLE_TOP
from symgrasp.tasks.dynamics import attach_dynamics
from symgrasp.tasks.gallery import (
    FailureGallery,
    encode_jpeg,
    failure_frame,
    grasp_pixels,
    wrist_thumbnail,
)
from symgrasp.tasks.grip_probe import GripProbe
from symgrasp.tasks.planners import SeeingPlanner, make_planner
from symgrasp.tasks.plugins import ViewPlanner
from symgrasp.tasks.record import Criterion, EpisodeConfig, EpisodeRecord, contacts_dict
from symgrasp.tasks.relief_view import episode_seen_3d
from symgrasp.tasks.setup import (
    BLOW_UP_WARNINGS,
    SETTLE_MAX_TIME,
    noisy_depth,
    sequence_setup,
)

LIFT_SUCCESS = 0.05  # [m]
SLIP_SUCCESS = 0.005  # [m]
FALL_MARGIN = 0.02  # an object this far below the table top has fallen [m]
# on_frame(scene, phase name, planned grasp or None), at ~30 Hz of simulated time.
FrameCallback = Callable[[Scene, str, WorldGrasp | None], None]


class GraspEpisode:
    """One episode: the scene, the robot's sequence on it, its monitors and its success.

    Args:
        config: the episode.
        planner: a planner to run instead of ``config.planner``'s (the friction experiment
            executes a chosen grasp this way); the record still names ``config.planner``.
        on_frame: optional callback at ~30 Hz of simulated time (for videos); nothing is
            rendered here for it.

    Raises:
        SymgraspError: bad configuration (unknown object or planner, bad mu or size).
    """

    def __init__(
        self,
        config: EpisodeConfig,
        planner: GraspPlanner | None = None,
        on_frame: FrameCallback | None = None,
    ):
        self.config = config
        self.planner = make_planner(config.planner, config.seed) if planner is None else planner
        self.on_frame = on_frame
        self.accessible: bool | None = None
        self.bridging: bool | None = None
        self.scene: Scene | None = None
        self.settle: SettleReport | None = None
        self.visual: VisualSpec | None = None
        self.camera_error: CameraError | None = None
        self.failure_frame: tuple[str, np.ndarray] | None = None  # (phase, close view)
        self.mass_scale = 1.0  # the object's mass over its nominal density's
        self.probe: GripProbe | None = None  # the pads' 3-D contacts and how they let go

    # ------------------------------------------------------------------ composer hooks
    def initialize_episode(self) -> None:
        """Build the scene from the configuration and let the object settle.

        The scene is the object's compiled model kept by `symgrasp.sim.scene_cache` (a
        compile on the first episode of an object, look and gripper), set for this
        episode's mu, grip force, mass and seed.

        The look (``visual="random"``) and the camera's hand-eye error are drawn here from
        the configuration's `adversity_seed`, each from its own stream (`symgrasp.sim.visual`,
        `symgrasp.sim.calibration`).
        """
        c = self.config
        seed = c.adversity_seed
        self.visual = random_visual(seed) if c.visual == "random" else None
        self.camera_error = (
            None if c.camera_error is None else CameraError.draw(*c.camera_error, seed=seed)
        )
        key = scene_key(c.object, c.size, self.visual, c.gripper, c.finger_radius)
        self.object = SCENES.sim_object(key) or load_object(c.object, size=c.size)
        self.mass_scale = 1.0 if c.mass is None else c.mass / self.object.mass
        self.scene = episode_scene(
            self.object, key, c.mu, c.seed, c.grip_force, mass_scale=self.mass_scale
        )
        self.body = int(self.scene.ids.object_bodies[0])
        data = self.scene.data
        self._qacc, self._xpos = data.qacc, data.xpos[self.body]
        self._warning_counts = data.warning.number
        self._vertices = np.asarray(self.object.vertices)
        self.settle = self.scene.settle(SETTLE_MAX_TIME, no_slip=c.motion is not None)

    def monitor(self) -> None:
        """Raises ControlError on a physics blow-up or the object off the table."""
        # views into the MjData (read every control period: no array made for them)
        finite = bool(np.isfinite(self._qacc).all())
        if self._warning_counts.any() or not finite:
            warnings = self.scene.warnings()
            bad = [name[7:] for name in BLOW_UP_WARNINGS if warnings.get(name)]
            if bad or not finite:
                raise ControlError(", ".join(bad) or "non-finite qacc", FailureKind.BLOW_UP)
        p = self._xpos
        if p[2] < TABLE_HEIGHT - FALL_MARGIN or not TABLE_TOP.contains(p[:2]):
            raise ControlError("", FailureKind.OFF_TABLE, position=list(p))
        if self.probe is not None:
            self.probe.sample()

    def object_lowest_z(self) -> float:
        """The object's lowest point now [m]."""
        return lowest_point(self.scene.data, self.body, self._vertices)

    def plan(self, contour: Contour, gripper: ParallelJawGripper, mu: float) -> Grasp | None:
        """The planner, remembering the accessibility verdict of the grasp it returned.

        An image-level planner (`ViewPlanner`) is shown the inspection view first, a
        symmetry planner (`SeeingPlanner`) what the robot saw in 3-D: the contour's heights
        and the relief in a depth frame from where the camera is
        (`symgrasp.tasks.relief_view`).
        """
        if isinstance(self.planner, ViewPlanner):
            st = self.sequence.state
            self.planner.show(st.view_image, st.view[1], self.sequence.setup.table_height)
        if isinstance(self.planner, SeeingPlanner):
            self.planner.see(episode_seen_3d(self))
        grasp = self.planner(contour, gripper, mu)
        self.accessible = None if grasp is None else bool(grasp.accessible)
        self.bridging = None if grasp is None else bool(grasp.bridging)
        return grasp

    def run(self) -> EpisodeRecord:
        """Initialize, run the sequence (unless the world failed first), score, record."""
        if self.start():
            self.run_phases(PHASES)
        return self.finish()

    def run_phases(self, names: Iterable[str]) -> bool:
        """Run these phases in order until one fails (after `start`); returns whether all
        ran. After the hold, a failed success criterion has its close view rendered then
        (`failure_frame`), while the object is still in (or just out of) the jaws."""
        for name in names:
            if not self.sequence.run_phase(name).ok:
                return False
            if name == "hold" and not all(c.ok for c in self.check_success().values()):
                self.keep_failure_frame("hold")
        return True

    def keep_failure_frame(self, phase: str) -> None:
        """Render the close view of the object now as the failure's frame."""
        frame = failure_frame(self.renderer, self.scene.data.xpos[self.body])
        self.failure_frame = (phase, frame)

    def start(self) -> bool:
        """Initialize and build the sequence on the scene, running no phase (`run` is
        start, ``sequence.run()``, `finish`; the Gymnasium environment runs the phases).

        Returns:
            Whether the robot may move: False when the world failed first (the failure is
            in ``sequence.state``).
        """
        self._t_wall = time.perf_counter()
        self.initialize_episode()
        scene = self.scene
        setup = sequence_setup(scene, self.config.mu, self.config.grasp_mode, self.config.vision)
        rig = Rig(scene.model, scene.data, self.monitor)
        v = self.visual
        sensor = None if v is None else Sensor(v.noise_sigma, v.blur_sigma, v.seed)
        self.renderer = renderer = SceneRenderer(scene, sensor, PLANNER_SAMPLES)
        # The image is taken from the true pose; the planner is given the believed one.
        error = self.camera_error
        self.believed = believed = (lambda camera: camera) if error is None else error.believed
        self.sequence = GraspSequence(
            rig,
            setup,
            lambda: (renderer.wrist_rgb(), believed(wrist_camera(scene))),
            self.plan,
            self.body,
            self.object_lowest_z,
            lambda: (renderer.wrist_rgb(), self.depth_frame(), believed(wrist_camera(scene))),
        )
        self.probe = GripProbe.of_episode(self, rig)
        if self.on_frame is not None:
            on_frame = self.on_frame
            rig.on_frame = lambda: on_frame(scene, rig.phase, self.sequence.state.grasp)
        self.dynamics = attach_dynamics(self)  # a moving object, the closed loop (or None)
        if self.dynamics is None:  # a still object: the no-slip solver holding it only
            rig.free_phases = frozenset(CREEP_FREE)
        self._sim_start = scene.data.time
        state = self.sequence.state
        if self.settle.off_table:
            state.failure = Failure(FailureKind.OFF_TABLE, "while settling")
        elif not self.settle.at_rest:
            state.failure = Failure(
                FailureKind.NOT_SETTLED,
                f"still moving after {self.settle.time:.1f} s",
                {"settle_time": self.settle.time},
            )
        else:
            try:
                self.monitor()
            except ControlError as err:
                state.failure = err.failure
        return state.failure is None

    def depth_frame(self) -> np.ndarray:
        """The wrist camera's depth with the depth sensor's noise (`noisy_depth`)."""
        return noisy_depth(self.renderer, self.config.adversity_seed)

    def finish(self) -> EpisodeRecord:
        """Score the outcome, record it (with its gallery if it failed), close the
        renderer (after `start`). The wall time excludes the gallery's rendering."""
        sim_time = self.scene.data.time - self._sim_start
        record = self.record(sim_time, time.perf_counter() - self._t_wall)
        if not record.success:
            record = dataclasses.replace(record, gallery=self.gallery())
        self.renderer.close()
        return record

    def gallery(self) -> FailureGallery:
        """The failure's pictures: the inspection view (else the last image taken) with
        the planned grasp, and the close view of the object when it failed (rendered now
        unless the hold kept one)."""
        st = self.sequence.state
        if self.failure_frame is None:
            self.keep_failure_frame(st.phases[-1].name if st.phases else "setup")
        phase, frame = self.failure_frame
        wrist, source = st.view_image, "inspection"
        if wrist is None:
            wrist, source = self.sequence.looking.image, "last look"
        pixels = None
        if st.grasp is not None and st.view is not None:
            pixels = grasp_pixels(st.view[1], st.grasp)
        return FailureGallery(
            wrist=None if wrist is None else encode_jpeg(wrist_thumbnail(wrist, pixels)),
            wrist_source=source,
            frame=encode_jpeg(frame),
            frame_phase=phase,
        )

    # ------------------------------------------------------------------ success
    def check_success(self) -> dict[str, Criterion]:
        """``is_grasped``, ``is_lifted``, ``is_held``, each with its measured value."""
        st = self.sequence.state
        hold = st.hold_contacts
        lifted = st.lift_height is not None and st.lift_height >= LIFT_SUCCESS
        return {
            "is_grasped": Criterion(
                hold is not None and hold.both,
                None if hold is None else [hold.left_count, hold.right_count],
            ),
            "is_lifted": Criterion(lifted, st.lift_height),
            "is_held": Criterion(
                st.slip is not None and st.slip < SLIP_SUCCESS and lifted, st.slip
            ),
        }

    def failure(self, criteria: dict[str, Criterion]) -> Failure | None:
        """The episode's failure: the first phase's, or the first failed criterion.

        When every phase up to the hold ran (only the release may have failed), a failed
        criterion is the cause to report; with every criterion met there is none (the grasp
        held: a release that went wrong after it stays in ``phases``).
        """
        st = self.sequence.state
        failure = st.failure
        failed = [p.name for p in st.phases if not p.ok]
        held_through = st.hold_contacts is not None and failed in ([], ["release"])
        if all(c.ok for c in criteria.values()):
            return None if held_through else failure
        if not (failure is None or held_through):
            return failure
        grasped, lifted = criteria["is_grasped"], criteria["is_lifted"]
        if not grasped.ok:
            return Failure(
                FailureKind.DROPPED,
                f"pads touch the object {grasped.value} times",
                {"contacts": grasped.value},
                "hold",
            )
        if not lifted.ok:
            return Failure(
                FailureKind.NOT_LIFTED,
                f"{st.lift_height * 1e3:.1f} mm",
                {"lift": st.lift_height},
                "hold",
            )
        return Failure(
            FailureKind.SLIP,
            f"{st.slip * 1e3:.1f} mm",
            {"slip": st.slip, "slip_rate": st.slip_rate},
            "hold",
        )

    def record(self, sim_time: float, wall_time: float) -> EpisodeRecord:
        """The episode's record."""
        st = self.sequence.state
        criteria = self.check_success()
        failure = self.failure(criteria)
        plane = st.parallax
        return EpisodeRecord(
            config=self.config,
            grasp=st.grasp,
            grasp_accessible=self.accessible,
            grasp_bridging=self.bridging,
            measured_contacts=contacts_dict(st.close_contacts),
            criteria=criteria,
            success=failure is None and all(c.ok for c in criteria.values()),
            failure=failure,
            phases=tuple(p.to_dict() for p in st.phases),
            contour_height=None if plane is None else float(plane.height),
            contour_planar=None if plane is None else bool(plane.is_planar),
            object_mass=round(float(self.object.mass * self.mass_scale), 9),
            grip_force=grip_force_limit(self.scene.model),
            settled=bool(self.settle.at_rest),
            settle_time=float(self.settle.time),
            hold_slip_rate=st.slip_rate,
            sim_time=float(sim_time),
            wall_time=wall_time,
            camera_error=self.camera_error,
            visual=self.visual,
            dynamics=None if self.dynamics is None else self.dynamics.to_dict(),
            grip=None if self.probe is None else self.probe.to_dict(),
        )


def run_episode(
    config: EpisodeConfig,
    on_frame: FrameCallback | None = None,
    planner: GraspPlanner | None = None,
) -> EpisodeRecord:
    """Run one episode headless and score it (`GraspEpisode`).

    Returns:
        The record; a failed episode has success False and its failure.

    Raises:
        SymgraspError: bad configuration (unknown object or planner, bad mu or size).
    """
    return GraspEpisode(config, planner, on_frame).run()
