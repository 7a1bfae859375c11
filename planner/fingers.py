"""Thin fingers: two vertical cylinders of radius r on the parallel-jaw mechanism.

The paper (section 2) separates thin fingers, which touch the object at points and can
realise every grasp on A and on S, from flat parallel jaws, which realise only grasps on A
(their faces stay parallel). A thin finger is a disc of radius r in the contour's plane.
At a planned contact p_i with inward unit normal n_i the disc touches the contour there
with its centre at

    c_i = p_i - r n_i,

so the two finger centres lie on the line c1 -> c2: that is the line the fingers close
along (the jaw axis, ``Grasp.angle`` of a finger grasp), and the gap between the fingers
along it is |c2 - c1| - 2 r (``Grasp.width`` of a finger grasp: what the jaw tendon reads,
the opening between the fingers' facing sides). For a type 1 or 2a grasp n2 = -n1 and the
line is the common normal; for a symmetric type 2s grasp (a1 = -a2) n2 - n1 is along the
chord, so the fingers close along the chord p1 -> p2, and their line runs beside the chord
by r sin a.

Accessibility (`ThinFingerGripper.access`): the grasp is compressive (each finger pushes
into the material: n1 . d > 0 > n2 . d, d the closing direction), the fingers open to
gap + 2 clearance <= max_opening, the open finger discs (centres ``clearance`` back along
the closing line) lie outside the object, and each disc, swept along the closing line to
its contact, comes no closer to the contour than r - ``contact_tolerance``; at the end it
touches (within the tolerance) only the run of contour through its contact. A concavity
narrower than the disc, or a corner in the way, blocks the finger: there is no bridging
(a disc resting on two points of a concavity is not the planned grasp and not a grasp the
planner rates). Friction (the contact normal within the cone about the closing force) is
the mu filter of `find_finger_grasps`: mu_required = max |tan a_i| < mu.

Ranking: `symgrasp.planner.grasps`' order (accessible first, type 1 by stability, type 2 by
mu_required); for lifting `symgrasp.planner.quality.rank_by_weight` with the finger's
``torsion_length``: a point contact has almost no torsional friction (`TORSION_OF_RADIUS`),
so the weight's moment about the grasp axis dominates, and a grasp through the centre of
mass ranks first.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.grasps import (
    ACCESS_SAMPLES,
    AntiSymmetryFunction,
    Grasp,
    _rank_key,
    find_grasps,
)
from symgrasp.planner.gripper import Access, ClosingLine, Opening, check_scale
from symgrasp.planner.shapes import point_in_polygon

if TYPE_CHECKING:
    from symgrasp.planner.bspline import Contour

CONTACT_TOLERANCE_OF_RADIUS = 0.1  # default contact_tolerance, as a fraction of the radius
# Default torsion_length as a fraction of the radius: a rubber cylinder pressed on a face
# touches it on a strip about r / 3 wide; (2/3) of its half-width, about r / 10.
TORSION_OF_RADIUS = 0.1
NORMAL_SAMPLES = 4096  # contour samples for the normal at a contact seen on another contour


@dataclass(frozen=True)
class ThinFingerGripper(Opening):
    """Two cylindrical fingers of one radius on the parallel-jaw mechanism.

    Attributes:
        finger_radius: radius r of each finger [units], > 0.
        max_opening: largest gap between the fingers' facing sides [units], > 2 clearance.
        clearance: stand-off of each open finger from its contact before closing [units].
        contact_tolerance: contour points this close to a finger's circle touch it
            [units]; default `CONTACT_TOLERANCE_OF_RADIUS` x r.
        torsion_length: torsional friction of a finger contact per unit sliding friction
            [units] (`symgrasp.planner.quality`); default `TORSION_OF_RADIUS` x r.
    """

    finger_radius: float
    max_opening: float
    clearance: float
    contact_tolerance: float | None = None
    torsion_length: float | None = None

    def __post_init__(self) -> None:
        self.check_lengths("finger gripper", ("finger_radius", "max_opening"))
        r = self.finger_radius
        if self.contact_tolerance is None:
            object.__setattr__(self, "contact_tolerance", CONTACT_TOLERANCE_OF_RADIUS * r)
        if self.torsion_length is None:
            object.__setattr__(self, "torsion_length", TORSION_OF_RADIUS * r)
        for name in ("contact_tolerance", "torsion_length"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise PlannerError(f"finger gripper {name} must be a positive number, got {value}")

    def scaled(self, factor: float) -> ThinFingerGripper:
        """The same fingers with every length multiplied by ``factor`` (e.g. pixels/metre)."""
        check_scale(factor)
        return ThinFingerGripper(
            finger_radius=self.finger_radius * factor,
            max_opening=self.max_opening * factor,
            clearance=self.clearance * factor,
            contact_tolerance=self.contact_tolerance * factor,
            torsion_length=self.torsion_length * factor,
        )

    def centres(self, p1, p2, n1, n2) -> tuple[np.ndarray, np.ndarray]:
        """Finger centres c_i = p_i - r n_i at contacts p_i with inward normals n_i, (G, 2)."""
        r = self.finger_radius
        return np.asarray(p1, float) - r * np.asarray(n1, float), np.asarray(
            p2, float
        ) - r * np.asarray(n2, float)

    def closing_line(self, contour: Contour, grasp: Grasp) -> ClosingLine:
        """The fingers' closing line for a grasp whose contacts lie on ``contour``.

        The normals are the contour's at its samples nearest the contacts (the grasp may
        have been planned on another contour of the same object, e.g. registered onto it).
        """
        u = np.linspace(0.0, contour.n_spans, NORMAL_SAMPLES, endpoint=False)
        points = contour.position(u)
        nearest = [int(np.argmin(np.linalg.norm(points - p, axis=1))) for p in (grasp.p1, grasp.p2)]
        n1, n2 = contour.normal(u[nearest])
        c1, c2 = self.centres(grasp.p1, grasp.p2, n1, n2)
        line = c2 - c1
        return ClosingLine(
            centre=0.5 * (c1 + c2),
            angle=float(np.arctan2(line[1], line[0])),
            width=float(np.linalg.norm(line) - 2 * self.finger_radius),
        )

    def access(
        self,
        outline: np.ndarray,
        outline_s: np.ndarray,
        p1: np.ndarray,
        p2: np.ndarray,
        closing: np.ndarray,
        normals: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> list[Access]:
        """Can the fingers close onto the contacts (module doc)? Vectorised over G grasps.

        Args:
            outline: dense samples of the closed contour in order, shape (N, 2) [units].
            outline_s: arc length of each sample, shape (N,) [units] (for reasons).
            p1, p2: the planned contacts, shape (G, 2) [units].
            closing: unit vectors (G, 2); used only without ``normals``, as the common
                normal of a grasp on A (n1 = closing, n2 = -closing), the signature of
                `symgrasp.planner.gripper.ParallelJawGripper.access`.
            normals: inward unit normals (n1, n2) at the contacts, each (G, 2).

        Returns:
            Per grasp its `Access` verdict (``pad_contacts`` always None).
        """
        p1, p2, axis = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (p1, p2, closing))
        n1, n2 = (axis, -axis) if normals is None else (np.atleast_2d(n) for n in normals)
        r = self.finger_radius
        c1, c2 = self.centres(p1, p2, n1, n2)
        line = c2 - c1
        length = np.linalg.norm(line, axis=1)
        d = line / np.maximum(length, 1e-300)[:, None]
        gap = length - 2 * r
        nearest = np.argmin(
            np.linalg.norm(outline[None, None] - np.stack([p1, p2])[:, :, None], axis=3), axis=2
        )
        verdicts = []
        for g in range(len(p1)):
            if not (n1[g] @ d[g] > 0 and n2[g] @ d[g] < 0):
                verdicts.append(Access(False, "expansive: closing fingers cannot push inwards"))
                continue
            if self.too_wide(gap[g]):
                verdicts.append(
                    Access(
                        False,
                        f"too wide: needs {self.opening(gap[g]):.4g} > max opening "
                        f"{self.max_opening:.4g}",
                    )
                )
                continue
            verdicts.append(
                self._finger_verdict(outline, outline_s, nearest[:, g], c1[g], c2[g], d[g])
            )
        return verdicts

    def _finger_verdict(self, outline, outline_s, nearest, c1, c2, d) -> Access:
        r, tol = self.finger_radius, self.contact_tolerance
        for finger, end, back, k in ((1, c1, -d, nearest[0]), (2, c2, d, nearest[1])):
            start = end + self.clearance * back
            if point_in_polygon(outline, start[None])[0]:
                return Access(False, f"blocked: the open finger {finger} lies inside the object")
            distance = _distance_to_segment(outline, start, end)
            crossed = distance < r - tol
            if crossed.any():
                at = outline_s[np.flatnonzero(crossed)[0]]
                return Access(
                    False,
                    f"blocked: finger {finger} meets the contour at s={at:.4g} before its contact",
                )
            touching = np.linalg.norm(outline - end, axis=1) <= r + tol
            elsewhere = touching & ~_run_through(touching, k)
            if elsewhere.any():
                at = outline_s[np.flatnonzero(elsewhere)[0]]
                return Access(
                    False,
                    f"blocked: finger {finger} also touches the contour at s={at:.4g}, "
                    "away from its contact",
                )
        return Access(True, "")


def _distance_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 2) from the segment a-b [units], shape (N,)."""
    ab = b - a
    denom = float(ab @ ab)
    t = np.zeros(len(points)) if denom == 0 else np.clip((points - a) @ ab / denom, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def _run_through(mask: np.ndarray, index: int) -> np.ndarray:
    """The cyclic run of True values of ``mask`` (N,) containing ``index`` (forced True)."""
    n = len(mask)
    run = np.zeros(n, dtype=bool)
    run[index] = True
    for step in (1, -1):
        i = (index + step) % n
        while mask[i] and not run[i]:
            run[i] = True
            i = (i + step) % n
    return run


def find_finger_grasps(
    contour: Contour,
    gripper: ThinFingerGripper | None = None,
    mu: float | None = None,
    antisymmetry: AntiSymmetryFunction | None = None,
) -> list[Grasp]:
    """The optimal grasps of ``contour`` for thin fingers (types 1, 2a and 2s), best first.

    `symgrasp.planner.grasps.find_grasps` with ``include_symmetric=True`` (no jaw check), then each
    grasp on the fingers' closing line (``angle``: c1 -> c2, ``width``: the gap between the
    fingers, module doc) with the fingers' `ThinFingerGripper.access` verdict, ranked in
    `symgrasp.planner.grasps`' order.

    Args:
        contour: the closed curve.
        gripper: the fingers; None skips the check (every grasp accessible, on fingers of
            radius 0: the chord's line for 2s, the common normal for 1 and 2a).
        mu: friction coefficient; only grasps in force closure at ``mu`` are kept.

    Raises:
        PlannerError: for a negative or non-finite ``mu``.
    """
    grasps = find_grasps(contour, None, mu, include_symmetric=True)
    if gripper is None or not grasps:
        return grasps
    u = np.array([[g.u1, g.u2] for g in grasps])
    n1, n2 = contour.normal(u[:, 0]), contour.normal(u[:, 1])
    p1, p2 = np.array([g.p1 for g in grasps]), np.array([g.p2 for g in grasps])
    samples_u = np.linspace(0.0, contour.n_spans, ACCESS_SAMPLES, endpoint=False)
    outline, outline_s = contour.position(samples_u), contour.arclength(samples_u)
    verdicts = gripper.access(outline, outline_s, p1, p2, n1, normals=(n1, n2))
    c1, c2 = gripper.centres(p1, p2, n1, n2)
    line = c2 - c1
    out = []
    for k, (g, verdict) in enumerate(zip(grasps, verdicts, strict=True)):
        out.append(
            dataclasses.replace(
                g,
                angle=float(np.arctan2(line[k, 1], line[k, 0])),
                width=float(np.linalg.norm(line[k]) - 2 * gripper.finger_radius),
                accessible=verdict.accessible,
                reason=verdict.reason,
                pad_contacts=None,
            )
        )
    return sorted(out, key=_rank_key)
