"""Inverse kinematics of the SCARA arm: speed-limited joint paths, and mink's servo.

`ArmIK.path` is a smooth, speed-limited path of joint position targets at the control
rate towards a known pose, in closed form (`symgrasp.controllers.scara.ScaraKinematics`:
four joints, exactly determined by a tcp position and yaw). `ArmIK.servo` runs mink on the
compiled model towards a target that moves between calls (the closed loop,
`symgrasp.controllers.servo`): a frame task on the tcp site weighing the position fully and
the orientation only about the tcp's (vertical) z axis, a light posture task,
configuration and velocity limits, the other degrees of freedom frozen. Targets are
validated first, in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.scara import ScaraKinematics, tcp_yaw
from symgrasp.planner.periodic import wrap_angle
from symgrasp.sim.names import name_to_id, names_to_ids
from symgrasp.sim.robot import ARM_JOINTS, TCP_SITE

# Joint speed limits of the path [rad/s] for hinges, [m/s] for the quill: gentle fractions
# of the ADEPT One's rated speeds, so the position servos track without overshoot.
JOINT_SPEED = (2.0, 2.5, 0.4, 4.0)
# Yaw rate of the moving target [rad/s] (its speed is the caller's).
YAW_RATE = 2.5
# Weight of the tcp yaw error relative to the position error [m/rad].
YAW_COST = 0.2
# Posture regulariser weight (relative to the frame task), keeps the elbow branch.
POSTURE_COST = 1e-3
# Convergence tolerances of the IK: position [m] and yaw [rad].
POSITION_TOL = 2e-4
YAW_TOL = 2e-3
# Stretches of a path's ease until no joint is faster than JOINT_SPEED (one is enough
# but for round-off: the joints' steps scale with the ease's duration).
MAX_STRETCHES = 4
SOLVER = "daqp"


@dataclass(frozen=True)
class ArmPath:
    """Joint position targets at the control rate, from the current pose to a target.

    Attributes:
        q: joint targets (q1, q2, q3, q4), shape (N, 4), one per control step.
        converged: whether the IK reached the target within tolerance.
        position_error: final tcp position error of the IK [m].
        yaw_error: final tcp yaw error of the IK [rad].
        iterations: IK steps taken.
    """

    q: np.ndarray
    converged: bool
    position_error: float
    yaw_error: float
    iterations: int


class ArmIK:
    """Differential IK with mink on the arm of a compiled model.

    Every degree of freedom other than the four arm joints (gripper, free objects) is
    frozen by an equality constraint, so the IK can run on the full scene model.
    """

    def __init__(self, model: mujoco.MjModel, control_dt: float):
        """Build the tasks and limits.

        Args:
            model: compiled MuJoCo model containing the ADEPT-1 arm (names in sim/robot.py).
            control_dt: control period, the IK integration step [s].
        """
        self.model = model
        self.control_dt = float(control_dt)
        self.kinematics = ScaraKinematics.from_model(model)
        ids = names_to_ids(model, "joint", ARM_JOINTS)
        self._site = name_to_id(model, "site", TCP_SITE)
        self._qadr = np.array([model.jnt_qposadr[j] for j in ids])
        arm_dofs = [int(model.jnt_dofadr[j]) for j in ids]
        self.configuration = mink.Configuration(model)
        self.frame_task = mink.FrameTask(
            TCP_SITE, "site", position_cost=1.0, orientation_cost=(0.0, 0.0, YAW_COST)
        )
        posture_cost = np.zeros(model.nv)
        posture_cost[arm_dofs] = POSTURE_COST
        self.posture_task = mink.PostureTask(model, cost=posture_cost)
        self.limits = [
            mink.ConfigurationLimit(model),
            mink.VelocityLimit(model, dict(zip(ARM_JOINTS, JOINT_SPEED, strict=True))),
        ]
        frozen = [i for i in range(model.nv) if i not in arm_dofs]
        self.constraints = [mink.DofFreezingTask(model, dof_indices=frozen)] if frozen else []

    def set_posture(self, q_arm: np.ndarray) -> None:
        """Set the posture the regulariser pulls towards, shape (4,)."""
        q = self.configuration.q
        q[self._qadr] = q_arm
        self.posture_task.set_target(q)

    def _tcp_error(self, p: np.ndarray, yaw: float) -> tuple[float, float]:
        data = self.configuration.data
        pos_err = float(np.linalg.norm(data.site_xpos[self._site] - p))
        yaw_err = abs(wrap_angle(tcp_yaw(data.site_xmat[self._site]) - yaw))
        return pos_err, yaw_err

    def _step(self) -> None:
        try:
            v = mink.solve_ik(
                self.configuration,
                [self.frame_task, self.posture_task],
                self.control_dt,
                SOLVER,
                damping=1e-9,
                limits=self.limits,
                constraints=self.constraints,
            )
        except mink.NoSolutionFound:
            raise ControlError("the QP has no solution", FailureKind.IK_NOT_CONVERGED) from None
        self.configuration.integrate_inplace(v, self.control_dt)

    def path(self, q_start: np.ndarray, q_goal: np.ndarray, speed: float) -> ArmPath:
        """Joint targets from `q_start` to the tcp pose of `q_goal` at bounded speed, in
        closed form (`ScaraKinematics.inverse` at every control period).

        `q_goal` comes from `kinematics.inverse` (which validated the target): the path
        aims at its tcp pose. The target moves on the straight line from the start tcp
        position with a cubic ease in and out whose peak speed is `speed` (the peak of the
        ease is 1.5 times its mean), its yaw turns the way the wrist must turn to reach
        `q_goal` (not necessarily the shorter way, because of the wrist's limits) at
        `YAW_RATE`; each period's joints are the closed form's at that pose nearest the
        last period's (the elbow's branch and the hinges' turns followed continuously),
        and the ease is stretched until no joint moves faster than `JOINT_SPEED`. The
        SCARA's four joints are exactly determined by a position and a yaw, so the path
        is exact where a differential IK (mink: the closed loop's `servo`, whose target
        moves) would integrate towards it: the old mink path took 23 % of an episode.

        Args:
            q_start: current arm joint positions, shape (4,).
            q_goal: joint positions of the target pose, shape (4,).
            speed: peak Cartesian speed of the moving target [m/s].

        Returns:
            The path; `converged` is False when a pose on the way is out of reach (the
            path then ends at the last reachable one).
        """
        q_start = np.asarray(q_start, dtype=float)
        q_goal = np.asarray(q_goal, dtype=float)
        kin = self.kinematics
        p0, yaw0 = kin.forward(q_start)
        p1, yaw1 = kin.forward(q_goal)
        s1, s2, _, s4 = kin.signs
        dq = q_goal - q_start
        dyaw = s1 * dq[0] + s2 * dq[1] + s4 * dq[3]
        duration = 1.5 * max(np.linalg.norm(p1 - p0) / speed, abs(dyaw) / YAW_RATE)
        n_move = max(1, int(np.ceil(duration / self.control_dt)))
        step_limit = np.asarray(JOINT_SPEED) * self.control_dt
        for _ in range(MAX_STRETCHES):
            q, reached = self._eased(q_start, p0, p1, yaw0, dyaw, n_move)
            fastest = np.max(np.abs(np.diff(np.vstack([q_start, q]), axis=0)) / step_limit)
            if not reached or fastest <= 1.0:
                break
            n_move = int(np.ceil(n_move * fastest * (1.0 + 1e-9)))
        p_end, yaw_end = kin.forward(q[-1])
        pos_err = float(np.linalg.norm(p_end - p1))
        yaw_err = abs(wrap_angle(yaw_end - yaw1))
        converged = reached and pos_err < POSITION_TOL and yaw_err < YAW_TOL
        return ArmPath(q, converged, pos_err, yaw_err, len(q))

    def _eased(
        self,
        q_start: np.ndarray,
        p0: np.ndarray,
        p1: np.ndarray,
        yaw0: float,
        dyaw: float,
        n_move: int,
    ) -> tuple[np.ndarray, bool]:
        """The closed form's joints at each of `n_move` eased poses, shape (N, 4), and
        whether every pose was reachable (else the path ends before the first that is not)."""
        f = np.arange(1, n_move + 1) / n_move
        f = f * f * (3.0 - 2.0 * f)
        q, reached = self.kinematics.inverse_path(
            p0 + f[:, None] * (p1 - p0), yaw0 + f * dyaw, q_start
        )
        return (q if len(q) else q_start[None]), reached

    def start_servo(self, q_arm: np.ndarray) -> None:
        """Start servoing (`servo`) from the commanded joints ``q_arm``, shape (4,)."""
        q = self.configuration.q
        q[self._qadr] = np.asarray(q_arm, dtype=float)
        self.configuration.update(q)
        self.set_posture(q_arm)

    def servo(self, p_world_tcp: np.ndarray, yaw: float) -> np.ndarray:
        """One IK step (one control period, within the velocity limits) towards a tcp
        target that may move between calls; returns the joint targets, shape (4,)."""
        target = mink.SE3.from_rotation_and_translation(
            mink.SO3.from_matrix(self.kinematics.rotation(yaw)), np.asarray(p_world_tcp, float)
        )
        self.frame_task.set_target(target)
        self._step()
        return self.configuration.q[self._qadr].copy()
