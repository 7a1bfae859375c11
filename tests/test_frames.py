"""Pose matrices, quaternion rotations and lowest points against MuJoCo's own frames."""

import mujoco
import numpy as np
import pytest

from symgrasp.sim import robot
from symgrasp.sim.frames import (
    lowest_offset,
    lowest_point,
    pose_matrix,
    quat_axis_angle,
    rotation_matrix,
)
from symgrasp.sim.names import name_to_id


@pytest.fixture(scope="module")
def posed():
    """The robot alone at a random configuration, kinematics and cameras computed."""
    model = mujoco.MjModel.from_xml_path(str(robot.MODEL_PATH))
    data = mujoco.MjData(model)
    data.qpos[:4] = [0.4, -0.9, 0.05, 2.0]
    mujoco.mj_forward(model, data)
    return model, data


def test_pose_matrix_maps_frame_points_to_the_world(posed):
    model, data = posed
    site = name_to_id(model, "site", robot.TCP_SITE)
    T = pose_matrix(data.site_xmat[site], data.site_xpos[site])
    assert T.shape == (4, 4) and np.array_equal(T[3], [0, 0, 0, 1])
    # the wrist camera's centre, given in the wrist body frame, through the body's pose
    body = name_to_id(model, "body", robot.WRIST_BODY)
    cam = name_to_id(model, "camera", robot.WRIST_CAMERA)
    T_world_wrist = pose_matrix(data.xmat[body], data.xpos[body])
    p = T_world_wrist @ np.append(model.cam_pos[cam], 1.0)
    np.testing.assert_allclose(p[:3], data.cam_xpos[cam], atol=1e-12)
    assert pose_matrix(data.xmat[body].reshape(3, 3), data.xpos[body]) == pytest.approx(
        T_world_wrist
    )


def test_rotation_matrix_and_axis_angle_agree_with_mujoco(posed):
    model, data = posed
    body = name_to_id(model, "body", robot.WRIST_BODY)
    np.testing.assert_allclose(
        rotation_matrix(data.xquat[body]), data.xmat[body].reshape(3, 3), atol=1e-12
    )
    R = rotation_matrix(quat_axis_angle((0, 0, 1), 0.3))
    np.testing.assert_allclose(R[:2, :2], [[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])


def test_lowest_point_is_the_lowest_world_vertex(posed):
    model, data = posed
    body = name_to_id(model, "body", robot.WRIST_BODY)
    rng = np.random.default_rng(0)
    vertices = rng.normal(scale=0.05, size=(50, 3))
    world = data.xpos[body] + vertices @ data.xmat[body].reshape(3, 3).T
    assert lowest_point(data, body, vertices) == pytest.approx(world[:, 2].min(), abs=1e-15)
    R = data.xmat[body].reshape(3, 3)
    assert lowest_offset(vertices, R) == pytest.approx(world[:, 2].min() - data.xpos[body, 2])
