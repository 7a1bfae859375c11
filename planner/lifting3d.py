"""Ranking grasps for lifting with what the robot saw in 3-D (`symgrasp.planner.quality3d`).

`Seen3D` is what the camera gave beyond the outline: the extremal contour at its parallax
heights and the relief in a depth image, with the pad band the jaws will close at.
`rank_seen` rates every grasp by the worse pad's squeeze per unit weight in 3-D:

    grip = grip_per_weight_3d(d, tan a, tan b, mu, a_t) x max(slope factor of each pad)

with d the horizontal distance of the relief's centre of mass from the grasp axis, tan a
the grasp's mu_required, tan b the contacts' height difference over their distance (their
parallax heights), a_t the pads' torsion length, and each pad's slope factor from the
flank its band's lower edge meets (`flank_elevation`, 1 for a vertical face). As in the
outline's ranking (`symgrasp.planner.quality.rank_by_weight`) the key is the worst case
after the pose error e, times the instability and width preferences, executable grasps
first; but the pose error only moves the axis (d + e): flat pads shifted along a curved
side rest on its new support point, whose normal is still the pads' (the outline's
ranking also turns each contact normal by |kappa| e, which ruled out every grasp on a
lobe's tip, where the grasps through a lobed solid's centre of mass rest).

A grasp whose pad bridges a concavity is rated where its pads rest, not at its planned
contacts (`rest_pairs`): each choice of one end of each bridge, with that chord's own
tan a against the closing line, and the worse of them counts. On a solid the two ends of
a bridge need not both touch: of the 5 bridging grasps main's rank executed on 60 tuning
solids near the limit, the 2 whose pad touched one end only (grip probe: contact spread
under 3 mm) turned, their true moment arms 10 and 7 mm where the planned contacts gave 2
and 1 mm; 2 of the 3 that touched both ends held. The conservative rating (one end) cost
one of those and won one other (24 of the 60 held either way).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import Grasp
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.quality import (
    MU_UNKNOWN,
    POSE_ERROR,
    WIDTH_PREFERENCE,
    centre_of_mass,
    contour_size,
    grasp_quality,
    instability_factor,
    with_quality,
)
from symgrasp.planner.quality3d import flank_elevation, grip_per_weight_3d, slope_factor
from symgrasp.planner.relief import Relief, relief_centre


@dataclass(frozen=True, eq=False)
class PadBand:
    """Where the jaws' pads close in height: the pad top `top_above` over the higher
    contact's height, the bottom at least `table_clearance` above the table [m]."""

    pad_height: float
    top_above: float
    table_clearance: float

    def bottom(self, contact_z: float, table_height: float) -> float:
        """The pad band's bottom for contacts whose higher one is at `contact_z` [m]."""
        top = max(contact_z + self.top_above, table_height + self.table_clearance + self.pad_height)
        return top - self.pad_height


@dataclass(frozen=True, eq=False)
class Seen3D:
    """What the robot saw of the object in 3-D.

    Attributes:
        points: the extremal contour at its parallax heights, world [m], shape (N, 3).
        relief: the top surface from a depth image, or None without one.
        band: how the pads will be placed in height.
    """

    points: np.ndarray
    relief: Relief | None
    band: PadBand

    def height_at(self, p: np.ndarray) -> float:
        """The extremal contour's height nearest the point p (2,) [m]."""
        return float(self.points[np.argmin(np.linalg.norm(self.points[:, :2] - p, axis=1)), 2])


EXTRUSION_CONTOUR_RANGE = 0.003  # largest spread of an extrusion's contour heights [m]
EXTRUSION_RELIEF_SPREAD = 0.004  # largest 10-90 % spread of its top's heights [m] (1 mm noise)


def looks_extruded(seen: Seen3D) -> bool:
    """Whether what was seen is an extrusion's: a flat top (the relief's heights within
    `EXTRUSION_RELIEF_SPREAD`, 10 to 90 %), or without a relief the extremal contour at one
    height (`EXTRUSION_CONTOUR_RANGE`; not with a relief: where a concave wall faces the
    camera the contour is that wall's foot, 15 to 40 mm below a star's or the smile's
    top). Vertical sides and one height are what the outline's ranking assumes: for such
    an object it is the 3-D rank's own answer, at a fraction of its time."""
    if seen.relief is None:
        return float(np.ptp(seen.points[:, 2])) <= EXTRUSION_CONTOUR_RANGE
    low, high = np.percentile(seen.relief.points[:, 2], [10, 90])
    return float(high - low) <= EXTRUSION_RELIEF_SPREAD


@dataclass(frozen=True)
class Quality3D:
    """The 3-D terms of one grasp: tan b, each pad's elevation [rad], the grip per weight
    (as planned) and its worst case after the pose error."""

    tan_b: float
    elevations: tuple[float, float]
    grip_per_weight: float
    robust_grip_per_weight: float


def rest_pairs(grasp: Grasp) -> list[tuple[np.ndarray, np.ndarray]]:
    """The pairs of points (2,), (2,) the pads may rest on: the contacts (p1, p2), or for a
    grasp with a bridging pad each choice of one end of each pad's bridge (its
    ``pad_contacts``): on a solid the two ends are seldom level to within the soft pad's
    give, and a pad touches one of them."""
    if grasp.pad_contacts is None:
        return [(np.asarray(grasp.p1, float), np.asarray(grasp.p2, float))]
    first, second = (np.atleast_2d(np.asarray(p, float)) for p in grasp.pad_contacts)
    return [(a, b) for a in first for b in second]


def grasp_quality_3d(
    grasp: Grasp,
    contour: Contour,
    seen: Seen3D,
    centre: np.ndarray,
    gripper: ParallelJawGripper,
    mu: float,
    pose_error: float,
) -> Quality3D:
    """The 3-D quality of one grasp (module doc), at the worse of its `rest_pairs`."""
    pairs = rest_pairs(grasp)
    if grasp.pad_contacts is None:
        tan_as = [grasp.mu_required]
    else:  # the squeeze along the closing line c on a bridge's end: the chord's own tan a
        closing = np.array([np.cos(grasp.angle), np.sin(grasp.angle)])
        tan_as = [_chord_tan(p2 - p1, closing) for p1, p2 in pairs]
    rated = [
        _pair_quality(p1, p2, tan_a, seen, centre, gripper, mu, pose_error)
        for (p1, p2), tan_a in zip(pairs, tan_as, strict=True)
    ]
    return max(rated, key=lambda q: (q.robust_grip_per_weight, q.grip_per_weight))


def _chord_tan(chord: np.ndarray, closing: np.ndarray) -> float:
    """|chord x c| / |chord . c|: the in-plane friction two contacts squeezed along the
    unit direction c need (infinite for a chord across c)."""
    along = abs(float(chord @ closing))
    across = abs(float(chord[0] * closing[1] - chord[1] * closing[0]))
    return across / along if along > 0 else np.inf


def _pair_quality(p1, p2, tan_a, seen, centre, gripper, mu, pose_error) -> Quality3D:
    """The 3-D quality of the pads resting on p1 and p2 (2,) with in-plane friction tan a."""
    z1, z2 = seen.height_at(p1), seen.height_at(p2)
    chord = p2 - p1
    width = float(np.hypot(*chord))
    tan_b = abs(z1 - z2) / width if width > 0 else 0.0
    elevations = (0.0, 0.0)
    if seen.relief is not None and width > 0:
        bottom = seen.band.bottom(max(z1, z2), seen.relief.table_height)
        inward = chord / width
        # a contact inside the band is a vertical face: only one below it meets a flank
        elevations = tuple(
            flank_elevation(seen.relief, p, d, bottom) if z < bottom else 0.0
            for p, d, z in ((p1, inward, z1), (p2, -inward, z2))
        )
    slope = max(slope_factor(e, mu) for e in elevations)
    q = grasp_quality(p1, p2, tan_a, (0.0, 0.0), centre, gripper.torsion_length, mu)
    a_t = gripper.torsion_length
    grip = slope * grip_per_weight_3d(q.moment_arm, tan_a, tan_b, mu, a_t)
    robust = slope * grip_per_weight_3d(q.moment_arm + pose_error, tan_a, tan_b, mu, a_t)
    return Quality3D(tan_b, elevations, grip, robust)


def seen_centre(contour: Contour, seen: Seen3D) -> np.ndarray:
    """The centre of mass the robot perceived [m], shape (2,): the relief's column model,
    or the contour's area centroid without a relief."""
    centre = None if seen.relief is None else relief_centre(seen.relief)
    return centre_of_mass(contour) if centre is None else centre


def rank_seen(
    contour: Contour,
    grasps: list[Grasp],
    gripper: ParallelJawGripper,
    mu: float | None,
    seen: Seen3D,
) -> list[Grasp]:
    """The grasps ranked for lifting in 3-D (module doc): executable first, then by the
    robust 3-D grip per weight x the instability and width preferences; each grasp carries
    its outline ``quality`` (`symgrasp.planner.quality.GraspQuality`, from the same centre
    of mass)."""
    mu = MU_UNKNOWN if mu is None else float(mu)
    centre = seen_centre(contour, seen)
    size = contour_size(contour)
    error = POSE_ERROR * size
    keyed = []
    for g in grasps:
        g = with_quality(contour, g, centre, gripper, mu, error)
        q3 = grasp_quality_3d(g, contour, seen, centre, gripper, mu, error)
        scale = instability_factor(g) * (1.0 + WIDTH_PREFERENCE * g.width / size)
        key = (not g.executable, scale * q3.robust_grip_per_weight, scale * q3.grip_per_weight)
        keyed.append((key, g))
    keyed.sort(key=lambda kg: kg[0])
    return [g for _, g in keyed]
