"""The record of one episode: configuration, plan, measured outcome, JSON form.

Success is the robosuite / ManiSkill way: named sub-criteria (`Criterion`), each with the
measured value it was decided on, ANDed into ``success``. A failure is a typed value
(`symgrasp.controllers.failures.Failure`); ``failure_reason`` is its text, derived, never parsed.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from symgrasp.controllers.failures import Failure
from symgrasp.controllers.gripper import PadContacts
from symgrasp.controllers.state import GRASP_MODES, VISION_MODES, WorldGrasp
from symgrasp.sim.calibration import CameraError
from symgrasp.sim.errors import SimError
from symgrasp.sim.motion import parse_motion
from symgrasp.sim.robot import FINGER_RADIUS, FINGER_RADIUS_RANGE, GRIPPERS
from symgrasp.sim.visual import VisualSpec
from symgrasp.tasks.gallery import FailureGallery
from symgrasp.tasks.planners import check_planner

VISUAL_MODES = ("default", "random")  # scene.xml's look; `symgrasp.sim.visual.random_visual(seed)`
LOOPS = ("open", "closed")  # plan once and move blind; track the grasp while approaching


def adversity_seed(seed: int, object_name: str) -> int:
    """A seed from a pose seed and an object name (stable across runs and machines)."""
    words = [int(seed), zlib.crc32(str(object_name).encode("utf-8"))]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


@dataclass(frozen=True)
class EpisodeConfig:
    """One episode.

    Attributes:
        object: built-in object name or mesh file path.
        size: the object's largest extent [m], or None for its default size.
        seed: seed of the object's pose (and of the random baseline).
        mu: pad-object sliding friction (the planner assumes the same value).
        planner: one of `symgrasp.tasks.planners.PLANNERS`, or a plug-in
            ``module:attr`` (`symgrasp.tasks.plugins.resolve`).
        mass: the object's mass [kg] (its density scaled to it), or None for the density
            of the catalogue.
        grip_force: the squeeze force limit of each pad [N], or None for the model's (30).
        camera_error: (translation [m], rotation [rad]) sizes of the wrist camera's
            hand-eye error, its directions drawn from the seed
            (`symgrasp.sim.calibration.CameraError.draw`), or None for a perfect calibration.
        visual: ``"default"`` (scene.xml's look, clean images) or ``"random"`` (lights,
            table, object colour from the seed and a noisy, blurred wrist sensor:
            `symgrasp.sim.visual`).
        gripper: ``"jaws"`` (flat pads) or ``"fingers"`` (thin cylindrical fingers,
            `symgrasp.sim.robot.fit_fingers`, planned by `symgrasp.planner.fingers`).
        finger_radius: the thin fingers' radius [m] (used with ``gripper="fingers"``).
        grasp_mode: ``"external"`` (squeeze the outline), ``"internal"`` (open the jaws in
            a hole) or ``"any"`` (`symgrasp.controllers.state.GRASP_MODES`).
        vision: ``"silhouette"`` (heights by parallax) or ``"rgbd"`` (the wrist camera's
            colour and depth through the RGB-D planner's path,
            `symgrasp.controllers.looking`).
        motion: how the object moves: ``"conveyor:VX,VY"``, ``"push:DX,DY"``, ``"random"``
            (`symgrasp.sim.motion`), or None: it keeps still.
        loop: ``"open"`` (plan once, then move blind) or ``"closed"`` (the grasp tracked
            on live wrist images while approaching, `symgrasp.controllers.servo`).
    """

    object: str
    size: float | None = None
    seed: int = 0
    mu: float = 1.0
    planner: str = "symmetry"
    mass: float | None = None
    grip_force: float | None = None
    camera_error: tuple[float, float] | None = None
    visual: str = "default"
    gripper: str = "jaws"
    finger_radius: float = FINGER_RADIUS
    grasp_mode: str = "external"
    vision: str = "silhouette"
    motion: str | None = None
    loop: str = "open"

    @property
    def adversity_seed(self) -> int:
        """Seed of the episode's look, camera error (and an evaluation's mu draw): the pose
        seed mixed with the object's name, so that objects sharing a trial's pose seed do
        not share one draw, while every planner of an (object, seed) sees the same."""
        return adversity_seed(self.seed, self.object)

    def __post_init__(self) -> None:
        check_planner(self.planner)
        if not (np.isfinite(self.mu) and self.mu > 0):
            raise SimError(f"mu must be a positive number, got {self.mu}")
        if self.size is not None and not (np.isfinite(self.size) and self.size > 0):
            raise SimError(f"size must be a positive length [m], got {self.size}")
        for label, value, unit in (("mass", self.mass, "kg"), ("grip force", self.grip_force, "N")):
            if value is not None and not (np.isfinite(value) and value > 0):
                raise SimError(f"{label} must be a positive number [{unit}], got {value}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise SimError(f"seed must be a non-negative integer, got {self.seed}")
        if self.camera_error is not None:
            CameraError.draw(*self.camera_error, seed=0)  # checks the sizes
        if self.visual not in VISUAL_MODES:
            raise SimError(f"visual must be one of {', '.join(VISUAL_MODES)}, got {self.visual!r}")
        if self.gripper not in GRIPPERS:
            raise SimError(f"gripper must be one of {', '.join(GRIPPERS)}, got {self.gripper!r}")
        lo, hi = FINGER_RADIUS_RANGE
        if not (np.isfinite(self.finger_radius) and lo <= self.finger_radius <= hi):
            raise SimError(f"finger radius must be in [{lo}, {hi}] m, got {self.finger_radius}")
        if self.grasp_mode not in GRASP_MODES:
            raise SimError(
                f"grasp mode must be one of {', '.join(GRASP_MODES)}, got {self.grasp_mode!r}"
            )
        if self.gripper == "fingers" and self.grasp_mode != "external":
            raise SimError("internal grasps are planned for the jaws only (--gripper jaws)")
        if self.vision not in VISION_MODES:
            raise SimError(f"vision must be one of {', '.join(VISION_MODES)}, got {self.vision!r}")
        if self.motion is not None:
            parse_motion(self.motion)
        if self.loop not in LOOPS:
            raise SimError(f"loop must be one of {', '.join(LOOPS)}, got {self.loop!r}")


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
            the bridge, not at the planned contact; `symgrasp.planner.gripper`).
        measured_contacts: pad contacts after closing: per pad the force-weighted mean
            point [m] and summed normal force [N], or None if the sequence never closed.
        criteria: ``is_grasped``, ``is_lifted``, ``is_held``.
        success: every criterion holds and nothing failed.
        failure: the first failure, or None.
        phases: per phase: name, simulated and wall time [s], ok, reason, failure kind.
        contour_height: parallax height of the extremal contour [m], or None.
        contour_planar: the parallax planarity verdict, or None.
        object_mass: the simulated object's mass [kg].
        grip_force: the squeeze force limit of each pad in the simulation [N].
        settled: whether the object came to rest before the robot moved.
        settle_time: simulated time the object took to settle [s].
        hold_slip_rate: rate of the object's displacement relative to the pads over the
            hold [m/s], or None without a hold.
        sim_time: total simulated time [s].
        wall_time: total wall time [s].
        camera_error: the drawn hand-eye error of the wrist camera, or None.
        visual: the drawn look of the scene (``visual="random"``), or None.
        gallery: a failed episode's pictures (`symgrasp.tasks.gallery`), or None
            (successful records carry none: no ``gallery`` key in `to_dict`).
        dynamics: a moving object's or closed loop's record (`symgrasp.tasks.dynamics`:
            ``loop``, ``motion``, ``tracking`` keys in `to_dict`), or None (a still object,
            open loop: no such keys).
        grip: the pads' contacts in 3-D at the close and how the grasp let go
            (`symgrasp.tasks.grip_probe.GripProbe.to_dict`), or None without a close.
    """

    config: EpisodeConfig
    grasp: WorldGrasp | None
    grasp_accessible: bool | None
    grasp_bridging: bool | None
    measured_contacts: dict[str, Any] | None
    criteria: dict[str, Criterion]
    success: bool
    failure: Failure | None
    phases: tuple[dict[str, Any], ...]
    contour_height: float | None
    contour_planar: bool | None
    object_mass: float
    grip_force: float
    settled: bool
    settle_time: float
    hold_slip_rate: float | None
    sim_time: float
    wall_time: float
    camera_error: CameraError | None = None
    visual: VisualSpec | None = None
    gallery: FailureGallery | None = None
    dynamics: dict[str, Any] | None = None
    grip: dict[str, Any] | None = None

    @property
    def failure_reason(self) -> str | None:
        """The failure as one line of text (derived from `failure`), or None."""
        return None if self.failure is None else self.failure.text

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
        out = {
            "object": c.object,
            "size": c.size,
            "seed": c.seed,
            "mu": c.mu,
            "planner": c.planner,
            "gripper": c.gripper,
            "finger_radius": c.finger_radius if c.gripper == "fingers" else None,
            "grasp_mode": c.grasp_mode,
            "vision": c.vision,
            "mass": self.object_mass,
            "grip_force": self.grip_force,
            "grasp": grasp,
            "measured_contacts": self.measured_contacts,
            "success": self.success,
            "criteria": {k: v.to_dict() for k, v in self.criteria.items()},
            "failure": None if self.failure is None else self.failure.to_dict(),
            "failure_reason": self.failure_reason,
            "phases": list(self.phases),
            "contour_height": self.contour_height,
            "contour_planar": self.contour_planar,
            "settled": self.settled,
            "settle_time": self.settle_time,
            "hold_slip_rate": self.hold_slip_rate,
            "sim_time": self.sim_time,
            "wall_time": self.wall_time,
            "camera_error": camera_error_dict(c.camera_error, self.camera_error),
            "visual": {"mode": c.visual, **({} if self.visual is None else self.visual.to_dict())},
            "grip": self.grip,
        }
        if self.dynamics is not None:
            out.update(self.dynamics)
        if self.gallery is not None:
            out["gallery"] = self.gallery.to_dict()
        return out


def camera_error_dict(
    size: tuple[float, float] | None, error: CameraError | None
) -> dict[str, Any] | None:
    """A camera error as JSON: its sizes [m, rad] and the drawn translation [m] and
    rotation vector [rad] (camera frame), or None without one."""
    if size is None or error is None:
        return None
    return {"size": [float(size[0]), float(size[1])], **error.to_dict()}


def contacts_dict(contacts: PadContacts | None) -> dict[str, Any] | None:
    """Pad contacts as JSON: each pad's mean point [m] (or None) and normal force [N]."""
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
