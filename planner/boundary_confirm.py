"""Grasps confirmed by the raw boundary: a fitted contour's claim checked against the
samples it was fitted to.

The fit (`symgrasp.planner.bspline.Contour.fit`) smooths a silhouette's boundary at the
scale of its spans; on a real sensor's mask that scale can hide a side's slope (a staircase
read as a straight side, a rounded corner as a continuum of normals), and a grasp then
claims less friction than the boundary under its contacts needs: a type 1 grasp claiming
``mu_required`` 0 where the mask's own sides meet the closing line at 6 to 37 degrees.

Here each contact is measured again on the raw boundary samples: the total-least-squares
line of the samples within `REACH_PX` of it gives the boundary's tangent t there, and the
friction the boundary needs at the contact is |t . c| / |t x c| (c the unit closing line
p1 -> p2: the tangent of the angle between the boundary's normal and c). A grasp's claim
is contradicted when, at either contact, that need exceeds its claimed ``mu_required`` by
more than `MU_TOLERANCE` plus `SE_FACTOR` standard errors of the measured slope (the
line's angle has standard error rms(across) / (rms(along) sqrt(n - 2)) [rad]; its
tangent's, that over cos^2 of the angle): noise does not contradict a true claim, a side
the fit misread does. The grasp then claims what the boundary needs and ranks after every
confirmed one (`confirmed_order`). A confirmed claim is precise when the measured need's
standard error is at most `PRECISE_SE` at both contacts; an imprecise one (the samples
in reach turn a corner, round a tip or follow a ragged run, so the slope the claim rests
on is not measured) ranks after the precise ones and before the contradicted.
A contact with fewer than `MIN_SAMPLES` samples in reach (a boundary run the sensor
missed) cannot be measured and does not count against the grasp. A contact further than
`MAX_OFFSET_PX` from the raw boundary (the distance to its nearest segment) is dropped:
the fit left the boundary there (a notch smoothed over, a corner cut), so the contact is
not where the jaws would touch. So is one further than `ON_BOUNDARY_PX`, unless no
accessible grasp would be left (then the accessible grasps within `MAX_OFFSET_PX` stay):
on a small or ragged mask a grasp a pixel or two off is better than none.

Tuned on the synthetic masks of `symgrasp.bench.noisy_masks` (seeds 0-59 of the tuning
range 0-999; `ON_BOUNDARY_PX` on seeds 0-49, `PRECISE_SE` on 0-149) and the real masks of
`symgrasp.bench.real_masks`; the held-out figures (seeds 1000-1099) are in
docs/RESULTS.md. Pixels throughout.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from symgrasp.planner.lines import tls_lines
from symgrasp.planner.shapes import polyline_distance
from symgrasp.planner.x_sweep import x_candidates

REACH_PX = 6.0  # boundary samples within this of a contact measure its slope [px]
MU_TOLERANCE = 0.1  # a need this far over the claim (plus the noise) contradicts it
SE_FACTOR = 2.0  # ... plus this many standard errors of the measured need
MIN_SAMPLES = 4  # fewer samples in reach: the contact is not measured
MAX_OFFSET_PX = 2.0  # a contact further than this from the raw boundary: dropped [px]
ON_BOUNDARY_PX = 1.0  # ... further than this: dropped while an accessible grasp is left [px]
PRECISE_SE = 0.15  # a confirmed claim measured to within this standard error ranks first


def boundary_needs(boundary_px: np.ndarray, contacts_px: np.ndarray, closing: np.ndarray):
    """(need, standard error) of the friction the raw boundary needs at each contact.

    Args:
        boundary_px: the silhouette's boundary samples, (N, 2) [px].
        contacts_px: the contacts, (M, 2) [px].
        closing: each contact's unit closing line p1 -> p2, (M, 2).

    Returns:
        (|tan a|, its standard error), each (M,), a the angle between the boundary's
        normal and the closing line; NaN where fewer than `MIN_SAMPLES` samples lie
        within `REACH_PX` of the contact.
    """
    boundary = np.asarray(boundary_px, dtype=float)
    contacts = np.asarray(contacts_px, dtype=float).reshape(-1, 2)
    need, se = np.full(len(contacts), np.nan), np.full(len(contacts), np.nan)
    index, near = x_candidates(boundary[:, 0], boundary[:, 0], contacts[:, 0], REACH_PX)
    points = boundary[index]  # (M, K, 2): the samples within REACH_PX in x, then in the plane
    near &= np.linalg.norm(points - contacts[:, None], axis=2) <= REACH_PX
    n = near.sum(axis=1)
    rows = np.flatnonzero(n >= MIN_SAMPLES)
    if not len(rows):
        return need, se
    points, near, n = points[rows], near[rows], n[rows]
    centre, tangent, residual = tls_lines(points, near)
    along_of = ((points - centre[:, None]) @ tangent[..., None])[..., 0]
    along = np.sqrt(np.sum(np.where(near, along_of, 0.0) ** 2, axis=1) / n)
    across = np.sqrt(np.sum(residual**2, axis=1) / n)
    cos_t = np.abs(np.sum(tangent * np.asarray(closing, dtype=float)[rows], axis=1))  # |sin a|
    sin_t = np.maximum(np.sqrt(np.maximum(1.0 - cos_t**2, 0.0)), 1e-9)  # = |cos a|
    se_angle = across / (np.maximum(along, 1e-12) * np.sqrt(np.maximum(n - 2, 1)))
    need[rows], se[rows] = cos_t / sin_t, se_angle / sin_t**2
    return need, se


def audit(contacts_px: np.ndarray, mu_claimed: np.ndarray, boundary_px: np.ndarray):
    """Each grasp measured on the raw boundary (module doc).

    Args:
        contacts_px: each grasp's contacts p1, p2, (G, 2, 2) [px].
        mu_claimed: each grasp's ``mu_required``, (G,).
        boundary_px: the boundary samples the contour was fitted to, (N, 2) [px].

    Returns:
        (offset, need, se): float (G,), the larger of the two contacts' distances to the
        raw boundary [px]; float (G,), the friction the raw boundary needs where it
        contradicts the claim (the larger of the two contacts'), NaN where it does not;
        float (G,), the larger of the two contacts' standard errors of the measured need
        (0 for a contact not measured).
    """
    contacts = np.asarray(contacts_px, dtype=float).reshape(-1, 2, 2)
    boundary = np.asarray(boundary_px, dtype=float)
    offset = polyline_distance(contacts.reshape(-1, 2), boundary, REACH_PX).reshape(-1, 2)
    offset = offset.max(axis=1)
    chord = contacts[:, 1] - contacts[:, 0]
    size = np.linalg.norm(chord, axis=1)
    offset[size <= 0] = 0.0
    closing = chord / np.where(size > 0, size, 1.0)[:, None]
    measured, error = (
        a.reshape(-1, 2)
        for a in boundary_needs(boundary, contacts.reshape(-1, 2), np.repeat(closing, 2, axis=0))
    )
    measured[size <= 0] = np.nan
    contradicts = (
        measured - np.asarray(mu_claimed, dtype=float)[:, None] > MU_TOLERANCE + SE_FACTOR * error
    )
    need = np.where(contradicts, measured, -np.inf).max(axis=1)
    need[~contradicts.any(axis=1)] = np.nan
    se = np.where(np.isnan(measured), 0.0, error).max(axis=1)
    return offset, need, se


def confirmed_order(grasps, contacts_px: np.ndarray, boundary_px: np.ndarray, mu=None):
    """The grasps as the raw boundary has them: (grasps, index into the input).

    Within each group of `symgrasp.planner.grasps`' ranking (accessible, bridging,
    blocked), grasps it confirms precisely keep their order and come first, then those it
    confirms imprecisely (module doc), in their order; a grasp whose claim it
    contradicts gets the friction it measures as ``mu_required`` and follows, by that
    (dropped when ``mu`` is given and it exceeds it). A grasp with a contact further than
    `ON_BOUNDARY_PX` off the boundary is dropped, unless no accessible grasp within it is
    left (then the accessible ones within `MAX_OFFSET_PX` stay); one further than that is
    dropped unless no other grasp is left (then they stand, as found).
    """
    offset, need, se = audit(contacts_px, np.array([g.mu_required for g in grasps]), boundary_px)
    accessible = np.array([g.accessible for g in grasps], dtype=bool)
    on = offset <= ON_BOUNDARY_PX
    if not (on & accessible).any():
        on |= accessible & (offset <= MAX_OFFSET_PX)
    kept = [
        k
        for k in range(len(grasps))
        if on[k] and (np.isnan(need[k]) or mu is None or need[k] <= mu)
    ]

    def key(k: int) -> tuple[int, int, float]:  # accessibility first, as `grasps` ranks
        g = grasps[k]
        group = 0 if g.accessible else 1 if g.bridging else 2
        if not np.isnan(need[k]):
            return (group, 2, float(need[k]))
        return (group, 0 if se[k] <= PRECISE_SE else 1, float(k))

    order = sorted(kept, key=key)
    if not order:
        order = [k for k in range(len(grasps)) if not on[k]]
    out = [
        grasps[k] if np.isnan(need[k]) else dataclasses.replace(grasps[k], mu_required=need[k])
        for k in order
    ]
    return tuple(out), np.array(order, dtype=int)
