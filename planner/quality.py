"""Grasp quality under the object's weight: the grip a grasp needs per unit of weight.

The paper ranks type 1 grasps by stability and type 2 grasps by mu_required: right for the
planar squeeze, blind to the weight. A parallel-jaw grasp lifts the object by friction at
the two pads, and each pad's contact must then carry, inside one friction cone (MuJoCo's
elliptic cone, the soft-finger model):

- the in-plane tangential force of the squeeze, N tan a (a the friction angle the grasp
  needs: tan a = mu_required);
- half the weight, W / 2, along the vertical;
- half the moment of the weight about the grasp axis (the line through the two contacts),
  W d / 2, as torsion about the pad normal, d being the horizontal distance from the
  centre of mass to that axis (the silhouette's area centroid: the centre of mass of a
  uniform extrusion seen from above).

With sliding friction mu and torsional friction mu * a_t (a_t the gripper's
`torsion_length`, the contact patch: (2/3) of the radius of a uniformly pressed disc), the
cone (f_t / mu)^2 + (tau / (mu a_t))^2 <= N^2 holds at every pad when

    N / W >= sqrt(1 + (d / a_t)^2) / (2 mu sqrt(1 - (mu_required / mu)^2)).

That right-hand side is `GraspQuality.grip_per_weight`: the squeeze force each pad needs per
newton of weight, infinite when mu_required >= mu; lower is better. Its three factors are
the terms of the quality, each isolated by a test:

- ``moment``: sqrt(1 + (d / a_t)^2), the weight's moment about the grasp axis: a grasp
  through the centre of mass needs 1; one 2 a_t off it sqrt(5) times the grip.
- ``friction``: 1 / sqrt(1 - (mu_required / mu)^2), the friction the squeeze already uses:
  1 for a type 1 grasp, growing without bound as mu_required approaches mu.
- ``pose``: the same grip evaluated with the grasp moved by the pose error e
  (`POSE_ERROR` of the object's size, or a given length): the axis e further from the
  centre of mass and each contact's normal turned by |kappa| e (a contact on a sharply
  curved side leaves the friction cone fastest; a flat side not at all). The worst case is
  the ranking key, `robust_grip_per_weight`.

Everything is in contour units (metres, or pixels) and needs no mass: the weight scales
out. mu unknown (None) is taken as `MU_UNKNOWN`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.shapes import polygon_centroid

if TYPE_CHECKING:
    from symgrasp.planner.grasps import Grasp

MU_UNKNOWN = 0.5  # the friction assumed when the planner is not told mu
POSE_ERROR = 0.02  # pose error for the robust grip, as a fraction of the contour's size
# The ranking key grows by this fraction per contour size of grasp width: of two grasps
# needing nearly the same grip the narrower ranks first (a smaller opening to fit between
# neighbours); on a box the two full-face grasps differ by the contour's noise alone, and
# the choice between them flipped with a 4 mm camera shift.
WIDTH_PREFERENCE = 0.05


@dataclass(frozen=True)
class GraspQuality:
    """The terms of a grasp's quality and the grip it needs per unit weight.

    Attributes:
        moment_arm: horizontal distance of the centre of mass from the grasp axis [units].
        moment: sqrt(1 + (moment_arm / torsion_length)^2), >= 1.
        friction: 1 / sqrt(1 - (mu_required / mu)^2), >= 1 (inf when mu_required >= mu).
        grip_per_weight: moment x friction / (2 mu): pad force per unit weight.
        robust_grip_per_weight: the same after the pose error (>= grip_per_weight).
    """

    moment_arm: float
    moment: float
    friction: float
    grip_per_weight: float
    robust_grip_per_weight: float


def _grip(d: float, tan_a: float, mu: float, torsion_length: float) -> tuple[float, float, float]:
    moment = float(np.sqrt(1.0 + (d / torsion_length) ** 2))
    usage = tan_a / mu
    friction = float(1.0 / np.sqrt(1.0 - usage**2)) if usage < 1.0 else np.inf
    return moment, friction, moment * friction / (2.0 * mu)


def grasp_quality(
    p1: np.ndarray,
    p2: np.ndarray,
    mu_required: float,
    curvatures: tuple[float, float],
    centre_of_mass: np.ndarray,
    torsion_length: float,
    mu: float | None = None,
    pose_error: float = 0.0,
) -> GraspQuality:
    """The quality of one parallel-jaw grasp (module doc for the model).

    Args:
        p1, p2: the contacts [units], shape (2,).
        mu_required: tan of the friction angle the squeeze needs, >= 0.
        curvatures: signed curvature at each contact [1/units].
        centre_of_mass: the object's centre of mass seen from above [units], shape (2,).
        torsion_length: the pads' torsional friction per unit sliding friction [units], > 0.
        mu: the pad friction, or None for `MU_UNKNOWN`.
        pose_error: the pose error of the robust grip [units], >= 0.
    """
    mu = MU_UNKNOWN if mu is None else float(mu)
    axis = np.asarray(p2, float) - np.asarray(p1, float)
    length = float(np.hypot(*axis))
    offset = np.asarray(centre_of_mass, float) - np.asarray(p1, float)
    d = abs(float(axis[0] * offset[1] - axis[1] * offset[0])) / length if length > 0 else 0.0
    moment, friction, grip = _grip(d, mu_required, mu, torsion_length)
    turn = max(abs(float(k)) for k in curvatures) * pose_error
    tan_worst = float(np.tan(min(np.arctan(mu_required) + turn, 0.5 * np.pi)))  # <= 1.6e16
    _, _, robust = _grip(d + pose_error, tan_worst, mu, torsion_length)
    return GraspQuality(d, moment, friction, grip, robust)


def centre_of_mass(contour: Contour, samples: int = 512) -> np.ndarray:
    """Area centroid of the region a contour bounds [units], shape (2,)."""
    _, p = contour.sample(samples)
    return polygon_centroid(p)


def contour_size(contour: Contour, samples: int = 256) -> float:
    """Largest extent of a contour's samples [units] (the scale of `POSE_ERROR`)."""
    _, p = contour.sample(samples)
    return float(np.ptp(p, axis=0).max())


def instability_factor(grasp: Grasp) -> float:
    """1 - stability for a squeeze-unstable type 1 grasp (stability < 0), else 1.

    At a local maximum of width the squeeze turns the object away from the grasp, and
    friction must hold that turn as well as the weight; the factor (1 to 2) makes such a
    grasp rank as if it needed that much more grip, so it is taken only when a stable one
    needs clearly more (a star's unstable grasp through its centre of mass, 1.6 N per N of
    weight, before a type 2a grasp 13 mm off it needing 5.8). A bridged pad rests on the
    concavity's supporting line, so the planned contacts' stability does not apply.
    """
    s = grasp.stability
    if grasp.kind != "1" or grasp.bridging or s is None or s >= 0:
        return 1.0
    return 1.0 - float(s)


def with_quality(
    contour: Contour,
    grasp: Grasp,
    centre: np.ndarray,
    gripper: ParallelJawGripper,
    mu: float | None,
    pose_error: float,
) -> Grasp:
    """``grasp`` carrying its `grasp_quality` on ``contour`` (the contacts' curvatures)
    about the centre of mass ``centre`` (2,) [units], with ``pose_error`` [units]."""
    kappa = contour.curvature(np.array([grasp.u1, grasp.u2]))
    q = grasp_quality(
        grasp.p1,
        grasp.p2,
        grasp.mu_required,
        tuple(kappa),
        centre,
        gripper.torsion_length,
        mu,
        pose_error,
    )
    return replace(grasp, quality=q)


def rank_by_weight(
    contour: Contour,
    grasps: list[Grasp],
    gripper: ParallelJawGripper,
    mu: float | None = None,
) -> list[Grasp]:
    """The grasps re-ranked for lifting: executable ones first (accessible as planned, or
    with a pad on the bridge of a concavity: under the weight a bridged pad, resting on two
    points across the pad, often holds better than an accessible type 2a grasp far from
    the centre of mass), squeeze-stable before squeeze-unstable type 1 grasps, then by
    `GraspQuality.robust_grip_per_weight` x (1 + `WIDTH_PREFERENCE` width / size)
    ascending (ties, e.g. all infinite, by ``grip_per_weight``); each grasp carries its
    ``quality``.

    Args:
        contour: the contour the grasps were planned on.
        grasps: grasps of `symgrasp.planner.grasps.find_grasps` (any order).
        gripper: the parallel-jaw gripper (its ``torsion_length``).
        mu: the pad friction, or None for `MU_UNKNOWN`.
    """
    com = centre_of_mass(contour)
    size = contour_size(contour)
    error = POSE_ERROR * size
    rated = [with_quality(contour, g, com, gripper, mu, error) for g in grasps]

    def key(g: Grasp) -> tuple[bool, float, float]:
        q = g.quality
        scale = instability_factor(g) * (1.0 + WIDTH_PREFERENCE * g.width / size)
        return (not g.executable, scale * q.robust_grip_per_weight, scale * q.grip_per_weight)

    return sorted(rated, key=key)
