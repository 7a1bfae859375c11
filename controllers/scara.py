"""Closed-form kinematics of the SCARA arm, measured from the compiled MuJoCo model.

The ADEPT-1 has four degrees of freedom (shoulder and elbow hinges about vertical axes, a
vertical quill, a wrist roll), so a tcp pose is a position and a yaw: the tcp's z axis is
vertical by construction. `ScaraKinematics` validates a target before anything moves
(outside the reach annulus, beyond a joint limit, below the table floor), gives the joint
positions of a reachable one (`inverse`), or of a sequence of poses, continuously
(`inverse_path`: the IK paths of `symgrasp.controllers.ik`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from symgrasp.controllers.errors import ControlError
from symgrasp.planner.periodic import wrap_angle
from symgrasp.sim.names import name_to_id, names_to_ids
from symgrasp.sim.robot import ARM_JOINTS, TCP_SITE


def _rot2(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def tcp_yaw(xmat: np.ndarray) -> float:
    """Yaw of a frame whose z axis is vertical: the angle of its x axis in world xy [rad].

    Args:
        xmat: rotation matrix, shape (9,) or (3, 3), frame to world.
    """
    R = np.asarray(xmat).reshape(3, 3)
    return float(np.arctan2(R[1, 0], R[0, 0]))


@dataclass(frozen=True)
class ScaraKinematics:
    """Closed-form kinematics of a SCARA arm, measured from a compiled model.

    With the joints q = (q1, q2, q3, q4) and the hinge signs s_i (+1 when the axis points
    up), the shoulder axis at S, the elbow axis at E, the wrist axis at W and the tcp at T:
    E = S + R(s1 q1) a, W = E + R(s1 q1 + s2 q2) b, T = W + R(s1 q1 + s2 q2 + s4 q4) c,
    z_T = z0 + s3 q3, yaw = yaw0 + s1 q1 + s2 q2 + s4 q4, where a, b, c are the horizontal
    vectors S->E, E->W, W->T at q = 0.

    Attributes:
        p_world_shoulder: shoulder axis position in world xy [m], shape (2,).
        a: shoulder->elbow vector at q = 0 [m], shape (2,).
        b: elbow->wrist vector at q = 0 [m], shape (2,).
        c: wrist axis->tcp vector at q = 0 [m], shape (2,).
        z0: tcp height at q3 = 0 [m].
        yaw0: tcp yaw at q = 0 [rad].
        R0: tcp orientation at q = 0, shape (3, 3), tcp to world.
        signs: axis signs (s1, s2, s3, s4), +1 for an upward axis.
        ranges: joint ranges [rad or m], shape (4, 2).
    """

    p_world_shoulder: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    z0: float
    yaw0: float
    R0: np.ndarray
    signs: tuple[float, float, float, float]
    ranges: np.ndarray

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> ScaraKinematics:
        """Measure the kinematics of the arm in `model` at q = 0 (other joints at qpos0)."""
        data = mujoco.MjData(model)
        ids = names_to_ids(model, "joint", ARM_JOINTS)
        for jid in ids:
            data.qpos[model.jnt_qposadr[jid]] = 0.0
        mujoco.mj_kinematics(model, data)
        signs = []
        for jid, name in zip(ids, ARM_JOINTS, strict=True):
            axis_z = float(data.xaxis[jid, 2])
            if abs(abs(axis_z) - 1.0) > 1e-6:
                raise ControlError(f"arm joint {name!r} is not vertical (axis z = {axis_z:.3f})")
            signs.append(float(np.sign(axis_z)))
        site = name_to_id(model, "site", TCP_SITE)
        S, E, W = (data.xanchor[ids[i], :2].copy() for i in (0, 1, 3))
        T = data.site_xpos[site].copy()
        return cls(
            p_world_shoulder=S,
            a=E - S,
            b=W - E,
            c=T[:2] - W,
            z0=float(T[2]),
            yaw0=tcp_yaw(data.site_xmat[site]),
            R0=data.site_xmat[site].reshape(3, 3).copy(),
            signs=tuple(signs),
            ranges=np.array([model.jnt_range[j] for j in ids]),
        )

    @property
    def wrist_reach(self) -> tuple[float, float]:
        """Inner and outer radius of the annulus the wrist axis can reach [m]."""
        l1, l2 = np.linalg.norm(self.a), np.linalg.norm(self.b)
        return float(abs(l1 - l2)), float(l1 + l2)

    def rotation(self, yaw: float) -> np.ndarray:
        """Tcp orientation at a yaw [rad], shape (3, 3), tcp to world."""
        c, s = np.cos(yaw - self.yaw0), np.sin(yaw - self.yaw0)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ self.R0

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, float]:
        """Tcp position [m], shape (3,), and yaw [rad] at joint positions q, shape (4,)."""
        s1, s2, s3, s4 = self.signs
        t1 = s1 * q[0]
        t12 = t1 + s2 * q[1]
        t124 = t12 + s4 * q[3]
        xy = self.p_world_shoulder + _rot2(t1) @ self.a + _rot2(t12) @ self.b
        xy = xy + _rot2(t124) @ self.c
        return np.array([xy[0], xy[1], self.z0 + s3 * q[2]]), wrap_angle(self.yaw0 + t124)

    def inverse(
        self,
        p_world_tcp: np.ndarray,
        yaw: float,
        q_near: np.ndarray,
        z_min: float = -np.inf,
        margin: float = 0.0,
    ) -> np.ndarray:
        """Joint positions putting the tcp at a position and yaw, nearest `q_near`.

        The elbow stays on the branch of `q_near`; each hinge takes the turn (angle plus a
        multiple of 2 pi) within its range closest to its value in `q_near`.

        Args:
            p_world_tcp: tcp target in world coordinates [m], shape (3,).
            yaw: tcp yaw target [rad].
            q_near: reference joint positions, shape (4,).
            z_min: lowest allowed tcp height [m] (the pads just clear the table).
            margin: distance kept from each joint limit [rad or m].

        Returns:
            Joint positions (q1, q2, q3, q4), shape (4,).

        Raises:
            ControlError: the target is below `z_min`, outside the reach annulus, or
                needs a joint beyond its limit; the message names the cause.
        """
        p = np.asarray(p_world_tcp, dtype=float)
        if p[2] < z_min:
            raise ControlError(f"target below the table: tcp z {p[2]:.3f} m < lowest {z_min:.3f} m")
        lo, hi = self.ranges[:, 0] + margin, self.ranges[:, 1] - margin
        raw, cos_g = self._joint_values(p[None], np.array([yaw]), q_near)
        q3 = raw[0, 2]
        if not lo[2] <= q3 <= hi[2]:
            raise ControlError(
                f"target height {p[2]:.3f} m beyond the quill stroke "
                f"(q3 = {q3:.3f} m, range [{lo[2]:.3f}, {hi[2]:.3f}])"
            )
        if not -1.0 <= cos_g[0] <= 1.0:
            r_in, r_out = self.wrist_reach
            r = self._wrist_distance(p[None], np.array([yaw]))[0]
            raise ControlError(
                f"target outside the reach annulus: wrist at {r:.3f} m from the shoulder, "
                f"reach [{r_in:.3f}, {r_out:.3f}] m"
            )
        q = list(raw[0])
        for i, name in ((0, "shoulder"), (1, "elbow"), (3, "wrist")):
            q[i] = _nearest_turn(q[i], q_near[i], lo[i], hi[i])
            if q[i] is None:
                raise ControlError(
                    f"target needs the {name} joint beyond its limit: tcp "
                    f"({p[0]:.3f}, {p[1]:.3f}) m, yaw {yaw:.2f} rad"
                )
        return np.array(q, dtype=float)

    def inverse_path(
        self, p_world_tcp: np.ndarray, yaw: np.ndarray, q_near: np.ndarray
    ) -> tuple[np.ndarray, bool]:
        """Joint positions along a sequence of tcp poses, continuous from `q_near`.

        The elbow stays on the branch of `q_near` and each hinge follows its turns from
        `q_near` continuously (the closest turn to the previous pose's, as `inverse` takes
        for one pose), in one vectorised pass.

        Args:
            p_world_tcp: tcp positions [m], shape (N, 3).
            yaw: tcp yaws [rad], shape (N,).
            q_near: the joints before the first pose, shape (4,).

        Returns:
            The joints of the poses up to the first one out of reach (outside the annulus
            or a joint beyond its limit), shape (M, 4), M <= N, and whether M == N.
        """
        p = np.asarray(p_world_tcp, dtype=float).reshape(-1, 3)
        q, cos_g = self._joint_values(p, np.asarray(yaw, dtype=float), q_near)
        for i in (0, 1, 3):
            q[:, i] = np.unwrap(np.concatenate([[q_near[i]], q[:, i]]))[1:]
        lo, hi = self.ranges[:, 0], self.ranges[:, 1]
        ok = (np.abs(cos_g) <= 1.0) & np.all((q >= lo) & (q <= hi), axis=1)
        m = len(ok) if ok.all() else int(np.argmin(ok))
        return q[:m], m == len(ok)

    def _wrist_distance(self, p: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """The wrist axis's distance from the shoulder at tcp poses (N, 3), (N,) [m], (N,)."""
        return np.linalg.norm(self._wrist_offsets(p, yaw), axis=1)

    def _wrist_offsets(self, p: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """The wrist axis's offset from the shoulder in world xy [m], shape (N, 2)."""
        phi = yaw - self.yaw0
        c, s = np.cos(phi), np.sin(phi)
        tcp_arm = np.stack([c * self.c[0] - s * self.c[1], s * self.c[0] + c * self.c[1]], 1)
        return p[:, :2] - tcp_arm - self.p_world_shoulder

    def _joint_values(
        self, p: np.ndarray, yaw: np.ndarray, q_near: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The joints at tcp poses (N, 3), (N,) on the elbow branch of `q_near`, each hinge
        at its principal turn, shape (N, 4), and the cosine of the elbow angle (N,): in
        [-1, 1] where the wrist is within reach (the angle is clipped there elsewhere)."""
        s1, s2, s3, s4 = self.signs
        d = self._wrist_offsets(p, yaw)
        l1, l2 = np.linalg.norm(self.a), np.linalg.norm(self.b)
        r = np.linalg.norm(d, axis=1)
        cos_g = (r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        alpha_a = np.arctan2(self.a[1], self.a[0])
        beta = np.arctan2(self.b[1], self.b[0]) - alpha_a
        # Stay on the elbow branch of q_near: the IK follows a continuous path and cannot
        # pass through the stretched-arm singularity to the other branch.
        branch = 1.0 if np.sin(s2 * q_near[1] + beta) >= 0.0 else -1.0
        gamma = branch * np.arccos(np.clip(cos_g, -1.0, 1.0))
        t2 = gamma - beta
        t1 = np.arctan2(d[:, 1], d[:, 0]) - alpha_a
        t1 -= np.arctan2(l2 * np.sin(gamma), l1 + l2 * np.cos(gamma))
        t4 = (yaw - self.yaw0) - t1 - t2
        q3 = (p[:, 2] - self.z0) / s3
        return np.stack([s1 * t1, s2 * t2, q3, s4 * t4], axis=1), cos_g


def _nearest_turn(angle: float, near: float, lo: float, hi: float) -> float | None:
    """The angle + 2 pi k within [lo, hi] closest to `near`, or None if there is none."""
    k0 = np.round((near - angle) / (2.0 * np.pi))
    options = [angle + 2.0 * np.pi * k for k in (k0 - 1, k0, k0 + 1)]
    inside = [v for v in options if lo <= v <= hi]
    return min(inside, key=lambda v: abs(v - near)) if inside else None
