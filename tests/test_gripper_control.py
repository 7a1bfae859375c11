"""Gripper control on the ADEPT-1 model: opening map, force-limited close, pad contacts."""

import mujoco
import numpy as np
import pytest

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.gripper import GripperControl
from symgrasp.controllers.scara import tcp_yaw
from symgrasp.sim.robot import HOME_KEY, JAW_TENDON, SCENE_PATH

# A 50 mm wide box fixed in the world (no joint) between the open jaws of the home pose.
BOX_SCENE = f"""
<mujoco>
  <include file="{SCENE_PATH}"/>
  <worldbody>
    <body name="box" pos="{{x}} {{y}} {{z}}" euler="0 0 {{yaw}}">
      <geom name="box" type="box" size="0.02 0.025 0.03" mass="0.2"/>
    </body>
  </worldbody>
</mujoco>
"""


def _scene(box_at_tcp: bool):
    probe = mujoco.MjModel.from_xml_path(str(SCENE_PATH))
    data = mujoco.MjData(probe)
    mujoco.mj_resetDataKeyframe(probe, data, probe.key(HOME_KEY).id)
    mujoco.mj_kinematics(probe, data)
    site = probe.site("tcp").id
    tcp = data.site_xpos[site]
    x, y, z = tcp if box_at_tcp else tcp + np.array([0.0, 0.0, -2.0])
    yaw = tcp_yaw(data.site_xmat[site])  # box axes along the tcp's: y is the closing axis
    model = mujoco.MjModel.from_xml_string(BOX_SCENE.format(x=x, y=y, z=z, yaw=yaw))
    data = mujoco.MjData(model)
    key = model.key(HOME_KEY).id
    data.qpos[: probe.nq] = model.key_qpos[key][: probe.nq]
    data.ctrl[:] = model.key_ctrl[key]
    mujoco.mj_forward(model, data)
    return model, data


def _run(model, data, seconds):
    for _ in range(round(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)


def test_width_is_the_tendon_opening():
    """Pad-face geometry against the model's tendon (its length is the opening by design)."""
    model, data = _scene(box_at_tcp=False)
    gripper = GripperControl(model)
    tendon = model.tendon(JAW_TENDON).id
    for q in (0.0, 0.013, 0.05):
        data.qpos[gripper._jaw_qadr] = q
        mujoco.mj_fwdPosition(model, data)
        assert gripper.width(data) == pytest.approx(data.ten_length[tendon], abs=1e-12)
        assert gripper.width(data) == pytest.approx(2 * q, abs=1e-12)
    assert gripper.max_opening == pytest.approx(0.10, abs=1e-9)


@pytest.mark.parametrize("width", [0.02, 0.06, 0.09])
def test_open_to_reaches_the_commanded_width(width):
    model, data = _scene(box_at_tcp=False)
    gripper = GripperControl(model)
    gripper.open_to(data, width)
    _run(model, data, 1.0)
    assert gripper.width(data) == pytest.approx(width, abs=5e-4)


def test_open_beyond_the_maximum_is_a_clear_error():
    model, data = _scene(box_at_tcp=False)
    with pytest.raises(ControlError, match="cannot open the jaws"):
        GripperControl(model).open_to(data, 0.12)


def test_close_on_a_box_touches_both_pads_at_the_force_limit():
    model, data = _scene(box_at_tcp=True)
    gripper = GripperControl(model)
    box = model.body("box").id
    assert not gripper.contacts(data, box).both and not gripper.both_touch(data, box)
    gripper.close(data)
    _run(model, data, 0.8)
    contacts = gripper.contacts(data, box)
    assert contacts.both and gripper.both_touch(data, box)
    # The box is 50 mm across the closing axis (y): the jaws stop on it.
    assert gripper.width(data) == pytest.approx(0.050, abs=1e-3)
    assert gripper.grip_force(data) == pytest.approx(gripper.force_limit, rel=1e-6)
    # Each pad's contact point lies on the box face it touches (y = +-25 mm).
    R_world_box = data.xmat[box].reshape(3, 3)
    ys = sorted(
        (R_world_box.T @ (p - data.xpos[box]))[1]
        for p in (contacts.left_point, contacts.right_point)
    )
    np.testing.assert_allclose(ys, [-0.025, 0.025], atol=1e-3)
    # Counts, forces and points: a plain loop over every contact, for the pads and the jaws.
    for whole_jaws, sides in ((False, [{p} for p in gripper.pads]), (True, gripper.jaw_geoms)):
        c = gripper.contacts(data, box, whole_jaws=whole_jaws)
        assert (c.left_count, c.right_count) == _brute_counts(model, data, sides)[0]
        forces = _brute_counts(model, data, sides)[1]
        assert [c.left_force, c.right_force] == pytest.approx(forces, rel=1e-12)


def _brute_counts(model, data, sides):
    """((left, right) contact count, [left, right] normal force) of the box's geom with
    each side's geoms, summed contact by contact."""
    counts, forces, wrench = [0, 0], [0.0, 0.0], np.zeros(6)
    box_geom = model.geom("box").id
    for i in range(data.ncon):
        pair = {int(data.contact[i].geom1), int(data.contact[i].geom2)}
        for side, geoms in enumerate(sides):
            if box_geom in pair and pair & geoms:
                mujoco.mj_contactForce(model, data, i, wrench)
                counts[side] += 1
                forces[side] += wrench[0]
    return tuple(counts), forces


def test_close_on_nothing_shuts_the_jaws_without_contacts():
    model, data = _scene(box_at_tcp=False)
    gripper = GripperControl(model)
    gripper.close(data)
    _run(model, data, 1.5)
    assert gripper.width(data) < 0.005
    contacts = gripper.contacts(data, model.body("box").id)
    assert contacts.left_count == contacts.right_count == 0
    assert not gripper.both_touch(data, model.body("box").id)
