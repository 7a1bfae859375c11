"""Grasp quality in the third dimension: contacts at two heights, sloped contacts, and
the weight seen in depth.

`symgrasp.planner.quality` rates a grasp on the outline: the weight's moment about the
grasp axis (from the outline's area centroid), the friction the squeeze already uses and
the pose error, for a vertical face under each pad. Two things of the third dimension
change that rating, and the robot can perceive both without the mesh:

0. **Contacts at two heights.** The pads touch the side where it is extremal along the
   closing line, at the extremal contour's height there, which parallax measures: z1 and
   z2 at the two contacts, w apart. Two squeezed contacts are in equilibrium only with
   their forces along the line joining them; a chord rising by tan b = |z1 - z2| / w
   needs a vertical friction F tan b at each pad, one up and one down, besides half the
   weight. With the squeeze's in-plane friction F tan a (tan a = mu_required) and the
   weight's moment W d / 2 about the grasp axis as torsion, the worse pad's elliptic cone
   (MuJoCo's soft contact, torsional friction mu a_t) holds when

       ((F tan a)^2 + (F tan b + W / 2)^2) / mu^2 + (W d / 2)^2 / (mu a_t)^2 <= F^2,

   a quadratic in F: A F^2 - B F - C >= 0 with A = 1 - (tan^2 a + tan^2 b) / mu^2,
   B = W tan b / mu^2, C = W^2 (1 + (d / a_t)^2) / (4 mu^2), so

       F / W >= (B + sqrt(B^2 + 4 A C)) / (2 A W)     (infinite when A <= 0)

   (`grip_per_weight_3d`); tan b = 0 gives the outline's quality exactly. On the lobed
   solids of `symgrasp.sim.novel3d` at mu 0.3 the contacts were 2 to 6 mm apart in
   height over 3 to 5 cm: tan b up to 0.15, half the friction.

1. **The centre of mass.** The column model of a depth image (`symgrasp.planner.relief`)
   weighs each part of the outline by its height: a thin flat lobe counts for less than
   the thick body. The moment arm is measured from that centre (`rank_by_weight`'s
   ``centre``).

2. **A sloped contact.** A vertical pad touches a curved side where the side is vertical
   (the extremal contour, whose height parallax measures) when that height lies inside
   the pad band; else its edge bites the side above or below, where the surface is
   sloped. With the outward normal of the object at elevation theta above the horizontal
   (> 0: the surface faces up), mu = tan phi, a horizontal squeeze F and half the weight
   W / 2 carried by each pad, the pad's force (F, W / 2) must lie in the friction cone
   about the inward normal, which points theta below the horizontal: its angle from that
   normal, atan(W / 2F) + theta, must be at most phi in magnitude:

       F / W >= 1 / (2 tan(phi - theta))        (theta < phi; none holds for theta >= phi)
       F / W <= 1 / (2 tan(-theta - phi))       (only when -theta > phi)

   The first is the grip the slope needs (`sloped_grip_per_weight`): 1 / (2 mu) for a
   vertical face, more for one facing up (the squeeze pushes the object down through the
   pads), less for one facing down (the squeeze carries part of the weight). The second
   is the squeeze-out (`squeeze_out_grip_per_weight`): a face turned down by more than
   phi is pushed up out of the pads by any grip above it. ``slope`` =
   tan(phi) / tan(phi - theta) is the factor on the grip per weight of the outline's
   quality (1 for a vertical face).

   The elevation at a pad is perceived, not read off the mesh (`flank_elevation`):
   where the extremal height of the contact (parallax) lies below the pad band's bottom
   z_b, the pad's lower edge meets the side at z_b on the flank above the extremal
   contour, a surface facing up, which the camera sees: along the closing line inward
   from the contact, the depth image's relief h(s) first reaches z_b at some s, and the
   outward normal there has elevation atan(1 / h'(s)) (0 for a wall, h' infinite;
   atan(R / H) on a cone of base radius R and height H). A contact inside the band is a
   vertical face (elevation 0).
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.relief import Relief

FLANK_DEPTH = 0.015  # how far inward from the contact the relief is read [m]
FLANK_WIDTH = 0.0015  # half-width of the strip along the closing line [m]
FLANK_FIT = 0.002  # half-length of the line fitted to the flank where the band meets it [m]


def grip_per_weight_3d(
    arm: float, tan_a: float, tan_b: float, mu: float, torsion_length: float
) -> float:
    """The squeeze per unit weight the worse pad needs with its contacts at two heights
    (module doc, item 0).

    Args:
        arm: horizontal distance of the centre of mass from the grasp axis [units].
        tan_a: the in-plane friction the squeeze uses (mu_required), >= 0.
        tan_b: the height difference of the contacts over their distance, >= 0.
        mu: the pad friction, > 0.
        torsion_length: the pads' torsional friction per unit sliding friction [units].
    """
    mu2 = float(mu) ** 2
    a = 1.0 - (tan_a**2 + tan_b**2) / mu2
    if a <= 0:
        return np.inf
    b = tan_b / mu2
    c = (1.0 + (arm / torsion_length) ** 2) / (4.0 * mu2)
    return float((b + np.sqrt(b * b + 4.0 * a * c)) / (2.0 * a))


def sloped_grip_per_weight(elevation: float, mu: float) -> float:
    """The squeeze per unit weight one pad needs on a contact whose outward normal is at
    ``elevation`` [rad] above the horizontal (module doc): 1 / (2 tan(atan(mu) -
    elevation)), infinite when elevation >= atan(mu)."""
    margin = np.arctan(mu) - float(elevation)
    return float(0.5 / np.tan(margin)) if margin > 0 else np.inf


def squeeze_out_grip_per_weight(elevation: float, mu: float) -> float:
    """The squeeze per unit weight above which a face turned down by more than atan(mu)
    pushes the object up out of the pads: 1 / (2 tan(-elevation - atan(mu))); infinite
    (no such limit) for a face turned down less."""
    excess = -float(elevation) - np.arctan(mu)
    return float(0.5 / np.tan(excess)) if excess > 0 else np.inf


def slope_factor(elevation: float, mu: float) -> float:
    """tan(atan(mu)) / tan(atan(mu) - elevation): the sloped contact's grip over a
    vertical face's, >= 1 for a face turned up, infinite at the cone's edge."""
    return sloped_grip_per_weight(elevation, mu) * 2.0 * float(mu)


def flank_elevation(
    relief: Relief,
    contact_xy: np.ndarray,
    inward: np.ndarray,
    bottom_z: float,
    depth: float = FLANK_DEPTH,
    width: float = FLANK_WIDTH,
) -> float:
    """The perceived elevation of the flank a pad's lower edge meets [rad] (module doc).

    Args:
        relief: the object's top surface from depth.
        contact_xy: the contact on the outline [m], shape (2,).
        inward: horizontal unit direction from the contact into the object, shape (2,).
        bottom_z: the pad band's bottom [m]; a contact whose relief never rises to it, or
            rises at the outline already, is a vertical face (0).
        depth, width: the strip along the closing line the relief is read in [m].
    """
    inward = np.asarray(inward, float) / np.linalg.norm(inward)
    r = relief.points[:, :2] - np.asarray(contact_xy, float)
    s = r @ inward
    across = np.abs(r[:, 0] * inward[1] - r[:, 1] * inward[0])
    strip = (s >= 0) & (s <= depth) & (across <= width)
    if strip.sum() < 4:
        return 0.0
    s, z = s[strip], relief.points[strip, 2]
    order = np.argsort(s)
    s, z = s[order], np.maximum.accumulate(z[order])  # the flank rising inward
    above = np.flatnonzero(z >= bottom_z)
    if above.size == 0 or above[0] == 0:
        return 0.0
    k = above[0]
    near = (s >= s[k] - FLANK_FIT) & (s <= s[k] + FLANK_FIT)
    if near.sum() < 2 or np.ptp(s[near]) == 0:
        return 0.0
    rise = float(np.polyfit(s[near], z[near], 1)[0])  # h'(s) at the crossing
    return float(np.arctan2(1.0, max(rise, 0.0)))
