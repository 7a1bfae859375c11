"""The composed scene: compiling, determinism, contact friction, grip force, lifting.

Only primitives and extrusions here (exact partitions): CoACD-decomposed solids are slow on
an empty cache.
"""

import mujoco
import numpy as np
import pytest

from symgrasp.sim import robot
from symgrasp.sim.compose import build_scene
from symgrasp.sim.errors import SimError
from symgrasp.sim.objects import load_object
from symgrasp.sim.workspace import TABLE_HEIGHT, TABLE_TOP, WORKSPACE

TCP_Z_RAISED = 0.69  # tcp height with the quill raised [m] (checked below)


def _box(mass=0.2):
    """S2's built-in box (0.06 x 0.045 x 0.035 m) with the given mass [kg]."""
    box = load_object("box")
    return load_object("box", density=mass / box.volume)


def _quat_z(yaw):
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def _contacts(scene, geoms_a, geoms_b):
    """Indices of the active contacts between a geom of `geoms_a` and one of `geoms_b`."""
    d = scene.data
    out = []
    for i in range(d.ncon):
        g1, g2 = d.contact[i].geom1, d.contact[i].geom2
        if (g1 in geoms_a and g2 in geoms_b) or (g2 in geoms_a and g1 in geoms_b):
            out.append(i)
    return out


def _pad_normal_forces(scene):
    """Total normal force of each pad on object 0 [N], shape (2,)."""
    f = np.zeros(2)
    c6 = np.zeros(6)
    for k, pad in enumerate(scene.ids.pad_geoms):
        for i in _contacts(scene, [pad], scene.ids.object_geoms[0]):
            mujoco.mj_contactForce(scene.model, scene.data, i, c6)
            f[k] += c6[0]
    return f


def _run(scene, duration, quill=None):
    """Step for `duration` [s]; `quill(t)` (t from now) sets the quill target when given."""
    t0 = scene.data.time
    for _ in range(round(duration / scene.model.opt.timestep)):
        if quill is not None:
            scene.data.ctrl[scene.ids.arm_actuators[2]] = quill(scene.data.time - t0)
        scene.step()


def _gripped_box(mu, mass=0.2):
    """A box on the table under the home tcp, jaws closed on it at the force limit.

    Joint-space motion only: the quill descends at 0.2 m/s until the pad centres are
    22 mm above the table, then the gripper is commanded shut (ctrl 0).
    """
    box = _box(mass)
    scene = build_scene([box], mu=mu, seed=0)
    tcp = scene.data.site_xpos[scene.ids.tcp_site].copy()
    R_tcp = scene.data.site_xmat[scene.ids.tcp_site].reshape(3, 3)
    home_yaw = np.arctan2(R_tcp[1, 0], R_tcp[0, 0])  # box axes along the tcp's
    z_box = TABLE_HEIGHT + box.extent[2] / 2
    scene.place(0, np.array([tcp[0], tcp[1], z_box + 1e-4]), _quat_z(home_yaw))
    assert scene.settle().ok
    depth = TCP_Z_RAISED - (TABLE_HEIGHT + 0.022)
    _run(scene, depth / 0.2 + 0.3, quill=lambda t: min(depth, 0.2 * t))
    scene.data.ctrl[scene.ids.gripper_actuator] = 0.0
    _run(scene, 0.8)
    return scene, depth


def _in_tcp_frame(scene, p_world):
    site = scene.ids.tcp_site
    R = scene.data.site_xmat[site].reshape(3, 3)
    return R.T @ (p_world - scene.data.site_xpos[site])


def test_scene_with_objects_compiles_and_steps_without_warnings():
    objs = [load_object(n) for n in ("box", "sphere", "egg", "u_shape")]
    scene = build_scene(objs, mu=0.8, seed=1)
    report = scene.settle(max_time=2.0)
    assert report.ok, report
    home = scene.home_ctrl
    for i in range(500):  # 1 s of deterministic arm motion
        t = i * scene.model.opt.timestep
        scene.data.ctrl[:] = home + 0.2 * np.sin(2 * np.pi * t) * np.array([1, -1, 0.1, 1, -0.5])
        scene.step()
    assert scene.warnings() == {}
    assert scene.names == ("box", "sphere", "egg", "u_shape")


def test_same_seed_gives_an_identical_state_and_another_seed_differs():
    def final_state(seed):
        scene = build_scene([load_object("box"), load_object("circle")], mu=0.5, seed=seed)
        scene.settle(max_time=1.0)
        _run(scene, 0.2)
        return scene.data.qpos.copy(), scene.data.qvel.copy()

    q1, v1 = final_state(11)
    q2, v2 = final_state(11)
    assert np.array_equal(q1, q2) and np.array_equal(v1, v2)
    q3, _ = final_state(12)
    assert not np.array_equal(q1, q3)


def test_placed_objects_do_not_overlap_and_lie_in_the_workspace():
    scene = build_scene([load_object(n) for n in ("box", "box", "capsule", "star")], 0.5, seed=3)
    assert scene.names == ("box", "box_1", "capsule", "star")
    p = scene.initial_poses[:, :3]
    for k in range(len(p)):
        assert WORKSPACE.contains(p[k, :2])
    # no two objects' geoms touch after settling
    assert scene.settle().ok
    for a in range(len(p)):
        for b in range(a + 1, len(p)):
            assert not _contacts(scene, scene.ids.object_geoms[a], scene.ids.object_geoms[b])


@pytest.mark.parametrize("mu", [0.25, 1.0])
def test_pad_object_friction_equals_mu_exactly(mu):
    # mu = 0.25 is below the objects' own friction (0.5): without the pads' priority MuJoCo
    # would take the larger of the two and this would fail.
    scene, _ = _gripped_box(mu)
    found = 0
    for pad in scene.ids.pad_geoms:
        for i in _contacts(scene, [pad], scene.ids.object_geoms[0]):
            c = scene.data.contact[i]
            assert c.friction[0] == mu and c.friction[1] == mu  # both sliding directions
            assert c.dim == 4
            found += 1
    assert found >= 2


def test_grip_force_matches_the_model_limit():
    scene, _ = _gripped_box(mu=1.0)
    limit = robot.grip_force_limit(scene.model)
    forces = _pad_normal_forces(scene)
    assert np.all(np.abs(forces - limit) < 0.1 * limit), forces
    # and the jaws stand still on the box (no chatter): same forces 0.1 s later
    _run(scene, 0.1)
    np.testing.assert_allclose(_pad_normal_forces(scene), forces, rtol=0.02)


def test_lifted_box_does_not_slip_with_mu_1():
    scene, depth = _gripped_box(mu=1.0, mass=0.2)
    p0 = _in_tcp_frame(scene, scene.object_position(0))
    z0 = scene.object_position(0)[2]
    _run(scene, 0.5, quill=lambda t: max(depth - 0.1, depth - 0.2 * t))  # lift 0.1 m
    _run(scene, 2.0)  # hold
    slip = np.linalg.norm(_in_tcp_frame(scene, scene.object_position(0)) - p0)
    assert scene.object_position(0)[2] - z0 > 0.095  # it was lifted
    assert slip < 1e-3
    assert scene.warnings() == {}


def test_table_camera_and_stroke_heights():
    scene = build_scene([], mu=0.5, seed=0)
    m, d = scene.model, scene.data
    top = d.geom_xpos[scene.ids.table_geom][2] + m.geom_size[scene.ids.table_geom][2]
    assert top == pytest.approx(TABLE_HEIGHT, abs=1e-12)
    assert d.site_xpos[scene.ids.tcp_site][2] == pytest.approx(TCP_Z_RAISED, abs=1e-12)
    cam_height = d.cam_xpos[scene.ids.wrist_cam][2] - TABLE_HEIGHT
    assert 0.25 <= cam_height <= 0.35
    # at full quill stroke the pad bottoms would reach below the table top
    d.qpos[scene.ids.arm_qpos[2]] = m.jnt_range[m.joint(robot.ARM_JOINTS[2]).id, 1]
    mujoco.mj_kinematics(m, d)
    pad = scene.ids.pad_geoms[0]
    pad_bottom = d.geom_xpos[pad][2] - m.geom_size[pad][2]
    assert pad_bottom < TABLE_HEIGHT - 0.01


def test_workspace_is_on_the_table_and_reachable_with_the_camera_offset():
    """Link lengths, elbow limit and camera offset read from the compiled model."""
    m = build_scene([], mu=0.5, seed=0).model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    shoulder, elbow, _, wrist = (
        d.xanchor[m.joint(n).id, :2] for n in robot.ARM_JOINTS
    )  # at qpos0: the arm stretched along x
    l1, l2 = np.linalg.norm(elbow - shoulder), np.linalg.norm(wrist - elbow)
    q2_max = m.jnt_range[m.joint(robot.ARM_JOINTS[1]).id, 1]
    camera_offset = np.linalg.norm(d.cam_xpos[m.camera(robot.WRIST_CAMERA).id, :2] - wrist)
    assert (l1, l2) == pytest.approx((0.425, 0.375), abs=1e-12)  # the ADEPT One's links
    corners = np.array(
        [[x, y] for x in WORKSPACE.x_range for y in WORKSPACE.y_range] + [[WORKSPACE.x_min, 0]]
    )
    r = np.linalg.norm(corners - shoulder, axis=1)
    # quill reach annulus: |l1 + l2 e^{i q2}| over |q2| <= q2_max, up to l1 + l2
    r_min = np.abs(l1 + l2 * np.exp(1j * q2_max))
    assert np.all(r - camera_offset > r_min) and np.all(r + camera_offset < l1 + l2)
    assert all(TABLE_TOP.contains(c) for c in corners)


def test_settle_reports_an_object_that_fell_off_the_table():
    scene = build_scene([load_object("sphere")], mu=0.5, seed=0)
    scene.place(0, np.array([1.1, 0.0, TABLE_HEIGHT + 0.2]), np.array([1.0, 0, 0, 0]))
    iterations = scene.model.opt.noslip_iterations
    report = scene.settle(max_time=1.0, no_slip=False)
    assert report.off_table == ("sphere",)
    assert not report.ok
    assert scene.model.opt.noslip_iterations == iterations > 0  # restored after settling


@pytest.mark.parametrize("mu", [-0.1, float("nan")])
def test_bad_mu_is_a_clear_error(mu):
    with pytest.raises(SimError, match="friction coefficient mu"):
        build_scene([], mu=mu, seed=0)


def test_grip_force_sets_the_squeeze_limit_of_each_pad():
    from symgrasp.sim.robot import grip_force_limit

    obj = load_object("box")
    assert grip_force_limit(build_scene([obj], 0.5, 0).model) == pytest.approx(30.0)
    assert grip_force_limit(build_scene([obj], 0.5, 0, grip_force=12.5).model) == pytest.approx(
        12.5
    )
    with pytest.raises(SimError, match="grip force"):
        build_scene([obj], 0.5, 0, grip_force=0.0)
