"""Type 1 grasps across two parallel flat sides, moved to the middle of their overlap.

Across two parallel flat sides (a box, a lying cylinder) the double normals form a
continuum: any line across the overlap of the two sides is one. On a fitted contour the
sides are not exactly straight, and the ripple of the fit decides where G vanishes, so the
refined type 1 grasps land anywhere along the sides, often near an end. Such a grasp is
moved to the line through the middle of the sides' overlap, along their mean normal, so
that the pads are centred and square to the sides (`centre_on_flat_stretches`); its
squeeze-stability index is then 1 (`symgrasp.planner.grasps`: a flat contact has an infinite radius
of curvature, and the fitted curvature of a flat face is ripple of either sign).

The flat stretch of a contact is the run of contour through it on which the normal stays
within asin(`FLAT_SIN`) of the closing line (the contacts' common normal); both runs must
extend at least `FLAT_STRETCH` x width across the jaws. The centred contacts need the
little friction of the sides' ripple, |tan a| <= about `FLAT_SIN`, recomputed from the
contour like every grasp's. A convex or concave stretch passes as flat only if its radius
of curvature exceeds about FLAT_STRETCH / (2 FLAT_SIN) = 2.5 widths.

The centring does not depend on the fit's smoothing (`symgrasp.planner.bspline`): the ripple of a
noisy box outline fitted with `SMOOTHING_DEFAULT` or `SMOOTHING_WORLD` stays within
`FLAT_SIN` (tests/test_grasps.py). A single flat face opposite a curved contact is another
matter: that contact's curvature decides (`SMOOTHING_WORLD`).
"""

from __future__ import annotations

import numpy as np

from symgrasp.planner.bspline import Contour

FLAT_SIN = 0.1  # flat stretch: |sin| of the normal's angle to the closing line at most this
FLAT_STRETCH = 0.5  # least extent of a flat stretch across the jaws (x width)
FLAT_SAMPLES = 720  # contour samples (uniform in u) searched for the flat runs


def centre_on_flat_stretches(contour: Contour, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Type 1 grasps (K, 2) whose contacts both lie on flat stretches, moved to their middle.

    When both contacts' runs (module doc) extend at least `FLAT_STRETCH` x width across the
    jaws, the grasp moves to the line along the two runs' mean normal through the middle of
    their overlap (the runs projected across that line).

    Args:
        contour: the closed curve.
        u: refined type 1 grasps as parameter pairs (u1, u2), shape (K, 2).

    Returns:
        The grasps (K, 2), and (K,) int: for a grasp centred (both contacts flat: its
        stability index is 1) the index of its two flat stretches, shared by every grasp
        centred on the same two (each run shares over half its samples with its
        counterpart), numbered in order of how far their grasps moved, least first; -1
        for the others. Grasps on the same two stretches are one grasp found several times
        (on a noisy box outline the ripple gave two or three, a few pixels apart): the
        caller keeps one (`symgrasp.planner.grasps` keeps the best accessible one).
    """
    stretch = np.full(len(u), -1, dtype=int)
    if len(u) == 0:
        return u, stretch
    samples = np.linspace(0.0, contour.n_spans, FLAT_SAMPLES, endpoint=False)
    outline, normal = contour.position(samples), contour.normal(samples)
    p1, p2 = contour.position(u[:, 0]), contour.position(u[:, 1])
    chord = p2 - p1
    width = np.linalg.norm(chord, axis=1)
    across = np.column_stack([-chord[:, 1], chord[:, 0]]) / width[:, None]
    n = FLAT_SAMPLES
    flat = np.abs(normal @ across.T).T <= FLAT_SIN  # (K, N)
    start = np.round(u * n / contour.n_spans).astype(int) % n
    # candidates by the old closing line (both contacts flat, their runs long enough),
    # looked at only where both contacts are flat; decided below along the sides' mean normal
    candidates = np.flatnonzero(np.take_along_axis(flat, start, axis=1).all(axis=1))
    # each contact's run, as indices rolled to start at the contact's sample: (K', 2, N)
    rolled_index = (start[candidates, :, None] + np.arange(n)) % n
    rolled = flat[candidates[:, None, None], rolled_index]
    whole = rolled.all(axis=2)
    forward = np.zeros_like(start)
    backward = np.zeros_like(start)
    forward[candidates] = np.where(whole, n, rolled.argmin(axis=2))
    backward[candidates] = np.where(whole, 0, rolled[..., ::-1].argmin(axis=2))
    position = np.arange(n)
    in_run = position < forward[candidates, :, None]
    in_run |= position >= n - backward[candidates, :, None]
    eta = np.einsum("knd,kd->kn", outline[None] - p1[candidates, None], across[candidates])
    eta = eta[np.arange(len(candidates))[:, None, None], rolled_index]
    extent = np.where(in_run, eta, -np.inf).max(axis=2) - np.where(in_run, eta, np.inf).min(axis=2)
    candidates = candidates[extent.min(axis=1) >= 0.9 * FLAT_STRETCH * width[candidates]]
    moved = u.copy()
    stretches: list[tuple[np.ndarray, np.ndarray]] = []  # the runs of each stretch pair
    found = []  # (distance moved, index, runs, centred parameters) of each centred grasp
    for k in candidates:
        runs = [
            (start[k, f] - backward[k, f] + np.arange(backward[k, f] + forward[k, f])) % n
            for f in (0, 1)
        ]  # in curve order
        # close along the sides' mean normal, not the ripple's normal at the old contacts
        closing = normal[runs[0]].mean(axis=0) - normal[runs[1]].mean(axis=0)
        closing_norm = float(np.linalg.norm(closing))
        if _common(runs[0], runs[1]) or closing_norm < 1e-6:
            continue  # one stretch holds both contacts, or the sides are not opposed
        side = (outline - p1[k]) @ np.array([-closing[1], closing[0]]) / closing_norm
        lows = [side[r].min() for r in runs]
        highs = [side[r].max() for r in runs]
        if min(h - lo for lo, h in zip(lows, highs, strict=True)) < FLAT_STRETCH * width[k]:
            continue
        middle = 0.5 * (max(lows) + min(highs))
        centred = np.empty(2)
        for finger, run in enumerate(runs):  # the run is monotonic in eta: interpolate u
            order = np.argsort(side[run])
            unwrapped = np.unwrap(samples[run], period=contour.n_spans)
            target = np.interp(middle, side[run][order], unwrapped[order])
            centred[finger] = np.mod(target, contour.n_spans)
        if np.all(np.isfinite(centred)):
            found.append((abs(middle), k, runs, centred))
    for _, k, runs, centred in sorted(found, key=lambda f: f[0]):
        same = [j for j, other in enumerate(stretches) if _same_stretches(runs, other)]
        if not same:
            stretches.append((runs[0], runs[1]))
        moved[k], stretch[k] = centred, same[0] if same else len(stretches) - 1
    return moved, stretch


def _common(a: np.ndarray, b: np.ndarray) -> int:
    """How many samples two runs (distinct indices into the `FLAT_SAMPLES` samples) share."""
    in_a = np.zeros(FLAT_SAMPLES, dtype=bool)
    in_a[a] = True
    return int(np.count_nonzero(in_a[b]))


def _same_stretches(runs, other) -> bool:
    """Whether two grasps' pairs of flat runs (sample indices) are the same two stretches:
    each run shares over half of the shorter one's samples with its counterpart, in
    either finger order."""

    def shared(a: np.ndarray, b: np.ndarray) -> bool:
        return _common(a, b) > 0.5 * min(a.size, b.size)

    a, b = other
    return (shared(runs[0], a) and shared(runs[1], b)) or (
        shared(runs[0], b) and shared(runs[1], a)
    )


def on_straight_side_pairs(contour: Contour, u: np.ndarray) -> np.ndarray:
    """(K,) bool: True where both contacts of a pair (K, 2) of parameters lie on exactly
    straight spans (curvature exactly 0) with antiparallel tangents, facing each other
    (p2 in front of p1 along p1's inward normal).

    Such a double normal is inside the interval of double normals across two facing
    straight sides, which `straight_side_pairs` represents by its middle line: a refined
    type 1 grasp there is one of the interval's continuum (where Newton stopped), not
    another grasp. Back-to-back sides (an expansive interval, across a notch) are not
    represented there and do not count.
    """
    if len(u) == 0:
        return np.zeros(0, dtype=bool)
    intervals, signs = contour.subspans()
    whole = (signs == 0) & (intervals[:, 1] - intervals[:, 0] > 1 - 1e-12)
    straight = np.zeros(contour.n_spans, dtype=bool)
    straight[np.floor(intervals[whole, 0]).astype(int)] = True
    span = np.floor(np.mod(u, contour.n_spans)).astype(int) % contour.n_spans
    t1, t2 = contour.tangent(u[:, 0]), contour.tangent(u[:, 1])
    antiparallel = np.sum(t1 * t2, axis=1) < -1 + 1e-12
    chord = contour.position(u[:, 1]) - contour.position(u[:, 0])
    facing = chord[:, 1] * t1[:, 0] - chord[:, 0] * t1[:, 1] > 0  # chord . n1, n1 = (-t2, t1)
    return straight[span].all(axis=1) & antiparallel & facing


def straight_side_pairs(contour: Contour) -> np.ndarray:
    """The centred grasp of every two exactly straight, antiparallel, facing sides.

    On a contour fitted with corners (`symgrasp.planner.bspline`) a straight side is a run of spans
    of curvature exactly 0. Two antiparallel sides facing each other make a 2-D patch of A
    (every pair of their points has parallel tangents) holding an interval of double
    normals, the lines across the overlap of the sides; its representative is the middle
    line (no A branch represents the patch, `symgrasp.planner.antisymmetry`).

    Returns:
        Parameter pairs (K, 2) of the middle double normals (G = 0 to round-off).
    """
    intervals, signs = contour.subspans()
    whole = (signs == 0) & (intervals[:, 1] - intervals[:, 0] > 1 - 1e-12)
    spans = np.unique(np.floor(intervals[whole, 0]).astype(int))
    if spans.size < 2:
        return np.zeros((0, 2))
    breaks = np.flatnonzero(np.diff(spans) > 1) + 1
    runs = np.split(spans, breaks)
    if len(runs) > 1 and runs[0][0] == 0 and runs[-1][-1] == contour.n_spans - 1:
        runs = [np.r_[runs[-1], runs[0]], *runs[1:-1]]  # a side across u = 0
    sides = [(float(r[0]), float(r[-1] + 1)) for r in runs]
    ends = [contour.position(np.array(side)) for side in sides]
    tangents = [(e[1] - e[0]) / np.linalg.norm(e[1] - e[0]) for e in ends]
    found = []  # (side, direction, x): on both sides of a pair, where position . t_i = x
    for i in range(len(sides)):
        for j in range(i + 1, len(sides)):
            t_i, t_j = tangents[i], tangents[j]
            n_i = np.array([-t_i[1], t_i[0]])
            if t_i @ t_j > -1 + 1e-12 or (ends[j][0] - ends[i][0]) @ n_i <= 0:
                continue
            a, b = np.sort(ends[i] @ t_i), np.sort(ends[j] @ t_i)
            low, high = max(a[0], b[0]), min(a[1], b[1])
            if high <= low:
                continue
            found += [(sides[k], t_i, 0.5 * (low + high)) for k in (i, j)]
    if not found:
        return np.zeros((0, 2))
    side, direction, x = (np.array(column) for column in zip(*found, strict=True))
    return _at(contour, side, direction, x).reshape(-1, 2) % contour.n_spans


def _at(contour: Contour, sides: np.ndarray, direction: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Parameters (K,) on straight sides (K, 2: u of their ends) where position .
    direction (K, 2) = x (K,) (monotonic there): interpolated between 257 samples, then
    four Newton steps, all sides at once."""
    u = np.array([np.linspace(a, b, 257) for a, b in sides])
    along = (contour.position(u) @ direction[:, :, None])[..., 0]  # (K, 257)
    v = np.empty(len(sides))
    for k in range(len(sides)):
        order = np.argsort(along[k])
        v[k] = np.interp(x[k], along[k][order], u[k][order])
    for _ in range(4):
        slope = (contour.derivative(v)[:, None] @ direction[:, :, None])[:, 0, 0]
        v -= ((contour.position(v)[:, None] @ direction[:, :, None])[:, 0, 0] - x) / slope
    return v
