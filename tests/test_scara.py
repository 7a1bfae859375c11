"""Closed-form SCARA kinematics against MuJoCo's own forward kinematics of the model.

The references here read nothing but the compiled model: MuJoCo's forward kinematics
(`mj_kinematics`), the joint ranges, and a numerical solve (a dense joint grid, refined by
bounded least squares) of where the tcp can go.
"""

import mujoco
import numpy as np
import pytest
from scipy.optimize import least_squares

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.scara import ScaraKinematics, tcp_yaw
from symgrasp.planner.periodic import wrap_angle
from symgrasp.sim.names import name_to_id, names_to_ids
from symgrasp.sim.robot import ARM_JOINTS, SCENE_PATH, TCP_SITE

ELBOW_UP, ELBOW_DOWN = (np.array([0.0, b, 0.0, 0.0]) for b in (1.2, -1.2))  # the two branches


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(SCENE_PATH))


@pytest.fixture(scope="module")
def kin(model):
    return ScaraKinematics.from_model(model)


class MujocoTcp:
    """The tcp position and yaw at arm joint positions q, by MuJoCo's forward kinematics."""

    def __init__(self, model):
        self.model, self.data = model, mujoco.MjData(model)
        self.qadr = model.jnt_qposadr[names_to_ids(model, "joint", ARM_JOINTS)]
        self.site = name_to_id(model, "site", TCP_SITE)
        self.ranges = model.jnt_range[names_to_ids(model, "joint", ARM_JOINTS)]

    def __call__(self, q):
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site].copy(), tcp_yaw(self.data.site_xmat[self.site])


def test_forward_matches_mujoco_and_inverse_recovers_the_joints(model, kin):
    fk = MujocoTcp(model)
    rng = np.random.default_rng(2)
    for _ in range(200):
        q = rng.uniform(fk.ranges[:, 0], fk.ranges[:, 1])
        p, yaw = fk(q)
        p_kin, yaw_kin = kin.forward(q)
        np.testing.assert_allclose(p_kin, p, atol=1e-12)
        assert abs(wrap_angle(yaw_kin - yaw)) < 1e-12
        # q_near on the same elbow branch, other joints perturbed: the exact q comes back,
        # and MuJoCo puts the tcp where it was asked to go.
        q_near = q + rng.normal(scale=0.05, size=4)
        q_near[1] = q[1]
        q_back = kin.inverse(p, yaw, q_near)
        np.testing.assert_allclose(q_back, q, atol=1e-7)
        p_back, yaw_back = fk(q_back)
        np.testing.assert_allclose(p_back, p, atol=1e-9)
        assert abs(wrap_angle(yaw_back - yaw)) < 1e-9


def test_reach_annulus_is_the_measured_link_lengths(model, kin):
    """0.800 m at full extension (the ADEPT One's specification), |l1 - l2| inside."""
    fk = MujocoTcp(model)
    p_stretched, _ = fk(np.zeros(4))
    shoulder = fk.data.xanchor[name_to_id(model, "joint", ARM_JOINTS[0]), :2].copy()
    p_folded, _ = fk(np.array([0.0, np.pi, 0.0, 0.0]))  # elbow folded back (beyond range)
    r_in, r_out = kin.wrist_reach  # the tcp is on the wrist axis (kin.c = 0)
    assert r_out == pytest.approx(np.linalg.norm(p_stretched[:2] - shoulder), abs=1e-12)
    assert r_out == pytest.approx(0.800, abs=1e-9)
    assert r_in == pytest.approx(np.linalg.norm(p_folded[:2] - shoulder), abs=1e-12)


def _reference_reachable(fk, grid, target_xy, yaw):
    """Residual [m] of the best in-range joints for a tcp target (xy, yaw), from MuJoCo.

    The nearest point of a dense (q1, q2) grid starts a bounded least-squares solve over
    (q1, q2, q4) of MuJoCo's forward kinematics; the residual is about 0 when the target
    is reachable and its distance from the reachable set otherwise.
    """
    q_grid, xy_grid = grid
    lo, hi = fk.ranges[[0, 1, 3], 0], fk.ranges[[0, 1, 3], 1]
    best = np.inf
    for k in np.argsort(np.linalg.norm(xy_grid - target_xy, axis=1))[:2]:
        if best < 1e-9:
            break
        q1, q2 = q_grid[k]
        _, yaw_grid = fk(np.array([q1, q2, 0.0, 0.0]))
        q4 = np.clip(wrap_angle(yaw - yaw_grid), lo[2], hi[2])

        def residual(x):
            p, y = fk(np.array([x[0], x[1], 0.0, x[2]]))
            return [*(p[:2] - target_xy), 0.1 * wrap_angle(y - yaw)]

        x0 = np.clip([q1, q2, q4], lo + 1e-9, hi - 1e-9)
        fit = least_squares(residual, x0, bounds=(lo, hi), xtol=1e-12, ftol=1e-12, gtol=1e-12)
        best = min(best, float(np.linalg.norm(fit.fun)))
    return best


def test_reachability_agrees_with_a_brute_force_solve_of_the_model(model, kin):
    """The closed form's verdict (either elbow branch) against MuJoCo's kinematics.

    Targets on a polar grid around the base, some behind it (the shoulder limit) and some
    beyond the reach or inside the hole; yaw 0 and 2.5 rad.
    """
    fk = MujocoTcp(model)
    q1 = np.linspace(*fk.ranges[0], 241)
    q2 = np.linspace(*fk.ranges[1], 241)
    q_grid = np.array([(a, b) for a in q1 for b in q2])
    xy_grid = np.array([fk(np.array([a, b, 0.0, 0.0]))[0][:2] for a, b in q_grid])
    z = fk(np.zeros(4))[0][2] - 0.05
    disagree, counts = [], {True: 0, False: 0}
    for r in (0.12, 0.3, 0.5, 0.79, 0.85):
        for phi in np.linspace(-np.pi, np.pi, 12, endpoint=False):
            for yaw in (0.0, 2.5):
                target = np.array([r * np.cos(phi), r * np.sin(phi), z])
                closed_form = False
                for q_near in (ELBOW_UP, ELBOW_DOWN):
                    try:
                        kin.inverse(target, yaw, q_near)
                        closed_form = True
                    except ControlError:
                        pass
                residual = _reference_reachable(fk, (q_grid, xy_grid), target[:2], yaw)
                if residual < 1e-4 * 0.1:  # reachable: the solve lands on the target
                    reference = True
                elif residual > 1e-3:  # at least 1 mm from anywhere the tcp can go
                    reference = False
                else:  # on the boundary of the reachable set: no verdict
                    continue
                counts[reference] += 1
                if closed_form != reference:
                    disagree.append((r, round(phi, 3), yaw, closed_form, residual))
    assert not disagree
    assert counts[True] > 40 and counts[False] > 40  # both verdicts were exercised


@pytest.mark.parametrize(
    ("target", "z_min", "cause"),
    [
        ((0.9, 0.0, 0.55), -np.inf, "outside the reach annulus"),  # beyond 0.8 m
        ((0.02, 0.0, 0.55), -np.inf, "outside the reach annulus"),  # inside the hole
        ((-0.79, 0.0, 0.55), -np.inf, "shoulder joint beyond its limit"),  # behind the base
        ((0.6, 0.0, 0.80), -np.inf, "beyond the quill stroke"),  # above the raised quill
        ((0.6, 0.0, 0.505), 0.52, "below the table"),
    ],
)
def test_unreachable_targets_name_their_cause(kin, target, z_min, cause):
    with pytest.raises(ControlError, match=cause):
        kin.inverse(np.array(target), 0.0, ELBOW_UP, z_min=z_min)


def test_inverse_path_is_inverse_pose_by_pose_and_stops_where_reach_ends(kin):
    """Along a line through the workspace with the yaw turning past pi, the vectorised
    path equals `inverse` at each pose nearest the previous one; a line running out of
    the annulus ends at its last reachable pose."""
    q = np.array([0.0, 1.2, 0.0, 0.0])
    f = np.linspace(0.0, 1.0, 60)[:, None]
    p = np.array([0.55, -0.25, 0.6]) + f * np.array([-0.1, 0.45, -0.05])
    yaw = 0.3 + 3.5 * f[:, 0]
    path, reached = kin.inverse_path(p, yaw, q)
    assert reached and path.shape == (60, 4)
    for pk, yk, qk in zip(p, yaw, path, strict=True):
        q = kin.inverse(pk, yk, q)
        np.testing.assert_allclose(qk, q, atol=1e-12)
    far = np.array([0.5, 0.0, 0.6]) + f * np.array([1.0, 0.0, 0.0])  # out to 1.5 m
    path, reached = kin.inverse_path(far, np.zeros(60), np.array([0.0, 1.2, 0.0, 0.0]))
    assert not reached and 0 < len(path) < 60
    kin.inverse(far[len(path) - 1], 0.0, path[-2])  # the last one kept is reachable
    with pytest.raises(ControlError):
        kin.inverse(far[len(path)], 0.0, path[-1])
