"""Parallel-jaw grasps sampled along the anti-symmetry set: the fallback when every optimal
grasp is blocked.

Every point of A is a parallel-jaw grasp (the contact tangents are parallel, so flat pads
can lie along both); the paper's optimal ones (types 1 and 2a) are the minima of the
friction function F along A. When the jaws can take none of those (a union of discs and
bars whose every double normal has a pad meeting another lobe first), a point of A
between them may still be in force closure and accessible: `sampled_a_grasps` checks up
to `MAX_SAMPLES` evenly spaced points of A (kind ``"A"``: on A, not optimal) with the same
access test, keeping those in force closure at mu (compressive, F < sin(atan mu)).
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.antisymmetry import AntiSymmetrySet
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasp_map import GraspGeometry, frame_pair
from symgrasp.planner.grasps import ACCESS_SAMPLES, Grasp, grasp_at
from symgrasp.planner.gripper import ParallelJawGripper

MAX_SAMPLES = 400  # points of A checked at the most
MU_UNKNOWN_LIMIT = 1.0  # force closure limit when mu is unknown


def sampled_a_grasps(
    contour: Contour,
    anti: AntiSymmetrySet,
    gripper: ParallelJawGripper,
    mu: float | None = None,
) -> list[Grasp]:
    """Accessible (or bridging) grasps at evenly spaced points of A, in force closure at mu.

    Args:
        contour: the closed curve.
        anti: its anti-symmetry set (ordered branches;
        `symgrasp.planner.grasps.default_antisymmetry`).
        gripper: the parallel-jaw gripper of the access test.
        mu: friction coefficient, or None (then F < sin(atan(`MU_UNKNOWN_LIMIT`))).

    Returns:
        The executable sampled grasps (kind "A", stability None), unordered.
    """
    if not anti.branches_u:
        return []
    u = np.concatenate(anti.branches_u)
    u = u[np.linspace(0, len(u) - 1, min(MAX_SAMPLES, len(u))).astype(int)]
    f1, f2 = frame_pair(contour, u)
    g = GraspGeometry.from_frames(f1, f2)
    limit = np.sin(np.arctan(MU_UNKNOWN_LIMIT if mu is None else mu))
    keep = np.flatnonzero(g.valid & g.compressive & (g.friction < limit))
    if keep.size == 0:
        return []
    closing = f1.normal[keep] * np.sign(g.cos_a1[keep])[:, None]
    samples_u = np.linspace(0.0, contour.n_spans, ACCESS_SAMPLES, endpoint=False)
    outline, outline_s = contour.position(samples_u), contour.arclength(samples_u)
    verdicts = gripper.access(outline, outline_s, g.p1[keep], g.p2[keep], closing)
    s = np.column_stack([contour.arclength(u[keep, 0]), contour.arclength(u[keep, 1])])
    grasps = []
    for k, (i, access) in enumerate(zip(keep, verdicts, strict=True)):
        if not (access.accessible or access.pad_contacts is not None):
            continue
        grasps.append(
            grasp_at(
                "A",
                s[k],
                u[i],
                g.p1[i],
                g.p2[i],
                closing[k],
                float(g.mu_required[i]),
                True,
                None,
                access,
            )
        )
    return grasps
