"""Names of model elements to ids: one lookup, checked once, with an error listing the names.

mink's `_resolve_frame_id` is the model: a name that is not in the compiled model raises
`SimError` naming the element kind and the names that do exist, instead of MuJoCo's -1
(which indexes the last element) or the bindings' bare ``KeyError``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from symgrasp.sim.errors import SimError

KINDS = {
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "joint": mujoco.mjtObj.mjOBJ_JOINT,
    "geom": mujoco.mjtObj.mjOBJ_GEOM,
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "camera": mujoco.mjtObj.mjOBJ_CAMERA,
    "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "tendon": mujoco.mjtObj.mjOBJ_TENDON,
    "key": mujoco.mjtObj.mjOBJ_KEY,
    "equality": mujoco.mjtObj.mjOBJ_EQUALITY,
}
_COUNTS = {
    "body": "nbody",
    "joint": "njnt",
    "geom": "ngeom",
    "site": "nsite",
    "camera": "ncam",
    "actuator": "nu",
    "tendon": "ntendon",
    "key": "nkey",
    "equality": "neq",
}
MAX_LISTED = 12  # names listed in the error message


def names_of(model: mujoco.MjModel, kind: str) -> list[str]:
    """Every non-empty name of elements of `kind` ("body", "joint", ...) in the model."""
    obj = KINDS[kind]
    n = getattr(model, _COUNTS[kind])
    names = (mujoco.mj_id2name(model, obj, i) for i in range(n))
    return [name for name in names if name]


def name_to_id(model: mujoco.MjModel, kind: str, name: str) -> int:
    """The id of the element of `kind` called `name`.

    Args:
        model: compiled model.
        kind: one of `KINDS` ("body", "joint", "geom", "site", "camera", "actuator", ...).
        name: the element's full name (attached models carry their prefix, e.g. "egg/").

    Raises:
        SimError: an unknown kind, or no element of that kind has that name; the message
            lists the names that exist.
    """
    if kind not in KINDS:
        raise SimError(f"unknown element kind {kind!r}; choose from {', '.join(KINDS)}")
    i = mujoco.mj_name2id(model, KINDS[kind], name)
    if i < 0:
        existing = names_of(model, kind)
        shown = ", ".join(repr(n) for n in existing[:MAX_LISTED])
        more = f" and {len(existing) - MAX_LISTED} more" if len(existing) > MAX_LISTED else ""
        raise SimError(f"the model has no {kind} named {name!r} (it has {shown or 'none'}{more})")
    return int(i)


def names_to_ids(model: mujoco.MjModel, kind: str, names) -> np.ndarray:
    """Ids of several elements of one kind, in order, shape (len(names),) int."""
    return np.array([name_to_id(model, kind, n) for n in names], dtype=int)
