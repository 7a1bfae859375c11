"""The relief's column model against a wedge ray-cast from a pinhole camera (closed form)."""

import numpy as np
import pytest

from symgrasp.planner.camera import PinholeCamera, look_at
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.relief import relief_from_depth

TABLE = 0.5
L, H = 0.06, 0.03  # the wedge's square side and its height at x = +L/2 [m]


def _camera(offset=(0.0, 0.0)) -> PinholeCamera:
    eye = np.array([offset[0], offset[1], TABLE + 0.3])
    T = look_at(eye, np.array([offset[0], offset[1], TABLE]))
    return PinholeCamera.from_fovy(640, 480, 45.0, T)


def _wedge_depth(camera: PinholeCamera, centre: np.ndarray) -> np.ndarray:
    """Depth of the table with a wedge h = H (x - x0 + L/2) / L over the square at centre."""
    u, v = np.meshgrid(np.arange(camera.width), np.arange(camera.height))
    uv = np.column_stack([u.ravel(), v.ravel()]).astype(float)
    o, d = camera.backproject(uv)
    x0, y0 = centre
    # o_z + t d_z = TABLE + H (o_x + t d_x - x0 + L/2) / L, solved for t
    slope = H / L
    t = (TABLE + slope * (o[:, 0] - x0 + L / 2) - o[:, 2]) / (d[:, 2] - slope * d[:, 0])
    p = o + t[:, None] * d
    inside = (np.abs(p[:, 0] - x0) <= L / 2) & (np.abs(p[:, 1] - y0) <= L / 2)
    t_table = (TABLE - o[:, 2]) / d[:, 2]
    t = np.where(inside, t, t_table)
    forward = -camera.R_world_cam[:, 2]
    return (t * (d @ forward)).reshape(camera.height, camera.width)


def _top_outline(camera: PinholeCamera, centre: np.ndarray) -> np.ndarray:
    x0, y0 = centre
    corners = [(-L / 2, -L / 2, 0), (L / 2, -L / 2, H), (L / 2, L / 2, H), (-L / 2, L / 2, 0)]
    return camera.project(np.array([[x0 + a, y0 + b, TABLE + c] for a, b, c in corners]))


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.03, -0.02)])
def test_wedge_column_centre_of_mass_and_volume(offset):
    camera = _camera(offset)
    centre = np.array([0.01, 0.005])
    depth = _wedge_depth(camera, centre)
    relief = relief_from_depth(depth, camera, _top_outline(camera, centre), TABLE)
    com = relief.centre_of_mass()
    # the wedge's centroid: L / 6 beyond the square's centre towards the high side, H / 3 up
    np.testing.assert_allclose(com[:2], centre + np.array([L / 6, 0.0]), atol=4e-4)
    assert com[2] == pytest.approx(TABLE + H / 3, abs=4e-4)
    # a pixel's rim is eroded away: the volume within a few per cent of H L^2 / 2
    assert relief.volume() == pytest.approx(H * L**2 / 2, rel=0.06)
    # the silhouette's area centroid would be off by L / 6 = 10 mm along x
    assert abs(com[0] - centre[0]) > 0.009


def test_relief_needs_measured_pixels():
    camera = _camera()
    depth = np.full((camera.height, camera.width), np.nan)
    with pytest.raises(PlannerError, match="measures 0 pixels"):
        relief_from_depth(depth, camera, _top_outline(camera, np.zeros(2)), TABLE)
