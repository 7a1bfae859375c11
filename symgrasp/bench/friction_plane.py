"""A flat block on a plane that carries the pads' contact parameters: tilted (gravity is
tilted instead of the plane) or pushed sideways, its creep below Coulomb's limit and its
sliding acceleration above it (`symgrasp.bench.friction`)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from symgrasp.bench.friction_setup import SETTLE, G, copy_settings

BLOCK_HALF = (0.05, 0.05, 0.005)  # flat, so it slides without tipping [m]
BLOCK_MASS = 0.2  # [kg]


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
    copy_settings(source, model, model.geom("plane").id)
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
