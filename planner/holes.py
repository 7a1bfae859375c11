"""Expansive grasps inside a hole (paper sections 5.3 and 5.6): the jaws open and push out.

A hole is planned on as its own counter-clockwise `Contour` (the hole as a region; its
inward normal points into the hole, away from the material; `Contour.fit` turns the
clockwise hole boundary of a `symgrasp.planner.silhouette.Silhouette` into it). The optimal grasps
of that region that squeeze it (both cos a_i > 0 in its frame) are exactly the valid
grasps of the material whose normals point away from the other finger: seen from the
material (normal n' = -n, tangent t' = -t) both cos a_i change sign, so cos a1 cos a2 > 0
still holds with cos a_i < 0: they are the material's expansive grasps. sin a_i changes
sign too, so F = max |sin a_i|, the type (1 or 2a, on A) and ``mu_required`` are the same in
both frames. Grasps of the region with cos a_i < 0 would need jaws outside the hole (in
the material) and are dropped; type 2s grasps (thin fingers, on S) are not planned.

Stability (type 1). The width function of the double normals has w'' = rho1 + rho2 - w
(radii of curvature of the hole region, `symgrasp.planner.grasps.squeeze_stability` with the
material's curvatures and e = -1 gives the same w''). Jaws that open push outwards: the
grasp settles where the width is a local maximum (w'' < 0), the opposite of squeezing,
so the index is (2 / pi) arctan(-w'' / w), > 0 iff stable: an elliptic hole is held
stably along its major axis, not its minor one; a circular hole's diameters are neutral
(index 0); a grasp on two flat sides (a slot) has index 1.

Accessibility (`expansion_access`, lengths in the contour's units). The closed jaws go
down into the hole centred on the grasp midpoint: two pads back to back, outer faces
2 jaw_thickness apart, plus ``clearance`` on each side (the gripper's convention, as the
open jaws stand ``clearance`` off each contact when squeezing), so the rectangle
2 (jaw_thickness + clearance) along the opening line by jaw_depth across must lie inside
the hole. The jaws then open along the common normal of the contacts; their outer faces
end ``width`` apart, so the inner faces are width - 2 jaw_thickness apart, which must be
at most ``max_opening``. Each pad's outer face sweeps outwards and comes to rest where it
first meets the hole boundary within its depth: at its planned contact (within
``contact_tolerance``: accessible), or bridging, resting on boundary points on both sides
of the contact across the face (a flat pad in a round hole rests on its two edges: the
sagitta jaw_depth^2 / (8 R) exceeds the tolerance unless R > 6 jaw_depth; executable, with
``pad_contacts`` as for a squeezing pad bridging a concavity, `symgrasp.planner.gripper`), or
blocked (it meets the boundary on one side of its contact only).

Ranking is `symgrasp.planner.grasps`' order: accessible, then bridging, then blocked; type 1 by
stability, then 2a by ``mu_required``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasp_map import curve_frames
from symgrasp.planner.grasps import ACCESS_SAMPLES, Grasp, _rank_key, find_grasps, squeeze_stability
from symgrasp.planner.gripper import Access, ParallelJawGripper
from symgrasp.planner.shapes import point_in_polygon


def find_hole_grasps(
    hole: Contour,
    gripper: ParallelJawGripper | None = None,
    mu: float | None = None,
) -> list[Grasp]:
    """Expansive grasps (type 1 and 2a) of the material around a hole, best first.

    Args:
        hole: the hole's boundary as its own counter-clockwise contour (module doc).
        gripper: jaws for `expansion_access`; None skips the check.
        mu: friction coefficient; only grasps in force closure at ``mu`` are kept.

    Returns:
        Grasps with ``compressive`` False; s, u, p1, p2 on ``hole``; ``width`` is the
        distance between the pads' outer faces at the contacts (the opening across the
        hole); ``angle`` the opening line, from p1's side to p2's.

    Raises:
        PlannerError: for a negative or non-finite ``mu``.
    """
    region = [g for g in find_grasps(hole, mu=mu) if g.compressive and g.kind in ("1", "2a")]
    if not region:
        return []
    u = np.array([[g.u1, g.u2] for g in region])
    kappa = curve_frames(hole, u).curvature  # the hole region's curvatures, (K, 2)
    access = [Access(True, "")] * len(region)
    if gripper is not None:
        samples_u = np.linspace(0.0, hole.n_spans, ACCESS_SAMPLES, endpoint=False)
        outline = hole.position(samples_u)
        access = [expansion_access(gripper, outline, g) for g in region]
    grasps = []
    for g, (k1, k2), verdict in zip(region, kappa, access, strict=True):
        stability = g.stability
        if g.kind == "1" and stability != 1.0:  # 1.0: flat contacts or a centred flat pair
            stability = squeeze_stability(-k1, -k2, g.width, compressive=False)
        grasps.append(
            dataclasses.replace(
                g,
                compressive=False,
                stability=stability,
                accessible=verdict.accessible,
                reason=verdict.reason,
                pad_contacts=verdict.pad_contacts,
            )
        )
    return sorted(grasps, key=_rank_key)


def expansion_access(gripper: ParallelJawGripper, outline: np.ndarray, grasp: Grasp) -> Access:
    """Whether the closed jaws fit into the hole and open onto the grasp (module doc).

    Args:
        gripper: the jaws, in the outline's units.
        outline: dense samples of the hole boundary (N, 2) [units], in order.
        grasp: a grasp of the hole region (p1, p2, width, angle).
    """
    d = np.array([np.cos(grasp.angle), np.sin(grasp.angle)])
    e = np.array([-d[1], d[0]])
    mid = 0.5 * (grasp.p1 + grasp.p2)
    a, b = (outline - mid) @ d, (outline - mid) @ e
    contacts_a = np.array([(grasp.p1 - mid) @ d, (grasp.p2 - mid) @ d])
    contacts_b = np.array([(grasp.p1 - mid) @ e, (grasp.p2 - mid) @ e])
    t, c, half = gripper.jaw_thickness, gripper.clearance, 0.5 * gripper.jaw_depth
    tol = gripper.contact_tolerance
    inner = grasp.width - 2 * t
    if inner > gripper.max_opening:
        return Access(
            False,
            f"too wide: the pads' inner faces open to {inner:.4g} > max opening "
            f"{gripper.max_opening:.4g}",
        )
    closed = 2 * (t + c)
    if grasp.width < closed:
        return Access(False, f"hole too narrow: width {grasp.width:.4g} < closed jaws {closed:.4g}")
    if (
        np.any((np.abs(a) <= t + c) & (np.abs(b) <= half))
        or not point_in_polygon(outline, mid[None])[0]
    ):
        return Access(False, "the closed jaws do not fit into the hole at the grasp")
    if np.any(np.abs(contacts_b) > half):
        return Access(False, "a contact is off its pad (offset across the jaws > jaw_depth / 2)")
    rests, bridging = [], False
    for side, a_contact, b_contact, p in zip(
        (-1, 1), contacts_a, contacts_b, (grasp.p1, grasp.p2), strict=True
    ):
        reach = side * a
        band = (np.abs(b) <= half) & (reach > 0)
        hit = reach[band].min() if np.any(band) else np.inf
        if side * a_contact - hit <= tol:
            rests.append(p[None].copy())
            continue
        touching = band & (reach <= hit + tol)
        if b[touching].min() < b_contact < b[touching].max():
            ends = outline[touching][[np.argmin(b[touching]), np.argmax(b[touching])]]
            rests.append(ends)
            bridging = True
            continue
        return Access(
            False,
            f"pad {1 if side < 0 else 2} meets the hole boundary on one side of its contact, "
            f"{side * a_contact - hit:.3g} short of it",
        )
    if bridging:
        return Access(
            False,
            "bridging: a pad rests across the hole's curve, not on its planned contact",
            (rests[0], rests[1]),
        )
    return Access(True, "")
