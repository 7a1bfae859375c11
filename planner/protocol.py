"""The planner plug-in protocol: a wrist image in, a ranked list of planar grasps out.

A `Planner` is any object with ``plan(observation) -> Sequence[PlanarGrasp]``:

- the `Observation`: the wrist camera's RGB image (H, W, 3) uint8, optionally its depth
  (H, W) [m], the camera (`symgrasp.planner.camera.PinholeCamera`: intrinsics K and pose
  T_world_cam), the gripper (`symgrasp.planner.gripper.ParallelJawGripper` in metres), the height
  of the table top (world z [m]) and the pad friction mu if known (None otherwise);
- the answer: `PlanarGrasp` values in the table frame (world x, y [m]: the table top is
  the plane z = table_height), best first; an empty list when there is no grasp.

The built-in planners implement it through `ContourPlanner`: the silhouette of the
largest fully visible object (`symgrasp.planner.silhouette`) back-projected onto the horizontal
plane of its outline (`contour_height`: from the depth when there is one, else the table
top) and fitted as a world `Contour`, as `symgrasp.planner.pipeline` plans in metres, then any
contour-level ranking of `symgrasp.planner.grasps.Grasp`
(`symgrasp.tasks.planners.protocol_planner` makes the named ones). The other way
round, `grasp_on_contour` turns a `PlanarGrasp` into the planner's `Grasp` on a contour
(access verdict, mu_required), which is how an episode executes a plug-in's grasp.

Pure NumPy/OpenCV: like all of `planner/`, it never imports a simulator.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import cv2
import numpy as np

from symgrasp.planner.baselines import line_crossings
from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasps import ACCESS_SAMPLES, Grasp
from symgrasp.planner.gripper import Access, ParallelJawGripper
from symgrasp.planner.silhouette import Silhouette, find_silhouettes
from symgrasp.planner.spline_fit import SMOOTHING_IMAGE

RIM_INSET_PX = 3  # the depth of an outline is read this far inside the silhouette [px]

# A contour-level ranking: (contour [m], gripper [m], mu or None) -> grasps, best first.
GraspRanking = Callable[[Contour, ParallelJawGripper, float | None], Sequence[Grasp]]


@dataclass(frozen=True, eq=False)
class Observation:
    """What a planner sees: one wrist-camera view of the object on the table.

    Attributes:
        image: RGB image, shape (H, W, 3) uint8, row 0 at the top (`planner/__init__.py`).
        camera: the camera that took it (its width and height are the image's).
        gripper: the parallel-jaw gripper, lengths in metres.
        table_height: world z of the table top [m]; the table frame is world (x, y) on it.
        mu: pad-object friction coefficient if known, else None.
        depth: depth along the optical axis [m], shape (H, W), or None (an RGB camera).
    """

    image: np.ndarray
    camera: PinholeCamera
    gripper: ParallelJawGripper
    table_height: float
    mu: float | None = None
    depth: np.ndarray | None = None

    def __post_init__(self) -> None:
        image = np.asarray(self.image)
        size = (self.camera.height, self.camera.width)
        if image.dtype != np.uint8 or image.shape != (*size, 3):
            raise PlannerError(
                f"observation image must be a {size[1]}x{size[0]} RGB uint8 array of shape "
                f"{(*size, 3)} (the camera's size), got {image.dtype} {image.shape}"
            )
        if not np.isfinite(self.table_height):
            raise PlannerError(f"table height must be a number [m], got {self.table_height}")
        if self.mu is not None and not (np.isfinite(self.mu) and self.mu > 0):
            raise PlannerError(f"mu must be a positive number or None, got {self.mu}")
        if self.depth is not None:
            depth = np.asarray(self.depth, dtype=np.float32)
            if depth.shape != size:
                raise PlannerError(f"depth must have shape {size}, got {depth.shape}")
            object.__setattr__(self, "depth", depth)
        object.__setattr__(self, "image", image)


@dataclass(frozen=True, eq=False)
class PlanarGrasp:
    """A parallel-jaw grasp on the table, in the table frame (world x, y [m]).

    Attributes:
        p1_world: first contact (x, y) [m], shape (2,): where jaw 1's face meets the object.
        p2_world: second contact (x, y) [m], shape (2,).
        width: distance between the jaw faces at the contacts [m] (|p2 - p1| when the
            contacts face each other across the closing line); the jaws open to it plus
            the gripper's clearance on each side before closing.
        closing_angle: world yaw [rad] of the direction jaw 1 closes in, from p1's side
            towards p2's (the jaws are symmetric: +pi is the same grasp).
        score: the planner's own rating, higher is better; informational (the order of the
            list is the ranking). The built-in planners give minus the rank (0 = best).
        kind: a label for the record ("1", "2a", "pca", ... for the built-in planners).
    """

    p1_world: np.ndarray
    p2_world: np.ndarray
    width: float
    closing_angle: float
    score: float = 0.0
    kind: str = "planar"

    def __post_init__(self) -> None:
        for name in ("p1_world", "p2_world"):
            p = np.array(getattr(self, name), dtype=float)
            if p.shape != (2,) or not np.all(np.isfinite(p)):
                raise PlannerError(f"grasp {name} must be a finite (x, y) [m], got {p}")
            p.setflags(write=False)
            object.__setattr__(self, name, p)
        if not (np.isfinite(self.width) and self.width >= 0):
            raise PlannerError(f"grasp width must be a length >= 0 [m], got {self.width}")
        if not np.isfinite(self.closing_angle):
            raise PlannerError(
                f"grasp closing angle must be finite [rad], got {self.closing_angle}"
            )
        if np.isnan(self.score):
            raise PlannerError("grasp score must be a number, got nan")
        object.__setattr__(self, "width", float(self.width))
        object.__setattr__(self, "closing_angle", float(self.closing_angle))
        object.__setattr__(self, "score", float(self.score))

    @classmethod
    def from_pose(
        cls, x: float, y: float, yaw: float, width: float, score: float = 0.0, kind: str = "planar"
    ) -> PlanarGrasp:
        """The grasp centred at (x, y) [m], closing along ``yaw`` [rad], ``width`` [m] wide.

        The contacts sit ``width / 2`` either side of the centre along the closing line.
        """
        d = np.array([np.cos(yaw), np.sin(yaw)])
        centre = np.array([x, y], dtype=float)
        half = 0.5 * float(width) * d
        return cls(centre - half, centre + half, width, yaw, score, kind)

    @classmethod
    def from_grasp(cls, grasp: Grasp, score: float = 0.0) -> PlanarGrasp:
        """A planner `Grasp` planned on a world contour [m], as a planar grasp."""
        return cls(grasp.p1, grasp.p2, grasp.width, grasp.angle, score, grasp.kind)

    @property
    def centre(self) -> np.ndarray:
        """Midpoint of the contacts (x, y) [m], shape (2,): where the jaws centre."""
        return 0.5 * (self.p1_world + self.p2_world)

    @property
    def pose(self) -> np.ndarray:
        """(x, y, yaw, width): centre [m], closing yaw wrapped into [-pi, pi) [rad], width [m].

        The Gymnasium environment's action (`symgrasp.tasks.gym_env`); `from_pose`
        inverts it up to the contacts' offset across the jaws (same motion of the robot).
        """
        yaw = (self.closing_angle + np.pi) % (2 * np.pi) - np.pi
        return np.array([*self.centre, yaw, self.width])


@runtime_checkable
class Planner(Protocol):
    """A grasp planner of one wrist-camera view (module doc)."""

    def plan(self, observation: Observation) -> Sequence[PlanarGrasp]:
        """Grasps of the object in view, best first; empty when there is none.

        Raises:
            PlannerError: the image shows nothing to plan on (an episode records it as a
                planning failure, as it does any exception of the planner).
        """
        ...


def largest_visible(observation: Observation) -> Silhouette:
    """The largest silhouette not cut by the image border.

    Raises:
        PlannerError: no object, or only objects cut by the image border.
    """
    visible = [s for s in find_silhouettes(observation.image) if not s.touches_border]
    if not visible:
        raise PlannerError("every object in the image touches the image border")
    return visible[0]


def contour_height(observation: Observation, silhouette: Silhouette) -> float:
    """World z [m] of the plane of a silhouette's outline.

    With depth: the median height of the pixels `RIM_INSET_PX` inside the silhouette (the
    top edge of a prism, just above the equator of a sphere); without, or when none of
    them has a finite depth, the table top.
    """
    if observation.depth is None:
        return float(observation.table_height)
    mask = silhouette.mask.astype(np.uint8)
    inner = cv2.erode(mask, np.ones((2 * RIM_INSET_PX + 1,) * 2, np.uint8))
    rim = inner.astype(bool) & ~cv2.erode(inner, np.ones((3, 3), np.uint8)).astype(bool)
    v, u = np.nonzero(rim)
    depth = observation.depth[v, u].astype(float)
    ok = np.isfinite(depth) & (depth > 0)
    if not np.any(ok):
        return float(observation.table_height)
    camera = observation.camera
    origins, rays = camera.backproject(np.column_stack([u[ok], v[ok]]).astype(float))
    forward = -camera.R_world_cam[:, 2]  # the optical axis: the camera looks along -z
    z = origins[:, 2] + rays[:, 2] * depth[ok] / (rays @ forward)
    return float(max(np.median(z), observation.table_height))


def observation_contour(observation: Observation) -> Contour:
    """The outline of the largest fully visible object as a world contour (x, y) [m].

    As `symgrasp.planner.pipeline` plans in metres: the silhouette boundary fitted in pixels
    (with `symgrasp.planner.spline_fit.SMOOTHING_IMAGE`, whatever the camera's resolution),
    sampled densely, back-projected onto the plane z = `contour_height` and re-fitted in
    metres with the same number of spans (exact under perspective).

    Raises:
        PlannerError: nothing fully visible, or a pixel ray that misses the plane.
    """
    silhouette = largest_visible(observation)
    z = contour_height(observation, silhouette)
    contour_px = Contour.fit(silhouette.boundary, smoothing=SMOOTHING_IMAGE)
    _, points_px = contour_px.sample(max(256, 16 * contour_px.n_spans))
    points = observation.camera.intersect_plane(points_px, z)
    return Contour.fit(points[:, :2], n_spans=contour_px.n_spans)


class ContourPlanner:
    """A `Planner` from a contour-level ranking of grasps (the built-in planners).

    Args:
        ranking: (world contour [m], gripper, mu or None) -> `Grasp`s, best first.
        name: a label (repr only).
    """

    def __init__(self, ranking: GraspRanking, name: str = ""):
        self.ranking = ranking
        self.name = name

    def __repr__(self) -> str:
        return f"ContourPlanner({self.name or self.ranking!r})"

    def plan(self, observation: Observation) -> list[PlanarGrasp]:
        """The ranking's grasps on `observation_contour`, as planar grasps, best first."""
        contour = observation_contour(observation)
        grasps = self.ranking(contour, observation.gripper, observation.mu)
        return [PlanarGrasp.from_grasp(g, score=-float(k)) for k, g in enumerate(grasps)]


def grasp_on_contour(
    grasp: PlanarGrasp, contour: Contour, gripper: ParallelJawGripper | None = None
) -> Grasp:
    """A planar grasp as the planner's `Grasp` on a contour in the same frame [m].

    The grasp executed is the planar grasp: its contacts, width and closing direction are
    kept. What the record says of it is measured where the closing jaws meet the contour:
    each contact moved along the closing line to the nearest crossing with the contour
    (the nearest contour sample when the line misses it), since a plug-in's contacts may
    lie off this contour (planned on another estimate of the outline, or an action's
    centre and width). There: arc lengths and parameters (fingers ordered s1 < s2, the
    closing direction turned by pi when they swap); ``mu_required`` = max |tan a_i|, a_i
    the angle between the contour's inward normal and the force of jaw i (+closing at p1,
    -closing at p2), infinite when a jaw would pull (``compressive`` False); the gripper's
    access verdict (None skips it). ``stability`` is None.
    """
    u_samples = np.linspace(0.0, contour.n_spans, ACCESS_SAMPLES, endpoint=False)
    outline = contour.position(u_samples)
    outline_s = contour.arclength(u_samples)
    p1, p2, angle = grasp.p1_world, grasp.p2_world, grasp.closing_angle
    closing = np.array([np.cos(angle), np.sin(angle)])
    u = np.array([_meet(contour, p, closing, outline, u_samples) for p in (p1, p2)])
    s = contour.arclength(u)
    if s[0] > s[1]:
        p1, p2, u, s, angle, closing = p2, p1, u[::-1], s[::-1], angle + np.pi, -closing
    met = contour.position(u)
    normals = contour.normal(u)
    cosines = np.array([normals[0] @ closing, -(normals[1] @ closing)])
    compressive = bool(np.all(cosines > 0))
    with np.errstate(divide="ignore"):
        tangents = np.sqrt(np.clip(1.0 - cosines**2, 0.0, None)) / np.abs(cosines)
    verdict = Access(True, "")
    if gripper is not None:
        verdict = gripper.access(outline, outline_s, met[:1], met[1:], closing[None])[0]
    return Grasp(
        kind=grasp.kind,
        s1=float(s[0]),
        s2=float(s[1]),
        u1=float(u[0]),
        u2=float(u[1]),
        p1=p1.copy(),
        p2=p2.copy(),
        width=grasp.width,
        angle=float(np.arctan2(closing[1], closing[0])),
        mu_required=float(tangents.max()) if compressive else float("inf"),
        compressive=compressive,
        stability=None,
        accessible=bool(verdict.accessible),
        reason=verdict.reason,
        pad_contacts=verdict.pad_contacts,
    )


def _meet(
    contour: Contour, p: np.ndarray, closing: np.ndarray, outline: np.ndarray, u: np.ndarray
) -> float:
    """Parameter of the contour point nearest `p` along the closing line through it."""
    crossings, lam = line_crossings(contour, p, closing)
    if crossings.size:
        return float(crossings[np.argmin(np.abs(lam))])
    return float(u[np.argmin(np.linalg.norm(outline - p, axis=1))])
