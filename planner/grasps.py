"""Optimal two-finger grasps of a contour (paper section 6, theorem 1) and their ranking.

`find_grasps` runs the pipeline: the ordered branches of A (anti-symmetry set, by default
`symgrasp.planner.antisymmetry`; any function of the contour returning an `AntiSymmetrySet` can
stand in, e.g. the grid reference `symgrasp.planner.antisymmetry_brute.antisymmetry_set_brute`)
and, on request, S (symmetry set, `symgrasp.planner.symmetry`) give seeds, refined by Newton's
method (`symgrasp.planner.grasp_refine`) to

    type 1   zeros of G = (sin a1, sin a2) (A and S meet);
    type 2a  critical points of G on A (det J = 0, a1 = a2), F > 0, meeting appendix A's
             sign condition (13) and verified minima of F by a local search;
    type 2s  the same on S (a1 = -a2, rows of J with the same sense); only with
             ``include_symmetric``: parallel jaws
             always close with parallel pad faces, so they can only realise grasps on A;
             S grasps are for thin fingers.

Type 1 grasps across two parallel flat sides are then centred on their overlap
(`symgrasp.planner.flat_stretch`). Finger-exchange copies (s1, s2) ~ (s2, s1) are merged, and a
grasp whose contacts both lie within `SUPPRESSION_RADIUS` of the perimeter of a better one
is dropped (a circle's continuum of diameters, or the ripples of a fitted spline, would
otherwise give hundreds of near-copies). Every returned grasp is valid (cos a1 cos a2 > 0)
and its ``mu_required`` is max |tan a_i| at its contacts.

Stability (type 1, parallel jaws): the squeeze stability of the width function w(theta).
At a double normal of width w with contact curvatures kappa_i (radius rho_i = 1/kappa_i,
infinite at a flat contact), w'' = e (rho1 + rho2) - w, with e = +1 for a compressive and
-1 for an expansive grasp; w'' > 0 is a local minimum of width. Squeezing jaws settle at a
minimum of width, opening jaws (an expansive grasp, pushing outwards, `symgrasp.planner.holes`) at a
maximum. The ranking index is dimensionless and bounded:

    stability = (2 / pi) * arctan(e w'' / w),   w'' / w = e (1 / (kappa1 w) + 1 / (kappa2 w)) - 1,

in (-1, 1), > 0 iff stable under rotation. A contact with |kappa_i w| < `FLAT_CURVATURE` (radius of
curvature over 100 widths) counts as flat, rho = infinity, and the index is 1: the fitted
curvature of a flat face is ripple of either sign, and 1 / kappa would decide at random.
For the same reason a grasp centred across two flat stretches has index 1.

Ranking: accessible grasps (the pads rest on the planned contacts) first, then grasps
with a pad bridging a concavity (`symgrasp.planner.gripper`: the pad rests on the contour's
supporting line, short of its planned contact; inaccessible as planned, executable on the
bridge, ``executable``), then the blocked ones; within each
group type 1 by stability descending, then type 2 (2a and 2s together) by mu_required
ascending, equal values by width ascending. A bridging grasp is not the planned grasp:
its ``mu_required``, ``stability`` and ``width`` are those of the planned contacts (the
optimality of section 6 holds for them), and ``pad_contacts`` says where the pads really
touch. It is ranked after every grasp realised as planned, and chosen only when there is
none (the banana's concave side).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from symgrasp.planner.antisymmetry import AntiSymmetrySet, antisymmetry_set
from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.flat_stretch import (
    centre_on_flat_stretches,
    on_straight_side_pairs,
    straight_side_pairs,
)
from symgrasp.planner.grasp_map import GraspGeometry, frame_pair
from symgrasp.planner.grasp_refine import refine_type1, refine_type2, seeds
from symgrasp.planner.gripper import Access, ParallelJawGripper
from symgrasp.planner.periodic import periodic_gap
from symgrasp.planner.quality import GraspQuality
from symgrasp.planner.symmetry import symmetry_set

A_SAMPLES_PER_SPAN = 4  # samples per span for the A set (seeds only: refined after)
FLAT_CURVATURE = 1e-2  # |kappa w| below this (radius > 100 widths) is flat: rho = infinity
ACCESS_SAMPLES = 720  # contour samples (uniform in u) for the accessibility check
SUPPRESSION_RADIUS = 0.01  # grasps this close (x length) to a better one are dropped
_ZERO_FRICTION = 1e-7  # a type 2 minimum with F below this is a type 1 grasp

AntiSymmetryFunction = Callable[[Contour], AntiSymmetrySet]


@dataclass(frozen=True)
class Grasp:
    """One locally optimal grasp.

    Attributes:
        kind: "1" (F = 0, on A and S), "2a" (critical point of G on A, a minimum of F),
            "2s" (the same on S).
        s1, s2: contact arc lengths [units]; s1 < s2.
        u1, u2: the same as spline parameters.
        p1, p2: contact points, arrays of shape (2,) [units].
        width: opening of the fingers at the contacts along the closing line [units]: for
            types 1 and 2a the distance between the parallel jaw faces, |p2 - p1| cos a
            (= |p2 - p1| for type 1); for 2s (thin fingers) |p2 - p1|.
        angle: direction of the closing line [rad], in (-pi, pi]: the common normal at the
            contacts, pointing from p1's side to p2's (types 1, 2a), or p1 -> p2 (2s).
        mu_required: least friction coefficient for equilibrium, max |tan a_i|.
        compressive: True when the fingers squeeze (both cos a_i > 0), False if expansive.
        stability: squeeze-stability index in (-1, 1) for type 1 (module doc), else None.
        accessible: False when the gripper cannot close onto the contacts.
        reason: why the grasp is inaccessible ("" when accessible or unchecked).
        pad_contacts: None when the pads rest on p1 and p2 (or unchecked); for a grasp
            whose pad bridges a concavity (`bridging`), per jaw the points it rests on:
            its planned contact (1, 2), or the two ends of the bridge (2, 2) [units].
        quality: the grip it needs under the object's weight (`symgrasp.planner.quality`), once
            rated by `symgrasp.planner.quality.rank_by_weight`; None before.
    """

    kind: str
    s1: float
    s2: float
    u1: float
    u2: float
    p1: np.ndarray
    p2: np.ndarray
    width: float
    angle: float
    mu_required: float
    compressive: bool
    stability: float | None
    accessible: bool
    reason: str
    pad_contacts: tuple[np.ndarray, np.ndarray] | None = None
    quality: GraspQuality | None = None

    @property
    def bridging(self) -> bool:
        """Whether a pad rests across a concavity, short of its planned contact."""
        return self.pad_contacts is not None

    @property
    def executable(self) -> bool:
        """Whether the jaws can take it: accessible as planned, or on a bridge."""
        return self.accessible or self.bridging

    @property
    def midpoint(self) -> np.ndarray:
        """Midpoint of the grasp line, array of shape (2,) [units]."""
        return 0.5 * (self.p1 + self.p2)

    def in_force_closure(self, mu: float) -> bool:
        """Whether the grasp is in equilibrium with friction coefficient ``mu`` (eq. 11)."""
        return bool(self.mu_required < mu)


def default_antisymmetry(contour: Contour) -> AntiSymmetrySet:
    """The A set `find_grasps` uses by default: the fast algorithm with
    max(16, `A_SAMPLES_PER_SPAN` x spans) samples (seeds only: refined after)."""
    return antisymmetry_set(contour, max(16, A_SAMPLES_PER_SPAN * contour.n_spans))


def find_grasps(
    contour: Contour,
    gripper: ParallelJawGripper | None = None,
    mu: float | None = None,
    include_symmetric: bool = False,
    antisymmetry: AntiSymmetryFunction | None = None,
) -> list[Grasp]:
    """All locally optimal grasps of ``contour``, ranked (module doc).

    Args:
        contour: the closed curve.
        gripper: parallel-jaw gripper for the accessibility check; None skips the check
            (every grasp is then accessible).
        mu: friction coefficient; when given, only grasps in force closure at ``mu``
            (F < sin(atan mu)) are returned.
        include_symmetric: also search S for type 2s grasps (thin fingers).
        antisymmetry: the A set of a contour, ``antisymmetry(contour) -> AntiSymmetrySet``
            (only its ordered branches are used); None is `default_antisymmetry`. The
            "brute" planner of the evaluation passes
            `symgrasp.planner.antisymmetry_brute.antisymmetry_set_brute` (the N x N grid, a
            reference: O(N^2)); seeds, refinement and ranking are the same.

    Returns:
        The grasps, best first.

    Raises:
        PlannerError: for a negative or non-finite ``mu``.
    """
    if mu is not None and not (np.isfinite(mu) and mu >= 0):
        raise PlannerError(f"friction coefficient mu must be a finite number >= 0, got {mu}")
    anti = (antisymmetry or default_antisymmetry)(contour)
    type1, type2a = seeds(contour, anti.branches_u, anti.closed)
    found = [("2a", refine_type2(contour, type2a, "2a"))]
    if include_symmetric:
        sym = symmetry_set(contour)
        type1_s, type2s = seeds(contour, sym.params, sym.closed)
        type1 = np.vstack([type1, type1_s])
        found.append(("2s", refine_type2(contour, type2s, "2s")))
    type1 = refine_type1(contour, type1)
    type1 = type1[~on_straight_side_pairs(contour, type1)]  # in an interval: its middle
    type1, stretch = centre_on_flat_stretches(contour, type1)
    sides = straight_side_pairs(contour)  # exactly straight facing sides: middle grasps
    stretch = np.where(stretch >= 0, stretch + len(sides), -1)  # the sides: one pair each
    type1, stretch = np.vstack([sides, type1]), np.r_[np.arange(len(sides)), stretch]
    found.insert(0, ("1", type1))
    grasps = _build(contour, found, stretch, gripper)
    if mu is not None:
        grasps = [g for g in grasps if g.in_force_closure(mu)]
    return sorted(grasps, key=_rank_key)


def _rank_key(g: Grasp) -> tuple[int, int, float, float]:
    group = (0 if g.accessible else 1 if g.bridging else 2,)
    if g.kind == "1":
        return (*group, 0, -float(g.stability), g.width)
    return (*group, 1, g.mu_required, g.width)


def _suppressed(s: np.ndarray, radius: float, length: float) -> np.ndarray:
    """Which grasps survive, best first: each is kept unless both its contacts lie within
    ``radius`` of a kept better one's, in either finger order (s wraps, so s1 < s2 is not
    canonical).

    Args:
        s: the grasps' arc lengths (K, 2), best first [units of length].
        radius: suppression radius [units of length].
        length: the perimeter.

    Returns:
        kept, (K,) bool.
    """
    alive = np.ones(len(s), dtype=bool)
    for a in range(len(s)):
        if not alive[a]:
            continue
        rest = np.arange(a + 1, len(s))[alive[a + 1 :]]
        same = periodic_gap(s[rest], s[a], length).max(axis=1)
        swapped = periodic_gap(s[rest], s[a, ::-1], length).max(axis=1)
        alive[rest[np.minimum(same, swapped) < radius]] = False
    return alive


def _build(
    contour: Contour,
    found: list[tuple[str, np.ndarray]],
    stretch: np.ndarray,
    gripper: ParallelJawGripper | None,
) -> list[Grasp]:
    """Grasps from refined (u1, u2) per kind (type 1 first; ``stretch`` (K1,) int, the
    index of the two flat stretches a type 1 grasp was centred on, -1 for none): validity,
    merging, suppression, access, one grasp per two flat stretches (the first accessible
    one in the geometric order, else the first)."""
    kinds = np.concatenate([np.full(len(u), kind) for kind, u in found])
    if kinds.size == 0:
        return []
    pair = np.r_[stretch, np.full(len(kinds) - len(stretch), -1)]
    flat = pair >= 0
    u = np.vstack([u for _, u in found])
    s = np.column_stack([contour.arclength(u[:, 0]), contour.arclength(u[:, 1])])
    swap = s[:, 0] > s[:, 1]  # finger order s1 < s2
    s[swap], u[swap] = s[swap, ::-1], u[swap, ::-1]
    # report the grasp at u = param(s), so that s, u, points and angles agree exactly; where
    # the spline nearly stops (a near-cusp) that round trip moves it, and it is dropped
    refined = GraspGeometry.from_frames(*frame_pair(contour, u))
    u = contour.param(s.ravel()).reshape(s.shape)
    f1, f2 = frame_pair(contour, u)
    g = GraspGeometry.from_frames(f1, f2)
    friction = g.friction
    keep = g.valid & np.isfinite(friction) & (friction < 1.0)
    keep &= np.abs(friction - refined.friction) < 1e-7
    keep &= (kinds == "1") | (friction > _ZERO_FRICTION)
    stability = np.full(len(kinds), np.nan)
    for i in np.flatnonzero(keep & (kinds == "1")):
        stability[i] = (
            1.0
            if flat[i]
            else squeeze_stability(g.kappa1[i], g.kappa2[i], g.distance[i], bool(g.compressive[i]))
        )
    # best first by geometry alone: type 1 by stability, then type 2 by friction; ties
    # (flat pairs, index 1) by width
    order = np.flatnonzero(keep)
    value = np.where(kinds[order] == "1", -stability[order], friction[order])
    order = order[np.lexsort((g.distance[order], value, kinds[order] != "1"))]
    chosen = order[_suppressed(s[order], SUPPRESSION_RADIUS * contour.length, contour.length)]
    # thin fingers (2s) close along the chord; jaws along the common normal, towards p2
    closing = np.where(
        (kinds[chosen] == "2s")[:, None],
        -g.r_hat[chosen],
        f1.normal[chosen] * np.sign(g.cos_a1[chosen])[:, None],
    )
    access = [Access(True, "")] * len(chosen)
    if gripper is not None:
        samples_u = np.linspace(0.0, contour.n_spans, ACCESS_SAMPLES, endpoint=False)
        outline, outline_s = contour.position(samples_u), contour.arclength(samples_u)
        jaws = np.flatnonzero(kinds[chosen] != "2s")
        checked = gripper.access(
            outline, outline_s, g.p1[chosen[jaws]], g.p2[chosen[jaws]], f1.normal[chosen[jaws]]
        )
        access = [
            Access(
                False, "symmetric (2s): the contact tangents are not parallel, jaws cannot hold it"
            )
        ] * len(chosen)
        for k, result in zip(jaws, checked, strict=True):
            access[k] = result
    mu, compressive = g.mu_required, g.compressive
    grasps = []
    for k, i in enumerate(chosen):
        if flat[i] and _another_on_the_pair(k, chosen, pair, access):
            continue
        grasps.append(
            grasp_at(
                str(kinds[i]),
                s[i],
                u[i],
                g.p1[i],
                g.p2[i],
                closing[k],
                float(mu[i]),
                bool(compressive[i]),
                float(stability[i]) if kinds[i] == "1" else None,
                access[k],
            )
        )
    return grasps


def _another_on_the_pair(k: int, chosen: np.ndarray, pair: np.ndarray, access: list) -> bool:
    """Whether chosen grasp k gives way to another on its two flat stretches: an earlier
    one, unless k is accessible and every earlier one is not, or a later accessible one
    when k is not accessible and no earlier one is."""
    same = [j for j in range(len(chosen)) if pair[chosen[j]] == pair[chosen[k]]]
    first_open = next((j for j in same if access[j].accessible), same[0])
    return k != first_open


def grasp_at(
    kind: str,
    s: np.ndarray,
    u: np.ndarray,
    p1: np.ndarray,
    p2: np.ndarray,
    closing: np.ndarray,
    mu_required: float,
    compressive: bool,
    stability: float | None,
    access: Access,
) -> Grasp:
    """A `Grasp` from its contacts: arc lengths s (2,), parameters u (2,), points (2,),
    the unit closing direction (2,) (width and angle follow from it) and its verdicts."""
    p1, p2 = np.array(p1, dtype=float), np.array(p2, dtype=float)
    return Grasp(
        kind=kind,
        s1=float(s[0]),
        s2=float(s[1]),
        u1=float(u[0]),
        u2=float(u[1]),
        p1=p1,
        p2=p2,
        width=float(abs((p2 - p1) @ closing)),
        angle=float(np.arctan2(closing[1], closing[0])),
        mu_required=mu_required,
        compressive=compressive,
        stability=stability,
        accessible=access.accessible,
        reason=access.reason,
        pad_contacts=access.pad_contacts,
    )


def squeeze_stability(kappa1: float, kappa2: float, width: float, compressive: bool) -> float:
    """Squeeze-stability index (2/pi) arctan(e w''/w) of a double normal (module doc).

    Args:
        kappa1, kappa2: signed curvatures at the contacts [1/units].
        width: contact distance w [units].
        compressive: True for a squeezing grasp, False for an expansive one.
    """
    k1, k2 = float(kappa1) * width, float(kappa2) * width
    if min(abs(k1), abs(k2)) < FLAT_CURVATURE:
        return 1.0
    e = 1.0 if compressive else -1.0
    ratio = e * (1.0 / k1 + 1.0 / k2) - 1.0  # w'' / w
    return float(2.0 / np.pi * np.arctan(e * ratio))
