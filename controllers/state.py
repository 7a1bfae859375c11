"""What the grasp sequence knows and learns: its setup, its state, the grasp in the world.

`SequenceSetup` is fixed before the sequence starts; `SequenceState` is filled in by the
phases as they run (`symgrasp.controllers.looking`, `symgrasp.controllers.grasping`); `WorldGrasp`
is the
planned grasp in world coordinates, which the grasping phases execute.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from symgrasp.controllers.failures import Failure
from symgrasp.controllers.gripper import PadContacts
from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.fingers import ThinFingerGripper
from symgrasp.planner.grasps import Grasp
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.parallax import ParallaxResult
from symgrasp.planner.silhouette import Silhouette


@dataclass(frozen=True)
class PhaseLog:
    """One phase as it ran: simulated and wall time [s], and how it ended."""

    name: str
    sim_s: float
    wall_s: float
    failure: Failure | None = None

    @property
    def ok(self) -> bool:
        """The phase ended without a failure."""
        return self.failure is None

    def to_dict(self) -> dict:
        """JSON form: name, sim_s, wall_s, ok, reason (text), failure kind."""
        return {
            "name": self.name,
            "sim_s": self.sim_s,
            "wall_s": self.wall_s,
            "ok": self.ok,
            "reason": None if self.failure is None else self.failure.text,
            "kind": None if self.failure is None else self.failure.kind.value,
        }


# A planner: (contour in world metres, gripper in metres, mu) -> the grasp to execute, or
# None when there is no accessible one.
GraspPlanner = Callable[[Contour, ParallelJawGripper | ThinFingerGripper, float], Grasp | None]
VISION_MODES = ("silhouette", "rgbd")  # contour heights from parallax, or from depth
GRASP_MODES = ("external", "internal", "any")  # squeeze the outline, open in a hole, either


@dataclass(frozen=True)
class WorldGrasp:
    """A planned parallel-jaw grasp in world coordinates.

    Attributes:
        kind: "1", "2a" or "2s" (symgrasp.planner.grasps) or the baseline's kind.
        p1_world: first contact [m], shape (3,), on the extremal contour.
        p2_world: second contact [m], shape (3,).
        width: opening of the jaws at the contacts, along the closing line [m].
        mu_required: friction needed for equilibrium.
        stability: squeeze-stability index (type 1) or None.
        closing: direction in which the jaws close, world yaw [rad]: the common contact
            normal for grasps on the anti-symmetry set (a type 2a grasp's contacts are
            offset across the pads, so this is not the chord p1 -> p2), else the chord;
            for thin fingers the line of the finger centres (`symgrasp.planner.fingers`).
        axis_xy: where the jaw axis is centred, world xy [m], shape (2,): the contacts'
            midpoint for flat pads, the finger centres' midpoint for thin fingers (beside
            the chord of a type 2s grasp by r sin a); None: the contacts' midpoint.
        expansive: True for an internal grasp (the jaws open inside a hole and push out).
    """

    kind: str
    p1_world: np.ndarray
    p2_world: np.ndarray
    width: float
    mu_required: float
    stability: float | None
    closing: float
    axis_xy: np.ndarray | None = None
    expansive: bool = False

    @property
    def centre(self) -> np.ndarray:
        """Where the jaw axis is centred [m], shape (3,): ``axis_xy`` (or the contacts'
        midpoint) at the contacts' mean height."""
        mid = 0.5 * (self.p1_world + self.p2_world)
        return mid if self.axis_xy is None else np.array([*self.axis_xy[:2], mid[2]])

    def to_dict(self) -> dict:
        """JSON-able form (lists of floats)."""
        return {
            "kind": self.kind,
            "mu_required": float(self.mu_required),
            "stability": None if self.stability is None else float(self.stability),
            "contacts_world": [[float(v) for v in p] for p in (self.p1_world, self.p2_world)],
            "width": float(self.width),
            "closing_yaw": float(self.closing),
            "axis_centre": [float(v) for v in self.centre],
            "expansive": bool(self.expansive),
        }


@dataclass
class SequenceState:
    """What the phases learn and measure, filled in as they run.

    Attributes:
        object_xy: the object's position estimate on the table [m], shape (2,).
        candidates: the survey's regions on the table [m], each (2,), best first.
        view: the inspection view's silhouette and camera.
        view_image: the inspection view's RGB image, (H, W, 3) uint8 (image-level planners).
        parallax: the extremal contour found by parallax.
        grasp: the grasp being executed.
        yaw: tcp yaw of the grasp [rad].
        grasp_z: tcp height of the grasp [m].
        close_width: jaw opening when the jaws stopped [m].
        close_contacts: pad contacts after closing.
        hold_contacts: pad contacts at the end of the hold.
        lift_height: the object's lowest point above its settled height, end of hold [m].
        slip: largest displacement of the object in the tcp frame during the hold [m].
        slip_rate: least-squares rate of that displacement over the hold [m/s].
        phases: log of each phase that ran.
        failure: the first failure, or None.
    """

    object_xy: np.ndarray | None = None
    candidates: list[np.ndarray] = field(default_factory=list)
    view: tuple[Silhouette, PinholeCamera] | None = None
    view_image: np.ndarray | None = None
    parallax: ParallaxResult | None = None
    grasp: WorldGrasp | None = None
    yaw: float | None = None
    grasp_z: float | None = None
    close_width: float | None = None
    close_contacts: PadContacts | None = None
    hold_contacts: PadContacts | None = None
    lift_height: float | None = None
    slip: float | None = None
    slip_rate: float | None = None
    phases: list[PhaseLog] = field(default_factory=list)
    failure: Failure | None = None

    @property
    def failure_reason(self) -> str | None:
        """The first failure as text (derived from `failure`), or None."""
        return None if self.failure is None else self.failure.text


@dataclass(frozen=True)
class SequenceSetup:
    """What the sequence knows of the world before it starts.

    Attributes:
        survey_xy: camera positions of the survey views over the workspace [m], (K, 2).
        table_height: z of the table top [m].
        mu: the friction coefficient the planner assumes.
        gripper: the planner's gripper (metres), measured in the compiled model: flat
            pads or thin fingers.
        pad_height: vertical extent of the pads [m].
        grasp_mode: one of `GRASP_MODES`: "external" squeezes the outline (the planner's
            grasp), "internal" opens the jaws in a hole of the silhouette
            (`symgrasp.planner.holes.find_hole_grasps`, flat pads only), "any" the external grasp
            when the planner has one, else an internal one.
        separate_touching: cut touching objects apart in the images (a cluttered table,
            `symgrasp.planner.segmentation`); False for one object alone, where there is nothing to
            cut apart and a shadow across the object was cut as an object edge.
        vision: how the contour's heights are measured: ``"silhouette"`` (parallax of
            two transverse views) or ``"rgbd"`` (the wrist camera's depth,
            `symgrasp.controllers.looking`); one of `VISION_MODES`.
    """

    survey_xy: np.ndarray
    table_height: float
    mu: float
    gripper: ParallelJawGripper | ThinFingerGripper
    pad_height: float
    grasp_mode: str = "external"
    separate_touching: bool = False
    vision: str = "silhouette"
