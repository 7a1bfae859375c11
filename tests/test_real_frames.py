"""Real RGB-D frames (tests/data/real, sources and licences in its README): every file is
described there, the plane fits with a small residual, and (slow) the objects a person
sees are found, with depth and, on the totes, with colour alone."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from symgrasp.planner.depth_image import read_depth
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.intrinsics import parse_intrinsics
from symgrasp.planner.pipeline import plan_image
from symgrasp.planner.rgbd import plan_rgbd
from symgrasp.planner.support_plane import fit_support_plane

REAL = Path(__file__).parent / "data" / "real"
JAWS_M = ParallelJawGripper(jaw_thickness=0.015, jaw_depth=0.025, max_opening=0.1, clearance=0.003)
# frame -> (largest plane RMS residual [m], centroids (u, v) [px] of objects a person sees)
EXPECTED = {
    "arc_tote_0": (0.007, [(310, 313), (390, 253)]),  # the flashlight, the whisk's handle
    "arc_tote_1": (0.007, [(315, 212)]),  # the flashlight
    "pcl_floor_bottles": (0.003, [(140, 223), (279, 144), (449, 172)]),  # the three bottles
    "pcl_floor_laptop": (0.003, [(257, 227)]),  # the laptop
}
CENTROID_TOLERANCE_PX = 25.0


def _frame(name):
    meta = json.loads((REAL / f"{name}.intrinsics.json").read_text())
    color = cv2.cvtColor(cv2.imread(str(REAL / f"{name}.color.png")), cv2.COLOR_BGR2RGB)
    depth = read_depth(REAL / f"{name}.depth.png", meta["depth_scale"])
    return color, depth, parse_intrinsics(str(REAL / f"{name}.intrinsics.json"))


def test_every_file_is_described_and_small():
    readme = (REAL / "README.md").read_text()
    files = sorted(p for p in REAL.iterdir() if p.name != "README.md")
    assert sum(p.stat().st_size for p in files) < 5e6
    for path in files:
        stem = path.name.split(".")[0]
        assert stem in readme or path.name in readme, path.name
    assert "Apache License 2.0" in readme and "BSD 3-Clause" in readme
    assert "33c02ba97097d7a3109736da47f7ded0fc8f19ff" in readme
    assert "1fdb03883eab28f642e938d9bf4d317903212cb4" in readme
    for name in EXPECTED:
        color, depth, intrinsics = _frame(name)
        assert color.shape == (480, 640, 3) and depth.shape == (480, 640)
        assert 0.3 < np.nanmedian(depth) < 3.0 and intrinsics.fx > 400


def test_the_tote_floor_is_a_plane_within_its_noise():
    _, depth, k = _frame("arc_tote_0")
    points = k.backproject(depth)[::6, ::6].reshape(-1, 3)
    plane = fit_support_plane(points, seed=0)
    assert plane.residual_m < EXPECTED["arc_tote_0"][0] and plane.inlier_fraction > 0.4
    assert plane.offset_m == pytest.approx(0.69, abs=0.02)  # the camera 69 cm over the tote


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_the_objects_are_found(name):
    color, depth, k = _frame(name)
    residual, centroids = EXPECTED[name]
    plan = plan_rgbd(color, depth, k, gripper=JAWS_M, all_objects=True)
    assert plan.plane.residual_m < residual
    whole = [o for o in plan.objects if not o.plan.partly_visible]
    found = np.array([o.plan.silhouette.centroid for o in whole])
    for c in centroids:
        assert np.min(np.linalg.norm(found - c, axis=1)) < CENTROID_TOLERANCE_PX, c
    for obj in whole:
        assert 0.0 < obj.height_m < 0.4
        for m in obj.metric:
            assert np.all(np.isfinite(m.center_opt)) and m.width_m > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["arc_tote_0", "arc_tote_1"])
def test_colour_alone_finds_the_flashlight_in_the_tote(name):
    color, _, _ = _frame(name)
    result = plan_image(color, all_objects=True)
    assert result.method == "support"
    found = np.array([o.silhouette.centroid for o in result.objects])
    flashlight = EXPECTED[name][1][0]
    assert np.min(np.linalg.norm(found - flashlight, axis=1)) < CENTROID_TOLERANCE_PX
