"""The robot holding an object lifted, under a load at a ratio of its friction limit: a
squeezed box under its weight plus a horizontal force, a sphere under a torque about the
grasp axis (`symgrasp.bench.friction`); creep and slip onset relative to the tcp, and the
physics real-time factor."""

from __future__ import annotations

import time
from dataclasses import dataclass

import mujoco
import numpy as np

from symgrasp.bench.friction_setup import MU, SETTLE, G, set_options
from symgrasp.controllers.gripper import GripperControl
from symgrasp.sim.compose import build_scene
from symgrasp.sim.objects import load_object
from symgrasp.sim.scene import Scene
from symgrasp.sim.workspace import TABLE_HEIGHT

# The squeezed box [kg]: its weight is 11 % of the limit at mu 0.3 and 30 N. A heavier box
# makes the jaws chatter on its flat faces (README.md, "Contact settings").
BOX_MASS = 0.2
PAD_CENTRE_HEIGHT = 0.022  # pad centres above the table when gripping [m]
LIFT = 0.1  # [m]
QUILL_SPEED = 0.2  # [m/s]


def gripped(name: str, mass: float | None = None, mu: float = MU, options=None) -> Scene:
    """The robot holding object `name` lifted `LIFT` above the table, at rest.

    The object stands under the home tcp, its centre of mass on the quill axis and turned
    with the wrist; the quill descends until the pad centres are `PAD_CENTRE_HEIGHT` above
    the table, the gripper closes at its force limit and the quill lifts.

    Args:
        name: built-in object.
        mass: its mass [kg] (default: the built-in density's).
        mu: pad friction.
        options: option fields to overwrite in memory first (e.g. `BEFORE_OPTIONS`).
    """
    obj = load_object(name)
    if mass is not None:
        obj = load_object(name, density=mass / obj.volume)
    scene = build_scene([obj], mu=mu, seed=0)
    set_options(scene.model, options or {})
    m, d, ids = scene.model, scene.data, scene.ids
    tcp = d.site_xpos[ids.tcp_site].copy()
    R = d.site_xmat[ids.tcp_site].reshape(3, 3)
    yaw = np.arctan2(R[1, 0], R[0, 0])
    quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    body = ids.object_bodies[0]
    z = scene.initial_poses[0, 2]
    scene.place(0, np.array([tcp[0], tcp[1], z]), quat)
    offset = d.subtree_com[body] - d.xpos[body]
    scene.place(0, np.array([tcp[0] - offset[0], tcp[1] - offset[1], z]), quat)
    scene.settle()
    quill = ids.arm_actuators[2]
    depth = tcp[2] - (TABLE_HEIGHT + PAD_CENTRE_HEIGHT)
    q0 = float(d.ctrl[quill])
    _run(scene, depth / QUILL_SPEED + 0.3, lambda t: q0 + min(depth, QUILL_SPEED * t))
    GripperControl(m).close(d)
    _run(scene, 0.8)
    top = depth - LIFT
    _run(scene, LIFT / QUILL_SPEED + 0.3, lambda t: q0 + max(top, depth - QUILL_SPEED * t))
    return scene


def _run(scene: Scene, duration: float, quill=None) -> None:
    t0 = scene.data.time
    for _ in range(round(duration / scene.model.opt.timestep)):
        if quill is not None:
            scene.data.ctrl[scene.ids.arm_actuators[2]] = quill(scene.data.time - t0)
        scene.step()


def snapshot(scene: Scene) -> np.ndarray:
    """The scene's full integration state, for `restore`."""
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.zeros(mujoco.mj_stateSize(scene.model, kind))
    mujoco.mj_getState(scene.model, scene.data, state, kind)
    return state


def restore(scene: Scene, state: np.ndarray) -> None:
    mujoco.mj_setState(scene.model, scene.data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(scene.model, scene.data)


@dataclass(frozen=True)
class GripLoad:
    """A load on the held object at a ratio of its friction limit (`grip_load`).

    Attributes:
        force: applied at the object's centre of mass, world [N], shape (3,).
        torque: world [N m], shape (3,).
        limit: the friction limit of the load case [N] or [N m].
        normal: mean pad normal force [N].
        mass: the object's mass [kg].
        inertia: its moment of inertia about the grasp axis [kg m^2].
    """

    force: np.ndarray
    torque: np.ndarray
    limit: float
    normal: float
    mass: float
    inertia: float


def grip_load(scene: Scene, ratio: float, case: str) -> GripLoad:
    """The load of `case` at `ratio` of its limit on the held object (module doc).

    case ``"combined"``: the weight plus a horizontal force along the pad faces (tcp x)
    with |f_t| = ratio 2 mu N; ``"torsion"``: a torque about the grasp axis (tcp y).
    """
    m, d, ids = scene.model, scene.data, scene.ids
    body = ids.object_bodies[0]
    pads = GripperControl(m).contacts(d, body)
    normal = 0.5 * (pads.left_force + pads.right_force)
    R = d.site_xmat[ids.tcp_site].reshape(3, 3)
    mass = float(m.body_subtreemass[body])
    weight = mass * G
    mu, mu_t = (float(v) for v in m.geom_friction[ids.pad_geoms[0], :2])
    force, torque = np.zeros(3), np.zeros(3)
    inertia = _inertia_about(scene, R[:, 1])
    if case == "combined":
        limit = 2.0 * mu * normal
        force = np.sqrt(max((ratio * limit) ** 2 - weight**2, 0.0)) * R[:, 0]
    elif case == "torsion":
        share = np.sqrt(max(1.0 - (weight / (2.0 * mu * normal)) ** 2, 0.0))
        limit = 2.0 * mu_t * normal * share
        torque = ratio * limit * R[:, 1]
    else:
        raise ValueError(f"unknown load case {case!r}")
    return GripLoad(force, torque, limit, normal, mass, inertia)


def _inertia_about(scene: Scene, axis: np.ndarray) -> float:
    """Moment of inertia of object 0 about the world `axis` through its centre of mass."""
    m, d = scene.model, scene.data
    root = scene.ids.object_bodies[0]  # a child of the world: the root of its own tree
    com = d.subtree_com[root]
    total = 0.0
    for b in np.flatnonzero(m.body_rootid == root):
        local = d.ximat[b].reshape(3, 3).T @ axis
        r = d.xipos[b] - com
        total += float(local**2 @ m.body_inertia[b]) + m.body_mass[b] * float(
            r @ r - (r @ axis) ** 2
        )
    return total


def _pose_in_tcp(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    d, ids = scene.data, scene.ids
    R = d.site_xmat[ids.tcp_site].reshape(3, 3)
    body = ids.object_bodies[0]
    p = R.T @ (d.subtree_com[body] - d.site_xpos[ids.tcp_site])
    return p, R.T @ d.xmat[body].reshape(3, 3)


def _apply(scene: Scene, load: GripLoad | None) -> None:
    m, d = scene.model, scene.data
    d.qfrc_applied[:] = 0.0
    if load is not None:
        body = scene.ids.object_bodies[0]
        mujoco.mj_applyFT(
            m, d, load.force, load.torque, d.subtree_com[body].copy(), body, d.qfrc_applied
        )


def _moved(scene: Scene, start, case: str) -> float:
    p, R = _pose_in_tcp(scene)
    if case == "torsion":
        cos = (np.trace(R @ start[1].T) - 1.0) / 2.0
        return float(np.arccos(np.clip(cos, -1.0, 1.0)))
    return float(np.linalg.norm(p - start[0]))


def hold_under_load(scene: Scene, ratio: float, case: str, hold: float = 5.0) -> float:
    """Creep of the held object under the load, relative to the tcp, over `hold` after
    `SETTLE`, from the scene's current state: the distance its centre of mass moved
    [m/s] (``combined``), or the angle it turned, summed step by step so that it does
    not wrap at pi [rad/s] (``torsion``)."""
    load = grip_load(scene, ratio, case)
    dt = scene.model.opt.timestep
    for _ in range(round(SETTLE / dt)):
        _apply(scene, load)
        scene.step()
    start = previous = _pose_in_tcp(scene)
    turned = 0.0
    for _ in range(round(hold / dt)):
        _apply(scene, load)
        scene.step()
        if case == "torsion":
            turned += _moved(scene, previous, case)
            previous = _pose_in_tcp(scene)
    _apply(scene, None)
    return (turned if case == "torsion" else _moved(scene, start, case)) / hold


def slip_onset(scene: Scene, ratio: float, case: str, reach: float, t_max: float = 0.5):
    """Under the load from rest: time [s] until the object has moved `reach` [m] (or
    turned `reach` [rad]) relative to the tcp, or None within `t_max`, and the time
    Coulomb's law gives for it from rest (`GripLoad`)."""
    load = grip_load(scene, ratio, case)
    excess = (ratio - 1.0) * load.limit
    per = load.inertia if case == "torsion" else load.mass
    coulomb = np.sqrt(2.0 * reach * per / excess) if excess > 0 else None
    start = _pose_in_tcp(scene)
    t0 = scene.data.time
    took = None
    while scene.data.time - t0 < t_max:
        _apply(scene, load)
        scene.step()
        if _moved(scene, start, case) > reach:
            took = scene.data.time - t0
            break
    _apply(scene, None)
    return took, coulomb


def real_time_factor(scene: Scene, seconds: float = 2.0, repeats: int = 5) -> float:
    """Median simulated / wall time of stepping the scene from its current state."""
    state = snapshot(scene)
    n = round(seconds / scene.model.opt.timestep)
    times = []
    for _ in range(repeats):
        restore(scene, state)
        t0 = time.perf_counter()
        mujoco.mj_step(scene.model, scene.data, nstep=n)
        times.append(time.perf_counter() - t0)
    restore(scene, state)
    return seconds / float(np.median(times))
