"""Silhouettes of synthetic objects with known outlines under noise, blur, light, texture."""

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.silhouette import SilhouetteConfig, find_silhouettes
from symgrasp.sim import synthetic as syn

STYLES = {
    "clean": syn.SceneStyle(),
    "noise_blur": syn.SceneStyle(noise_sigma=10.0, blur_sigma=1.2),
    "gradient": syn.SceneStyle(gradient=0.5, noise_sigma=3.0),
    "texture": syn.SceneStyle(texture=15.0, noise_sigma=3.0, table_rgb=(90, 120, 160)),
    "shadow": syn.SceneStyle(shadow=0.4, blur_sigma=0.8, noise_sigma=3.0),
    "all": syn.SceneStyle(gradient=0.4, texture=10.0, shadow=0.35, blur_sigma=1.2, noise_sigma=8),
}


def _random_colour(rng, table):
    """A random object colour at least 60 grey levels from the table colour at any
    brightness ratio in [0.3, 1.3] (the silhouette code takes those for shadow/highlight)."""
    table = np.asarray(table, dtype=float)
    while True:
        rgb = rng.uniform(0, 255, 3)
        k = np.clip(rgb @ table / (table @ table), 0.3, 1.3)
        if np.linalg.norm(rgb - k * table) > 60:
            return tuple(rgb)


@pytest.mark.parametrize("style_name", list(STYLES))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_boundary_within_one_pixel_of_true_outline(style_name, seed):
    style = STYLES[style_name]
    rng = np.random.default_rng(100 * seed + len(style_name))
    outline = syn.random_blob(rng)
    image = syn.render([outline], [_random_colour(rng, style.table_rgb)], style, seed=seed)
    (sil,) = find_silhouettes(image)
    dist = syn.distance_to_outline(sil.boundary, outline)
    assert dist.mean() < (0.25 if style_name == "clean" else 1.0)
    assert np.median(dist) < 0.6
    assert not sil.touches_border
    # The boundary goes all the way round: every true outline point has a boundary point near.
    assert syn.distance_to_outline(outline[::10], sil.boundary).max() < 3.0


def test_orientation_area_centroid_and_mask():
    outline = syn.ellipse_outline((300.0, 220.0), (120.0, 70.0), 0.4)
    image = syn.render([outline], [(30, 30, 200)], syn.SceneStyle(noise_sigma=4.0), seed=5)
    (sil,) = find_silhouettes(image)
    x, y = sil.boundary[:, 0], sil.boundary[:, 1]
    signed = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert signed > 0  # counter-clockwise in (u, v)
    assert sil.area == pytest.approx(np.pi * 120 * 70, rel=0.01)
    np.testing.assert_allclose(sil.centroid, [300.0, 220.0], atol=0.3)
    assert sil.mask.shape == image.shape[:2]
    assert sil.mask.sum() == pytest.approx(sil.area, rel=0.02)  # includes boundary pixels
    # Contour.fit keeps the orientation: its inward normal points into the object.
    contour = Contour.fit(sil.boundary)
    u, points = contour.sample(64)
    inside = np.round(points + 3.0 * contour.normal(u)).astype(int)
    assert sil.mask[inside[:, 1], inside[:, 0]].all()


def test_material_mask_is_the_pixels_inside_the_object_without_its_holes():
    """A 16 px wide bar and a ring (hole radius 40 px): ``material_mask`` against the
    pixels more than half inside the true outline (8 x 8 supersampled coverage), where
    ``mask`` (boundary pixels in, holes filled) is far off for both."""
    bar = np.array([[360.4, 150.0], [376.4, 150.0], [376.4, 330.0], [360.4, 330.0]])
    (sil,) = find_silhouettes(syn.render([bar], [(30, 30, 200)], syn.SceneStyle(noise_sigma=3.0)))
    truth = syn.coverage(bar, 640, 480) > 0.5
    material = sil.material_mask
    assert (material & truth).sum() / (material | truth).sum() >= 0.98
    assert (sil.mask & truth).sum() / (sil.mask | truth).sum() < 0.92
    outer = syn.ellipse_outline((320.0, 240.0), (80.0, 80.0), 0.0)
    inner = syn.ellipse_outline((320.0, 240.0), (40.0, 40.0), 0.0)
    style = syn.SceneStyle(noise_sigma=3.0)
    image = syn.render([outer], [(200, 60, 40)], style)
    table = syn.render([], [], style)
    hole = syn.coverage(inner, 640, 480) > 0.5
    image[hole] = table[hole]
    (sil,) = find_silhouettes(image)
    assert len(sil.holes) == 1
    truth = (syn.coverage(outer, 640, 480) > 0.5) & ~hole
    material = sil.material_mask
    assert (material & truth).sum() / (material | truth).sum() >= 0.98
    assert (sil.mask & truth).sum() / (sil.mask | truth).sum() < 0.8


def test_several_objects_largest_first_and_border_flag():
    outlines = [
        syn.ellipse_outline((150.0, 150.0), (50.0, 35.0), 0.2),
        syn.blob_outline((420.0, 300.0), 90.0, [(3, 0.05, 0.3)]),
        syn.ellipse_outline((250.0, 380.0), (30.0, 25.0), 1.0),
        syn.ellipse_outline((630.0, 60.0), (40.0, 30.0), 0.0),  # cut by the right border
    ]
    colours = [(200, 40, 40), (40, 160, 60), (240, 240, 240), (20, 20, 90)]
    style = syn.SceneStyle(gradient=0.3, noise_sigma=5.0, shadow=0.3)
    sils = find_silhouettes(syn.render(outlines, colours, style, seed=9))
    assert len(sils) == 4
    areas = [s.area for s in sils]
    assert areas == sorted(areas, reverse=True)
    # Visible areas: blob 1, ellipse 0, ellipse 2 (2356 px^2), the cut ellipse 3 (~1885 px^2).
    by_order = [outlines[1], outlines[0], outlines[2], outlines[3]]
    visible = [syn.coverage(o, 640, 480).sum() for o in by_order]
    np.testing.assert_allclose(areas[:3], visible[:3], rtol=0.01)
    assert areas[3] == pytest.approx(visible[3], rel=0.1)  # cut by the border: approximate
    assert [s.touches_border for s in sils] == [False, False, False, True]
    for sil, truth in zip(sils[:3], by_order[:3], strict=True):
        assert syn.distance_to_outline(sil.boundary, truth).mean() < 1.0


def test_grey_image():
    outline = syn.ellipse_outline((320.0, 240.0), (90.0, 60.0), -0.3)
    rgb = syn.render([outline], [(230, 230, 230)], syn.SceneStyle(table_rgb=(80, 80, 80)))
    (sil,) = find_silhouettes(rgb[..., 0])
    assert syn.distance_to_outline(sil.boundary, outline).mean() < 0.3


def test_no_object_raises():
    image = syn.render([], [], syn.SceneStyle(gradient=0.5, texture=8.0, noise_sigma=8.0))
    with pytest.raises(PlannerError, match="no object found"):
        find_silhouettes(image)


@pytest.mark.parametrize(
    "image",
    [np.zeros((480, 640, 3)), np.zeros((480, 640, 4), np.uint8), np.zeros((8, 8), np.uint8), []],
)
def test_bad_images_raise(image):
    with pytest.raises(PlannerError, match="image"):
        find_silhouettes(image)


def _ring_image(style, hole_radius=90.0, seed=0):
    centre = (320.0, 240.0)
    outer = syn.ellipse_outline(centre, (150.0, 150.0), 0.0)
    hole = syn.ellipse_outline(centre, (hole_radius, hole_radius), 0.0)
    # the hole drawn in the table colour (exact for a style without gradient or texture)
    image = syn.render([outer, hole], [(30, 30, 200), style.table_rgb], style, seed=seed)
    return image, outer, hole


@pytest.mark.parametrize("style", [syn.SceneStyle(), syn.SceneStyle(noise_sigma=4, blur_sigma=0.8)])
def test_ring_has_one_hole_on_the_exact_hole(style):
    image, outer, hole = _ring_image(style)
    (sil,) = find_silhouettes(image)
    assert len(sil.holes) == 1 == len(sil.hole_areas)
    (points,) = sil.holes
    x, y = points[:, 0], points[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0  # clockwise in (u, v)
    dist = syn.distance_to_outline(points, hole)  # measured: mean 0.037, max 0.11 px
    assert dist.mean() < 0.1 and dist.max() < 0.3
    assert syn.distance_to_outline(hole[::10], points).max() < 1.0  # all the way round
    assert sil.hole_areas[0] == pytest.approx(np.pi * 90.0**2, rel=0.005)
    assert syn.distance_to_outline(sil.boundary, outer).mean() < 0.1
    # the fitted hole contour is counter-clockwise around the hole region
    contour = Contour.fit(points)
    assert contour.length == pytest.approx(2 * np.pi * 90.0, rel=0.002)


def test_no_holes_and_the_minimum_hole_area():
    outline = syn.ellipse_outline((300.0, 220.0), (120.0, 70.0), 0.4)
    (sil,) = find_silhouettes(syn.render([outline], [(30, 30, 200)]))
    assert sil.holes == () and sil.hole_areas == ()
    image, _, _ = _ring_image(syn.SceneStyle(), hole_radius=12.0)  # 452 px^2
    (sil,) = find_silhouettes(image)
    assert len(sil.holes) == 1
    assert sil.hole_areas[0] == pytest.approx(np.pi * 144.0, rel=0.03)
    (sil,) = find_silhouettes(image, SilhouetteConfig(min_hole_area_px=500.0))
    assert sil.holes == ()


def test_masks_are_cropped_to_the_box():
    outlines = [
        syn.ellipse_outline((300.0 + 250 * k, 400.0), (40.0, 25.0), 0.3 * k) for k in range(5)
    ]
    image = syn.render(outlines, [(30, 30, 200)] * 5, width=1600, height=800)
    silhouettes = find_silhouettes(image)
    assert len(silhouettes) == 5
    for sil in silhouettes:
        u0, v0, u1, v1 = sil.box
        assert sil.box_mask.shape == (v1 - v0, u1 - u0)
        assert sil.box_mask.size < 0.01 * 1600 * 800  # about 83 x 53 px
        lo, hi = sil.boundary.min(axis=0), sil.boundary.max(axis=0)
        assert u0 <= lo[0] and v0 <= lo[1] and hi[0] < u1 and hi[1] < v1
        full = sil.mask
        assert full.shape == (800, 1600) and full.sum() == sil.box_mask.sum()
        perimeter = np.sum(np.linalg.norm(np.diff(sil.boundary, axis=0), axis=1))
        assert abs(sil.box_mask.sum() - sil.area) < 0.6 * perimeter  # boundary pixels in


def _bar(width, angle=0.3, length=400.0, centre=(320.0, 240.0)):
    c, s = np.cos(angle), np.sin(angle)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [length / 2, width / 2]
    return local @ np.array([[c, s], [-s, c]]) + centre


@pytest.mark.parametrize("width", [3.0, 4.0, 5.0])
def test_thin_bar_is_found(width):
    """A 400 x 4 px bar vanished in the half-resolution opening (issue 12)."""
    bar = _bar(width)
    (sil,) = find_silhouettes(syn.render([bar], [(30, 30, 200)], syn.SceneStyle(noise_sigma=3)))
    # measured: area 1430 / 1719 / 2050 px^2, mean distance 0.29 / 0.15 / 0.07 px
    assert sil.area == pytest.approx(400 * width, rel=0.2)
    assert syn.distance_to_outline(sil.boundary, bar).mean() < 0.4


def test_too_thin_a_bar_is_named():
    # low contrast (60 grey levels): the 1 px bar stays under 3 px wide after the blur
    image = syn.render([_bar(1.0)], [(150, 140, 50)])
    with pytest.raises(PlannerError, match=r"px wide, under the 3 px the silhouette keeps"):
        find_silhouettes(image)


def test_a_thin_bar_leaves_the_other_objects_as_half_resolution_found_them():
    """The full-resolution look for a bar the half-resolution opening lost (2 px wide, low
    contrast) redoes only the bar: the disc beside it keeps its half-resolution silhouette
    (redone at full resolution, a U on a checker table was cut in two at a shadow's edge:
    tests/test_visual.py)."""
    disc = syn.ellipse_outline((160.0, 120.0), (50.0, 40.0), 0.2)
    style = syn.SceneStyle(noise_sigma=3.0)
    alone = find_silhouettes(syn.render([disc], [(30, 30, 200)], style))
    bar = _bar(2.0, angle=0.0, centre=(380.0, 330.0))
    sils = find_silhouettes(syn.render([disc, bar], [(30, 30, 200), (150, 140, 50)], style))
    assert len(alone) == 1 and len(sils) == 2
    assert sils[1].area == pytest.approx(800, rel=0.2)  # the bar: 798 px^2 measured
    np.testing.assert_array_equal(sils[0].boundary, alone[0].boundary)
