"""The control loop: whole physics steps per control period, or a clear refusal."""

import mujoco
import numpy as np
import pytest

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.rig import CONTROL_DT, Rig, control_substeps
from symgrasp.sim import robot


def test_substeps_are_the_whole_ratio():
    assert control_substeps(0.01, 0.002) == 5
    assert control_substeps(0.01, 0.01) == 1
    assert control_substeps(0.01, 0.001) == 10
    assert control_substeps(0.3, 0.1) == 3  # 0.3 / 0.1 = 2.9999999999999996: rounding only


@pytest.mark.parametrize("timestep", [0.003, 0.0021, 0.02, 0.01 / 5 * (1 + 1e-7)])
def test_a_timestep_that_does_not_divide_the_period_is_refused(timestep):
    with pytest.raises(ControlError, match="does not divide the control period"):
        control_substeps(0.01, timestep)


def test_the_rig_refuses_such_a_model_and_takes_the_scene_as_it_is():
    model = mujoco.MjModel.from_xml_path(str(robot.SCENE_PATH))
    assert Rig(model, mujoco.MjData(model)).substeps == round(CONTROL_DT / model.opt.timestep)
    model.opt.timestep = 0.003
    with pytest.raises(ControlError, match=r"timestep 0.003 s does not divide .* 0.01 s"):
        Rig(model, mujoco.MjData(model))


def test_a_control_period_is_its_physics_steps_one_by_one_bit_for_bit():
    """`Rig.step` advances the physics in one ``mj_step(nstep=substeps)``: the state of
    stepping one timestep at a time, exactly."""
    model = mujoco.MjModel.from_xml_path(str(robot.SCENE_PATH))
    rig, one_by_one = Rig(model, mujoco.MjData(model)), mujoco.MjData(model)
    rig.data.ctrl[:] = one_by_one.ctrl[:] = 0.3  # every joint moving
    for _ in range(3):
        rig.step()
        for _ in range(rig.substeps):
            mujoco.mj_step(model, one_by_one)
    assert rig.data.time == one_by_one.time
    assert np.array_equal(rig.data.qpos, one_by_one.qpos)
    assert np.array_equal(rig.data.qvel, one_by_one.qvel)


def test_the_no_slip_solver_is_off_in_the_free_phases_only():
    model = mujoco.MjModel.from_xml_path(str(robot.SCENE_PATH))
    compiled = model.opt.noslip_iterations
    rig = Rig(model, mujoco.MjData(model))
    rig.free_phases = frozenset({"survey"})
    rig.begin_phase("survey", 2.0)
    assert model.opt.noslip_iterations == 0 and rig.deadline == rig.data.time + 2.0
    rig.begin_phase("close", 1.0)
    assert model.opt.noslip_iterations == compiled > 0 and rig.phase == "close"
