"""RGB-D planning in metres (`symgrasp.planner.rgbd`) on a ray-cast frame with exactly known
plane, objects and intrinsics (`symgrasp.sim.synthetic_depth`): the plane's normal and
offset, the objects' masks, a cylinder's width and grasp centre, a box's width, invalid
depth, and determinism.

Tolerances (the depth has 1 mm of noise; a pixel is about 1 mm at 0.6 m): plane normal
within 0.2 degrees and offset within 1 mm; mask IoU over 0.95; widths within 1.5 mm; the
grasp centre within 3 mm of the cylinder's axis at half its height.
"""

import cv2
import numpy as np
import pytest

from symgrasp.planner.errors import PlannerError
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.intrinsics import Intrinsics
from symgrasp.planner.rgbd import plan_rgbd
from symgrasp.sim.synthetic_depth import Box, Cylinder, PlaneScene, render_rgbd

JAWS_M = ParallelJawGripper(jaw_thickness=0.015, jaw_depth=0.025, max_opening=0.1, clearance=0.003)
CYLINDER = Cylinder((-0.09, -0.02), 0.025, 0.07)
BOX = Box((0.03, 0.05), (0.08, 0.04), 0.05, 0.4)
SCENE = PlaneScene(objects=(BOX, CYLINDER), tilt_deg=20.0, height_m=0.6)


@pytest.fixture(scope="module")
def frame():
    return render_rgbd(SCENE, noise_m=0.001, seed=1)


@pytest.fixture(scope="module")
def plan(frame):
    color, depth, _ = frame
    return plan_rgbd(color, depth, SCENE.intrinsics, gripper=JAWS_M, all_objects=True)


def _by_truth(plan, labels):
    """{truth index: object plan} by the best mask overlap."""
    out = {}
    for obj in plan.objects:
        mask = obj.plan.silhouette.material_mask
        ious = [(mask & (labels == k)).sum() / (mask | (labels == k)).sum() for k in (0, 1)]
        out[int(np.argmax(ious))] = (obj, max(ious))
    return out


def _true_point(obj, height):
    return (SCENE.T_cam_plane @ [*obj.centre, height, 1.0])[:3]


def test_the_plane_is_the_true_plane(plan):
    cos = float(plan.plane.normal_opt @ SCENE.normal_opt)
    assert np.degrees(np.arccos(min(cos, 1.0))) < 0.2
    assert plan.plane.offset_m == pytest.approx(SCENE.offset_m, abs=0.001)
    assert plan.plane.residual_m < 0.002 and plan.band_m < 0.006


def test_masks_width_and_centre(plan, frame):
    found = _by_truth(plan, frame[2])
    assert set(found) == {0, 1}
    assert all(iou > 0.95 for _, iou in found.values())
    cylinder, _ = found[1]
    best = cylinder.metric[0]
    assert cylinder.plan.grasps[0].accessible
    assert best.width_m == pytest.approx(2 * CYLINDER.radius, abs=0.0015)
    assert cylinder.height_m == pytest.approx(CYLINDER.height, abs=0.004)
    assert best.approach_depth_m == pytest.approx(CYLINDER.height / 2, abs=0.003)
    assert np.linalg.norm(best.center_opt - _true_point(CYLINDER, best.top_m / 2)) < 0.003
    assert abs(best.axis_opt @ SCENE.normal_opt) < 0.02 and np.linalg.norm(best.axis_opt) == (
        pytest.approx(1.0)
    )
    box, _ = found[0]
    assert box.metric[0].width_m == pytest.approx(BOX.size[1], abs=0.0015)
    # the pixel fields line up with the image: the contacts lie on the pixel outline
    for obj, _ in found.values():
        _, outline = obj.plan.contour.sample(2000)
        for p in obj.plan.contacts_px[:3].reshape(-1, 2):
            assert np.min(np.linalg.norm(outline - p, axis=1)) < 1.5


def test_invalid_depth_is_left_out(frame):
    color, depth, labels = frame
    broken = depth.copy()
    broken[20:60, 20:120] = 0.0  # a hole in the support
    cylinder = labels == 1
    every_third = np.arange(cylinder.sum()) % 3 == 0
    broken[cylinder] = np.where(every_third, np.nan, broken[cylinder])  # a speckled object
    box = (labels == 0).astype(np.uint8)
    shadow = (cv2.dilate(box, np.ones((13, 13), np.uint8)) > 0) & (labels < 0)
    rows = np.nonzero(box)[0]
    shadow[rows.mean().astype(int) :] = False  # a sensor's shadow along one side of the box
    broken[shadow] = np.inf
    plan = plan_rgbd(color, broken[..., None], SCENE.intrinsics, gripper=JAWS_M, all_objects=True)
    assert plan.plane.offset_m == pytest.approx(SCENE.offset_m, abs=0.001)
    found = _by_truth(plan, labels)
    assert all(iou > 0.93 for _, iou in found.values())
    assert found[1][0].metric[0].width_m == pytest.approx(2 * CYLINDER.radius, abs=0.0015)
    box_plan = found[0][0]
    pairs = zip(box_plan.plan.grasps, box_plan.metric, strict=True)
    widths = [m.width_m for g, m in pairs if g.accessible]
    assert min(widths) == pytest.approx(BOX.size[1], abs=0.002)
    with pytest.raises(PlannerError, match="no valid pixel"):
        plan_rgbd(color, np.zeros_like(depth), SCENE.intrinsics)
    with pytest.raises(PlannerError, match="registered"):
        plan_rgbd(color, depth[:-1], SCENE.intrinsics)


def test_seeded_and_deterministic(frame, plan):
    color, depth, _ = frame
    again = plan_rgbd(color, depth, SCENE.intrinsics, gripper=JAWS_M, all_objects=True)
    assert np.array_equal(again.plane.normal_opt, plan.plane.normal_opt)
    for a, b in zip(again.objects, plan.objects, strict=True):
        assert [m.width_m for m in a.metric] == [m.width_m for m in b.metric]


def test_a_flat_empty_table_has_no_object():
    small = PlaneScene(intrinsics=Intrinsics(150.0, 150.0, 79.5, 59.5), width=160, height=120)
    color, depth, _ = render_rgbd(small, noise_m=0.001)
    with pytest.raises(PlannerError, match="no object found in the RGB-D frame"):
        plan_rgbd(color, depth, (150.0, 150.0, 79.5, 59.5))
