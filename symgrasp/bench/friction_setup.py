"""What every friction measurement of the `friction` bench shares: the pad friction
`MU`, gravity, the settle time, and the contact settings read from the compiled robot
scene (`pad_settings`) and copied into standalone scenes (`copy_settings`), so the
measurements run what the robot runs."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from symgrasp.sim.compose import build_scene

MU = 0.3  # the pads' sliding friction of the measurements (the friction experiment's range)
G = 9.81  # [m/s^2], the scene's gravity
SETTLE = 0.3  # load applied this long before creep is measured [s]
# The options before issue 13 (the XML had no noslip attributes: MuJoCo's defaults).
BEFORE_OPTIONS = {"noslip_iterations": 0, "noslip_tolerance": 1e-6}
# Option fields copied from the robot scene into the standalone scenes (solmix and fricmix:
# MuJoCo 4.1's global contact-mixing options).
OPTION_FIELDS = (
    "timestep", "integrator", "cone", "impratio", "noslip_iterations", "noslip_tolerance",
    "iterations", "tolerance", "ls_iterations", "ls_tolerance", "solver", "jacobian",
    "ccd_iterations", "ccd_tolerance", "enableflags", "disableflags", "solmix", "fricmix",
)  # fmt: skip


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


def copy_settings(source: mujoco.MjModel, model: mujoco.MjModel, geom: int) -> None:
    """Give ``model`` the `OPTION_FIELDS` of ``source`` and its geom ``geom`` the pads'
    contact parameters in ``source`` (`pad_settings`)."""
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
