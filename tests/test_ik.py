"""IK paths of the ADEPT-1: the closed form (itself checked in test_scara.py) along a
straight, eased line within the joints' speed limits."""

import mujoco
import numpy as np
import pytest

from symgrasp.controllers.ik import JOINT_SPEED, POSITION_TOL, ArmIK
from symgrasp.controllers.rig import CONTROL_DT
from symgrasp.sim.robot import SCENE_PATH


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(SCENE_PATH))


@pytest.fixture(scope="module")
def ik(model):
    return ArmIK(model, CONTROL_DT)


def test_path_reaches_the_closed_form_solution_along_the_straight_line(ik):
    kin = ik.kinematics
    rng = np.random.default_rng(3)
    q = np.array([0.0, 1.2, 0.0, 0.0])
    for _ in range(12):
        r = rng.uniform(0.35, 0.75)
        phi = rng.uniform(-1.2, 1.2)
        target = np.array([r * np.cos(phi), r * np.sin(phi), rng.uniform(0.52, 0.68)])
        yaw = rng.uniform(-np.pi, np.pi)
        q_goal = kin.inverse(target, yaw, q)
        path = ik.path(q, q_goal, speed=0.4)
        assert path.converged
        np.testing.assert_allclose(path.q[-1], q_goal, atol=5e-4)
        p_end, _ = kin.forward(path.q[-1])
        assert np.linalg.norm(p_end - target) < POSITION_TOL
        # every period's tcp on the segment from the start to the target (forward kinematics)
        p_start, _ = kin.forward(q)
        tcp = np.array([kin.forward(qk)[0] for qk in path.q])
        u = (target - p_start) / np.linalg.norm(target - p_start)
        off_line = (tcp - p_start) - np.outer((tcp - p_start) @ u, u)
        assert np.abs(off_line).max() < 1e-9
        q = path.q[-1]


def test_path_respects_speed_and_joint_limits(ik):
    kin = ik.kinematics
    q0 = np.array([0.0, 1.2, 0.0, 0.0])
    q_goal = kin.inverse(np.array([0.7, -0.3, 0.55]), 2.5, q0)
    path = ik.path(q0, q_goal, speed=0.4)
    assert path.converged
    q = np.vstack([q0, path.q])
    speeds = np.abs(np.diff(q, axis=0)) / CONTROL_DT
    assert np.all(speeds <= np.array(JOINT_SPEED) * (1 + 1e-6))
    assert np.all(q >= kin.ranges[:, 0] - 1e-9)
    assert np.all(q <= kin.ranges[:, 1] + 1e-9)
    tcp = np.array([kin.forward(qk)[0] for qk in q])
    tcp_speed = np.linalg.norm(np.diff(tcp, axis=0), axis=1) / CONTROL_DT
    assert tcp_speed.max() <= 0.4 * 1.05
    # Smooth: the joint targets never jump (bounded second difference).
    assert np.abs(np.diff(q, 2, axis=0)).max() < 0.01


def test_path_is_capped_when_the_target_is_blocked(ik):
    """A goal beyond a joint limit (not validated) ends with converged False, inside the
    limits."""
    kin = ik.kinematics
    q0 = np.array([0.0, 1.2, 0.0, 0.0])
    q_bad = np.array([3.0, 0.2, 0.1, 0.0])  # shoulder past its 150 deg limit
    path = ik.path(q0, q_bad, speed=0.4)
    assert not path.converged
    assert np.all(path.q[:, 0] <= kin.ranges[0, 1] + 1e-9)
