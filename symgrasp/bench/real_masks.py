"""Benchmark section `real_masks`: the outline fit on masks of real depth-camera frames,
each accessible grasp checked against the mask's own boundary, before and after corners
were decided at the noise's scale (issue 19, part 1).

The masks: every fully visible object the RGB-D path finds in the real frames of
tests/data/real (`symgrasp.planner.rgbd_objects.find_rgbd_objects`; sources and licences
in that folder's README), drawn white on black at 640 x 480 and planned as an image by
`plan_image` with 8 x 24 px jaws, as a user with a segmentation mask would. "Before" is the
fit of `symgrasp.bench.outlines.BASELINE_COMMIT` (one-sample corners, no raw-boundary
audit), "after" the working tree.

The check reads only the mask (`check_on_mask`), never the planner: the boundary is the
mask's pixel chain (`cv2.findContours`, pixel centres, so the true edge lies within half a
pixel); a contact passes within `CONTACT_TOL_PX` of it; the boundary's normals are the
gradient of the mask blurred by `NORMAL_SIGMA_PX` (the raster's staircase averages out, a
real side's slope does not), taken at the chain points within `CONTACT_TOL_PX` of the
contact's nearest one, and the grasp's claimed ``mu_required`` must lie within `MU_TOL` of
the range of |tan a| those normals need against the closing chord (as
`symgrasp.bench.mask_truth.check_grasp` takes the range of the true normals near a
contact). It is a rough instrument: on the synthetic masks of
`symgrasp.bench.noisy_masks` (seeds 0-59, the tuning range), whose analytic truth is
known, its verdict agreed with `check_grasp`'s on 199 of 255 accessible grasps (it failed
26 that the truth passes and passed 30 that the truth fails). Printed per frame: masks,
accessible grasps, the share passing, and the masks whose every accessible grasp passes.
Nothing is asserted. Run ``python -m symgrasp.bench.real_masks``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np

from symgrasp.bench.outlines import JAWS_PX, baseline_fit
from symgrasp.planner.depth_image import read_depth
from symgrasp.planner.errors import SymgraspError
from symgrasp.planner.intrinsics import parse_intrinsics
from symgrasp.planner.rgbd_objects import RGBDConfig, find_rgbd_objects

REAL = Path(__file__).resolve().parents[2] / "tests" / "data" / "real"
FRAMES = ("arc_tote_0", "arc_tote_1", "pcl_floor_bottles", "pcl_floor_laptop")
CONTACT_TOL_PX = 2.0  # a contact within this of the mask's boundary chain [px]
MU_TOL = 0.1  # the claimed mu_required within this of what the boundary needs
NORMAL_SIGMA_PX = 3.0  # the mask blurred by this gives the boundary's normals [px]


class MaskCheck(NamedTuple):
    """One accessible grasp checked against its mask: contact distances [px], the friction
    the boundary needs and the grasp claims, and the verdict."""

    distance_px: tuple[float, float]
    mu_needed: float
    mu_claimed: float
    passed: bool


def real_masks() -> list[tuple[str, np.ndarray]]:
    """(frame name, mask (480, 640) bool) of every fully visible object of the real frames."""
    out = []
    for name in FRAMES:
        meta = json.loads((REAL / f"{name}.intrinsics.json").read_text())
        color = cv2.cvtColor(cv2.imread(str(REAL / f"{name}.color.png")), cv2.COLOR_BGR2RGB)
        depth = read_depth(REAL / f"{name}.depth.png", meta["depth_scale"])
        camera = parse_intrinsics(str(REAL / f"{name}.intrinsics.json"))
        scene = find_rgbd_objects(color, depth, camera, RGBDConfig())
        out += [(name, sil.mask) for sil in scene.silhouettes if not sil.touches_border]
    return out


def check_on_mask(mask: np.ndarray, p1, p2, mu_required: float) -> MaskCheck:
    """A grasp's contacts p1, p2 (u, v) [px] and claimed friction against the mask's own
    boundary (module doc)."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    chain = max(contours, key=len).reshape(-1, 2).astype(float)
    soft = cv2.GaussianBlur(mask.astype(np.float32), (0, 0), NORMAL_SIGMA_PX)
    grad_u = cv2.Sobel(soft, cv2.CV_32F, 1, 0, ksize=3)
    grad_v = cv2.Sobel(soft, cv2.CV_32F, 0, 1, ksize=3)
    p = np.array([p1, p2], dtype=float)
    chord = (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
    distance, needed = [], []
    for q in p:
        gap = np.linalg.norm(chain - q, axis=1)
        distance.append(float(gap.min()))
        near = chain[gap <= gap.min() + CONTACT_TOL_PX].astype(int)  # the contact's reach
        normal = np.column_stack([grad_u[near[:, 1], near[:, 0]], grad_v[near[:, 1], near[:, 0]]])
        cos_a = np.abs(normal @ chord) / np.maximum(np.linalg.norm(normal, axis=1), 1e-12)
        tan_a = np.sqrt(np.maximum(1.0 - cos_a**2, 0.0)) / np.maximum(cos_a, 1e-9)
        needed.append(tan_a)
    # the least the boundary needs within each contact's reach, and the most (as the
    # analytic check takes the range of the true normals near a contact)
    low = max(float(t.min()) for t in needed)
    high = max(float(t.max()) for t in needed)
    ok = max(distance) <= CONTACT_TOL_PX and low - MU_TOL <= mu_required <= high + MU_TOL
    return MaskCheck((distance[0], distance[1]), low, float(mu_required), bool(ok))


def scores(masks: list[tuple[str, np.ndarray]]) -> dict[str, tuple[int, int, int, int]]:
    """Per frame: (masks, accessible grasps, grasps passing, masks all passing), with the
    planner as it is patched now."""
    from symgrasp.planner.pipeline import plan_image

    out: dict[str, list[int]] = {}
    for name, mask in masks:
        row = out.setdefault(name, [0, 0, 0, 0])
        image = np.where(mask[..., None], 255, 0).astype(np.uint8).repeat(3, axis=2)
        try:
            planned = plan_image(image, gripper=JAWS_PX).objects[0].grasps
            grasps = [g for g in planned if g.accessible]
        except SymgraspError:
            grasps = []
        passed = [check_on_mask(mask, g.p1, g.p2, g.mu_required).passed for g in grasps]
        row[0] += 1
        row[1] += len(grasps)
        row[2] += sum(passed)
        row[3] += bool(passed) and all(passed)
    return {k: tuple(v) for k, v in out.items()}


def run(quick: bool = False) -> None:
    """Print the section's table (before and after, side by side); ``quick`` changes
    nothing (eight masks)."""
    masks = real_masks()
    with baseline_fit():
        before = scores(masks)
    after = scores(masks)
    print(f"# real_masks: {len(masks)} object masks of {len(FRAMES)} real frames")
    print("frame | masks | before: grasps, passing, masks all passing | after: the same")
    total = np.zeros((2, 4), dtype=int)
    for name in before:
        b, a = before[name], after[name]
        total += [b, a]
        print(f"{name} | {b[0]} | {b[1]}, {b[2]}, {b[3]} | {a[1]}, {a[2]}, {a[3]}")
    (n, gb, pb, mb), (_, ga, pa, ma) = total
    print(f"all | {n} | {gb}, {pb} ({pb / max(gb, 1):.0%}), {mb}/{n} | "
          f"{ga}, {pa} ({pa / max(ga, 1):.0%}), {ma}/{n}")  # fmt: skip


if __name__ == "__main__":
    run()
