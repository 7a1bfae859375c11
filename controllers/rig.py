"""The robot on a running scene: arm and gripper commands, the control loop, monitors.

`Rig` is the robot's input/output: the control loop (one IK target per control period,
`substeps` physics steps per period, a whole number: see `control_substeps`), the health
monitors (physics blow-up, the object off
the table, given by the caller), and the frame callback at `FRAME_RATE` of simulated time.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.gripper import GripperControl
from symgrasp.controllers.ik import ArmIK
from symgrasp.controllers.scara import tcp_yaw
from symgrasp.sim.frames import pose_matrix
from symgrasp.sim.names import name_to_id, names_to_ids
from symgrasp.sim.robot import ARM_ACTUATORS, ARM_JOINTS, TCP_SITE

CONTROL_DT = 0.01  # control period [s]
FRAME_RATE = 30.0  # frame callback rate [Hz of simulated time]
# Peak tcp speed of the free moves (quill raised) [m/s]: the paths are also held to
# `symgrasp.controllers.ik.JOINT_SPEED`, which bounds them first on long moves. At 1.0
# instead of 0.4 the survey takes 1.0 s of simulated time instead of 1.9 s, the default
# suite's success unchanged (docs/RESULTS.md, "Episode speed").
MOVE_SPEED = 1.0
# Settling of the arm at a waypoint: joint tracking error [rad or m] and speed.
SETTLE_TOL = 1e-3
SETTLE_SPEED = 0.02
SETTLE_TIME = 1.0  # longest wait for the servos after a path [s]
DIVISIBLE_RTOL = 1e-9  # tolerated relative rounding of control period / physics timestep


def control_substeps(control_dt: float, timestep: float) -> int:
    """Physics steps per control period, refusing a timestep that does not divide it.

    The IK integrates over `control_dt` while the physics advances `substeps` timesteps,
    so the two must agree: like dm_control's ``_check_timesteps_divisible``, a period that
    is not a whole multiple of the timestep (within `DIVISIBLE_RTOL`) is an error, not
    silently rounded.

    Args:
        control_dt: control period [s].
        timestep: physics timestep (``model.opt.timestep``) [s].

    Returns:
        control_dt / timestep as an int, >= 1.

    Raises:
        ControlError: the timestep does not divide the control period.
    """
    ratio = control_dt / timestep
    n = round(ratio)
    if n < 1 or abs(ratio - n) > DIVISIBLE_RTOL * ratio:
        raise ControlError(
            f"the physics timestep {timestep:g} s does not divide the control period "
            f"{control_dt:g} s ({ratio:.6g} steps per period): use {control_dt:g} s / k "
            "for a whole number k"
        )
    return n


class Rig:
    """The robot on a running scene: arm and gripper commands, the control loop, monitors.

    Args:
        model: compiled scene model.
        data: its data, stepped in place.
        monitor: called after every control period; raises `ControlError` to abort (the
            episode's blow-up and object-off-the-table checks).
        on_frame: called at `FRAME_RATE` of simulated time with no arguments.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        monitor: Callable[[], None] = lambda: None,
        on_frame: Callable[[], None] | None = None,
    ):
        self.model = model
        self.data = data
        self.ik = ArmIK(model, CONTROL_DT)
        self.gripper = GripperControl(model)
        self.substeps = control_substeps(CONTROL_DT, model.opt.timestep)
        self.monitor = monitor
        self.on_frame = on_frame
        self._next_frame = data.time
        joints = names_to_ids(model, "joint", ARM_JOINTS)
        self._qadr = np.array([model.jnt_qposadr[j] for j in joints])
        self._dofadr = np.array([model.jnt_dofadr[j] for j in joints])
        self._act = names_to_ids(model, "actuator", ARM_ACTUATORS)
        self.tcp_site = name_to_id(model, "site", TCP_SITE)
        self.deadline = np.inf  # simulated time at which the current phase times out
        self.phase = ""
        # phases run without MuJoCo's no-slip post-solver (`begin_phase`)
        self.free_phases: frozenset[str] = frozenset()
        self._noslip = int(model.opt.noslip_iterations)  # the compiled iterations

    def begin_phase(self, name: str, limit: float) -> None:
        """Start phase `name` under a simulated-time limit [s] (its deadline), with MuJoCo's
        no-slip post-solver off in `free_phases` and at its compiled iterations otherwise.

        The no-slip solver stops a held object creeping in the pads
        (assets/adept1/README.md); it needs the full constraint matrix, whose cost grows
        with the square of the contact rows: an extrusion of 32 convex pieces resting on
        the table (the washer: 128 contacts, 769 rows) stepped 3.6 ms a timestep with it
        and 0.38 ms without (docs/RESULTS.md, "Episode speed").
        """
        self.phase = name
        self.deadline = self.data.time + limit
        self.model.opt.noslip_iterations = 0 if name in self.free_phases else self._noslip

    @property
    def q_arm(self) -> np.ndarray:
        """Measured arm joint positions, shape (4,)."""
        return self.data.qpos[self._qadr].copy()

    @property
    def tcp(self) -> tuple[np.ndarray, float]:
        """Measured tcp position [m], shape (3,), and yaw [rad]."""
        site = self.tcp_site
        return self.data.site_xpos[site].copy(), tcp_yaw(self.data.site_xmat[site])

    @property
    def T_world_tcp(self) -> np.ndarray:
        """Measured tcp pose, shape (4, 4)."""
        return pose_matrix(self.data.site_xmat[self.tcp_site], self.data.site_xpos[self.tcp_site])

    def step(self) -> None:
        """One control period of physics, then the monitors and the frame callback."""
        if self.data.time >= self.deadline:
            raise ControlError(f"the {self.phase} phase", FailureKind.TIMED_OUT)
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.monitor()
        if self.on_frame is not None and self.data.time >= self._next_frame - 1e-9:
            self.on_frame()
            self._next_frame += 1.0 / FRAME_RATE

    def command(self, q_arm: np.ndarray) -> None:
        """Set the arm's joint position targets, shape (4,) (held until the next command)."""
        self.data.ctrl[self._act] = q_arm

    @property
    def q_command(self) -> np.ndarray:
        """The arm's current joint position targets, shape (4,)."""
        return self.data.ctrl[self._act].copy()

    def wait(self, duration: float) -> None:
        """Step with the commands unchanged for `duration` [s] of simulated time."""
        end = self.data.time + duration - 1e-9
        while self.data.time < end:
            self.step()

    def move_to(
        self,
        p_world_tcp: np.ndarray,
        yaw: float,
        speed: float = MOVE_SPEED,
        z_min: float = -np.inf,
        via: tuple[tuple[np.ndarray, float], ...] = (),
    ) -> None:
        """Move the tcp to a position [m] and yaw [rad] along smooth IK paths, then settle.

        Args:
            p_world_tcp, yaw: the target.
            speed: peak tcp speed of the path to it [m/s].
            z_min: lowest tcp z of the IK [m].
            via: (position [m], peak speed [m/s]) of each pose passed through first, at
                the target's yaw, one path after another without settling between them
                (a fast approach, then a slow one); every pose is checked before moving.

        Raises:
            ControlError: an unreachable target (checked in closed form before moving),
                an IK that does not converge, or servos that do not settle in time.
        """
        q_cmd = self.data.ctrl[self._act].copy()
        goals = []
        for p, v in (*via, (p_world_tcp, speed)):
            try:
                q_cmd = self.ik.kinematics.inverse(p, yaw, q_cmd, z_min=z_min)
            except ControlError as err:
                raise ControlError(str(err), FailureKind.UNREACHABLE) from None
            goals.append((q_cmd, v))
        q_cmd = self.data.ctrl[self._act].copy()
        for q_goal, v in goals:
            path = self.ik.path(q_cmd, q_goal, v)
            if not path.converged:
                raise ControlError(
                    f"tcp error {path.position_error * 1e3:.1f} mm, yaw error "
                    f"{path.yaw_error:.3f} rad",
                    FailureKind.IK_NOT_CONVERGED,
                    position_error=path.position_error,
                    yaw_error=path.yaw_error,
                )
            for q in path.q:
                self.data.ctrl[self._act] = q
                self.step()
            q_cmd = path.q[-1]
        self.settle(q_cmd)

    def settle(self, q_target: np.ndarray) -> None:
        """Wait until the arm tracks `q_target` (shape (4,)) and is still."""
        end = self.data.time + SETTLE_TIME
        while self.data.time < end:
            err = np.max(np.abs(self.q_arm - q_target))
            speed = np.max(np.abs(self.data.qvel[self._dofadr]))
            if err < SETTLE_TOL and speed < SETTLE_SPEED:
                return
            self.step()
        raise ControlError(
            f"tracking error {err:.4f} (rad or m)",
            FailureKind.ARM_NOT_SETTLED,
            tracking_error=err,
            speed=speed,
        )
