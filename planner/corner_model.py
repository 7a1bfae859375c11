"""Corners decided at the scale of the noise: a sharp-corner model tested against the samples.

A measured outline (a silhouette's boundary) rounds every corner over a few samples (the
mask's pixels, the silhouette's opening and closing, the sub-pixel search's blur) and
jitters everywhere by about a sample's noise: the turn at one sample
(`symgrasp.planner.corner_fit`) then misses blurred corners and reads the jitter as corners.
Here a corner at sample c is a hypothesis about the samples around it:

    arms: the ``m`` = `ARM_SAMPLES` samples before c - q and after c + q, each fitted by a
          straight line (total least squares), meeting at the vertex V;
    gap:  the 2q - 1 samples between (q = 0 .. `MAX_HALF_GAP`), the corner's rounding,
          not fitted: V must only lie within a reach of the samples (`reach_allowed`).

It is tested against the smooth hypothesis, one parametric quadratic through the whole
window (2 (m + q) + 1 samples). A corner is kept when its lines turn by more than the
corner angle and

- on a noisy outline (`corners_in_noise`): the arms explain the samples within noise
  (rms at most `ARM_SIGMAS` x sigma, sigma the window's typical smooth-fit rms,
  `_window_noise`) and much better than the smooth quadratic (arm residuals under
  `RATIO` of its, which itself exceeds `SMOOTH_SIGMAS` x sigma): a smooth curve, however
  tight, fits one quadratic over the window about as well as two lines, and noise on a
  straight side makes both fit;
- on an exact or clean outline (`straight_corners`): both arms are straight, every sample
  within the straight tolerance of their lines (`symgrasp.planner.boundary_noise`): two
  straight sides blurred together, which the one-sample test misses on an anti-aliased
  polygon's silhouette. Exact smooth outlines (the gear's resolved teeth) have no straight
  arms.

Overlapping hypotheses keep the best (largest share of the smooth residual explained).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from symgrasp.planner.boundary_noise import NoiseModel
from symgrasp.planner.lines import tls_lines

ARM_SAMPLES = 8  # samples in each arm of a corner hypothesis
MAX_HALF_GAP = 3  # largest half gap q [samples]: the rounding a corner may have
ARM_SIGMAS = 2.0  # noisy outline: the arms' rms residual at most this x sigma
SMOOTH_SIGMAS = 2.0  # ... the smooth quadratic's at least this x sigma
RATIO = 0.35  # ... and the arms' residual sum under this share of the quadratic's
ARM_TURN = 0.3  # ... and each arm turns, half to half, by under this share of the corner
REACH_NOISE = 0.5  # V within this many spacings of the samples ...
ROUNDING = 2.4  # ... plus the cut of a rounding of this many spacings' radius ...
REACH_MAX = 1.3  # ... and at most this many spacings
CURVE_SIGMAS = 5.0  # a long arm whose parabola gains over this many sigma is curved
ARM_SKIP = 2  # long arms keep this many samples further from the corners' roundings
QUARTILE_TO_MEDIAN = 0.82  # lower quartile / median of the windows' smooth rms (no corner)


class Corner(NamedTuple):
    """A corner found at the scale of the noise.

    Attributes:
        centre: index c of the sample at its middle.
        half_gap: q [samples]: the samples c - q + 1 .. c + q - 1 are its rounding.
        vertex: where its arms' lines meet, (2,) [units].
        turn: signed turn [rad] from the arm before to the arm after (> 0 to the left).
        score: share of the smooth quadratic's residual the arms explain, in (0, 1].
    """

    centre: int
    half_gap: int
    vertex: np.ndarray
    turn: float
    score: float


def _windows(n: int, start: np.ndarray, length: int) -> np.ndarray:
    return (start[:, None] + np.arange(length)[None, :]) % n


def _quadratic_rss(p: np.ndarray) -> np.ndarray:
    """Residual sum of squares (W,) of parametric quadratics fitted to windows p (W, K, 2),
    parameterised by chord length."""
    step = np.linalg.norm(np.diff(p, axis=1), axis=2)
    t = np.concatenate([np.zeros((len(p), 1)), np.cumsum(step, axis=1)], axis=1)
    t = t / np.maximum(t[:, -1:], 1e-300) - 0.5
    design = np.stack([np.ones_like(t), t, t * t], axis=-1)  # (W, K, 3)
    gram = design.transpose(0, 2, 1) @ design + 1e-12 * np.eye(3)
    coef = np.linalg.solve(gram, design.transpose(0, 2, 1) @ p)
    return np.sum((design @ coef - p) ** 2, axis=(1, 2))


class Hypotheses(NamedTuple):
    """The corner hypothesis of half gap q at every sample (arrays over the samples)."""

    vertex: np.ndarray  # (N, 2) [units]
    turn: np.ndarray  # (N,) [rad], 0 where the arms do not meet ahead of themselves
    arm_rss: np.ndarray  # (N,) residual sum of squares of the arms about their lines
    arm_max: np.ndarray  # (N,) largest residual of an arm sample [units]
    smooth_rss: np.ndarray  # (N,) of the quadratic through the window
    reach: np.ndarray  # (N,) distance from V to the nearest sample of the window [units]
    arm_turn: np.ndarray  # (N,) the larger turn [rad] along an arm, half to half
    size: int  # samples in the window


class Arms(NamedTuple):
    """The straight-line fit of every window of m + 1 samples of a closed polyline: the
    arms of every hypothesis (the in-arm of centre c and half gap q is the window that
    starts at c - q - m, the out-arm the one at c + q), fitted once for every q."""

    windows: np.ndarray  # (N, m + 1, 2): window j holds samples j .. j + m
    centre: np.ndarray  # (N, 2) their lines' centroids
    direction: np.ndarray  # (N, 2) unit directions, first sample towards the last
    residual: np.ndarray  # (N, m + 1) |residuals| across the lines
    bend: np.ndarray  # (N,) [rad] turn between the lines of their halves (`_bend`)


def arms_of(xy: np.ndarray, m: int = ARM_SAMPLES) -> Arms:
    """`Arms` of a closed polyline (N, 2)."""
    windows = xy[_windows(len(xy), np.arange(len(xy)), m + 1)]
    return Arms(windows, *tls_lines(windows), _bend(windows))


def _meet(a: Arms, i_in: np.ndarray, i_out: np.ndarray) -> tuple[np.ndarray, ...]:
    """Where the lines of in-arms ``i_in`` and out-arms ``i_out`` (indices of `Arms`
    windows, (K,)) meet: vertices (K, 2), signed turns (K,) [rad] (0 where the lines do
    not meet ahead of the arms, within a sample's slack) and (K,) bool, not parallel."""
    arm_in, arm_out = a.windows[i_in], a.windows[i_out]
    ca, da = a.centre[i_in], a.direction[i_in]
    cb, db = a.centre[i_out], a.direction[i_out]
    det = da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0]
    meets = np.abs(det) > 1e-9
    k = ((cb - ca)[:, 0] * db[:, 1] - (cb - ca)[:, 1] * db[:, 0]) / np.where(meets, det, 1.0)
    vertex = ca + k[:, None] * da
    step_in = np.linalg.norm(arm_in[:, -1] - arm_in[:, -2], axis=1)
    step_out = np.linalg.norm(arm_out[:, 1] - arm_out[:, 0], axis=1)
    # V lies beyond the in-arm's end and before the out-arm's start (a sample's slack)
    ahead = np.sum((vertex - arm_in[:, -1]) * da, axis=1) > -step_in
    ahead &= np.sum((arm_out[:, 0] - vertex) * db, axis=1) > -step_out
    turn = np.where(meets & ahead, np.arctan2(det, np.sum(da * db, axis=1)), 0.0)
    return vertex, turn, meets


def hypotheses(
    xy: np.ndarray,
    q: int,
    m: int = ARM_SAMPLES,
    arms: Arms | None = None,
    at: np.ndarray | None = None,
) -> Hypotheses:
    """The corner hypothesis of half gap ``q`` centred at every sample of a closed
    polyline (N, 2) (module doc), N > 2 (m + q), or only at the samples ``at`` (indices,
    (K,): the arrays are then over them); ``arms`` its `arms_of` (computed when None)."""
    n = len(xy)
    index = np.arange(n) if at is None else at
    a = arms_of(xy, m) if arms is None else arms
    i_in, i_out = (index - q - m) % n, (index + q) % n
    vertex, turn, meets = _meet(a, i_in, i_out)
    window = xy[_windows(n, index - q - m, 2 * (m + q) + 1)]
    arms = np.concatenate([a.residual[i_in], a.residual[i_out]], axis=1)
    reach = np.linalg.norm(window - vertex[:, None], axis=2).min(axis=1)
    return Hypotheses(
        vertex, turn, np.sum(arms**2, axis=1), arms.max(axis=1), _quadratic_rss(window),
        np.where(meets, reach, np.inf), np.maximum(a.bend[i_in], a.bend[i_out]),
        2 * (m + q) + 1,
    )  # fmt: skip


def _bend(arms: np.ndarray) -> np.ndarray:
    """|Turn| [rad] between the lines of the first and the second half of arms (W, K, 2)."""
    half = (arms.shape[1] + 1) // 2
    _, first, _ = tls_lines(arms[:, :half])
    _, second, _ = tls_lines(arms[:, -half:])
    cross = first[:, 0] * second[:, 1] - first[:, 1] * second[:, 0]
    return np.abs(np.arctan2(cross, np.sum(first * second, axis=1)))


def reach_allowed(turn: np.ndarray, spacing: float) -> np.ndarray:
    """How far V may lie from the samples [units]: a rounding of radius r cuts a corner of
    turn a by r (sec(a / 2) - 1); V may lie `REACH_NOISE` spacings plus the cut of a
    rounding of `ROUNDING` spacings away, at most `REACH_MAX` spacings.

    Measured on synthetic masks (edge jitter 0.3 to 0.7 px, seeds 0-299, without bites),
    V's distance from the samples in spacings, true corners (90th percentile) against
    smooth bends found as corners (median): 0.59 / 0.95 at turns of 30-60 degrees,
    0.77 / 1.12 at 60-80, 1.41 / 2.03 at 80-100, 1.26 / 2.29 at 100-130; sharper turns
    were only smooth tips (3 to 4 spacings).
    """
    cut = 1.0 / np.cos(0.5 * np.minimum(np.abs(turn), 3.0)) - 1.0
    return spacing * np.minimum(REACH_NOISE + ROUNDING * cut, REACH_MAX)


def _window_noise(h0: Hypotheses) -> float:
    """Typical rms residual [units] of the smooth quadratic over the corner windows of
    2 m + 1 samples (``h0`` the hypotheses of half gap 0 at every sample): their lower
    quartile over `QUARTILE_TO_MEDIAN` (the quartile is 0.8 to 0.86 of the median on masks
    of smooth shapes), so that up to about two thirds of the windows may hold a corner (a
    cross's every side is about one window long)."""
    return float(np.quantile(np.sqrt(h0.smooth_rss / h0.size), 0.25) / QUARTILE_TO_MEDIAN)


def _select(candidates: list[tuple[np.ndarray, np.ndarray, np.ndarray]], n: int) -> list[Corner]:
    """Best-first corners from per-q (score, vertex, turn) arrays over the samples ((N,),
    (N, 2), (N,)): a corner whose rounding (c - q .. c + q) comes within `MAX_HALF_GAP` + 1
    samples of a better one's is the same corner seen off centre."""
    score = np.zeros(n)
    half_gap = np.zeros(n, dtype=int)
    for q, (s, _, _) in enumerate(candidates):
        better = s > score
        score, half_gap = np.where(better, s, score), np.where(better, q, half_gap)
    taken = np.zeros(n, dtype=bool)
    found = []
    for c in np.argsort(-score, kind="stable"):
        if score[c] <= 0:
            break
        q = int(half_gap[c])
        if taken[(c + np.arange(-q, q + 1)) % n].any():
            continue
        taken[(c + np.arange(-(q + MAX_HALF_GAP + 1), q + MAX_HALF_GAP + 2)) % n] = True
        _, vertex, turn = candidates[q]
        found.append(Corner(int(c), q, vertex[c], float(turn[c]), float(score[c])))
    return sorted(found, key=lambda corner: corner.centre)


def corners_in_noise(
    xy: np.ndarray, noise: NoiseModel, corner_angle: float, m: int = ARM_SAMPLES
) -> list[Corner]:
    """The corners of a noisy closed polyline (N, 2) (module doc), N > 2 (m + q) + 2."""
    arms = arms_of(xy, m)
    fits = [hypotheses(xy, q, m, arms) for q in range(MAX_HALF_GAP + 1)]

    def accept(sigma: float) -> list[Corner]:
        candidates = []
        for h in fits:
            arm_rms = np.sqrt(h.arm_rss / (2 * m + 2))
            ok = np.abs(h.turn) > corner_angle
            ok &= h.arm_rss < RATIO * h.smooth_rss
            ok &= arm_rms <= ARM_SIGMAS * sigma
            ok &= np.sqrt(h.smooth_rss / h.size) >= SMOOTH_SIGMAS * sigma
            ok &= h.reach <= reach_allowed(h.turn, noise.spacing)
            ok &= h.arm_turn <= ARM_TURN * np.abs(h.turn)
            score = np.where(ok, 1.0 - h.arm_rss / h.smooth_rss, 0.0)
            candidates.append((score, h.vertex, h.turn))
        return _select(candidates, len(xy))

    sigma = _window_noise(fits[0])
    return longest_arms(xy, accept(sigma), lambda arms, r: _straight_in_noise(arms, r, sigma))


def straight_corners(
    xy: np.ndarray, noise: NoiseModel, corner_angle: float, m: int = ARM_SAMPLES
) -> list[Corner]:
    """The corners of an exact or clean closed polyline (N, 2) between two straight arms
    (module doc), N > 2 (m + q) + 2."""
    # straight within the noise: the straight tolerance itself (about 1 px on any
    # silhouette) would take the tight ends of an ellipse's clean outline for corners
    arm_tolerance = noise.noise_reach
    arms = arms_of(xy, m)
    straight = arms.residual.max(axis=1) <= arm_tolerance
    if not straight.any():
        return []  # no straight arm anywhere (a smooth outline): no hypothesis can hold
    n = len(xy)
    candidates = []
    for q in range(MAX_HALF_GAP + 1):
        # tested only where both arms are straight (the hypothesis's arm_max within the
        # tolerance) and turn by more than the corner angle
        i_in, i_out = (np.arange(n) - q - m) % n, (np.arange(n) + q) % n
        at = np.flatnonzero(straight[i_in] & straight[i_out])
        at = at[np.abs(_meet(arms, i_in[at], i_out[at])[1]) > corner_angle]
        score, vertex, turn = np.zeros(n), np.zeros((n, 2)), np.zeros(n)
        if len(at):
            h = hypotheses(xy, q, m, arms, at)
            ok = (np.abs(h.turn) > corner_angle) & (h.arm_max <= arm_tolerance)
            ok &= h.reach <= reach_allowed(h.turn, noise.spacing)
            # on an exact polygon every q explains all: the least rounding is the corner
            s = 1.0 - h.arm_rss / np.maximum(h.smooth_rss, 1e-300) - 1e-6 * q
            score[at] = np.where(ok, np.maximum(s, 1e-12), 0.0)
            vertex[at], turn[at] = h.vertex, h.turn
        candidates.append((score, vertex, turn))
    corners = _select(candidates, n)
    return longest_arms(xy, corners, lambda arms, r: r.max(axis=1) <= arm_tolerance)


def _straight_in_noise(arms: np.ndarray, residual: np.ndarray, sigma: float) -> np.ndarray:
    """(G,) bool: whether noisy arms (G, K, 2) with |residuals| (G, K) about their lines
    are straight: the line's rms residual at most `ARM_SIGMAS` x sigma, and a parabola
    across the line explains no more than `CURVE_SIGMAS` squared x sigma squared of its
    residual sum (the arm of an arc bends)."""
    out = np.sqrt(np.mean(residual**2, axis=1)) <= ARM_SIGMAS * sigma
    for g in np.flatnonzero(out):
        arm = arms[g]
        centre, direction, _ = tls_lines(arm[None])
        x = (arm - centre[0]) @ direction[0]
        y = (arm - centre[0]) @ np.array([-direction[0, 1], direction[0, 0]])
        design = np.stack([np.ones_like(x), x, x * x], axis=1)
        fitted = design @ np.linalg.lstsq(design, y, rcond=None)[0]
        out[g] = np.sum(y**2) - np.sum((y - fitted) ** 2) <= (CURVE_SIGMAS * sigma) ** 2
    return out


def _arm_lengths(m: int, longest: int) -> list[int]:
    """m, then half as many again each time, and last ``longest`` itself (if over m)."""
    lengths = []
    length = m
    while length < longest:
        lengths.append(length)
        length = int(np.ceil(1.5 * length))
    return [*lengths, longest] if longest >= m else lengths


def longest_arms(
    xy: np.ndarray, corners: list[Corner], straight, m: int = ARM_SAMPLES
) -> list[Corner]:
    """The corners with their vertices where their longest straight arms meet.

    Each arm grows from m samples by steps of half as many again, as long as it stays
    short of the neighbouring corner's rounding and ``straight(arms (G, K, 2), |residuals|
    (G, K)) -> (G,) bool`` holds for its line: along a polygon's side the whole side, so
    the vertex is not at the mercy of the noise on m samples. A vertex where the longer
    lines do not meet ahead of the arms is left as it was. (Every length of every arm is
    fitted at once, those of one length together.)
    """
    n = len(xy)
    if not corners:
        return corners
    spacing = float(np.median(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    trials = []  # (corner, side, step, first sample, length) of every arm length tried
    for k, c in enumerate(corners):
        before, after = corners[k - 1], corners[(k + 1) % len(corners)]
        room_in = (c.centre - c.half_gap - (before.centre + before.half_gap)) % n or n
        room_out = (after.centre - after.half_gap - (c.centre + c.half_gap)) % n or n
        offset = c.half_gap + ARM_SKIP
        for side, room in enumerate((room_in, room_out)):
            for step, length in enumerate(_arm_lengths(m, room - 2 * ARM_SKIP - 1)):
                start = c.centre - offset - length if side == 0 else c.centre + offset
                trials.append((k, side, step, start, length))
    line = {}  # (corner, side, step) -> (centroid, direction) of a straight arm, else None
    for length in sorted({t[4] for t in trials}):
        group = [t for t in trials if t[4] == length]
        start = np.array([t[3] for t in group])
        arms = xy[(start[:, None] + np.arange(length + 1)) % n]
        centre, direction, residual = tls_lines(arms)
        ok = straight(arms, residual)
        for g, t in enumerate(group):
            line[t[:3]] = (centre[g], direction[g]) if ok[g] else None
    out = []
    for k, c in enumerate(corners):
        lines = []
        for side in (0, 1):
            best, step = None, 0
            while line.get((k, side, step)) is not None:  # grown while straight
                best, step = line[(k, side, step)], step + 1
            lines.append(best)
        if lines[0] is None or lines[1] is None:
            out.append(c)
            continue
        (ca, da), (cb, db) = lines
        det = da[0] * db[1] - da[1] * db[0]
        if abs(det) <= 1e-9:
            out.append(c)
            continue
        vertex = ca + ((cb - ca)[0] * db[1] - (cb - ca)[1] * db[0]) / det * da
        moved = np.linalg.norm(vertex - c.vertex)
        turn = float(np.arctan2(det, da @ db))
        if moved > reach_allowed(np.array([turn]), spacing)[0]:
            out.append(c)
            continue
        out.append(c._replace(vertex=vertex, turn=turn))
    return out
