"""Touching objects cut apart (symgrasp.planner.segmentation inside find_silhouettes): synthetic
images with exactly known outlines, and rendered scenes against the renderer's
segmentation."""

import cv2
import numpy as np
import pytest

from symgrasp.planner import shapes
from symgrasp.planner.segmentation import cut_apart, separated_mask, split_regions
from symgrasp.planner.segmentation_merge import pair_features
from symgrasp.planner.segmentation_regions import PixelMaps
from symgrasp.planner.silhouette import SilhouetteConfig, find_silhouettes
from symgrasp.sim import synthetic as syn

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
    return [max(_iou(s.material_mask, t) for s in silhouettes) for t in truths], silhouettes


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


def _rectangle(u0, v0, u1, v1):
    """Closed polygon of the pixel-area rectangle [u0, u1] x [v0, v1] [px]."""
    return np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]], float)


def test_a_thin_bar_of_its_own_colour_against_a_disc_is_its_own_silhouette():
    """A bar 16 px wide (8 px at the working half resolution, about 5 px between its
    edges: no dome of the distance transform reaches the seeds' 5 px radius) touching a
    disc of another colour: the piece of the bar between the colour edges seeds its own
    region, so the disc does not absorb it."""
    disc = _placed(shapes.circle(600), 60, (300, 240))
    bar = _rectangle(360.4, 150, 376.4, 330)
    ious, silhouettes = _best_ious([disc, bar], [RED, BLUE])
    assert len(silhouettes) == 2
    assert min(ious) >= 0.9, ious


def test_touching_pair_of_one_colour_split_at_its_concavities():
    """Two discs of one colour 0.3 px apart (a pinched outline, no colour edge between
    them): cut where the outline's two concavities meet, at the contact point, each IoU
    >= 0.95."""
    direction = np.array([np.cos(-0.2), np.sin(-0.2)])
    c1 = np.array([260.0, 250.0])
    c2 = c1 + 100.3 * direction
    outlines = [_placed(shapes.circle(600), 55, c1), _placed(shapes.circle(600), 45, c2)]
    image = syn.render(outlines, [GREEN, GREEN], STYLE)
    truths = [syn.coverage(o, 640, 480) > 0.5 for o in outlines]
    mask = (truths[0] | truths[1]).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)) > 0
    assert cv2.connectedComponents(mask.astype(np.uint8))[0] == 2  # one region
    labels = split_regions(mask, cv2.GaussianBlur(image.astype(np.float32), (0, 0), 1.0))
    assert labels.max() == 2
    for t in truths:
        assert max(_iou(labels == k, t) for k in (1, 2)) >= 0.95
    # every pixel of the cut (one label beside the other) within 12 px of the contact (the
    # closed crevice, 2 px wide there)
    contact = c1 + 55.15 * direction
    cut_h = (labels[:, :-1] != labels[:, 1:]) & (labels[:, :-1] > 0) & (labels[:, 1:] > 0)
    cut_v = (labels[:-1] != labels[1:]) & (labels[:-1] > 0) & (labels[1:] > 0)
    v, u = np.concatenate([np.nonzero(cut_h), np.nonzero(cut_v)], axis=1)
    assert len(u) and np.hypot(u - contact[0], v - contact[1]).max() < 12.0


def test_flush_squares_of_one_colour_are_separated_by_their_depth_step_only():
    """Two squares side by side in one colour (their union a rectangle: no neck, no colour
    edge) at 0.25 m and 0.27 m: one region from the image alone, two with the depth."""
    outlines = [_rectangle(200, 180, 300, 280), _rectangle(300, 180, 400, 280)]
    image = syn.render(outlines, [RED, RED], STYLE)
    truths = [syn.coverage(o, 640, 480) > 0.5 for o in outlines]
    depth = np.full((480, 640), 0.3, np.float32)
    depth[truths[0]], depth[truths[1]] = 0.25, 0.27
    assert len(find_silhouettes(image)) == 1
    silhouettes = find_silhouettes(image, depth=depth)
    assert len(silhouettes) == 2
    for t in truths:
        assert max(_iou(s.mask, t) for s in silhouettes) >= 0.95


def test_pair_features_of_two_rectangles_against_direct_counts():
    """Two labelled rectangles side by side (20 x 10 and 20 x 30 px): the cut, the
    colours' angle and brightness and the depth steps against values counted by hand."""
    labels = np.zeros((40, 60), np.int32)
    labels[5:25, 10:20] = 1  # 20 rows x 10 columns
    labels[5:25, 20:50] = 2  # 20 rows x 30 columns
    image = np.zeros((40, 60, 3), np.float32)
    image[labels == 1] = (100.0, 0.0, 0.0)
    image[labels == 2] = (100.0, 100.0, 0.0)
    steps = np.zeros((40, 60), bool)
    steps[5:15, 19:21] = True  # the upper half of the cut is a depth step
    mask = labels > 0
    context = PixelMaps(
        mask=mask,
        image=image,
        dist=cv2.distanceTransform(mask.astype(np.uint8), cv2.DIST_L2, 5),
        edges=np.zeros((40, 60), bool),
        quiet=np.ones((40, 60), bool),
        steps=steps,
    )
    f = pair_features(labels, context)
    assert list(f.a) == [1] and list(f.b) == [2]
    assert f.angle[0] == pytest.approx(45.0, abs=1e-4)
    assert f.brightness[0] == pytest.approx(1 / np.sqrt(2), abs=1e-6)
    # the smaller region's boundary: 20 + 20 rows of its two sides, 10 + 10 columns
    assert f.cut_share[0] == pytest.approx(20 / 60)
    assert f.jump[0] == pytest.approx(0.5)
    assert f.small_area[0] == 200


def test_separated_mask_is_cut_apart_of_the_labels():
    """The silhouettes' mask (only the split components cut) is `cut_apart` of
    `split_regions`, pixel for pixel, on a scene of a touching pair and a lone object."""
    outlines = [*TOUCHING["discs, two colours"][0], _placed(shapes.star(600), 50, (520, 100))]
    image = syn.render(outlines, [RED, BLUE, GREEN], STYLE)
    mask = np.zeros((480, 640), bool)
    for o in outlines:
        mask |= syn.coverage(o, 640, 480) > 0.5
    smooth = cv2.GaussianBlur(image.astype(np.float32), (0, 0), 1.0)
    labels = split_regions(mask, smooth)
    assert labels.max() == 3
    assert np.array_equal(separated_mask(mask, smooth), cut_apart(labels))


def test_cut_apart_clears_only_contacts():
    labels = np.zeros((9, 12), np.int32)
    labels[2:7, 1:6], labels[2:7, 6:11] = 1, 2
    out = cut_apart(labels)
    assert out[2:7, 6].sum() == 0  # the column of label 2 touching label 1
    assert out[2:7, 1:6].all() and out[2:7, 7:11].all()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cylinder_standing", "box"])
def test_rendered_touching_pair_separated(name):
    """Two touching cylinders (or boxes) of two colours, placed by symgrasp.sim.layout and seen
    from above: two silhouettes, IoU >= 0.95 against the renderer's segmentation."""
    from symgrasp.bench.segmentation import VIEW_REGION, look_down
    from symgrasp.sim.layout import layout_scene, touching_pairs
    from symgrasp.sim.objects import load_object
    from symgrasp.sim.render import SceneRenderer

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
        assert max(_iou(s.material_mask, truth == k) for s in silhouettes) >= 0.95


def test_merging_by_sums_matches_measuring_the_pixels_after_every_merge():
    """`merge_regions` adds the regions' sums as they merge; the definition measures every
    pair's features from the relabelled pixels after each merge (written out here): the
    same labels on over-segmented discs of a few colours, with and without depth steps."""
    from symgrasp.planner.segmentation_config import SegmentationConfig
    from symgrasp.planner.segmentation_merge import (
        _features,
        _measure,
        _merged,
        apart_score,
        merge_regions,
    )

    def by_definition(labels, context, config):
        labels = labels.copy()
        while True:
            f = pair_features(labels, context)
            if not len(f.a):
                break
            score = apart_score(f, context.steps is not None, config)
            k = int(np.argmin(score))
            if score[k] > 0:
                break
            labels[labels == f.b[k]] = f.a[k]
        values = np.unique(labels)
        lut = np.zeros(int(values.max()) + 1, np.int32)
        lut[values[values > 0]] = np.arange(1, int((values > 0).sum()) + 1)
        return lut[labels]

    rng = np.random.default_rng(4)
    yy, xx = np.mgrid[:90, :120]
    merges = 0
    for trial in range(6):
        mask = np.zeros((90, 120), bool)
        colours = np.zeros((90, 120, 3))
        for _ in range(3):  # overlapping discs: touching objects of their own colours
            c, r = rng.uniform([25, 25], [95, 65]), rng.uniform(12, 24)
            disc = (xx - c[0]) ** 2 + (yy - c[1]) ** 2 < r * r
            mask |= disc
            colours[disc] = rng.uniform(30, 220, 3)
        seeds = rng.uniform([0, 0], [120, 90], (12, 2))
        near = np.argmin(
            (xx[..., None] - seeds[:, 0]) ** 2 + (yy[..., None] - seeds[:, 1]) ** 2, axis=2
        )
        labels = np.where(mask, near + 1, 0).astype(np.int32)
        image = (colours + rng.normal(0, 4, colours.shape)).astype(np.float32)
        edges = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3))) > 0
        context = PixelMaps(
            mask=mask,
            image=image,
            dist=cv2.distanceTransform(mask.astype(np.uint8), cv2.DIST_L2, 5),
            edges=edges,
            quiet=~edges,
            steps=(rng.random((90, 120)) < 0.05) if trial % 2 else None,
        )
        want = by_definition(labels, context, SegmentationConfig())
        assert np.array_equal(merge_regions(labels, context, SegmentationConfig()), want)
        merges += len(np.unique(labels)) - len(np.unique(want))
        # every intermediate step's features, from the sums and from the pixels
        regions, pairs = _measure(labels, context)
        now = labels.copy()
        while len(pairs.a):
            by_sums, by_pixels = _features(regions, pairs), pair_features(now, context)
            for name in vars(by_pixels):
                assert getattr(by_sums, name) == pytest.approx(getattr(by_pixels, name), rel=1e-12)
            k = int(np.argmin(by_pixels.cut_share))  # any pair: merge them all, one by one
            now[now == by_pixels.b[k]] = by_pixels.a[k]
            regions, pairs = _merged(regions, pairs, k)
    assert merges >= 20  # the merging ran, many times
