"""Touching objects cut apart (planner.segmentation inside find_silhouettes): synthetic
images with exactly known outlines, and rendered scenes against the renderer's
segmentation."""

import cv2
import numpy as np
import pytest

from planner import shapes
from planner.segmentation import cut_apart, split_regions
from planner.silhouette import SilhouetteConfig, find_silhouettes
from sim import synthetic as syn

STYLE = syn.SceneStyle(noise_sigma=3.0, blur_sigma=0.7)
RED, BLUE, GREEN = (200.0, 60.0, 40.0), (40.0, 90.0, 210.0), (60.0, 180.0, 60.0)


def _placed(outline, scale, centre, angle=0.0):
    points = np.asarray(outline, float) - np.mean(outline, axis=0)
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, s], [-s, c]]) * scale + np.asarray(centre, float)


def _square(side, centre, angle=0.0):
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * side / 2
    edges = [np.linspace(corners[i], corners[(i + 1) % 4], 100, endpoint=False) for i in range(4)]
    return _placed(np.concatenate(edges), 1.0, centre, angle)


def _iou(a, b):
    return (a & b).sum() / (a | b).sum()


def _best_ious(outlines, colours):
    """Best IoU of each true outline with a silhouette, and the silhouettes."""
    image = syn.render(outlines, colours, STYLE)
    silhouettes = find_silhouettes(image)
    truths = [syn.coverage(o, 640, 480) > 0.5 for o in outlines]
    return [max(_iou(s.mask, t) for s in silhouettes) for t in truths], silhouettes


# Touching: the discs' and squares' outlines 0.3-0.5 px apart.
TOUCHING = {
    "discs, two colours": (
        [
            _placed(shapes.circle(600), 60, (250, 240)),
            _placed(shapes.circle(600), 60, (370.3, 240)),
        ],
        [RED, BLUE],
    ),
    "discs, one colour": (
        [
            _placed(shapes.circle(600), 60, (250, 240)),
            _placed(shapes.circle(600), 50, (360.3, 250)),
        ],
        [RED, RED],
    ),
    "squares side by side": ([_square(110, (250, 240)), _square(110, (360.5, 240))], [RED, GREEN]),
    "squares offset": ([_square(110, (250, 240)), _square(110, (360.5, 270))], [RED, BLUE]),
    "squares tilted": ([_square(100, (250, 240), 0.3), _square(90, (352, 262), 0.3)], [BLUE, RED]),
}


@pytest.mark.parametrize("name", sorted(TOUCHING))
def test_touching_objects_come_back_as_two_silhouettes(name):
    outlines, colours = TOUCHING[name]
    ious, silhouettes = _best_ious(outlines, colours)
    assert len(silhouettes) == 2
    assert min(ious) >= 0.95, ious


def test_without_segmentation_the_touching_pair_is_one_silhouette():
    outlines, colours = TOUCHING["discs, two colours"]
    image = syn.render(outlines, colours, STYLE)
    assert len(find_silhouettes(image, SilhouetteConfig(segmentation=None))) == 1


SINGLE = {
    "star": _placed(shapes.star(600), 90, (320, 240), 0.3),
    "smile": _placed(shapes.smile(600), 120, (320, 240), 0.3),
    "l_shape": _placed(shapes.l_shape(), 120, (320, 240), 0.3),
    "cross": _placed(shapes.cross(), 120, (320, 240), 0.3),
    "gear": _placed(shapes.gear(), 90, (320, 240), 0.3),
    "u_shape": _placed(shapes.u_shape(), 120, (320, 240), 1.0),
}


@pytest.mark.parametrize("name", sorted(SINGLE))
def test_a_single_non_convex_object_is_not_split(name):
    ious, silhouettes = _best_ious([SINGLE[name]], [RED])
    assert len(silhouettes) == 1
    assert ious[0] >= 0.97


def test_split_regions_labels_and_cut_apart_disconnects_them():
    outlines, colours = TOUCHING["squares side by side"]
    image = syn.render(outlines, colours, STYLE)
    mask = np.zeros((480, 640), bool)
    for o in outlines:
        mask |= syn.coverage(o, 640, 480) > 0.5
    mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    labels = split_regions(mask, cv2.GaussianBlur(image.astype(np.float32), (0, 0), 1.0))
    assert labels.max() == 2
    assert np.array_equal(labels > 0, mask > 0)  # every foreground pixel is labelled
    count, _ = cv2.connectedComponents(cut_apart(labels), connectivity=8)
    assert count - 1 == 2


def test_cut_apart_clears_only_contacts():
    labels = np.zeros((9, 12), np.int32)
    labels[2:7, 1:6], labels[2:7, 6:11] = 1, 2
    out = cut_apart(labels)
    assert out[2:7, 6].sum() == 0  # the column of label 2 touching label 1
    assert out[2:7, 1:6].all() and out[2:7, 7:11].all()


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        pytest.param(
            "cylinder_standing",
            marks=pytest.mark.xfail(
                strict=True,
                reason="measured IoU 0.936: the cut between the cylinders (side walls in "
                "view) misses their colour edge; open",
            ),
        ),
        "box",
    ],
)
def test_rendered_touching_pair_separated(name):
    """Two touching cylinders (or boxes) of two colours, placed by sim.layout and seen
    from above: two silhouettes, IoU >= 0.95 against the renderer's segmentation."""
    from scripts.experiments.bench_segmentation import VIEW_REGION, look_down
    from sim.layout import layout_scene, touching_pairs
    from sim.objects import load_object
    from sim.render import SceneRenderer

    colours = [(0.85, 0.2, 0.2, 1), (0.9, 0.8, 0.2, 1)]
    objects = [load_object(name, size=0.05, rgba=c) for c in colours]
    layout = layout_scene(objects, seed=3, touching=1.0, region=VIEW_REGION)
    assert layout.touching == ((0, 1),)
    scene = layout.scene
    scene.settle()
    assert touching_pairs(scene) == ((0, 1),)
    look_down(scene)
    renderer = SceneRenderer(scene)
    rgb, truth = renderer.wrist_rgb(), renderer.wrist_segmentation()
    renderer.close()
    silhouettes = find_silhouettes(rgb)
    assert len(silhouettes) == 2
    for k in range(2):
        assert max(_iou(s.mask, truth == k) for s in silhouettes) >= 0.95
