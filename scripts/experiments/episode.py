"""One headless grasp episode: configuration -> scene -> grasp sequence -> JSON-able record.

`run_episode` builds the scene (robot, table, one object on a random pose from the seed),
lets it settle, runs `controllers.sequence.GraspSequence` with the chosen planner, and
scores the outcome the robosuite / ManiSkill way: named sub-criteria, each with its
measured value, ANDed into `success`:

- ``is_grasped``: both pads touch the object at the end of the hold (robosuite's
  `_check_grasp`); value: contacts on the left and right pad.
- ``is_lifted``: the object's lowest point at least `LIFT_SUCCESS` above its settled
  height at the end of the hold (dm_control's lift); value: that rise [m].
- ``is_held``: held for `controllers.sequence.HOLD_TIME` (1 s) with less than
  `SLIP_SUCCESS` displacement relative to the pads; value: the largest displacement [m].

Failures end the episode with a short reason (``category: detail``), success false, and
never an exception: a physics blow-up (a MuJoCo instability warning or a non-finite
acceleration), the object off the table, an unreachable grasp, no accessible grasp, an
object too wide for the jaws; a criterion that fails after every phase ran is named too
("dropped", "not lifted", "slip").

Planners: "symmetry" (`find_grasps`: the fast anti-symmetry set), "brute" (the same
selection on the brute-force anti-symmetry set), "pca" and "random" (planner.baselines).
The symmetry planner executes only an accessible grasp; the baselines execute what they
return, as a naive planner would.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from controllers.errors import ControlError
from controllers.rig import Rig
from controllers.sequence import GraspPlanner, GraspSequence, SequenceSetup, WorldGrasp
from planner.baselines import pca_grasp, random_antipodal_grasp
from planner.bspline import Contour
from planner.grasps import Grasp, find_grasps
from planner.gripper import ParallelJawGripper
from sim.errors import SimError
from sim.objects import load_object
from sim.render import SceneRenderer, wrist_camera
from sim.robot import gripper_from_model, gripper_geometry
from sim.scene import TABLE_HEIGHT, TABLE_TOP, WORKSPACE, Scene, build_scene

PLANNERS = ("symmetry", "brute", "pca", "random")
LIFT_SUCCESS = 0.05  # [m]
SLIP_SUCCESS = 0.005  # [m]
SETTLE_MAX_TIME = 2.0  # [s]
FALL_MARGIN = 0.02  # an object this far below the table top has fallen [m]
# Survey views: the camera over two points splitting the workspace along y (each view
# covers about 0.22 m x 0.29 m of the table from the raised quill).
SURVEY_XY = np.array(
    [
        [0.5 * (WORKSPACE.x_min + WORKSPACE.x_max), (1 - f) * WORKSPACE.y_min + f * WORKSPACE.y_max]
        for f in (0.25, 0.75)
    ]
)

# on_frame(scene, phase name, planned grasp or None), at ~30 Hz of simulated time.
FrameCallback = Callable[[Scene, str, WorldGrasp | None], None]


@dataclass(frozen=True)
class EpisodeConfig:
    """One episode.

    Attributes:
        object: built-in object name or mesh file path.
        size: the object's largest extent [m], or None for its default size.
        seed: seed of the object's pose (and of the random baseline).
        mu: pad-object sliding friction (the planner assumes the same value).
        planner: one of `PLANNERS`.
    """

    object: str
    size: float | None = None
    seed: int = 0
    mu: float = 1.0
    planner: str = "symmetry"

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise SimError(f"unknown planner {self.planner!r}; choose from {', '.join(PLANNERS)}")
        if not (np.isfinite(self.mu) and self.mu > 0):
            raise SimError(f"mu must be a positive number, got {self.mu}")
        if self.size is not None and not (np.isfinite(self.size) and self.size > 0):
            raise SimError(f"size must be a positive length [m], got {self.size}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise SimError(f"seed must be a non-negative integer, got {self.seed}")


@dataclass(frozen=True)
class Criterion:
    """One success sub-criterion and the value it was decided on."""

    ok: bool
    value: Any

    def to_dict(self) -> dict[str, Any]:
        return {"ok": bool(self.ok), "value": self.value}


@dataclass(frozen=True)
class EpisodeRecord:
    """What happened in one episode (JSON-able through `to_dict`).

    Attributes:
        config: the episode's configuration.
        grasp: the planned grasp in world coordinates, or None.
        grasp_accessible: the planner's accessibility verdict of that grasp.
        grasp_bridging: whether a pad of that grasp rests across a concavity (executed on
            the bridge, not at the planned contact; `planner.gripper`).
        measured_contacts: pad contacts after closing: per pad the force-weighted mean
            point [m] and summed normal force [N], or None if the sequence never closed.
        criteria: ``is_grasped``, ``is_lifted``, ``is_held``.
        success: every criterion holds and no phase failed.
        failure_reason: the first failure (``category: detail``), or None.
        phases: per phase: name, simulated and wall time [s], ok, reason.
        contour_height: parallax height of the extremal contour [m], or None.
        contour_planar: the parallax planarity verdict, or None.
        settle_time: simulated time the object took to settle [s].
        sim_time: total simulated time [s].
        wall_time: total wall time [s].
    """

    config: EpisodeConfig
    grasp: WorldGrasp | None
    grasp_accessible: bool | None
    grasp_bridging: bool | None
    measured_contacts: dict[str, Any] | None
    criteria: dict[str, Criterion]
    success: bool
    failure_reason: str | None
    phases: tuple[dict[str, Any], ...]
    contour_height: float | None
    contour_planar: bool | None
    settle_time: float
    sim_time: float
    wall_time: float

    def to_dict(self) -> dict[str, Any]:
        """The record as plain JSON types."""
        c = self.config
        grasp = None
        if self.grasp is not None:
            grasp = {
                **self.grasp.to_dict(),
                "accessible": self.grasp_accessible,
                "bridging": self.grasp_bridging,
            }
        return {
            "object": c.object,
            "size": c.size,
            "seed": c.seed,
            "mu": c.mu,
            "planner": c.planner,
            "grasp": grasp,
            "measured_contacts": self.measured_contacts,
            "success": self.success,
            "criteria": {k: v.to_dict() for k, v in self.criteria.items()},
            "failure_reason": self.failure_reason,
            "phases": list(self.phases),
            "contour_height": self.contour_height,
            "contour_planar": self.contour_planar,
            "settle_time": self.settle_time,
            "sim_time": self.sim_time,
            "wall_time": self.wall_time,
        }


def make_planner(name: str, seed: int) -> GraspPlanner:
    """The grasp planner called `name` (one of `PLANNERS`)."""

    def first_accessible(grasps: list[Grasp]) -> Grasp:
        # ranked: accessible as planned first, then bridging a concavity (`Grasp.executable`)
        chosen = next((g for g in grasps if g.executable), None)
        if chosen is None:
            best = f"best (type {grasps[0].kind}): {grasps[0].reason}" if grasps else "none found"
            raise ControlError(f"no accessible grasp: {best}")
        return chosen

    if name == "symmetry":
        return lambda contour, gripper, mu: first_accessible(find_grasps(contour, gripper, mu))
    if name == "brute":
        return lambda contour, gripper, mu: first_accessible(
            find_grasps(contour, gripper, mu, brute_force=True)
        )
    if name == "pca":
        return lambda contour, gripper, mu: pca_grasp(contour, gripper)
    rng = np.random.default_rng([seed, 1])
    return lambda contour, gripper, mu: random_antipodal_grasp(contour, gripper, mu, rng)


def lowest_point(data: mujoco.MjData, body: int, vertices: np.ndarray) -> float:
    """World z of the lowest of `vertices` (object frame, (V, 3)) on `body` [m]."""
    R = data.xmat[body].reshape(3, 3)
    return float(data.xpos[body, 2] + np.min(vertices @ R[2]))


def _monitor(scene: Scene, body: int) -> Callable[[], None]:
    """Raises ControlError on a physics blow-up or the object off the table.

    A blow-up is any of MuJoCo's instability warnings (NaN, infinite or huge qpos, qvel or
    qacc, after which MuJoCo resets the state) or a non-finite acceleration.
    """
    data = scene.data
    unstable = [
        int(w)
        for w in (
            mujoco.mjtWarning.mjWARN_BADQPOS,
            mujoco.mjtWarning.mjWARN_BADQVEL,
            mujoco.mjtWarning.mjWARN_BADQACC,
        )
    ]

    def check() -> None:
        bad = [mujoco.mjtWarning(w).name[7:] for w in unstable if data.warning[w].number > 0]
        if bad or not np.all(np.isfinite(data.qacc)):
            what = ", ".join(bad) or "non-finite qacc"
            raise ControlError(f"physics blow-up: {what}")
        p = data.xpos[body]
        if p[2] < TABLE_HEIGHT - FALL_MARGIN or not TABLE_TOP.contains(p[:2]):
            raise ControlError("object fell off the table")

    return check


def run_episode(
    config: EpisodeConfig,
    on_frame: FrameCallback | None = None,
    planner: GraspPlanner | None = None,
) -> EpisodeRecord:
    """Run one episode headless and score it.

    Args:
        config: the episode.
        on_frame: optional callback at ~30 Hz of simulated time (for videos); nothing is
            rendered here for it.
        planner: a planner to run instead of ``config.planner``'s (the friction experiment
            executes a chosen grasp this way); the record still names ``config.planner``.

    Returns:
        The record; a failed episode has success False and its failure reason.

    Raises:
        SymgraspError: bad configuration (unknown object or planner, bad mu or size).
    """
    t_wall = time.perf_counter()
    planner = make_planner(config.planner, config.seed) if planner is None else planner
    obj = load_object(config.object, size=config.size)
    scene = build_scene([obj], config.mu, config.seed)
    body = int(scene.ids.object_bodies[0])
    settle = scene.settle(SETTLE_MAX_TIME)
    setup = SequenceSetup(
        survey_xy=SURVEY_XY,
        table_height=TABLE_HEIGHT,
        mu=config.mu,
        gripper=gripper_from_model(scene.model),
        pad_height=gripper_geometry(scene.model).pad_height,
    )
    vertices = np.asarray(obj.vertices)
    rig = Rig(scene.model, scene.data, _monitor(scene, body))
    renderer = SceneRenderer(scene)
    sequence = GraspSequence(
        rig,
        setup,
        lambda: (renderer.wrist_rgb(), wrist_camera(scene)),
        _recording(planner),
        body,
        lambda: lowest_point(scene.data, body, vertices),
    )
    if on_frame is not None:
        rig.on_frame = lambda: on_frame(scene, rig.phase, sequence.state.grasp)
    sim_start = scene.data.time
    if settle.off_table:
        sequence.state.failure_reason = "object fell off the table"
    else:
        try:
            rig.monitor()
        except ControlError as err:
            sequence.state.failure_reason = str(err)
        else:
            sequence.run()
    renderer.close()
    return _record(config, sequence, settle.time, scene.data.time - sim_start, t_wall)


def _recording(planner: GraspPlanner) -> GraspPlanner:
    """The planner, remembering the accessibility verdict of the grasp it returned."""

    def plan(contour: Contour, gripper: ParallelJawGripper, mu: float) -> Grasp | None:
        grasp = planner(contour, gripper, mu)
        plan.accessible = None if grasp is None else bool(grasp.accessible)
        plan.bridging = None if grasp is None else bool(grasp.bridging)
        return grasp

    plan.accessible = None
    plan.bridging = None
    return plan


def _contacts_dict(contacts) -> dict[str, Any] | None:
    if contacts is None:
        return None

    def point(p):
        return None if p is None else [float(v) for v in p]

    return {
        "left_point": point(contacts.left_point),
        "right_point": point(contacts.right_point),
        "left_force": float(contacts.left_force),
        "right_force": float(contacts.right_force),
    }


def _record(
    config: EpisodeConfig,
    sequence: GraspSequence,
    settle_time: float,
    sim_time: float,
    t_wall: float,
) -> EpisodeRecord:
    st = sequence.state
    hold = st.hold_contacts
    grasped = hold is not None and hold.both
    lifted = st.lift_height is not None and st.lift_height >= LIFT_SUCCESS
    held = st.slip is not None and st.slip < SLIP_SUCCESS and lifted
    criteria = {
        "is_grasped": Criterion(
            grasped, None if hold is None else [hold.left_count, hold.right_count]
        ),
        "is_lifted": Criterion(lifted, st.lift_height),
        "is_held": Criterion(held, st.slip),
    }
    success = grasped and lifted and held and st.failure_reason is None
    reason = st.failure_reason
    # Every phase up to the hold ran (only the release may have failed, e.g. the arm not
    # settling over an object it dropped): the failed criterion is the cause to report.
    failed = [p.name for p in st.phases if not p.ok]
    held_through = st.hold_contacts is not None and failed in ([], ["release"])
    if not (grasped and lifted and held) and (reason is None or held_through):
        if not grasped:
            reason = f"dropped: pads touch the object {criteria['is_grasped'].value} times"
        elif not lifted:
            reason = f"not lifted: {st.lift_height * 1e3:.1f} mm"
        else:
            reason = f"slip: {st.slip * 1e3:.1f} mm"
    phases = tuple(
        {"name": p.name, "sim_s": p.sim_s, "wall_s": p.wall_s, "ok": p.ok, "reason": p.reason}
        for p in st.phases
    )
    plane = st.parallax
    return EpisodeRecord(
        config=config,
        grasp=st.grasp,
        grasp_accessible=sequence.planner.accessible,
        grasp_bridging=sequence.planner.bridging,
        measured_contacts=_contacts_dict(st.close_contacts),
        criteria=criteria,
        success=bool(success),
        failure_reason=reason,
        phases=phases,
        contour_height=None if plane is None else float(plane.height),
        contour_planar=None if plane is None else bool(plane.is_planar),
        settle_time=float(settle_time),
        sim_time=float(sim_time),
        wall_time=time.perf_counter() - t_wall,
    )
