"""Flat-pad grasps through a point: where two pads closing along a direction come to rest.

The optimal grasps of the paper and the grasps sampled along A are chosen for the
outline; on a lobed solid none of them may pass near the centre of mass, where the
weight's moment about the grasp axis vanishes. `support_grasps` adds, for `DIRECTIONS`
closing directions c and `OFFSETS` positions of the jaw axis beside a point q (the centre
of mass the robot perceived), the grasp the pads make there: each pad, a face of width
``jaw_depth`` across c centred on the axis, rests on the outline's outermost point along
-c (jaw 1) and +c (jaw 2) within its strip, p1 and p2 (kept only when they stay the
outermost points in a strip `MARGIN` wider: the pad rests on them, not on its edge against
a side that goes on outward). Both contacts are on the outline's
support lines perpendicular to c; the squeeze's in-plane friction is that of the chord
p1 p2 against c, tan a = |(p2 - p1) x c| / ((p2 - p1) . c) (kind ``"support"``). The
gripper's access test then decides as for every other grasp (the pads centred on the
contacts' midpoint).
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import ACCESS_SAMPLES, Grasp
from symgrasp.planner.gripper import ParallelJawGripper

DIRECTIONS = 36  # closing directions over half a turn
OFFSETS = (-0.4, -0.2, 0.0, 0.2, 0.4)  # jaw-axis offsets beside the point, x jaw_depth / 2
STRIP = 0.8  # the part of the pad's half-width a contact is looked for in
MARGIN = 0.2  # a contact must stay outermost in a strip this much wider (x half-width)
TOLERANCE = 1e-4  # [units] of that test
SAMPLES = 512  # outline samples


def support_grasps(
    contour: Contour, point: np.ndarray, gripper: ParallelJawGripper, mu: float
) -> list[Grasp]:
    """The pads' grasps through and beside ``point`` (module doc), compressive, in force
    closure at ``mu`` (tan a < mu) and executable (accessible or bridging), unordered.

    Args:
        contour: the closed outline [units].
        point: the point the jaw axes pass by [units], shape (2,).
        gripper: the flat-pad gripper (its jaw depth and the access test).
        mu: the pad friction, > 0.
    """
    u, outline = contour.sample(SAMPLES)
    half = 0.5 * gripper.jaw_depth
    candidates: dict[tuple[int, int], tuple[np.ndarray, float]] = {}
    for theta in np.pi * np.arange(DIRECTIONS) / DIRECTIONS:
        c = np.array([np.cos(theta), np.sin(theta)])
        across = np.array([-c[1], c[0]])
        along, side = outline @ c, (outline - point) @ across
        for offset in OFFSETS:
            lateral = np.abs(side - offset * half)
            strip = np.flatnonzero(lateral <= STRIP * half)
            wider = lateral <= (STRIP + MARGIN) * half
            if strip.size < 2:
                continue
            i, j = strip[np.argmin(along[strip])], strip[np.argmax(along[strip])]
            if (
                along[i] > along[wider].min() + TOLERANCE
                or along[j] < along[wider].max() - TOLERANCE
            ):
                continue  # the outline goes on outward past the strip's edge: no rest there
            chord = outline[j] - outline[i]
            depth = float(chord @ c)
            tan_a = abs(float(chord @ across)) / depth if depth > 0 else np.inf
            if tan_a < mu and (i, j) not in candidates:
                candidates[(i, j)] = (c, tan_a)
    if not candidates:
        return []
    pairs = np.array(list(candidates))
    closing = np.array([c for c, _ in candidates.values()])
    p1, p2 = outline[pairs[:, 0]], outline[pairs[:, 1]]
    samples_u = np.linspace(0.0, contour.n_spans, ACCESS_SAMPLES, endpoint=False)
    dense, dense_s = contour.position(samples_u), contour.arclength(samples_u)
    verdicts = gripper.access(dense, dense_s, p1, p2, closing)
    grasps = []
    for k, ((i, j), (c, tan_a)) in enumerate(candidates.items()):
        v = verdicts[k]
        grasp = _grasp(contour, u[i], u[j], outline[i], outline[j], c, tan_a, v)
        if grasp.executable:
            grasps.append(grasp)
    return grasps


def _grasp(contour, u1, u2, p1, p2, c, tan_a, verdict) -> Grasp:
    s1, s2 = (
        float(contour.arclength(np.array([u1]))[0]),
        float(contour.arclength(np.array([u2]))[0]),
    )
    if s1 > s2:  # the fingers ordered s1 < s2, jaw 1 closing towards p2
        s1, s2, u1, u2, p1, p2, c = s2, s1, u2, u1, p2, p1, -c
    return Grasp(
        kind="support",
        s1=s1,
        s2=s2,
        u1=float(u1),
        u2=float(u2),
        p1=np.array(p1, float),
        p2=np.array(p2, float),
        width=float((p2 - p1) @ c),
        angle=float(np.arctan2(c[1], c[0])),
        mu_required=float(tan_a),
        compressive=True,
        stability=None,
        accessible=bool(verdict.accessible),
        reason=verdict.reason,
        pad_contacts=verdict.pad_contacts,
    )
