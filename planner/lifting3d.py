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


def grasp_quality_3d(
    grasp: Grasp,
    contour: Contour,
    seen: Seen3D,
    centre: np.ndarray,
    gripper: ParallelJawGripper,
    mu: float,
    pose_error: float,
) -> Quality3D:
    """The 3-D quality of one grasp (module doc)."""
    z1, z2 = seen.height_at(grasp.p1), seen.height_at(grasp.p2)
    chord = np.asarray(grasp.p2, float) - np.asarray(grasp.p1, float)
    width = float(np.hypot(*chord))
    tan_b = abs(z1 - z2) / width if width > 0 else 0.0
    elevations = (0.0, 0.0)
    if seen.relief is not None and width > 0:
        bottom = seen.band.bottom(max(z1, z2), seen.relief.table_height)
        inward = chord / width
        # a contact inside the band is a vertical face: only one below it meets a flank
        elevations = tuple(
            flank_elevation(seen.relief, p, d, bottom) if z < bottom else 0.0
            for p, d, z in ((grasp.p1, inward, z1), (grasp.p2, -inward, z2))
        )
    slope = max(slope_factor(e, mu) for e in elevations)
    q = grasp_quality(
        grasp.p1, grasp.p2, grasp.mu_required, (0.0, 0.0), centre, gripper.torsion_length, mu
    )
    a_t = gripper.torsion_length
    grip = slope * grip_per_weight_3d(q.moment_arm, grasp.mu_required, tan_b, mu, a_t)
    robust = slope * grip_per_weight_3d(
        q.moment_arm + pose_error, grasp.mu_required, tan_b, mu, a_t
    )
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
