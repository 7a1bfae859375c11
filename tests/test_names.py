"""One name-to-id lookup: a wrong name is a SimError that lists the names that exist."""

import mujoco
import pytest

from symgrasp.controllers.gripper import GripperControl
from symgrasp.controllers.rig import Rig
from symgrasp.controllers.scara import ScaraKinematics
from symgrasp.sim import robot
from symgrasp.sim.errors import SimError
from symgrasp.sim.names import name_to_id, names_of, names_to_ids
from symgrasp.sim.scene_ids import SceneIds


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(robot.SCENE_PATH))


def test_names_resolve_to_mujocos_ids(model):
    for kind, names in (
        ("joint", robot.ARM_JOINTS),
        ("actuator", robot.ARM_ACTUATORS),
        ("geom", robot.PAD_GEOMS),
    ):
        ids = names_to_ids(model, kind, names)
        assert ids.dtype.kind == "i"
        assert [getattr(model, kind)(n).id for n in names] == list(ids)
    assert name_to_id(model, "site", robot.TCP_SITE) == model.site(robot.TCP_SITE).id
    assert name_to_id(model, "key", robot.HOME_KEY) == 0


def test_a_wrong_name_is_an_error_listing_the_real_names(model):
    with pytest.raises(SimError) as err:
        name_to_id(model, "joint", "joint5")
    message = str(err.value)
    assert "no joint named 'joint5'" in message
    for real in robot.ARM_JOINTS:  # the first names of that kind are listed
        assert repr(real) in message
    assert set(robot.ARM_JOINTS) <= set(names_of(model, "joint"))
    with pytest.raises(SimError, match=r"no site named 'tool' \(it has 'tcp'\)"):
        name_to_id(model, "site", "tool")
    with pytest.raises(SimError, match="unknown element kind 'link'"):
        name_to_id(model, "link", "joint1")


def test_a_long_list_of_names_is_cut_short():
    geoms = "".join(f"<geom name='g{i}' size='0.1'/>" for i in range(20))
    many = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{geoms}</worldbody></mujoco>")
    with pytest.raises(SimError, match=r"'g11' and 8 more\)$"):
        name_to_id(many, "geom", "g20")


# A model with one named body and joint and none of the robot's names.
BARE = "<mujoco><worldbody><body name='b'><joint name='j'/><geom size='.1'/></body></worldbody>"
BARE += "</mujoco>"


@pytest.mark.parametrize(
    "build",
    [
        ScaraKinematics.from_model,
        GripperControl,
        lambda m: Rig(m, mujoco.MjData(m)),
        lambda m: SceneIds.resolve(m, []),
        robot.gripper_geometry,
    ],
    ids=["scara", "gripper", "rig", "scene_ids", "gripper_geometry"],
)
def test_every_lookup_of_a_model_without_the_robot_fails_with_the_names(build):
    """No lookup of the robot's names can silently take MuJoCo's -1 (the last element)."""
    bare = mujoco.MjModel.from_xml_string(BARE)
    with pytest.raises(SimError, match=r"^the model has no \w+ named '\w+' \(it has "):
        build(bare)
