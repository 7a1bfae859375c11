"""The depth path of an episode (``--vision rgbd``): the measured contour's plane against
analytic planes, the RGB-D outline of a ray-cast cylinder against its radius and height,
and a simulated episode whose contour height is the extrusion's known top.

Tolerances: plane fits of exact points to round-off; the ray-cast frame has 1 mm of depth
noise and about 1 mm per pixel, so its outline is held to 1.5 mm across and 3 mm in height;
the episode's depth camera has 1 mm of noise (`DEPTH_NOISE_M`) at 0.3 m, the contour height
to 1.5 mm of the extrusion's top.
"""

import numpy as np
import pytest

from symgrasp.planner.errors import PlannerError, SymgraspError
from symgrasp.planner.parallax import measured_contour
from symgrasp.planner.rgbd import depth_outline
from symgrasp.sim.objects import EXTRUSION_HEIGHT
from symgrasp.sim.synthetic_depth import Cylinder, PlaneScene, render_rgbd
from symgrasp.sim.workspace import TABLE_HEIGHT
from symgrasp.tasks.episode import run_episode
from symgrasp.tasks.record import EpisodeConfig


def _circle(n: int, radius: float, slope: float, z0: float) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    x, y = radius * np.cos(t), radius * np.sin(t)
    return np.column_stack([x, y, z0 + slope * x])


def test_a_measured_contour_is_its_plane():
    points = _circle(64, 0.03, 0.2, 0.55)
    result = measured_contour(points)
    normal = np.array([-0.2, 0.0, 1.0]) / np.hypot(0.2, 1.0)
    assert result.plane_normal == pytest.approx(normal, abs=1e-12)
    assert result.tilt == pytest.approx(np.arctan(0.2), abs=1e-12)
    assert result.height == pytest.approx(0.55, abs=1e-12) and result.rms_residual < 1e-12
    assert not result.is_level and result.is_planar and result.n_dropped == 0
    np.testing.assert_array_equal(result.points_world, points)  # the points, as measured


def test_an_outlier_of_a_measured_contour_is_left_out_of_its_plane():
    points = _circle(64, 0.03, 0.0, 0.55)
    points[5, 2] += 0.02  # one point 2 cm off (a depth spike)
    result = measured_contour(points)
    assert result.n_dropped == 1 and result.tilt < 1e-9
    assert result.plane_offset == pytest.approx(0.55, abs=1e-12)


@pytest.mark.parametrize("bad", [np.zeros((2, 3)), np.zeros((5, 2)), np.full((5, 3), np.nan)])
def test_a_measured_contour_refuses_bad_points(bad):
    with pytest.raises(PlannerError):
        measured_contour(bad)


def test_the_depth_outline_of_a_cylinder_is_its_rim():
    cylinder = Cylinder((0.01, 0.02), 0.03, 0.06)
    scene = PlaneScene(objects=(cylinder,), tilt_deg=15.0, height_m=0.5)
    color, depth, _ = render_rgbd(scene, noise_m=0.001, seed=3)
    outline = depth_outline(color, depth, scene.intrinsics)
    q = outline.plane.to_plane(outline.points_opt)  # plane frame: x, y on it, z its normal
    truth = np.linalg.inv(scene.T_cam_plane)  # the true plane frame
    p_true = outline.points_opt @ truth[:3, :3].T + truth[:3, 3]
    radial = np.linalg.norm(p_true[:, :2] - cylinder.centre, axis=1)
    assert np.median(np.abs(radial - cylinder.radius)) < 0.0015
    assert np.median(np.abs(q[:, 2] - cylinder.height)) < 0.003
    assert outline.height_m == pytest.approx(cylinder.height, abs=0.003)


def test_an_rgbd_episode_measures_the_extrusion_top_and_lifts():
    record = run_episode(EpisodeConfig(object="smile", vision="rgbd"))
    assert record.success, record.failure_reason
    assert record.contour_height == pytest.approx(TABLE_HEIGHT + EXTRUSION_HEIGHT, abs=0.0015)
    assert record.to_dict()["vision"] == "rgbd"


def test_vision_is_checked():
    with pytest.raises(SymgraspError, match="vision must be one of"):
        EpisodeConfig(object="egg", vision="lidar")
