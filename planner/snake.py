"""The imploding closed B-spline snake (paper section 2; Cipolla and Blake's snakes).

The snake is a closed periodic uniform cubic B-spline whose state is its L control points
C (L, 2) in pixels (u, v), counter-clockwise in (u, v), so a locked snake is a `Contour`
directly. It starts on a rectangle at the image periphery (or on a given box) and moves
its samples x_j = A C (A the B-spline design matrix at M = ``samples_per_span`` L
uniform parameters) with the velocity

    v_j = g(x_j) (pressure d_j + alpha_j kappa_j n_j) + edge_gain w^2 grad log(E + lam)(x_j)

clipped to ``max_step`` per iteration, where

    E      colour gradient magnitude of the Gaussian-smoothed image (``edge_sigma_px``),
    lam    its robust background level, ``lam_factor`` x median(E),
    g      1 / (1 + (E / lam)^2): switches pressure and curvature flow off on edges,
    d_j    the pressure direction: the unit vector down the distance transform of the
           strong edges (E > ``strong_edge`` lam, specks removed) while the sample is
           more than ``near_px`` from one, else the inward normal n_j. Plain normal
           pressure from the periphery forms folds around an off-centre object that pinch
           the snake into loops; heading for the nearest edge wraps it round the object,
    kappa  the signed curvature; alpha_j = ``smoothing`` x (local control spacing)^2 is a
           curve-shortening flow that keeps the snake smooth and embedded,
    w      the edge width (w^2 = edge_sigma^2 + 1): near an edge grad log E = -d / w^2 for
           a point d pixels off the ridge, so the attraction converges onto the ridge at
           a rate independent of the edge contrast.

The control points move by the basis-weighted mean of the sample velocities,
dC = diag(A^T 1)^-1 A^T v (stable, unlike the pseudo-inverse, which triples the
alternating mode), and are re-spaced evenly in arc length every ``respace_every``
iterations while the snake still moves.

Coarse to fine: the snake implodes on the coarsest pyrDown level (``levels``), then is
refined level by level to full resolution by the edge attraction alone (no pressure, no
curvature flow, so the lock is unbiased), on maps computed only round the snake; a
coordinate x on level k is 2^k x at full resolution. Convergence: the largest normal
motion of the curve at its samples stays below ``tol_px`` (level pixels) for ``patience``
consecutive iterations on every level (tangential motion is only re-parameterisation).
Failure: the snake collapses below ``min_size_px`` or turns inside out (nothing to lock
onto), runs out of iterations, or converges with fewer than ``min_locked`` of its samples
on an edge (E > lam on the coarsest level).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.shapes import signed_area
from symgrasp.planner.silhouette import as_rgb
from symgrasp.planner.spline_basis import design_matrix


@dataclass(frozen=True)
class SnakeConfig:
    """Tuning of `implode`.

    Attributes:
        n_spans: number of B-spline spans (= control points) L.
        samples_per_span: force samples per span.
        levels: pyramid levels (1 = full resolution only).
        edge_sigma_px: Gaussian smoothing before the gradient, on every level [px].
        pressure: inward speed away from edges [px per iteration, on the level].
        smoothing: curvature flow: away from edges the inward speed is g (pressure +
            alpha kappa) with alpha = smoothing x (control-point spacing)^2, which keeps
            the imploding snake round and retracts folds from their tips (curve-shortening
            flow never self-intersects); < 0.2 for a stable explicit step.
        max_step: largest sample motion per iteration [px, on the level].
        edge_gain: gain of the edge attraction (< 1 for a stable, damped lock).
        strong_edge: E / lam above which a pixel is a strong edge (for the pressure
            direction).
        min_edge_px: strong-edge components smaller than this are ignored [px, full res].
        near_px: distance to the nearest strong edge below which the pressure acts along
            the inward normal [px, on the level].
        lam_factor: edge-strength scale lam = lam_factor x median(E).
        tol_px: convergence threshold on the samples' normal motion per iteration [px, on
            each level].
        patience: consecutive quiet iterations needed per level.
        max_iterations: iterations over all levels before giving up.
        min_size_px: collapse threshold on the snake's bounding-box diagonal [px]
            (collapse and inversion are checked every ``respace_every`` iterations).
        margin_px: inset of the initial snake from the image border [px].
        respace_every: iterations between arc-length re-spacings of the control points.
        min_locked: fraction of samples that must end on an edge (E > lam).
    """

    n_spans: int = 32
    samples_per_span: int = 4
    levels: int = 3
    edge_sigma_px: float = 1.5
    pressure: float = 0.7
    smoothing: float = 0.1
    max_step: float = 1.5
    edge_gain: float = 0.5
    strong_edge: float = 2.0
    min_edge_px: float = 40.0
    near_px: float = 3.0
    lam_factor: float = 4.0
    tol_px: float = 0.05
    patience: int = 4
    max_iterations: int = 1000
    min_size_px: float = 8.0
    margin_px: float = 3.0
    respace_every: int = 8
    min_locked: float = 0.95


@dataclass(frozen=True, eq=False)
class SnakeResult:
    """Outcome of an implosion.

    Attributes:
        converged: True if the snake locked onto an outline.
        iterations: iterations run over all levels.
        reason: "locked" or why it failed.
        control_points: final state, (L, 2) at full resolution [px].
        contour: the locked snake as a `Contour` in pixels (None on failure).
    """

    converged: bool
    iterations: int
    reason: str
    control_points: np.ndarray
    contour: Contour | None


def _edge_strength(image: np.ndarray, sigma: float) -> np.ndarray:
    """Colour gradient magnitude E of the Gaussian-smoothed image, (H, W) float32."""
    smooth = cv2.GaussianBlur(image, (0, 0), sigma)
    gx = cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    gy = cv2.Sobel(smooth, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    return np.sqrt(np.einsum("ijk,ijk->ij", gx, gx) + np.einsum("ijk,ijk->ij", gy, gy))


def _attraction(strength: np.ndarray, lam: float) -> tuple[np.ndarray, np.ndarray]:
    """grad log(E + lam), two (H, W) float32 maps."""
    log_e = np.log(strength + lam)
    lx = cv2.Sobel(log_e, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
    ly = cv2.Sobel(log_e, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
    return lx, ly


@dataclass(frozen=True)
class _ImplosionMaps:
    """Force maps of the coarsest level, where the snake implodes."""

    forces: np.ndarray  # (H, W, 6) float32: g, grad log(E + lam), unit vector to edge, D
    ratio: np.ndarray  # (H, W) float32: E / lam
    has_edges: bool


def _implosion_maps(image: np.ndarray, scale: float, config: SnakeConfig) -> _ImplosionMaps:
    strength = _edge_strength(image, config.edge_sigma_px)
    lam = max(config.lam_factor * float(np.median(strength[::2, ::2])), 0.5)
    lx, ly = _attraction(strength, lam)
    ratio = strength * (1.0 / lam)
    stop = 1.0 / (1.0 + ratio * ratio)
    # Strong edges without specks; the distance to them and the unit vector towards them.
    edges = (ratio > config.strong_edge).astype(np.uint8)
    _, labels, stats, _ = cv2.connectedComponentsWithStats(edges, connectivity=8)
    keep = stats[:, cv2.CC_STAT_AREA] >= config.min_edge_px / scale
    keep[0] = False
    edges = keep[labels]
    dist = cv2.distanceTransform((~edges).astype(np.uint8), cv2.DIST_L2, 5)
    dx = cv2.Sobel(dist, cv2.CV_32F, 1, 0, ksize=3, scale=-0.125)
    dy = cv2.Sobel(dist, cv2.CV_32F, 0, 1, ksize=3, scale=-0.125)
    norm = np.maximum(np.sqrt(dx * dx + dy * dy), 1e-6)
    forces = cv2.merge([stop, lx, ly, dx / norm, dy / norm, dist])
    return _ImplosionMaps(forces, ratio, bool(edges.any()))


def _sample(maps: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bilinear samples of (H, W, C) maps at points (M, 2) [px], shape (M, C)."""
    xy = points.astype(np.float32)[None]
    out = cv2.remap(maps, xy[..., 0], xy[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return out.reshape(len(points), -1)


def _start(width: float, height: float, box, n_spans: int, margin: float) -> np.ndarray:
    """Control points of the initial snake, evenly spaced round a rectangle.

    The rectangle is the image inset by ``margin``, or ``box``; the B-spline cuts its
    corners slightly. Counter-clockwise in (u, v): (u0, v0) -> (u1, v0) -> (u1, v1).
    """
    if box is None:
        u0, v0, u1, v1 = margin, margin, width - 1 - margin, height - 1 - margin
    else:
        u0, v0, u1, v1 = (float(b) for b in box)
        if not (u1 - u0 > 2 and v1 - v0 > 2):
            raise PlannerError(f"snake start box {box} is empty")
    corners = np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])
    sides = np.array([u1 - u0, v1 - v0, u1 - u0, v1 - v0])
    edges = np.concatenate([[0.0], np.cumsum(sides)])
    s = (np.arange(n_spans) + 0.5) * edges[-1] / n_spans
    side = np.minimum(np.searchsorted(edges, s, side="right") - 1, 3)
    t = ((s - edges[side]) / sides[side])[:, None]
    return corners[side] + t * (np.roll(corners, -1, axis=0)[side] - corners[side])


@dataclass(frozen=True)
class _Basis:
    """Design matrices of the snake: samples, derivatives, projection, re-spacing."""

    design: np.ndarray  # (M, L)
    stacked: np.ndarray  # (3 M, L): positions, d/du, d^2/du^2
    project: np.ndarray  # (L, M)
    dense: np.ndarray  # (4 M, L)

    @classmethod
    def of(cls, n_spans: int, samples_per_span: int) -> _Basis:
        u = np.arange(n_spans * samples_per_span) / samples_per_span
        design = design_matrix(u, n_spans)
        h = 1e-3
        plus, minus = design_matrix(u + h, n_spans), design_matrix(u - h, n_spans)
        # Each control point moves by the basis-weighted mean velocity of the samples in
        # its support. Unlike the pseudo-inverse this never amplifies the alternating mode
        # (by 3 for cubic B-splines), so the lock is stable; the equilibria A^T v = 0 agree.
        project = design.T / design.sum(axis=0)[:, None]
        dense = design_matrix(np.arange(4 * len(u)) / (4 * samples_per_span), n_spans)
        stacked = np.vstack([design, (plus - minus) / (2 * h), (plus - 2 * design + minus) / h**2])
        return cls(design, stacked, project, dense)

    def respace(self, control: np.ndarray) -> np.ndarray:
        """Refit the control points so the parameter is proportional to arc length."""
        n_spans = len(control)
        points = self.dense @ control
        chord = np.linalg.norm(np.diff(points, axis=0, append=points[:1]), axis=1)
        u_new = n_spans * np.concatenate([[0.0], np.cumsum(chord)[:-1]]) / chord.sum()
        design = design_matrix(u_new, n_spans)
        return np.linalg.solve(design.T @ design, design.T @ points)


def _evolve(
    control: np.ndarray,
    basis: _Basis,
    maps: np.ndarray,
    implosion: _ImplosionMaps | None,
    scale: float,
    budget: int,
    config: SnakeConfig,
) -> tuple[np.ndarray, int, str]:
    """Run one level until convergence; (control, iterations used, reason or "")."""
    width_sq = config.edge_sigma_px**2 + 1.0  # edge width^2 on the level [px^2]
    quiet = 0
    for step in range(1, budget + 1):
        points, d1, d2 = np.split(basis.stacked @ control, 3)
        ds_du = np.maximum(np.sqrt(d1[:, 0] ** 2 + d1[:, 1] ** 2), 1e-12)
        normal = np.column_stack([-d1[:, 1], d1[:, 0]]) / ds_du[:, None]
        if implosion is None:  # refinement: edge attraction only
            v = config.edge_gain * width_sq * _sample(maps, points)
        else:
            f = _sample(maps, points)
            kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / ds_du**3
            alpha = config.smoothing * ds_du * ds_du  # local control spacing^2
            # Pressure: towards the nearest strong edge while far from it, else inward.
            far = (f[:, 5:6] > config.near_px) & implosion.has_edges
            push = np.where(far, f[:, 3:5], normal)
            v = f[:, :1] * (config.pressure * push + (alpha * kappa)[:, None] * normal)
            v += config.edge_gain * width_sq * f[:, 1:3]
        speed = np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2)
        v *= np.minimum(1.0, config.max_step / np.maximum(speed, 1e-12))[:, None]
        delta = basis.project @ v
        control = control + delta
        moved = basis.design @ delta
        motion = float(np.abs(moved[:, 0] * normal[:, 0] + moved[:, 1] * normal[:, 1]).max())
        quiet = quiet + 1 if motion < config.tol_px else 0
        if quiet >= config.patience:
            return control, step, ""
        if step % config.respace_every:
            continue
        if motion > 10 * config.tol_px:
            control = basis.respace(control)
        if np.linalg.norm(np.ptp(points, axis=0)) * scale < config.min_size_px:
            return control, step, f"collapsed below {config.min_size_px:g} px: nothing to lock onto"
        if signed_area(points) <= 0:
            return control, step, "collapsed (turned inside out): nothing to lock onto"
    return control, budget, f"no convergence within {config.max_iterations} iterations"


def implode(
    image: np.ndarray,
    config: SnakeConfig = SnakeConfig(),
    box: tuple[float, float, float, float] | None = None,
) -> SnakeResult:
    """Implode a B-spline snake onto the outline of the object in the image.

    Args:
        image: RGB (H, W, 3) or grey (H, W) uint8 image, row 0 at the top.
        config: snake parameters.
        box: (u_min, v_min, u_max, v_max) [px] to start around instead of the periphery.

    Returns:
        The result; ``result.contour`` is the locked snake when ``result.converged``.

    Raises:
        PlannerError: on a bad image or an empty start box.
    """
    img = as_rgb(image).astype(np.float32)
    height, width = img.shape[:2]
    pyramid = [img]  # finest first
    while len(pyramid) < config.levels and min(pyramid[-1].shape[:2]) >= 128:
        pyramid.append(cv2.pyrDown(pyramid[-1]))
    basis = _Basis.of(config.n_spans, config.samples_per_span)
    coarse_scale = 2.0 ** (len(pyramid) - 1)
    coarse = _implosion_maps(pyramid[-1], coarse_scale, config)
    control = _start(width, height, box, config.n_spans, config.margin_px) / coarse_scale
    control, iterations, reason = _evolve(
        control, basis, coarse.forces, coarse, coarse_scale, config.max_iterations, config
    )
    level = len(pyramid) - 1
    while not reason and level > 0:
        level -= 1
        control = 2.0 * control
        # Refinement maps only on the snake's bounding box (plus a margin).
        points = basis.dense @ control
        lo = np.maximum(np.floor(points.min(axis=0)).astype(int) - 12, 0)
        hi = np.minimum(np.ceil(points.max(axis=0)).astype(int) + 13, pyramid[level].shape[1::-1])
        crop = pyramid[level][lo[1] : hi[1], lo[0] : hi[0]]
        strength = _edge_strength(crop, config.edge_sigma_px)
        lam = max(config.lam_factor * float(np.median(strength[::2, ::2])), 0.5)
        maps = cv2.merge(list(_attraction(strength, lam)))
        local, used, reason = _evolve(
            control - lo, basis, maps, None, 2.0**level, config.max_iterations - iterations, config
        )
        control = local + lo
        iterations += used
    scale = 2.0**level
    control_full = control * scale
    control_full.setflags(write=False)
    if not reason:
        ratio = _sample(coarse.ratio[..., None], basis.design @ control_full / coarse_scale)
        locked = float(np.mean(ratio > 1.0))
        if locked < config.min_locked:
            reason = (
                f"converged off the edges: only {locked:.0%} of the snake is on an edge "
                "(several objects, or a gap in the outline)"
            )
    if not reason:
        try:
            contour = Contour.from_control_points(control_full)
        except PlannerError as err:  # e.g. pinched to a cusp
            reason = f"locked onto a degenerate curve ({err})"
    if reason:
        return SnakeResult(False, iterations, reason, control_full, None)
    return SnakeResult(True, iterations, "locked", control_full, contour)
