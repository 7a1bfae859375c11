"""Benchmark section `outlines`: the outline fit on noisy masks and drawn polygons, before
and after corners were decided at the noise's scale (issue 19, part 1).

"Before" is the fit of `BASELINE_COMMIT` (`symgrasp.planner.corner_fit`, `spline_fit` and
`flat_stretch` as they were: a corner wherever one sample turns by 30 degrees), loaded from
git and patched in for the run, without the raw-boundary audit that came later
(`baseline_fit`); "after" is the working tree. Side by side:

- synthetic masks (`symgrasp.bench.noisy_masks.noisy_mask`; seeds 0-999 are the range the
  fit was tuned on, 1000-1999 held out): planned by `plan_image` with 8 x 24 px jaws, each
  accessible grasp checked against the analytic truth
  (`symgrasp.bench.mask_truth.check_grasp`: contacts within 1 px of the true boundary,
  mu_required within 0.05 of what it needs there), at 110 to 380 px and small (30 to
  110 px, `symgrasp.bench.noisy_masks.SMALL_SIZES_PX`). Printed: the fraction of masks whose
  every accessible grasp passes, whose top grasp and top three pass, the mean number of
  grasps and the mean planning time;
- anti-aliased polygons (`polygon_drawing`, 9 shapes x 12 seeds): the fraction planned
  with exactly one type 1 grasp across each pair of facing parallel sides (contacts more
  than 4 px from a vertex, within 1.5 px of a side: cv2's anti-aliasing grows a polygon
  by about 0.7 px), and the mean number of grasps;
- noisy closed curves (tests/test_grasps.py's, noise 0.02 on a unit-size curve, 300
  samples, seeds 0-4): grasps and seconds.

Nothing is asserted. Run ``python -m symgrasp.bench.outlines [--quick]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
import types
from contextlib import contextmanager
from pathlib import Path
from typing import NamedTuple

import numpy as np

from symgrasp.bench.mask_truth import check_grasp
from symgrasp.bench.noisy_masks import (
    SIZES_PX,
    SMALL_SIZES_PX,
    facing_side_middles,
    noisy_mask,
    polygon_drawing,
)
from symgrasp.planner.errors import SymgraspError
from symgrasp.planner.gripper import ParallelJawGripper

BASELINE_COMMIT = "27bfcdc"  # the fit before issue 19 (one-sample corners)
TUNING_SEEDS = range(0, 1000)
HELD_OUT_SEEDS = range(1000, 2000)
JAWS_PX = ParallelJawGripper(jaw_thickness=8.0, jaw_depth=24.0, max_opening=500.0, clearance=4.0)
DRAWN = ("octagon", "rectangle", "square", "hexagon", "trapezoid", "l_shape", "t_shape",
         "u_shape", "cross")  # fmt: skip


@contextmanager
def baseline_fit(commit: str = BASELINE_COMMIT):
    """Plan with the outline fit of ``commit`` while inside: its corner_fit, spline_fit
    and flat_stretch, compiled from ``git show`` and patched into the planner, and no
    raw-boundary audit (`symgrasp.planner.boundary_confirm`, which came after)."""
    import symgrasp.planner.bspline as bspline
    import symgrasp.planner.grasps as grasps
    import symgrasp.planner.pipeline as pipeline

    root = Path(__file__).resolve().parents[2]

    def source(path: str) -> str:
        command = ["git", "-C", str(root), "show", f"{commit}:{path}"]
        return subprocess.run(command, capture_output=True, text=True, check=True).stdout

    modules = {}
    for name in ("corner_fit", "spline_fit", "flat_stretch"):
        module = types.ModuleType(f"_baseline_{name}")
        text = source(f"planner/{name}.py").replace(
            "from symgrasp.planner.corner_fit import", "from _baseline_corner_fit import"
        )
        sys.modules[module.__name__] = module
        exec(compile(text, f"{commit}:planner/{name}.py", "exec"), module.__dict__)
        modules[name] = module
    flat_names = ("centre_on_flat_stretches", "on_straight_side_pairs", "straight_side_pairs")
    saved = (bspline.fit_control_points, {n: getattr(grasps, n) for n in flat_names})
    bspline.fit_control_points = modules["spline_fit"].fit_control_points
    for n in flat_names:
        setattr(grasps, n, getattr(modules["flat_stretch"], n))
    centre = modules["flat_stretch"].centre_on_flat_stretches  # (grasps, centred: bool)

    def centre_as_pairs(contour, u):  # as now: each centred grasp its own stretch pair
        moved, flat = centre(contour, u)
        return moved, np.where(flat, np.arange(len(flat)), -1)

    grasps.centre_on_flat_stretches = centre_as_pairs
    audit = pipeline.confirmed_order
    pipeline.confirmed_order = lambda found, contacts, *_: (found, np.arange(len(found)))
    try:
        yield
    finally:
        pipeline.confirmed_order = audit
        bspline.fit_control_points = saved[0]
        for n, function in saved[1].items():
            setattr(grasps, n, function)
        for module in modules.values():
            sys.modules.pop(module.__name__, None)


class MaskScores(NamedTuple):
    """Scores over a set of synthetic masks (fractions of the masks)."""

    masks: int
    every_grasp: float  # every accessible grasp passes the check (and there is one)
    top1: float  # the first accessible grasp passes
    top3: float  # the first three accessible grasps pass
    no_grasp: float  # no accessible grasp at all
    grasps: float  # mean number of grasps
    seconds: float  # mean planning time [s]


def mask_scores(seeds, sizes_px: tuple[float, float] = SIZES_PX) -> MaskScores:
    """`MaskScores` of the masks of ``seeds`` (extents drawn from ``sizes_px``) with the
    planner as it is patched now."""
    from symgrasp.planner.pipeline import plan_image

    every = top1 = top3 = none = 0
    counts, seconds = [], []
    for seed in seeds:
        mask = noisy_mask(seed, sizes_px=sizes_px)
        start = time.perf_counter()
        try:
            plan = plan_image(mask.image, gripper=JAWS_PX, grasp_mode="external")
            grasps = plan.objects[0].grasps
        except SymgraspError:
            grasps = ()
        seconds.append(time.perf_counter() - start)
        counts.append(len(grasps))
        passed = [
            check_grasp(mask.truth, g.p1, g.p2, g.mu_required).passed
            for g in grasps
            if g.accessible
        ]
        none += not passed
        every += bool(passed) and all(passed)
        top1 += bool(passed) and passed[0]
        top3 += bool(passed) and all(passed[:3])
    n = len(counts)
    return MaskScores(n, every / n, top1 / n, top3 / n, none / n, float(np.mean(counts)),
                      float(np.mean(seconds)))  # fmt: skip


def _on_a_side(vertices: np.ndarray, p: np.ndarray) -> bool:
    if np.linalg.norm(vertices - p, axis=1).min() < 4.0:
        return False
    edges = np.roll(vertices, -1, axis=0) - vertices
    t = np.clip(np.sum((p - vertices) * edges, axis=1) / np.sum(edges**2, axis=1), 0, 1)
    return bool(np.linalg.norm(vertices + t[:, None] * edges - p, axis=1).min() < 1.5)


def drawing_scores(seeds=range(12)) -> tuple[float, float]:
    """Over `DRAWN` x ``seeds``: the fraction planned with exactly one type 1 grasp across
    each pair of facing parallel sides, and the mean number of grasps."""
    from symgrasp.planner.pipeline import plan_image

    right, counts = 0, []
    for name in DRAWN:
        for seed in seeds:
            image, vertices = polygon_drawing(name, seed)
            grasps = plan_image(image).objects[0].grasps
            across = [
                g for g in grasps
                if g.kind == "1" and g.compressive
                and _on_a_side(vertices, g.p1) and _on_a_side(vertices, g.p2)
            ]  # fmt: skip
            right += len(across) == len(facing_side_middles(vertices))
            counts.append(len(grasps))
    return right / len(counts), float(np.mean(counts))


def noisy_curve_scores(noise: float = 0.02, seeds=range(5)) -> tuple[float, float]:
    """Mean grasps and seconds of tests/test_grasps.py's noisy closed curves."""
    from symgrasp.planner.bspline import Contour
    from symgrasp.planner.grasps import find_grasps

    pads = ParallelJawGripper(jaw_thickness=0.1, jaw_depth=0.5, max_opening=3.0, clearance=0.05)
    counts, seconds = [], []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
        harmonics = rng.normal(0, 0.15, (2, 4)) / np.arange(1, 5)
        k = np.arange(1, 5)
        r = 1 + harmonics[0] @ np.cos(np.outer(k, t)) + harmonics[1] @ np.sin(np.outer(k, t))
        points = np.column_stack([r * np.cos(t), r * np.sin(t)]) + rng.normal(0, noise, (300, 2))
        start = time.perf_counter()
        grasps = find_grasps(Contour.fit(points), pads, include_symmetric=True)
        seconds.append(time.perf_counter() - start)
        counts.append(len(grasps))
    return float(np.mean(counts)), float(np.mean(seconds))


def _measure(quick: bool) -> dict[str, tuple]:
    tuning = TUNING_SEEDS[:100] if quick else TUNING_SEEDS
    held_out = HELD_OUT_SEEDS[:100] if quick else HELD_OUT_SEEDS
    drawn = range(4) if quick else range(12)
    return {
        f"masks, seeds {tuning.start}-{tuning.stop - 1} (tuning)": mask_scores(tuning),
        f"masks, seeds {held_out.start}-{held_out.stop - 1} (held out)": mask_scores(held_out),
        f"small masks, seeds {tuning.start}-{tuning.stop - 1} (tuning)": mask_scores(
            tuning, SMALL_SIZES_PX
        ),
        f"small masks, seeds {held_out.start}-{held_out.stop - 1} (held out)": mask_scores(
            held_out, SMALL_SIZES_PX
        ),
        "drawn polygons": drawing_scores(drawn),
        "noisy closed curves": noisy_curve_scores(),
    }


def run(quick: bool) -> None:
    """Print the before / after figures (module doc)."""
    with baseline_fit():
        before = _measure(quick)
    after = _measure(quick)
    for (name, b), a in zip(before.items(), after.values(), strict=True):
        print(f"-- {name}")
        if isinstance(b, MaskScores):
            print(f"   {'':8} every grasp  top 1  top 3  none  grasps  s/plan   (of {b.masks})")
            for label, s in (("before", b), ("after", a)):
                print(f"   {label:8} {s.every_grasp:11.3f} {s.top1:6.3f} {s.top3:6.3f} "
                      f"{s.no_grasp:5.2f} {s.grasps:7.1f} {s.seconds:7.3f}")  # fmt: skip
        elif name == "drawn polygons":
            for label, s in (("before", b), ("after", a)):
                print(f"   {label:8} one grasp per facing pair {s[0]:.3f}, {s[1]:.1f} grasps")
        else:
            for label, s in (("before", b), ("after", a)):
                print(f"   {label:8} {s[0]:.1f} grasps, {s[1]:.3f} s")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 seeds per range")
    run(quick=parser.parse_args().quick)
