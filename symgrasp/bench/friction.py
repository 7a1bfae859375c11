"""Benchmark section `friction`: creep below Coulomb's limit and the physics speed, with the
contact settings before and after issue 13, side by side in one run.

Load cases, each at 50 % and 90 % of its friction limit, mu = `MU` (the friction
experiment's range):

- tilted plane: a flat block on a plane carrying the pads' contact parameters, tilted to
  atan(r mu) (gravity is tilted instead of the plane): creep down the slope [mm/s];
- sideways push: the block on the level plane pushed by r mu m g at its centre [mm/s];
- squeezed box: the robot holds the built-in box (0.06 x 0.045 x 0.035 m, 0.047 kg, and
  again at 0.2 kg) lifted, squeezed across its 45 mm; its weight
  plus a horizontal force along the pad faces make the tangential load
  |f_t| = sqrt(W^2 + F_h^2) = r 2 mu N (N: mean pad normal force): creep relative to the
  tcp [mm/s];
- torsion: the robot holds the built-in sphere (one contact per pad) lifted; a torque
  about the grasp axis of r times the torsional limit 2 mu_t N sqrt(1 - (W / 2 mu N)^2)
  (mu_t: the pads' torsional friction [m]; the root is the elliptic cone's share left by
  the weight): rotation relative to the tcp [rad/s].

"Before" is the compiled scene with its options patched in memory to those before issue 13
(`BEFORE_OPTIONS`: no no-slip post-solver); "after" is the scene as the XML has it. Also
printed: the tilted plane's threshold (bisected), the sliding acceleration above it
against g (sin t - mu cos t), and the physics real-time factor of the robot holding the
box and the smile (medians).

The measurement functions are public: ``tests/test_friction.py`` asserts the same numbers
against their closed forms. Every contact setting comes from the compiled robot scene
(`pad_settings`), so they measure what the robot runs.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from symgrasp.controllers.gripper import GripperControl
from symgrasp.sim.objects import load_object
from symgrasp.sim.scene import TABLE_HEIGHT, Scene, build_scene

MU = 0.3
G = 9.81  # [m/s^2], the scene's gravity
RATIOS = (0.5, 0.9)
# The options before issue 13 (the XML had no noslip attributes: MuJoCo's defaults).
BEFORE_OPTIONS = {"noslip_iterations": 0, "noslip_tolerance": 1e-6}
# Option fields copied from the robot scene into the standalone scenes.
OPTION_FIELDS = (
    "timestep", "integrator", "cone", "impratio", "noslip_iterations", "noslip_tolerance",
    "iterations", "tolerance", "ls_iterations", "ls_tolerance", "solver", "jacobian",
    "ccd_iterations", "ccd_tolerance", "enableflags", "disableflags", "solmix", "fricmix",
)  # fmt: skip  (solmix and fricmix: MuJoCo 4.1's global contact-mixing options)
BLOCK_HALF = (0.05, 0.05, 0.005)  # flat, so it slides without tipping [m]
BLOCK_MASS = 0.2  # [kg]
# The squeezed box [kg]: its weight is 11 % of the limit at mu 0.3 and 30 N. A heavier box
# makes the jaws chatter on its flat faces (README.md, "Contact settings").
BOX_MASS = 0.2
PAD_CENTRE_HEIGHT = 0.022  # pad centres above the table when gripping [m]
LIFT = 0.1  # [m]
QUILL_SPEED = 0.2  # [m/s]
SETTLE = 0.3  # load applied this long before creep is measured [s]


# ------------------------------------------------------------------ contact settings


def robot_scene_model(mu: float = MU) -> mujoco.MjModel:
    """The compiled robot scene without objects: the source of every contact setting."""
    return build_scene([], mu=mu, seed=0).model


def set_options(model: mujoco.MjModel, options: dict[str, float]) -> None:
    """Overwrite option fields of a compiled model in memory (e.g. `BEFORE_OPTIONS`)."""
    for key, value in options.items():
        setattr(model.opt, key, value)


@dataclass(frozen=True)
class PadSettings:
    """A pad geom's contact parameters in a compiled model (they decide pad contacts)."""

    condim: int
    priority: int
    friction: np.ndarray  # (sliding, torsional [m], rolling [m]), shape (3,)
    solref: np.ndarray  # shape (2,)
    solimp: np.ndarray  # shape (5,)
    margin: float
    gap: float


def pad_settings(model: mujoco.MjModel) -> PadSettings:
    """The left pad's contact parameters (both pads share the ``pad`` class)."""
    g = model.geom("left_pad").id
    return PadSettings(
        condim=int(model.geom_condim[g]),
        priority=int(model.geom_priority[g]),
        friction=model.geom_friction[g].copy(),
        solref=model.geom_solref[g].copy(),
        solimp=model.geom_solimp[g].copy(),
        margin=float(model.geom_margin[g]),
        gap=float(model.geom_gap[g]),
    )


def _copy_settings(source: mujoco.MjModel, model: mujoco.MjModel, geom: int) -> None:
    for key in OPTION_FIELDS:
        setattr(model.opt, key, getattr(source.opt, key))
    pad = pad_settings(source)
    model.geom_condim[geom] = pad.condim
    model.geom_priority[geom] = pad.priority
    model.geom_friction[geom] = pad.friction
    model.geom_solref[geom] = pad.solref
    model.geom_solimp[geom] = pad.solimp
    model.geom_margin[geom] = pad.margin
    model.geom_gap[geom] = pad.gap


# ------------------------------------------------------------- block on a pad plane


@dataclass(frozen=True)
class Motion:
    """The block's motion along its load after the load was applied.

    Attributes:
        creep: mean speed along the load over the hold, after `SETTLE` [m/s].
        acceleration: a parabola's, fitted to the displacement from the moment the load
            is applied until it reaches 10 mm [m/s^2] (0 below the limit).
        theory: Coulomb's acceleration (0 below the limit) [m/s^2].
    """

    creep: float
    acceleration: float
    theory: float


def block_on_pad_plane(source: mujoco.MjModel) -> mujoco.MjModel:
    """A flat block resting on a level plane that has `source`'s pad contact parameters
    (and friction) and options."""
    hx, hy, hz = BLOCK_HALF
    xml = f"""
<mujoco>
  <worldbody>
    <geom name="plane" type="plane" size="5 5 0.1"/>
    <body name="block" pos="0 0 {hz}">
      <freejoint/>
      <geom type="box" size="{hx} {hy} {hz}" mass="{BLOCK_MASS}" friction="0.5 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    _copy_settings(source, model, model.geom("plane").id)
    return model


def _slide(model, data, body, direction, hold, fit_reach=0.01):
    """Track the displacement of `body` along `direction` for SETTLE + hold seconds."""
    dt = model.opt.timestep
    x0 = data.xpos[body].copy()
    xs = []
    for _ in range(round((SETTLE + hold) / dt)):
        mujoco.mj_step(model, data)
        xs.append(float((data.xpos[body] - x0) @ direction))
    xs = np.array(xs)
    ts = dt * np.arange(1, len(xs) + 1)
    k = round(SETTLE / dt) - 1
    creep = (xs[-1] - xs[k]) / (ts[-1] - ts[k])
    fit = np.abs(xs) < fit_reach
    fit[:10] = True
    acc = 2.0 * np.polyfit(ts[fit], xs[fit], 2)[0]
    return creep, acc


def tilted_plane(source: mujoco.MjModel, ratio: float, hold: float = 5.0) -> Motion:
    """The block on the pad plane tilted to atan(ratio mu) (mu: the pads' friction).

    The block is seated on the level plane for 0.3 s, then gravity is turned by the tilt.
    """
    model = block_on_pad_plane(source)
    data = mujoco.MjData(model)
    mu = float(model.geom_friction[model.geom("plane").id, 0])
    model.opt.gravity[:] = (0.0, 0.0, -G)
    mujoco.mj_step(model, data, nstep=round(0.3 / model.opt.timestep))
    theta = np.arctan(ratio * mu)
    model.opt.gravity[:] = (G * np.sin(theta), 0.0, -G * np.cos(theta))
    creep, acc = _slide(model, data, model.body("block").id, np.array([1.0, 0, 0]), hold)
    theory = max(0.0, G * (np.sin(theta) - mu * np.cos(theta)))
    return Motion(creep, acc if theory > 0 else 0.0, theory)


def sideways_push(source: mujoco.MjModel, ratio: float, hold: float = 5.0) -> Motion:
    """The block on the level pad plane pushed by ratio mu m g at its centre."""
    model = block_on_pad_plane(source)
    data = mujoco.MjData(model)
    mu = float(model.geom_friction[model.geom("plane").id, 0])
    model.opt.gravity[:] = (0.0, 0.0, -G)
    body = model.body("block").id
    mujoco.mj_step(model, data, nstep=round(0.3 / model.opt.timestep))
    data.xfrc_applied[body, 0] = ratio * mu * BLOCK_MASS * G
    creep, acc = _slide(model, data, body, np.array([1.0, 0, 0]), hold)
    theory = max(0.0, (ratio - 1.0) * mu * G)
    return Motion(creep, acc if theory > 0 else 0.0, theory)


def tilt_threshold(
    source: mujoco.MjModel, lo: float = 0.9, hi: float = 1.1, step: float = 1e-3
) -> float:
    """tan(t) / mu at which the block starts to move: bisected between `lo` and `hi` until
    they are `step` apart; moving means more than 0.1 mm in 2 s."""
    while hi - lo > step:
        mid = 0.5 * (lo + hi)
        if tilted_plane(source, mid, hold=2.0).creep * 2.0 > 1e-4:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


# ------------------------------------------------------------ the robot holding an object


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


# ---------------------------------------------------------------------------- report


def run(quick: bool) -> None:
    hold = 2.0 if quick else 5.0
    repeats = 3 if quick else 7
    load = os.getloadavg()[0]
    print(f"(1-minute load average {load:.1f} on {os.cpu_count()} CPUs: times scale with it)")
    after = robot_scene_model()
    before = robot_scene_model()
    set_options(before, BEFORE_OPTIONS)
    o = after.opt
    print(
        f"mu {MU}; after = the XML: cone {mujoco.mjtCone(o.cone).name[7:].lower()}, impratio "
        f"{o.impratio:g}, noslip_iterations {o.noslip_iterations}, noslip_tolerance "
        f"{o.noslip_tolerance:g}; before = the same with noslip_iterations 0"
    )
    print(f"creep over {hold:.0f} s at 50 % and 90 % of the friction limit")
    print(
        f"  {'load case':<28}{'before 50%':>12}{'before 90%':>12}{'after 50%':>12}{'after 90%':>12}"
    )
    rows = {
        "tilted plane [mm/s]": lambda src, r: 1e3 * tilted_plane(src, r, hold).creep,
        "sideways push [mm/s]": lambda src, r: 1e3 * sideways_push(src, r, hold).creep,
    }
    for label, measure in rows.items():
        cells = [measure(src, r) for src in (before, after) for r in RATIOS]
        print(f"  {label:<28}" + "".join(f"{c:12.5f}" for c in cells))
    held = {}
    for label, name, mass, case, scale in (
        ("squeezed box 0.047 kg [mm/s]", "box", None, "combined", 1e3),
        (f"squeezed box {BOX_MASS} kg [mm/s]", "box", BOX_MASS, "combined", 1e3),
        ("torsion, sphere [rad/s]", "sphere", None, "torsion", 1.0),
    ):
        cells = []
        for options in (BEFORE_OPTIONS, None):
            scene = gripped(name, mass, options=options)
            state = snapshot(scene)
            for r in RATIOS:
                restore(scene, state)
                cells.append(scale * hold_under_load(scene, r, case, hold))
            restore(scene, state)
            held[(name, mass, options is None)] = scene
        print(f"  {label:<28}" + "".join(f"{c:12.5f}" for c in cells))

    print("tilted plane: threshold tan t / mu (angle error); sliding acceleration error")
    for label, src in (("before", before), ("after", after)):
        k = tilt_threshold(src)
        err = np.arctan(k * MU) / np.arctan(MU) - 1.0
        accs = [tilted_plane(src, r, hold=1.0) for r in (1.05, 1.2)]
        acc = ", ".join(f"{(a.acceleration / a.theory - 1) * 100:+.1f} %" for a in accs)
        print(f"  {label:<7} threshold {k:.4f} ({err * 100:+.2f} %); at 1.05 and 1.2: {acc}")

    print(f"physics real-time factor of the robot holding an object, medians of {repeats}")
    held[("smile", None, False)] = gripped("smile", options=BEFORE_OPTIONS)
    held[("smile", None, True)] = gripped("smile")
    for name in ("box", "smile"):
        rtf = [real_time_factor(held[(name, None, a)], repeats=repeats) for a in (False, True)]
        print(f"  {name:<6} before {rtf[0]:6.0f}   after {rtf[1]:6.0f}   (target >= 50)")
