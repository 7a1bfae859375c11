"""Silhouettes of synthetic objects with known outlines under noise, blur, light, texture."""

import numpy as np
import pytest

from planner.bspline import Contour
from planner.errors import PlannerError
from planner.silhouette import find_silhouettes
from sim import synthetic as syn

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
