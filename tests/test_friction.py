"""Textbook friction against its closed forms, on the contact settings the robot runs.

Every scene takes its options and the pads' contact parameters from the compiled robot
scene (`symgrasp.bench.friction_setup.robot_scene_model`, `pad_settings`): a block on a
plane carrying the pad's parameters, tilted or pushed; the robot's own gripper holding a
box under its weight plus a horizontal force (combined load), and a sphere (one contact
per pad) under a torque about the grasp axis. Below each friction limit nothing may
creep; above it the body must slide, on the plane with Coulomb's acceleration.

Creep is measured after a 0.3 s settling; "no measurable creep" is < 0.001 mm/s (the
options before issue 13, without the no-slip post-solver, creep 0.008 to 3 mm/s here: see
`test_the_measurement_sees_the_creep_of_the_soft_solver`).
"""

import numpy as np
import pytest

from symgrasp.bench import friction_grip as grip
from symgrasp.bench import friction_plane as plane
from symgrasp.bench import friction_setup as contact

MU = contact.MU
NO_CREEP = 1e-6  # [m/s] on the plane: 0.001 mm/s
HELD_CREEP = 1e-5  # [m/s] in the jaws: 0.01 mm/s (issue 13's target: 0.1 mm/s at 90 %)
NO_TURN = 1e-3  # [rad/s]
ACCELERATION_TOL = 0.05  # sliding acceleration against Coulomb's
THRESHOLD_TOL = 0.02  # tilted plane threshold against atan(mu)


@pytest.fixture(scope="module")
def source():
    """The robot scene compiled at mu = MU: options and pad parameters."""
    return contact.robot_scene_model(MU)


@pytest.fixture(scope="module")
def source_05():
    return contact.robot_scene_model(0.5)


@pytest.fixture(scope="module")
def held_box():
    scene = grip.gripped("box", grip.BOX_MASS)
    return scene, grip.snapshot(scene)


@pytest.fixture(scope="module")
def held_sphere():
    scene = grip.gripped("sphere")
    return scene, grip.snapshot(scene)


def _fresh(held):
    scene, state = held
    grip.restore(scene, state)
    return scene


# ------------------------------------------------------------------------ settings


@pytest.mark.parametrize("mu", [0.3, 1.0])
def test_pad_contact_settings_are_the_readme_ones(mu):
    model = contact.robot_scene_model(mu)
    pad = contact.pad_settings(model)
    assert pad.condim == 4 and pad.priority == 1
    # sliding mu, torsional (2/3) a mu for a uniformly pressed disc of radius a = 7.5 mm
    assert pad.friction[0] == mu
    assert pad.friction[1] == pytest.approx(2.0 / 3.0 * 0.0075 * mu, rel=1e-12)
    assert model.opt.noslip_iterations >= 1 and model.opt.noslip_tolerance <= 1e-8


# ------------------------------------------------------------------- tilted plane


@pytest.mark.parametrize("ratio", [0.9, 0.98])
def test_block_on_a_plane_tilted_below_atan_mu_holds_still_for_5_s(source, ratio):
    motion = plane.tilted_plane(source, ratio, hold=5.0)
    assert abs(motion.creep) < NO_CREEP, f"creep {motion.creep * 1e3:.4f} mm/s"


@pytest.mark.parametrize("ratio", [1.05, 1.2])
@pytest.mark.parametrize("mu", [0.3, 0.5])
def test_block_on_a_plane_tilted_above_atan_mu_slides_at_g_sin_minus_mu_cos(
    source, source_05, mu, ratio
):
    motion = plane.tilted_plane(source if mu == MU else source_05, ratio, hold=1.0)
    theta = np.arctan(ratio * mu)
    theory = 9.81 * (np.sin(theta) - mu * np.cos(theta))
    assert motion.theory == pytest.approx(theory)
    assert motion.acceleration == pytest.approx(theory, rel=ACCELERATION_TOL)


def test_tilted_plane_threshold_is_atan_mu(source):
    k = plane.tilt_threshold(source)  # tan(threshold) / mu
    error = np.arctan(k * MU) / np.arctan(MU) - 1.0
    assert abs(error) < THRESHOLD_TOL, f"threshold {k:.4f} mu: {error * 100:+.2f} %"


# ------------------------------------------------------------------ sideways push


@pytest.mark.parametrize("ratio", [0.5, 0.9])
def test_block_pushed_below_mu_m_g_holds_still(source, ratio):
    motion = plane.sideways_push(source, ratio, hold=5.0)
    assert abs(motion.creep) < NO_CREEP, f"creep {motion.creep * 1e3:.4f} mm/s"


@pytest.mark.parametrize("ratio", [1.05, 1.2])
def test_block_pushed_above_mu_m_g_slides_at_the_excess_over_mu_g(source, ratio):
    motion = plane.sideways_push(source, ratio, hold=1.0)
    assert motion.theory == pytest.approx((ratio - 1.0) * MU * 9.81)
    assert motion.acceleration == pytest.approx(motion.theory, rel=ACCELERATION_TOL)


# ------------------------------------------------------- the gripper: combined load


@pytest.mark.parametrize("ratio", [0.5, 0.9])
def test_squeezed_box_under_weight_and_side_force_inside_the_cone_holds(held_box, ratio):
    scene = _fresh(held_box)
    load = grip.grip_load(scene, ratio, "combined")
    weight = load.mass * 9.81
    # a combined load: the weight and the side force together reach the ratio
    assert np.hypot(weight, np.linalg.norm(load.force)) == pytest.approx(ratio * load.limit)
    assert load.limit == pytest.approx(2.0 * MU * 30.0, rel=0.01)  # 2 mu F_grip
    creep = grip.hold_under_load(scene, ratio, "combined", hold=1.0)
    assert creep < HELD_CREEP, f"creep {creep * 1e3:.4f} mm/s"


@pytest.mark.parametrize("ratio", [1.02, 1.1])
def test_squeezed_box_under_weight_and_side_force_outside_the_cone_slides(held_box, ratio):
    """Above the cone the box slides out of the jaws, but slower than Coulomb's law says
    (5 mm in 1.3 to 4 times Coulomb's time): while slipping, MuJoCo's convex contact pushes
    the pads apart, which the damped jaws resist with extra squeeze (README.md)."""
    scene = _fresh(held_box)
    took, coulomb = grip.slip_onset(scene, ratio, "combined", reach=0.005, t_max=0.5)
    assert took is not None, f"not 5 mm in 0.5 s (Coulomb: {coulomb * 1e3:.0f} ms)"


# ------------------------------------------------------------- the gripper: torsion


@pytest.mark.parametrize("ratio", [0.5, 0.9])
def test_torque_about_the_grasp_axis_below_the_torsional_limit_holds(held_sphere, ratio):
    scene = _fresh(held_sphere)
    load = grip.grip_load(scene, ratio, "torsion")
    mu_t = scene.model.geom_friction[scene.ids.pad_geoms[0], 1]
    assert load.limit == pytest.approx(2.0 * mu_t * 30.0, rel=0.01)  # 2 mu_t F_grip
    turn = grip.hold_under_load(scene, ratio, "torsion", hold=1.0)
    assert turn < NO_TURN, f"turns {turn:.5f} rad/s"


@pytest.mark.parametrize("ratio", [1.2, 1.5])
def test_torque_about_the_grasp_axis_above_the_torsional_limit_turns_at_coulomb_rate(
    held_sphere, ratio
):
    """0.2 rad from rest within 25 % (+ one step) of the time Coulomb's law gives."""
    scene = _fresh(held_sphere)
    took, coulomb = grip.slip_onset(scene, ratio, "torsion", reach=0.2, t_max=0.5)
    assert took is not None
    assert took <= 1.25 * coulomb + scene.model.opt.timestep, (took, coulomb)


def test_the_measurement_sees_the_creep_of_the_soft_solver():
    """Without the no-slip post-solver (the options before issue 13) the same measurement
    finds the creep the issue reported: these tests can fail."""
    scene = grip.gripped("sphere", options=contact.BEFORE_OPTIONS)
    assert grip.hold_under_load(scene, 0.9, "combined", hold=1.0) > 1e-4  # > 0.1 mm/s
    assert grip.hold_under_load(scene, 0.9, "torsion", hold=1.0) > 0.1  # rad/s


# ---------------------------------------------------------------------------- slow


@pytest.mark.slow
@pytest.mark.parametrize("mu", [0.5, 1.0])
@pytest.mark.parametrize("ratio", [0.5, 0.9, 0.98])
def test_tilted_plane_holds_still_at_other_mu(mu, ratio):
    motion = plane.tilted_plane(contact.robot_scene_model(mu), ratio, hold=5.0)
    assert abs(motion.creep) < NO_CREEP


@pytest.mark.slow
@pytest.mark.parametrize("mu", [0.5, 1.0])
def test_tilted_plane_threshold_at_other_mu(mu):
    k = plane.tilt_threshold(contact.robot_scene_model(mu))
    assert abs(np.arctan(k * mu) / np.arctan(mu) - 1.0) < THRESHOLD_TOL


@pytest.mark.slow
@pytest.mark.parametrize("mass", [None, 0.1, 0.2])
@pytest.mark.parametrize("ratio", [0.5, 0.9])
def test_squeezed_box_holds_for_5_s(mass, ratio):
    scene = grip.gripped("box", mass)
    creep = grip.hold_under_load(scene, ratio, "combined", hold=5.0)
    assert creep < HELD_CREEP, f"creep {creep * 1e3:.4f} mm/s"


@pytest.mark.slow
@pytest.mark.parametrize("ratio", [0.5, 0.9])
def test_torque_below_the_torsional_limit_holds_for_5_s(held_sphere, ratio):
    scene = _fresh(held_sphere)
    assert grip.hold_under_load(scene, ratio, "torsion", hold=5.0) < NO_TURN / 5


@pytest.mark.slow
@pytest.mark.parametrize("name", ["smile", "cookie_cutter_bell", "gaussian_bell", "heart"])
def test_held_extrusions_do_not_creep_under_weight_and_side_force(name):
    scene = grip.gripped(name)
    state = grip.snapshot(scene)
    for ratio in (0.5, 0.9):
        grip.restore(scene, state)
        creep = grip.hold_under_load(scene, ratio, "combined", hold=3.0)
        assert creep < HELD_CREEP, f"{name} at {ratio}: creep {creep * 1e3:.4f} mm/s"
