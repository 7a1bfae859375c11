"""Parallel-jaw gripper geometry and the accessibility of a planar grasp.

Model (in the contour's plane and units): each jaw is a rectangular pad whose flat face is
perpendicular to the closing line. ``jaw_depth`` is the in-plane extent of the face across
the closing line (centred on it), ``jaw_thickness`` the pad's extent along the closing
line behind the face. The gripper opens to width + 2 clearance (the jaws stand
``clearance`` off each contact), then the two pads sweep towards each other along the
closing line until their faces meet the contour. The closing line is the common normal of
the contacts (a grasp on A has parallel tangents, and the pad faces lie along them), so at a
type 2a grasp the contacts are offset across the jaws by width * tan a and both must lie on
the pads (offset <= jaw_depth, pads centred on the grasp midpoint).

A grasp is accessible when it is compressive (closing jaws push inwards), the opening fits
(separation + 2 clearance <= max_opening), the contacts lie on the pads, the open pads do
not overlap the object, and each closing pad comes to rest on the contour either

- at its planned contact: it meets the contour nowhere before it, and at the contact it
  touches only the run of contour through the contact (points within
  ``contact_tolerance`` of the face count as touching: a flat side touching the face along
  a segment through the contact is the contact), or
- bridging a concavity: the points where the pad first meets the contour, short of its
  contact, all lie on the resting face (within ``contact_tolerance`` of the first one) and
  the planned contact lies between them across the face. A flat pad on a concave side
  rests on its supporting line across the pad: that is where it really touches (the
  grasp's ``pad_contacts``, the two ends of the bridge), the planned contact stands off the
  face by the bridge's depth. The pad still squeezes along the closing line and holds
  the object between points on both sides of the contact. The planned two-point grasp is
  then NOT accessible (the paper's smile, figure 9a: its axis grasp is blocked by the
  concavity), and the verdict says so with a reason starting "bridging:"; but the grasp is
  executable as a different, three- or four-point grasp on the bridge (the banana's
  concave side), so ``pad_contacts`` records where the pads rest and `symgrasp.planner.grasps` ranks
  such grasps after the accessible ones and before the blocked ones.

A pad that meets the contour first on one side of its contact only (a corner of the object
in the way) is blocked.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.shapes import point_in_polygon

if TYPE_CHECKING:
    from symgrasp.planner.bspline import Contour
    from symgrasp.planner.grasps import Grasp

CONTACT_TOLERANCE_OF_DEPTH = 0.02  # default contact_tolerance, as a fraction of jaw_depth
TORSION_OF_DEPTH = 0.2  # default torsion_length, as a fraction of jaw_depth


@dataclass(frozen=True)
class Access:
    """The accessibility verdict of one grasp.

    Attributes:
        accessible: whether the jaws can close onto the grasp (module doc).
        reason: "" when accessible, else one line naming the first failed condition.
        pad_contacts: None when both pads rest on their planned contacts; for a grasp
            with a bridging pad, per jaw the points where the pad rests: the planned
            contact, array of shape (1, 2), or the two ends of the bridge, (2, 2) [units].
    """

    accessible: bool
    reason: str
    pad_contacts: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True)
class ClosingLine:
    """Where a gripper closes for one grasp, in contour units.

    Attributes:
        centre: the point the jaw axis is centred on, shape (2,) [units] (the tcp's place).
        angle: direction of the closing line, jaw 1 towards jaw 2 [rad].
        width: opening between the jaws' facing sides at the grasp [units].
    """

    centre: np.ndarray
    angle: float
    width: float


def check_scale(factor: float) -> None:
    """Raises PlannerError unless a gripper's scale factor is a positive number."""
    if not (np.isfinite(factor) and factor > 0):
        raise PlannerError(f"scale factor must be a positive number, got {factor}")


class Opening:
    """The opening of a two-jaw gripper with ``clearance`` and ``max_opening`` [units]."""

    clearance: float
    max_opening: float

    def check_lengths(self, what: str, positive: tuple[str, ...]) -> None:
        """Raises PlannerError (naming `what`, e.g. "gripper") unless every attribute in
        `positive` is a positive number, the clearance >= 0 and the opening leaves room."""
        for name in positive:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise PlannerError(f"{what} {name} must be a positive number, got {value}")
        if not (np.isfinite(self.clearance) and self.clearance >= 0):
            raise PlannerError(f"{what} clearance must be >= 0, got {self.clearance}")
        if 2 * self.clearance >= self.max_opening:
            raise PlannerError(
                f"{what} clearance {self.clearance} leaves no opening "
                f"(2 clearance >= max_opening {self.max_opening})"
            )

    def opening(self, width):
        """The opening of the approach for a grasp `width` apart: width + 2 clearance."""
        return width + 2 * self.clearance

    def too_wide(self, width):
        """Whether a grasp `width` apart needs more than the maximum opening."""
        return self.opening(width) > self.max_opening


@dataclass(frozen=True)
class ParallelJawGripper(Opening):
    """A parallel-jaw gripper, lengths in contour units (metres, or pixels after `scaled`).

    Attributes:
        jaw_thickness: pad thickness along the closing line [units], > 0.
        jaw_depth: in-plane extent of the pad face across the closing line [units], > 0.
        max_opening: largest distance between the pad faces [units], > 2 clearance.
        clearance: stand-off of each open pad from its contact before closing [units], >= 0.
        contact_tolerance: contour points this close to a pad face touch it [units], > 0;
            it must exceed the noise of the contour (vision) and the bumps of a fitted
            spline. Default (None): `CONTACT_TOLERANCE_OF_DEPTH` x jaw_depth (0.5 mm for
            the simulated 25 mm pads, about one wrist-camera pixel; 0.5 px for 24 px pads),
            resolved at construction, so the attribute is always a number.
        torsion_length: torsional friction of a pad contact per unit sliding friction
            [units], > 0: the pad resists a torque mu x torsion_length x N about its normal
            (`symgrasp.planner.quality`). Default (None): `TORSION_OF_DEPTH` x jaw_depth (5 mm for
            the
            25 mm pads: (2/3) of the 7.5 mm radius of the pressed patch, the simulated
            pads' torsional coefficient per mu).
    """

    jaw_thickness: float
    jaw_depth: float
    max_opening: float
    clearance: float
    contact_tolerance: float | None = None
    torsion_length: float | None = None

    def __post_init__(self) -> None:
        self.check_lengths("gripper", ("jaw_thickness", "jaw_depth", "max_opening"))
        if self.contact_tolerance is None:
            object.__setattr__(
                self, "contact_tolerance", CONTACT_TOLERANCE_OF_DEPTH * self.jaw_depth
            )
        if self.torsion_length is None:
            object.__setattr__(self, "torsion_length", TORSION_OF_DEPTH * self.jaw_depth)
        if not (np.isfinite(self.torsion_length) and self.torsion_length > 0):
            raise PlannerError(
                f"gripper torsion_length must be a positive number, got {self.torsion_length}"
            )
        if not (np.isfinite(self.contact_tolerance) and self.contact_tolerance > 0):
            raise PlannerError(
                f"gripper contact_tolerance must be a positive number, got {self.contact_tolerance}"
            )

    def scaled(self, factor: float) -> ParallelJawGripper:
        """The same gripper with every length multiplied by ``factor`` (e.g. pixels/metre)."""
        check_scale(factor)
        return ParallelJawGripper(
            jaw_thickness=self.jaw_thickness * factor,
            jaw_depth=self.jaw_depth * factor,
            max_opening=self.max_opening * factor,
            clearance=self.clearance * factor,
            contact_tolerance=self.contact_tolerance * factor,
            torsion_length=self.torsion_length * factor,
        )

    def closing_line(self, contour: Contour, grasp: Grasp) -> ClosingLine:
        """The jaws close on the grasp as planned: centred on the contacts' midpoint, along
        ``grasp.angle``, to ``grasp.width`` (``contour`` is not needed for flat pads)."""
        return ClosingLine(grasp.midpoint, float(grasp.angle), float(grasp.width))

    def access(
        self,
        outline: np.ndarray,
        outline_s: np.ndarray,
        p1: np.ndarray,
        p2: np.ndarray,
        closing: np.ndarray,
    ) -> list[Access]:
        """Can the jaws close along ``closing`` and come to rest on the contacts?

        The planned pad faces are perpendicular to ``closing`` through p1 and p2 (for a
        grasp on A they are the contact tangents), their centre line runs through the
        midpoint. Each pad rests on its contact, or bridges a concavity (module doc).
        Vectorised over G grasps.

        Args:
            outline: dense samples of the closed contour in order, array of shape (N, 2).
            outline_s: arc length of each sample, array of shape (N,) [units] (for reasons).
            p1, p2: the planned contacts, arrays of shape (G, 2) [units].
            closing: unit vectors (G, 2), the direction in which jaw 1 closes (towards p2).

        Returns:
            Per grasp its `Access` verdict.
        """
        p1, p2, axis = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (p1, p2, closing))
        n_grasps = len(p1)
        chord = p2 - p1
        separation = np.sum(chord * axis, axis=1)
        across = np.column_stack([-axis[:, 1], axis[:, 0]])
        offset = np.abs(np.sum(chord * across, axis=1))
        centre = 0.5 * (p1 + p2)
        rel = outline[None, :, :] - centre[:, None, :]
        xi = np.einsum("gnd,gd->gn", rel, axis)  # faces at -separation/2 and +separation/2
        eta = np.einsum("gnd,gd->gn", rel, across)
        in_strip = np.abs(eta) <= 0.5 * self.jaw_depth
        tol = self.contact_tolerance
        reach = self.clearance + self.jaw_thickness
        needed = self.opening(separation)
        failures = [
            (separation <= 0, lambda g: "expansive: closing jaws cannot push the contacts apart"),
            (
                self.too_wide(separation),
                lambda g: f"too wide: needs {needed[g]:.4g} > max opening {self.max_opening:.4g}",
            ),
            (
                offset > self.jaw_depth,
                lambda g: (
                    f"off the pads: contacts {offset[g]:.4g} apart across the jaws > "
                    f"jaw depth {self.jaw_depth:.4g}"
                ),
            ),
        ]
        # both jaws at once: their open pads' centres and nearest outline samples, (2, G, ...)
        pad_offset = np.array([[-1.0], [1.0]]) * (
            0.5 * separation + self.clearance + 0.5 * self.jaw_thickness
        )
        pad_centres = centre + pad_offset[..., None] * axis
        inside = point_in_polygon(outline, pad_centres.reshape(-1, 2)).reshape(2, n_grasps)
        contacts = np.stack([p1, p2])
        nearest = np.argmin(
            np.linalg.norm(outline[None, None] - contacts[:, :, None], axis=3), axis=2
        )
        rests = []  # per jaw: (bridges (G,), first (G,), last (G,)) bridge ends as indices
        for jaw, contact, sign in ((1, p1, -1.0), (2, p2, 1.0)):
            beyond = sign * xi - 0.5 * separation[:, None]  # > 0 behind the face at contact
            open_pad = in_strip & (beyond >= self.clearance) & (beyond <= reach)
            first_open = np.argmax(open_pad, axis=1)
            swept = in_strip & (beyond > tol) & (beyond < reach)
            first_met = np.argmax(np.where(swept, beyond, -np.inf), axis=1)
            # bridging: the pad rests where it first meets the contour, on both sides of
            # the contact across the face
            depth = np.take_along_axis(beyond, first_met[:, None], axis=1)
            resting = swept & (beyond >= depth - tol)
            eta_rest = np.where(resting, eta, np.nan)
            eta_contact = np.sum((contact - centre) * across, axis=1)
            eta_rest = np.where(resting.any(axis=1)[:, None], eta_rest, 0.0)  # no all-NaN row
            low, high = np.nanargmin(eta_rest, axis=1), np.nanargmax(eta_rest, axis=1)
            bridges = (
                swept.any(axis=1)
                & (np.take_along_axis(eta, low[:, None], axis=1)[:, 0] < eta_contact - tol)
                & (np.take_along_axis(eta, high[:, None], axis=1)[:, 0] > eta_contact + tol)
            )
            rests.append((bridges, low, high))
            touching = in_strip & (np.abs(beyond) <= tol)
            elsewhere = touching & ~_runs_through(touching, nearest[jaw - 1])
            first_else = np.argmax(elsewhere, axis=1)
            failures += [
                (
                    open_pad.any(axis=1),
                    lambda g, j=jaw, k=first_open: (
                        f"blocked: the open jaw {j} overlaps the contour at s={outline_s[k[g]]:.4g}"
                    ),
                ),
                (
                    inside[jaw - 1],
                    lambda g, j=jaw: f"blocked: the open jaw {j} lies inside the object",
                ),
                (
                    swept.any(axis=1) & ~bridges,
                    lambda g, j=jaw, k=first_met: (
                        f"blocked: jaw {j} meets the contour at "
                        f"s={outline_s[k[g]]:.4g} before its contact"
                    ),
                ),
                (
                    elsewhere.any(axis=1) & ~bridges,
                    lambda g, j=jaw, k=first_else: (
                        f"blocked: jaw {j} also touches the contour "
                        f"at s={outline_s[k[g]]:.4g}, away from its contact"
                    ),
                ),
            ]
        failed = np.stack([f for f, _ in failures], axis=1)  # (G, checks), in priority order
        first = np.argmax(failed, axis=1)
        verdicts = []
        for g in range(n_grasps):
            if failed[g].any():
                verdicts.append(Access(False, failures[first[g]][1](g)))
                continue
            if not (rests[0][0][g] or rests[1][0][g]):
                verdicts.append(Access(True, ""))
                continue
            pads = tuple(
                outline[[low[g], high[g]]].copy() if bridges[g] else contact[g : g + 1].copy()
                for (bridges, low, high), contact in zip(rests, (p1, p2), strict=True)
            )
            short = max(
                float(np.max(np.abs((pad - contact[g]) @ axis[g])))
                for pad, contact in zip(pads, (p1, p2), strict=True)
            )
            reason = (
                f"bridging: a pad rests across a concavity {short:.4g} short of its planned "
                "contact (executable as a grasp on the bridge, not as planned)"
            )
            verdicts.append(Access(False, reason, pads))
        return verdicts


def _runs_through(mask: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Per row of ``mask`` (G, N), the cyclic run of True values containing ``index[g]``."""
    n = mask.shape[1]
    order = (np.arange(n)[None, :] + index[:, None]) % n  # row g rolled to start at index[g]
    rolled = np.take_along_axis(mask, order, axis=1)
    rolled[:, 0] = True
    right = np.where(rolled.all(axis=1), n, np.argmin(rolled, axis=1))  # first False after
    left = n - np.argmin(rolled[:, ::-1], axis=1)  # one past the last False
    position = np.arange(n)[None, :]
    run_rolled = (position < right[:, None]) | (position >= left[:, None])
    run = np.zeros_like(mask)
    np.put_along_axis(run, order, run_rolled, axis=1)
    return run
