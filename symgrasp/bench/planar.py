"""Benchmark section `planar`: fast anti-symmetry set (paper 7.1) against the N x N grid.

For each contour, span count L and sample count N, the fast set and the brute-force
reference are timed side by side on the same fitted contour (median wall time, and median
process CPU time, which a loaded machine disturbs less), and their agreement is measured
both ways in grid steps h = length / N (see `reference_distances`), with the exactness of
each method's points as the largest residual |a| = |n(s1) . t(s2)|. Then the cusp census
of appendix B over random convex curves. Nothing is asserted.
"""

from __future__ import annotations

import os

import numpy as np

from symgrasp.bench.timing import median_cpu_seconds, median_seconds
from symgrasp.planner import shapes
from symgrasp.planner.antisymmetry import AntiSymmetrySet, antisymmetry_set
from symgrasp.planner.antisymmetry_brute import (
    antisymmetry_points_brute,
    cusp_census,
    reference_distances,
)
from symgrasp.planner.bspline import Contour

# the paper's generic egg (convex), a kidney (smooth, one concavity) and the bell-shaped
# cookie cutter (flat base and rim: near-straight spans make A large, the hard case)
CONTOURS = ("egg", "kidney", "cookie_cutter_bell")
OUTLINE_POINTS = 2000


def _measure(
    contour: Contour, n: int, fast_repeats: int, brute_repeats: int
) -> tuple[list[float], AntiSymmetrySet, np.ndarray]:
    """Wall and CPU medians [s] of the fast set and the reference, and their outputs."""
    result: dict[str, object] = {}

    def fast() -> None:
        result["fast"] = antisymmetry_set(contour, n)

    def brute() -> None:
        result["brute"] = antisymmetry_points_brute(contour, n)

    times = [
        median_seconds(fast, fast_repeats),
        median_seconds(brute, brute_repeats, warmup=0),
        median_cpu_seconds(fast, fast_repeats),
        median_cpu_seconds(brute, brute_repeats, warmup=0),
    ]
    return times, result["fast"], result["brute"]


def _residual(contour: Contour, points_s: np.ndarray) -> float:
    """Largest |a(s1, s2)| = |n(s1) . t(s2)| over points of A: how exact they are."""
    if len(points_s) == 0:
        return float("nan")
    n1 = contour.normal(contour.param(points_s[:, 0]))
    t2 = contour.tangent(contour.param(points_s[:, 1]))
    return float(np.abs(np.sum(n1 * t2, axis=1)).max())


def run(quick: bool) -> None:
    sizes = (1024, 4096) if quick else (1024, 2048, 4096, 8192)
    span_counts = (32,) if quick else (16, 32, 64)
    fast_repeats = 9 if quick else 21
    brute_calls = "1 brute call" if quick else "3 brute calls (1 at N = 8192)"
    print(
        f"fast A (paper 7.1) vs N x N brute force: median [ms] of {fast_repeats} fast and "
        f"{brute_calls}, wall and process CPU time; "
        f"1-minute load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs"
    )
    print(
        f"{'contour':<20}{'L':>4}{'N':>6}{'fast':>8}{'brute':>9}{'ratio':>7}"
        f"{'fast cpu':>10}{'brute cpu':>10}{'ratio':>7}{'points':>8}"
        f"{'ref->fast [h]':>15}{'fast->ref [h]':>15}{'|a| fast':>10}{'|a| brute':>10}"
    )
    for name in CONTOURS:
        points = getattr(shapes, name)(OUTLINE_POINTS)
        for n_spans in span_counts:
            contour = Contour.fit(points, n_spans=n_spans)
            for n in sizes:
                brute_repeats = 1 if quick or n > 4096 else 3
                times, aset, reference = _measure(contour, n, fast_repeats, brute_repeats)
                fast, brute, fast_cpu, brute_cpu = (1e3 * t for t in times)
                to_fast, to_reference = reference_distances(aset, reference, n)
                print(
                    f"{name:<20}{n_spans:>4}{n:>6}{fast:>8.2f}{brute:>9.1f}{brute / fast:>7.1f}"
                    f"{fast_cpu:>10.2f}{brute_cpu:>10.1f}{brute_cpu / fast_cpu:>7.1f}"
                    f"{len(aset.points_s()):>8}{to_fast:>15.3f}{to_reference:>15.3f}"
                    f"{_residual(contour, aset.points_s()):>10.1e}"
                    f"{_residual(contour, reference):>10.1e}"
                )
    n_curves = 20 if quick else 100
    histogram = cusp_census(n_curves=n_curves, seed=0, n_samples=1024)
    odd = all(count % 2 == 1 for count in histogram)
    print(f"cusps of A over {n_curves} random convex curves (count: curves): {histogram}")
    print(f"every count odd: {odd}")
