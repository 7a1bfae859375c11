"""Motion-parallax heights of synthetic 3D contours seen by a camera 0.3 m above the table."""

import numpy as np
import pytest

from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera, look_at
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.parallax import ParallaxConfig, height_from_parallax
from symgrasp.planner.silhouette import find_silhouettes
from symgrasp.sim import synthetic as syn

EYE = np.array([0.0, 0.0, 0.3])


def _camera(offset=(0.0, 0.0, 0.0), target_offset=None):
    eye = EYE + np.asarray(offset)
    target = eye - [0, 0, 0.3] if target_offset is None else EYE - [0, 0, 0.3] + target_offset
    return PinholeCamera.from_fovy(640, 480, 60.0, look_at(eye, target))


def _contour_3d(height, tilt=0.0, saddle=0.0, n=3000, phase=0.0):
    """A smooth blob in the world: z = height (+ tilt about world x) (+ a saddle)."""
    th = np.linspace(0, 2 * np.pi, n, endpoint=False) + phase
    r = 0.045 * (1 + 0.15 * np.cos(3 * th + 0.4) + 0.05 * np.cos(2 * th))
    x, y = 0.01 + r * np.cos(th), -0.015 + 0.8 * r * np.sin(th)
    z = height + np.tan(tilt) * (y + 0.015) + saddle * np.cos(2 * th)
    return np.column_stack([x, y, z])


def _views(offsets, n0=240, **shape):
    """View 0 sees n0 contour points, the others a 1000-gon sampled elsewhere on the curve.

    Returns:
        curves, cameras, and the world points of the view-0 samples.
    """
    cams = [_camera(o) for o in offsets]
    sparse = _contour_3d(n=n0, phase=0.0123, **shape)
    dense = _contour_3d(n=1000, **shape)
    curves = [cams[0].project(sparse)] + [c.project(dense) for c in cams[1:]]
    return curves, cams, sparse


@pytest.mark.parametrize("height", [0.0, 0.03, 0.08])
def test_planar_level_contour_height_within_2mm(height):
    curves, cams, _ = _views([(0, 0, 0), (0.02, 0, 0), (0, 0.02, 0)], height=height)
    res = height_from_parallax(curves, cams)
    assert abs(res.height - height) < 0.002
    used = np.isfinite(res.heights)
    assert np.max(np.abs(res.heights[used] - height)) < 0.002
    assert res.is_planar and res.is_level
    assert res.n_used + res.n_dropped == len(curves[0])
    assert res.n_used > 0.9 * len(curves[0])  # two orthogonal motions cover every normal
    np.testing.assert_allclose(res.points_world[:, 2], height, atol=0.002)
    # The world contour re-projects onto the view-0 curve exactly (back-projected points).
    np.testing.assert_allclose(cams[0].project(res.points_world), curves[0], atol=1e-6)


def test_single_motion_drops_aperture_points():
    curves, cams, _ = _views([(0, 0, 0), (0.03, 0, 0)], height=0.04)
    res = height_from_parallax(curves, cams)
    assert abs(res.height - 0.04) < 0.002
    # Normals nearly perpendicular to the x motion (top and bottom of the blob) are dropped.
    assert 0.1 * len(curves[0]) < res.n_dropped < 0.5 * len(curves[0])
    tangent = np.roll(curves[0], -1, axis=0) - np.roll(curves[0], 1, axis=0)
    cos_motion = np.abs(tangent[:, 1]) / np.linalg.norm(tangent, axis=1)  # |n . x_image|
    dropped = ~np.isfinite(res.heights)
    assert np.all(cos_motion[dropped] < 0.4)
    assert not dropped[cos_motion > 0.4].any()


def test_motion_with_rotation():
    world = _contour_3d(0.05)
    cams = [_camera(), _camera((0.025, 0.01, 0.005), target_offset=(0.01, 0.0, 0.0))]
    curves = [cams[0].project(world[::12]), cams[1].project(world)]
    res = height_from_parallax(curves, cams)
    assert abs(res.height - 0.05) < 0.002


def test_tilted_contour_is_flagged_not_level():
    tilt = np.deg2rad(20.0)
    curves, cams, sparse = _views([(0, 0, 0), (0.02, 0, 0), (0, 0.02, 0)], height=0.04, tilt=tilt)
    res = height_from_parallax(curves, cams)
    assert res.is_planar and not res.is_level
    assert res.tilt == pytest.approx(tilt, abs=np.deg2rad(1.0))
    truth = sparse[:, 2]
    used = np.isfinite(res.heights)
    assert np.max(np.abs(res.heights[used] - truth[used])) < 0.002


def test_non_planar_contour_is_flagged():
    curves, cams, _ = _views([(0, 0, 0), (0.02, 0, 0), (0, 0.02, 0)], height=0.04, saddle=0.01)
    res = height_from_parallax(curves, cams)
    assert not res.is_planar
    assert res.rms_residual > 0.005


def test_heights_from_rendered_silhouettes():
    """End to end: render each view, extract the silhouette, fit a contour, triangulate."""
    height = 0.035
    world = _contour_3d(height)
    cams = [_camera(o) for o in [(0, 0, 0), (0.02, 0, 0), (0, 0.02, 0)]]
    curves = []
    for k, cam in enumerate(cams):
        image = syn.render(
            [cam.project(world)], [(200, 60, 40)], syn.SceneStyle(noise_sigma=4.0), seed=k
        )
        (sil,) = find_silhouettes(image)
        curves.append(Contour.fit(sil.boundary).sample(300 if k == 0 else 1500)[1])
    res = height_from_parallax(curves, cams)
    assert abs(res.height - height) < 0.002
    assert res.is_planar and res.is_level


def test_bad_inputs():
    curves, cams, _ = _views([(0, 0, 0), (0.02, 0, 0)], height=0.0)
    with pytest.raises(PlannerError, match="one curve per camera"):
        height_from_parallax(curves[:1], cams)
    with pytest.raises(PlannerError, match="closed polyline"):
        height_from_parallax([curves[0], np.zeros((3, 2))], cams)
    # No motion at all: nothing can be triangulated.
    with pytest.raises(PlannerError, match="could be matched"):
        height_from_parallax([curves[0], curves[0]], [cams[0], cams[0]])
    # A config that refuses every point.
    with pytest.raises(PlannerError, match="could be matched"):
        height_from_parallax(curves, cams, ParallaxConfig(min_aperture=1.01))
