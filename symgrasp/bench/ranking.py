"""Benchmark section `ranking`: planning time of the lifting ranking against the paper's.

On the exact outline of every built-in extrusion (metres, as the episode sees its world
contour), with the robot's gripper and mu 0.5: the time of planner ``symmetry`` (the
optimal grasps ranked by `symgrasp.planner.quality.rank_by_weight`, with the A-sample fallback)
and of planner ``paper`` (the same grasps in the paper's order), called in turn in each
round (`timing.interleaved_medians`), and their ratio (target: symmetry within 20 % of
paper). Both include the contour fit.
"""

from __future__ import annotations

import statistics

from symgrasp.bench.timing import interleaved_medians
from symgrasp.planner.bspline import Contour
from symgrasp.sim.compose import build_scene
from symgrasp.sim.objects import list_objects, load_object
from symgrasp.sim.robot import gripper_from_model
from symgrasp.tasks.planners import ranking

MU = 0.5


def run(quick: bool) -> None:
    gripper = gripper_from_model(build_scene([], mu=MU, seed=0).model)
    names = [n for n in list_objects() if load_object(n).outline is not None]
    if quick:
        names = names[:6]
    repeats = 3 if quick else 5
    planners = {"symmetry": ranking("symmetry", 0), "paper": ranking("paper", 0)}
    print(f"planning time, world contour -> ranked grasps, mu {MU}, medians of {repeats} [ms]")
    print(f"{'outline':20s}{'symmetry':>10s}{'paper':>10s}{'ratio':>8s}{'grasps':>8s}")
    ratios, totals = [], {"symmetry": 0.0, "paper": 0.0}
    for name in names:
        outline = load_object(name).outline
        fns = {p: _planning(rank, outline, gripper) for p, rank in planners.items()}
        times = interleaved_medians(fns, repeats)
        ratio = times["symmetry"] / times["paper"]
        ratios.append(ratio)
        for p in totals:
            totals[p] += times[p]
        count = len(planners["symmetry"](Contour.fit(outline), gripper, MU))
        print(
            f"{name:20s}{1e3 * times['symmetry']:10.1f}{1e3 * times['paper']:10.1f}"
            f"{ratio:8.2f}{count:8d}"
        )
    print(
        f"symmetry / paper: median ratio {statistics.median(ratios):.2f} over {len(names)} "
        f"outlines (min {min(ratios):.2f}, max {max(ratios):.2f}); summed times "
        f"{1e3 * totals['symmetry']:.0f} / {1e3 * totals['paper']:.0f} ms = "
        f"{totals['symmetry'] / totals['paper']:.2f} (target <= 1.20)"
    )


def _planning(rank, outline, gripper):
    """One planning call: fit the outline (N, 2) [m], rank its grasps."""
    return lambda: rank(Contour.fit(outline), gripper, MU)
