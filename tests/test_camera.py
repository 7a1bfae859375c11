"""PinholeCamera: hand-computed projections, MuJoCo's fovy convention, round trips."""

import numpy as np
import pytest

from symgrasp.planner.camera import PinholeCamera, look_at
from symgrasp.planner.errors import PlannerError


def _down_camera(width=640, height=480, fovy=60.0, eye=(0.0, 0.0, 0.3)):
    """Camera looking straight down; world +x is image right, world +y is image up."""
    return PinholeCamera.from_fovy(width, height, fovy, look_at(eye, (eye[0], eye[1], 0.0)))


def _cam_to_world(cam: PinholeCamera, p_cam: np.ndarray) -> np.ndarray:
    """Camera-frame points (N, 3) -> world, from T_world_cam itself: p = R p_cam + t."""
    return p_cam @ cam.T_world_cam[:3, :3].T + cam.T_world_cam[:3, 3]


def test_from_fovy_focal_and_principal_point():
    cam = _down_camera(640, 480, 90.0)
    # tan(45 deg) = 1: half the image height is one focal length.
    np.testing.assert_allclose(cam.K, [[240.0, 0, 319.5], [0, 240.0, 239.5], [0, 0, 1]])


def test_fovy_spans_the_full_image_height():
    fovy = 50.0
    cam = _down_camera(320, 200, fovy)
    half = np.tan(np.deg2rad(fovy) / 2) * 0.3
    # Points on the table seen at the top and bottom edges of the field of view project to
    # the outer edges of the first and last pixel rows (v = -0.5 and v = H - 0.5).
    uv = cam.project(np.array([[0.0, half, 0.0], [0.0, -half, 0.0]]))
    np.testing.assert_allclose(uv, [[159.5, -0.5], [159.5, 199.5]], atol=1e-9)


def test_project_hand_computed_down_camera():
    cam = _down_camera(640, 480, 90.0)
    p_world = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.05, -0.05, 0.1]])
    # f = 240, depth 0.3 (0.2 for the last point); +x right, +y up (v decreases).
    expected = [
        [319.5, 239.5],
        [319.5 + 240 * 0.1 / 0.3, 239.5],
        [319.5, 239.5 - 240 * 0.1 / 0.3],
        [319.5 + 240 * 0.05 / 0.2, 239.5 + 240 * 0.05 / 0.2],
    ]
    np.testing.assert_allclose(cam.project(p_world), expected, atol=1e-9)
    np.testing.assert_allclose(cam.depth(p_world), [0.3, 0.3, 0.3, 0.2], atol=1e-12)


def test_camera_frame_is_mujoco_convention():
    cam = _down_camera()
    # The camera looks along its -z axis: the table point below it has z_cam = -0.3.
    np.testing.assert_allclose(cam.world_to_cam(np.array([[0.0, 0.0, 0.0]])), [[0, 0, -0.3]])
    # +y_cam is up in the image (smaller v), +x_cam is right (larger u).
    uv = cam.project(_cam_to_world(cam, np.array([[0.0, 0.0, -1.0], [0.1, 0.1, -1.0]])))
    assert uv[1, 0] > uv[0, 0] and uv[1, 1] < uv[0, 1]


def test_explicit_intrinsics_match_the_formula():
    K = np.array([[500.0, 0.0, 300.0], [0.0, 520.0, 210.0], [0.0, 0.0, 1.0]])
    T = look_at((0.1, -0.2, 0.5), (0.0, 0.05, 0.0), up=(0.0, 0.0, 1.0))
    cam = PinholeCamera(600, 400, K, T)
    p_world = np.array([[0.02, 0.03, 0.01], [-0.05, 0.1, 0.0]])
    p_cam = (p_world - T[:3, 3]) @ T[:3, :3]
    u = 500.0 * p_cam[:, 0] / -p_cam[:, 2] + 300.0
    v = -520.0 * p_cam[:, 1] / -p_cam[:, 2] + 210.0
    np.testing.assert_allclose(cam.project(p_world), np.column_stack([u, v]), atol=1e-9)


def test_look_at_puts_target_on_the_optical_axis():
    T = look_at((0.3, 0.2, 0.4), (0.0, 0.1, 0.02), up=(0.0, 0.0, 1.0))
    cam = PinholeCamera.from_fovy(640, 480, 45.0, T)
    np.testing.assert_allclose(cam.project(np.array([[0.0, 0.1, 0.02]])), [[319.5, 239.5]])
    np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)


def test_round_trips_to_1e9():
    rng = np.random.default_rng(3)
    T = look_at((0.05, -0.1, 0.3), (0.02, 0.01, 0.0), up=(0.2, 1.0, 0.0))
    cam = PinholeCamera.from_fovy(640, 480, 58.0, T)
    p_world = np.column_stack([rng.uniform(-0.1, 0.1, (200, 2)), np.full(200, 0.03)])
    uv = cam.project(p_world)
    np.testing.assert_allclose(cam.intersect_plane(uv, 0.03), p_world, atol=1e-9)
    uv_pix = rng.uniform([0, 0], [640, 480], (200, 2))
    np.testing.assert_allclose(cam.project(cam.intersect_plane(uv_pix, -0.02)), uv_pix, atol=1e-9)
    np.testing.assert_allclose(_cam_to_world(cam, cam.world_to_cam(p_world)), p_world, atol=1e-12)
    origins, dirs = cam.backproject(uv_pix)
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(cam.project(origins + 0.7 * dirs), uv_pix, atol=1e-9)
    # Rays point away from the camera: points along them have positive depth.
    assert np.all(cam.depth(origins + 0.1 * dirs) > 0)


def test_moving_the_camera_shifts_the_image():
    cam = _down_camera()
    moved = PinholeCamera(cam.width, cam.height, cam.K, look_at((0.02, 0.0, 0.3), (0.02, 0, 0)))
    # Moving the camera +2 cm in x moves a table point 2 cm * f / Z pixels to the left.
    p = np.array([[0.0, 0.0, 0.0]])
    f = cam.focal[0]
    np.testing.assert_allclose(moved.project(p) - cam.project(p), [[-f * 0.02 / 0.3, 0.0]])


def test_is_immutable():
    cam = _down_camera()
    with pytest.raises(ValueError):
        cam.K[0, 0] = 1.0


@pytest.mark.parametrize(
    "make",
    [
        lambda: PinholeCamera.from_fovy(640, 480, 0.0, np.eye(4)),
        lambda: PinholeCamera.from_fovy(0, 480, 45.0, np.eye(4)),
        lambda: PinholeCamera(640, 480, np.eye(2), np.eye(4)),
        lambda: PinholeCamera.from_fovy(640, 480, 45.0, np.diag([1.0, 1.0, -1.0, 1.0])),
        lambda: look_at((0, 0, 1), (0, 0, 0), up=(0, 0, 1)),
    ],
)
def test_bad_input_raises_planner_error(make):
    with pytest.raises(PlannerError):
        make()


def test_behind_camera_and_parallel_rays_raise():
    cam = _down_camera()
    with pytest.raises(PlannerError, match="in front"):
        cam.project(np.array([[0.0, 0.0, 1.0]]))
    with pytest.raises(PlannerError, match="plane"):
        cam.intersect_plane(np.array([[320.0, 240.0]]), 0.5)  # plane above the camera
    with pytest.raises(PlannerError, match="shape"):
        cam.project(np.zeros(3))
