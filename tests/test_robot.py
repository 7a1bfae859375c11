"""The ADEPT-1 model alone: kinematics, limits, servos, and the gripper read from the model."""

import mujoco
import numpy as np
import pytest

from symgrasp.planner.periodic import wrap_angle
from symgrasp.sim import robot
from symgrasp.sim.errors import SimError

L1, L2 = 0.425, 0.375  # link lengths of the ADEPT One [m] (issue 4)


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(robot.MODEL_PATH))


def _tcp(model, q):
    data = mujoco.MjData(model)
    data.qpos[[model.joint(n).qposadr[0] for n in robot.ARM_JOINTS]] = q
    mujoco.mj_forward(model, data)
    return data.site(robot.TCP_SITE).xpos.copy(), data


def test_robot_alone_steps_without_warnings(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(robot.HOME_KEY).id)
    home = data.ctrl.copy()
    for i in range(1000):  # 2 s of deterministic sinusoidal targets on every actuator
        t = i * model.opt.timestep
        data.ctrl[:] = home + 0.3 * np.sin(2 * np.pi * 0.5 * t) * np.array([1, -1, -0.1, 2, -0.1])
        data.ctrl[:] = np.clip(
            data.ctrl, model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
        )
        mujoco.mj_step(model, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))


def test_reach_at_full_extension_is_0_800(model):
    p_tcp, data = _tcp(model, np.zeros(4))
    axis_xy = data.body("link1").xpos[:2]  # joint 1's axis is vertical through link1's origin
    assert np.linalg.norm(p_tcp[:2] - axis_xy) == pytest.approx(L1 + L2, abs=1e-3)


def test_forward_kinematics_matches_the_planar_scara_formula(model):
    rng = np.random.default_rng(4)
    p0, _ = _tcp(model, np.zeros(4))
    ranges = model.jnt_range[[model.joint(n).id for n in robot.ARM_JOINTS]]
    for q in rng.uniform(ranges[:, 0], ranges[:, 1], size=(20, 4)):
        p, data = _tcp(model, q)
        q1, q2, q3, q4 = q
        expected = [
            L1 * np.cos(q1) + L2 * np.cos(q1 + q2),
            L1 * np.sin(q1) + L2 * np.sin(q1 + q2),
            p0[2] - q3,  # the quill extends downwards
        ]
        np.testing.assert_allclose(p, expected, atol=1e-9)
        yaw = np.arctan2(data.site(robot.TCP_SITE).xmat[3], data.site(robot.TCP_SITE).xmat[0])
        assert wrap_angle(yaw - (q1 + q2 + q4)) == pytest.approx(0, abs=1e-9)


def test_joint_limits_as_specified(model):
    spec = {
        "joint1": np.deg2rad([-150, 150]),
        "joint2": np.deg2rad([-147, 147]),
        "joint3": [0.0, 0.2],
        "joint4": np.deg2rad([-277, 277]),
    }
    for (name, rng_), act in zip(spec.items(), robot.ARM_ACTUATORS, strict=True):
        j = model.joint(name)
        assert j.limited[0]
        np.testing.assert_allclose(j.range, rng_, atol=1e-5)
        np.testing.assert_allclose(model.actuator(act).ctrlrange, rng_, atol=1e-5)


def test_joint_limits_stop_the_motion(model):
    """Pushed past its limit by an external torque, each joint stops at the limit."""
    for name, push in (("joint1", 150.0), ("joint2", -75.0), ("joint4", 5.0)):
        data = mujoco.MjData(model)
        j = model.joint(name)
        act = model.actuator(robot.ARM_ACTUATORS[robot.ARM_JOINTS.index(name)])
        data.ctrl[act.id] = j.range[1] if push > 0 else j.range[0]
        data.qfrc_applied[j.dofadr[0]] = push
        for _ in range(1500):
            mujoco.mj_step(model, data)
        limit = j.range[1] if push > 0 else j.range[0]
        assert abs(data.qpos[j.qposadr[0]] - limit) < 0.01


@pytest.mark.parametrize("k, amplitude", [(0, 0.2), (1, 0.2), (2, 0.05), (3, 0.5)])
def test_servo_step_response_without_oscillation(model, k, amplitude):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(robot.HOME_KEY).id)
    adr = model.joint(robot.ARM_JOINTS[k]).qposadr[0]
    q0 = data.qpos[adr]
    data.ctrl[model.actuator(robot.ARM_ACTUATORS[k]).id] = q0 + amplitude
    x = []
    for _ in range(300):  # 0.6 s
        mujoco.mj_step(model, data)
        x.append((data.qpos[adr] - q0) / amplitude)
    x = np.array(x)
    assert x.max() < 1.02  # overshoot below 2 %
    assert np.all(np.abs(x[100:] - 1) < 0.01)  # within 1 % after 0.2 s
    assert abs(x[-1] - 1) < 1e-4


def test_home_keyframe_ctrl_matches_qpos(model):
    key = model.key(robot.HOME_KEY)
    for joint, act in zip(robot.ARM_JOINTS, robot.ARM_ACTUATORS, strict=True):
        assert key.ctrl[model.actuator(act).id] == key.qpos[model.joint(joint).qposadr[0]]
    opening = sum(key.qpos[model.joint(n).qposadr[0]] for n in robot.JAW_JOINTS)
    assert key.ctrl[model.actuator(robot.GRIPPER_ACTUATOR).id] == pytest.approx(opening)


def _ray(model, data, origin, direction, body):
    """Distance [m] along a ray to the first collision geom of `body` (groups 3 only)."""
    geomgroup = np.array([0, 0, 0, 1, 0, 0], dtype=np.uint8)
    geomid = np.array([-1], dtype=np.int32)
    dist = mujoco.mj_ray(model, data, origin, direction, geomgroup, 1, -1, geomid)
    assert model.geom_bodyid[geomid[0]] == model.body(body).id
    return dist


def test_gripper_geometry_agrees_with_ray_casts(model):
    g = robot.gripper_geometry(model)
    data = mujoco.MjData(model)
    for n in robot.JAW_JOINTS:
        data.qpos[model.joint(n).qposadr[0]] = model.joint(n).range[1]
    mujoco.mj_forward(model, data)
    tcp = data.site(robot.TCP_SITE)
    R = tcp.xmat.reshape(3, 3)
    y, x, z = R[:, 1], R[:, 0], R[:, 2]  # jaws close along the wrist's y axis
    # opening: rays from the tcp outwards hit each pad face
    d_left = _ray(model, data, tcp.xpos, y, "left_jaw")
    d_right = _ray(model, data, tcp.xpos, -y, "right_jaw")
    assert d_left + d_right == pytest.approx(g.max_opening, abs=1e-9)
    assert g.max_opening == pytest.approx(0.10, abs=1e-9)
    # thickness: a ray from far outside inwards hits the back of the left finger
    far = tcp.xpos + 0.5 * y
    back = 0.5 - _ray(model, data, far, -y, "left_jaw")
    assert back - d_left == pytest.approx(g.jaw_thickness, abs=1e-9)
    # depth and height: rays along x and z towards the pad centre from outside
    pad = data.geom(robot.PAD_GEOMS[0]).xpos
    inside = pad - 0.001 * y  # just inside the pad, behind its face
    depth = 1.0 - _ray(model, data, inside + 0.5 * x, -x, "left_jaw")
    depth += 1.0 - _ray(model, data, inside - 0.5 * x, x, "left_jaw")
    assert depth - 1.0 == pytest.approx(g.jaw_depth, abs=1e-9)
    height = 0.5 - _ray(model, data, inside - 0.5 * z, z, "left_jaw")
    assert height + (pad - inside) @ z == pytest.approx(g.pad_height / 2, abs=1e-9)
    assert g.pad_height == pytest.approx(2 * model.geom(robot.PAD_GEOMS[0]).size[2])


def test_grip_force_limit_is_in_the_specified_range(model):
    force = robot.grip_force_limit(model)
    assert 20.0 <= force <= 40.0
    assert force == pytest.approx(-model.actuator(robot.GRIPPER_ACTUATOR).forcerange[0])


def test_pads_are_high_priority_boxes_with_condim_at_least_4(model):
    for name in robot.PAD_GEOMS:
        pad = model.geom(name)
        assert pad.type[0] == mujoco.mjtGeom.mjGEOM_BOX
        assert pad.condim[0] >= 4
        assert pad.priority[0] == 1


def test_wrist_camera_looks_down_and_turns_with_joint_4(model):
    for q4 in (0.0, 1.0, -2.5):
        _, data = _tcp(model, np.array([0.3, -0.7, 0.1, q4]))
        cam = data.cam(robot.WRIST_CAMERA)
        R = cam.xmat.reshape(3, 3)
        np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-12)  # looks along -z
        offset = cam.xpos[:2] - data.site(robot.TCP_SITE).xpos[:2]
        heading = np.arctan2(offset[1], offset[0])
        assert wrap_angle(heading - (0.3 - 0.7 + q4)) == pytest.approx(0, abs=1e-9)
        assert np.linalg.norm(offset) > 0.06  # beside the jaws, not above them
    assert list(model.cam_resolution[model.cam(robot.WRIST_CAMERA).id]) == [640, 480]


def test_a_model_without_the_gripper_is_a_clear_error():
    bare = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(SimError, match="no joint named 'left_jaw_joint'"):
        robot.gripper_geometry(bare)


def test_physics_options_are_those_the_scene_compiles_with():
    """`physics_options` reads the XML; a scratch model given them steps like the scene."""
    scene = mujoco.MjModel.from_xml_path(str(robot.SCENE_PATH))
    options = robot.physics_options()
    assert {"timestep", "integrator", "cone", "impratio"} <= set(options)
    assert options["timestep"] == scene.opt.timestep
    attrs = " ".join(f'{k}="{v}"' for k, v in options.items())
    scratch = mujoco.MjModel.from_xml_string(f"<mujoco><option {attrs}/></mujoco>")
    for field in ("timestep", "integrator", "cone", "impratio"):
        assert getattr(scratch.opt, field) == getattr(scene.opt, field), field


def test_the_planner_gripper_has_the_simulated_pads_torsional_friction():
    # symgrasp.planner.quality's torsion length is what sim/compose.py gives the pads per unit mu
    import mujoco

    from symgrasp.sim.compose import PAD_TORSION_PER_MU

    gripper = robot.gripper_from_model(mujoco.MjModel.from_xml_path(str(robot.SCENE_PATH)))
    assert gripper.torsion_length == pytest.approx(PAD_TORSION_PER_MU)
