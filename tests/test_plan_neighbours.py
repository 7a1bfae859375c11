"""Clutter without depth: with ``all_objects`` and jaws, `plan_image` judges each object's
grasps among the other objects' outlines as the clearing robot does."""

import numpy as np

from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.pipeline import plan_image
from symgrasp.sim import synthetic as syn

JAWS_PX = ParallelJawGripper(jaw_thickness=10, jaw_depth=30, max_opening=300, clearance=3)


def test_a_neighbour_blocks_the_jaws_that_would_hit_it():
    # a disc with a bar 15 px to its right: the jaws closing left-right meet the bar
    disc = syn.ellipse_outline((260.0, 240.0), (60.0, 60.0), 0.0)
    bar = np.array([[335.0, 140.0], [365.0, 140.0], [365.0, 340.0], [335.0, 340.0]])
    image = syn.render([disc, bar], [(40, 90, 210), (200, 60, 40)], seed=2)
    alone = plan_image(image, gripper=JAWS_PX)
    every = plan_image(image, gripper=JAWS_PX, all_objects=True)
    (plan,) = [o for o in every.objects if abs(o.silhouette.centroid[0] - 260.0) < 5]
    assert alone.objects[0].index == plan.index
    blocked = [g for g in plan.grasps if g.reason.startswith("blocked by neighbour")]
    assert blocked and not any(
        g.reason.startswith("blocked by neighbour") for g in alone.objects[0].grasps
    )
    for g in blocked:
        assert abs(np.cos(g.angle)) > 0.5  # closing left-right, towards the bar
    best = plan.grasps[0]
    assert best.accessible and abs(np.sin(best.angle)) > 0.8  # up-down clears the bar
    # the contacts stay in step with their grasps after the re-ranking
    for g, contacts in zip(plan.grasps, plan.contacts_px, strict=True):
        np.testing.assert_allclose(contacts, [g.p1, g.p2])
