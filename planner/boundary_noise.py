"""The noise of a sampled closed outline, and the tolerances the corner fit derives from it.

An outline is either exact (samples of an analytic curve or polygon: `symgrasp.planner.shapes`,
the tests' polygons, the samples of a fitted contour) or measured (a silhouette's sub-pixel
boundary, a back-projected one). `noise_model` tells them apart from the samples alone,
with no unit attached:

- ``sigma``: the samples' noise across the outline, from the fourth difference of the
  samples (x[i-2] - 4 x[i-1] + 6 x[i] - 4 x[i+1] + x[i+2], its component across the local
  chord): it vanishes on any cubic, so the curvature of a resolved curve does not count,
  and has std sqrt(70) sigma on independent noise; robust (median of absolute values), so
  the few samples at corners do not count either. It is the sample-to-sample noise: a
  silhouette's boundary also wanders over several samples (measured on synthetic masks with
  1 to 2 px of edge jitter: sigma 0.15 to 0.2 px for a wander of 0.3 to 0.65 px std).
- ``noisy``: sigma over `NOISY_SIGMA` x spacing. Exact smooth outlines of `shapes` at 500
  samples measure 0 to 0.0033 spacings (the gear's barely resolved teeth), anti-aliased
  polygons' silhouettes 0.007 to 0.013, binary masks' 0.03 to 0.045, masks with edge jitter
  0.06 to 0.1, and the tests' noisy parallelogram (noise a tenth of the spacing) 0.11.
  Outlines under it keep the corner test at the sampling (`symgrasp.planner.corner_fit`, as
  before); noisy ones get corners decided at the noise's scale
  (`symgrasp.planner.corner_model`).
- ``tolerance``: how far the raw samples may lie from a fitted piece that is declared
  straight: `TOLERANCE_SIGMAS` x sigma, at most `TOLERANCE_SPACINGS` x spacing (about 1 px
  on a silhouette, sampled every 2 to 2.8 px) and at least `STRAIGHT_TOLERANCE` x extent
  (exact outlines: straight means straight to round-off).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

NOISY_SIGMA = 0.02  # sigma above this x spacing: a measured, noisy outline
TOLERANCE_SIGMAS = 100.0  # a straight piece's samples lie within this x sigma of its line ...
TOLERANCE_SPACINGS = 0.4  # ... and within this x spacing (about 1 px on a silhouette)
STRAIGHT_TOLERANCE = 1e-9  # ... or within this x extent (exact outlines)
NOISE_REACH_SIGMAS = 20.0  # a line's samples stray this x sigma from it (same cap, floor)
_FOURTH_DIFFERENCE_GAIN = np.sqrt(70.0)  # std of the fourth difference of unit white noise
_MAD = 1.4826  # median absolute deviation to std (normal noise)


class NoiseModel(NamedTuple):
    """The noise of a sampled closed outline (module doc).

    Attributes:
        spacing: median distance between neighbouring samples [units].
        sigma: sample-to-sample noise across the outline [units].
        extent: largest extent of the samples' bounding box [units].
        tolerance: largest distance of a straight piece's samples from its line [units].
        noise_reach: how far samples of a straight line may stray at this noise:
            `NOISE_REACH_SIGMAS` x sigma, capped and floored as ``tolerance`` [units].
        noisy: True for a measured outline (sigma over `NOISY_SIGMA` x spacing).
    """

    spacing: float
    sigma: float
    extent: float
    tolerance: float
    noise_reach: float
    noisy: bool


def fourth_difference_noise(xy: np.ndarray) -> float:
    """Robust noise [units] of a closed polyline (N, 2), N >= 5, from its fourth difference
    across the chord from x[i-2] to x[i+2] (module doc)."""
    d4 = (
        np.roll(xy, 2, axis=0)
        - 4 * np.roll(xy, 1, axis=0)
        + 6 * xy
        - 4 * np.roll(xy, -1, axis=0)
        + np.roll(xy, -2, axis=0)
    )
    chord = np.roll(xy, -2, axis=0) - np.roll(xy, 2, axis=0)
    length = np.linalg.norm(chord, axis=1)
    across = (d4[:, 0] * chord[:, 1] - d4[:, 1] * chord[:, 0]) / np.maximum(length, 1e-300)
    return float(_MAD * np.median(np.abs(across)) / _FOURTH_DIFFERENCE_GAIN)


def noise_model(xy: np.ndarray) -> NoiseModel:
    """The `NoiseModel` of a closed polyline (N, 2), N >= 5, distinct neighbouring samples."""
    spacing = float(np.median(np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1)))
    sigma = fourth_difference_noise(xy)
    extent = float(np.ptp(xy, axis=0).max())
    floor, cap = STRAIGHT_TOLERANCE * extent, TOLERANCE_SPACINGS * spacing
    tolerance = max(min(TOLERANCE_SIGMAS * sigma, cap), floor)
    reach = max(min(NOISE_REACH_SIGMAS * sigma, cap), floor)
    return NoiseModel(spacing, sigma, extent, tolerance, reach, bool(sigma > NOISY_SIGMA * spacing))
