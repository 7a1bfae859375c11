"""Benchmark section `grasps`: whole planar planning, contour points -> ranked grasps.

For 500-point outlines (smooth shapes, and polygons sampled evenly along their sides, whose
corners the default fit keeps; ``NAME:vertices`` rows sample the same polygon with its
vertices among the samples, where the corner fit makes every side exactly straight):
`Contour.fit`, then `find_grasps` with a parallel-jaw gripper on A
only (target <= 5 ms) and with the symmetry set S as well (target <= 50 ms). Medians of
wall time, with the fit, the A set and the S set alone, measured side by side in one run;
the planning columns also give the median process CPU time, which a loaded machine
inflates less (a few-millisecond job is often preempted there).
"""

from __future__ import annotations

import os

import numpy as np

from symgrasp.bench.timing import median_cpu_seconds, median_seconds
from symgrasp.planner import shapes
from symgrasp.planner.bspline import Contour
from symgrasp.planner.grasps import default_antisymmetry, find_grasps
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.symmetry import symmetry_set

POINTS = 500
GRIPPER = ParallelJawGripper(jaw_thickness=0.08, jaw_depth=0.5, max_opening=2.6, clearance=0.05)
POLYGONS = ("l_shape", "t_shape", "u_shape", "cross")  # resampled to POINTS along the sides
COLUMNS = ("fit", "A set", "S set", "plan A", "(cpu)", "plan A+S", "(cpu)")


def run(quick: bool) -> None:
    names = (
        ("egg", "smile", "l_shape")
        if quick
        else (
            *("egg", "ellipse", "smile", "kidney", "cookie_cutter_bell", *POLYGONS),
            *(f"{name}:vertices" for name in POLYGONS),
        )
    )
    repeats = 5 if quick else 21
    load = os.getloadavg()[0]
    print(f"planar planning, {POINTS}-point outlines, medians of {repeats} [ms]")
    print(f"(1-minute load average {load:.1f} on {os.cpu_count()} CPUs: times scale with it)")
    print(f"{'outline':20s}" + "".join(f"{c:>10s}" for c in COLUMNS) + f"{'grasps':>8s}")
    cpu = {}  # plan A's CPU median per outline [s]
    for name in names:
        times, count = _measure(_outline(name), repeats)
        cpu[name] = times[COLUMNS.index("(cpu)")]
        print(f"{name:20s}" + "".join(f"{1e3 * t:10.2f}" for t in times) + f"{count:8d}")
    print("targets: plan A <= 5 ms (parallel jaws, A only), plan A+S <= 50 ms")
    _polygon_summary(cpu)


def _polygon_summary(cpu: dict[str, float]) -> None:
    """Plan A's CPU medians on the polygons (this run's), with their vertices among the
    samples and evenly sampled, side by side: the ratio of the two (target <= 2), and of
    each to the egg's."""
    rows = [name for name in POLYGONS if f"{name}:vertices" in cpu and name in cpu]
    if not rows or "egg" not in cpu:
        return
    print("polygons, plan A CPU medians [ms] (target: vertices <= 5, evenly <= 2 x vertices)")
    header = ("vertices", "evenly", "even/vert", "vert/egg", "even/egg")
    print(f"{'polygon':12s}" + "".join(f"{h:>10s}" for h in header))
    for name in rows:
        vertices, evenly = cpu[f"{name}:vertices"], cpu[name]
        values = (1e3 * vertices, 1e3 * evenly, evenly / vertices)
        values += (vertices / cpu["egg"], evenly / cpu["egg"])
        print(f"{name:12s}" + "".join(f"{v:10.2f}" for v in values))


def _outline(name: str) -> np.ndarray:
    """POINTS samples of a smooth shape, or of a polygon evenly along its perimeter (with
    its vertices among them for ``NAME:vertices``)."""
    polygon, _, vertices = name.partition(":")
    if polygon not in POLYGONS:
        return getattr(shapes, name)(POINTS)
    ring = getattr(shapes, polygon)()
    ring = np.vstack([ring, ring[:1]])
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(ring, axis=0), axis=1))]
    t = np.linspace(0.0, s[-1], POINTS, endpoint=False)
    if vertices:
        between = (np.arange(POINTS - len(s) + 1) + 0.5) * s[-1] / (POINTS - len(s) + 1)
        t = np.sort(np.r_[s[:-1], between])
    return np.c_[np.interp(t, s, ring[:, 0]), np.interp(t, s, ring[:, 1])]


def _measure(points: np.ndarray, repeats: int) -> tuple[list[float], int]:
    contour = Contour.fit(points)

    def plan_a() -> None:
        find_grasps(Contour.fit(points), GRIPPER)

    def plan_as() -> None:
        find_grasps(Contour.fit(points), GRIPPER, include_symmetric=True)

    times = [
        median_seconds(lambda: Contour.fit(points), repeats),
        median_seconds(lambda: default_antisymmetry(contour), repeats),
        median_seconds(lambda: symmetry_set(contour), repeats),
        median_seconds(plan_a, repeats),
        median_cpu_seconds(plan_a, repeats),
        median_seconds(plan_as, repeats),
        median_cpu_seconds(plan_as, repeats),
    ]
    return times, len(find_grasps(contour, GRIPPER))
