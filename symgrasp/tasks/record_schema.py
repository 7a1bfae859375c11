"""The schema of a results line: what every reader of a results file may rely on.

A results file holds one JSON object per line, of three kinds: a grasp episode
(`symgrasp.tasks.record.EpisodeRecord.to_dict` plus the evaluation's keys,
`symgrasp.tasks.spec.evaluation_keys`), a friction-sweep episode (the same plus ``ratio``
and the registration keys, `symgrasp.tasks.friction`) and a clear episode (``task:
"clear"``, `symgrasp.tasks.clear_record.ClearRecord.to_dict` plus
`symgrasp.running.clear_batch.ClearSpec.keys`). `record_problem` checks one parsed line
against its kind's schema: the keys the summaries, plots, the HTML report and a resume
read, each of the JSON type they read it as (a number is an int or a float, never a bool,
and finite). Other keys are not looked at; a line that passes can be summarised without
a type error.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

# A check returns None when the value fits, else (path inside the value, problem).
Check = Callable[[Any], "tuple[str, str] | None"]


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _expect(ok: Callable[[Any], bool], what: str) -> Check:
    return lambda v: None if ok(v) else ("", f"expected {what}, got {_shown(v)}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


NUMBER = _expect(_is_number, "a number")
POSITIVE = _expect(lambda v: _is_number(v) and v > 0, "a positive number")
INTEGER = _expect(lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer")
INDEX = _expect(lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0, "an index")
TEXT = _expect(lambda v: isinstance(v, str), "a string")
BOOL = _expect(lambda v: isinstance(v, bool), "true or false")
ANY: Check = lambda v: None  # noqa: E731
PAIR = _expect(
    lambda v: isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v),
    "a list of two numbers",
)


def _inside(prefix: str, problem: tuple[str, str] | None) -> tuple[str, str] | None:
    if problem is None:
        return None
    path, message = problem
    return (prefix + ("." + path if path and not path.startswith("[") else path), message)


def optional(check: Check) -> Check:
    """``check``, or null."""
    return lambda v: None if v is None else check(v)


def list_of(check: Check) -> Check:
    """A JSON list whose every item passes ``check``."""

    def checked(v: Any) -> tuple[str, str] | None:
        if not isinstance(v, list):
            return ("", f"expected a list, got {_shown(v)}")
        for k, item in enumerate(v):
            problem = _inside(f"[{k}]", check(item))
            if problem is not None:
                return problem
        return None

    return checked


def obj(required: dict[str, Check], optional_keys: dict[str, Check] | None = None) -> Check:
    """A JSON object with the ``required`` keys and, when present, the ``optional_keys``,
    each passing its check."""
    optional_keys = optional_keys or {}

    def checked(v: Any) -> tuple[str, str] | None:
        if not isinstance(v, dict):
            return ("", f"expected an object, got {_shown(v)}")
        for key, check in required.items():
            if key not in v:
                return (key, "missing")
            problem = _inside(key, check(v[key]))
            if problem is not None:
                return problem
        for key, check in optional_keys.items():
            if key in v:
                problem = _inside(key, check(v[key]))
                if problem is not None:
                    return problem
        return None

    return checked


FAILURE = obj(
    {"kind": TEXT},
    {
        "detail": optional(TEXT),
        "phase": optional(TEXT),
        "values": optional(obj({}, {"type": optional(TEXT)})),
    },
)
GALLERY = obj(
    {},
    {
        "wrist": optional(TEXT),
        "frame": optional(TEXT),
        "wrist_source": optional(TEXT),
        "frame_phase": optional(TEXT),
    },
)
CRITERION = obj({}, {"ok": optional(BOOL), "value": ANY})
TRIPLE = _expect(
    lambda v: isinstance(v, list) and len(v) == 3 and all(_is_number(x) for x in v),
    "a list of three numbers",
)
PAD_NORMAL = obj(
    {"normal": TRIPLE, "tilt": NUMBER, "elevation": NUMBER, "z": NUMBER, "force": NUMBER}
)
GRIP_EVENT = obj(
    {"kind": TEXT, "phase": TEXT},
    {k: NUMBER for k in ("time", "rise", "dz", "turn", "tip")},
)
GRIP = obj(
    {"pads": list_of(optional(PAD_NORMAL)), "pad_band": PAIR},
    {
        "contour_z": optional(PAIR),
        "event": optional(GRIP_EVENT),
        "spread": PAIR,
        "arm_true": optional(NUMBER),
        "arm_planned": optional(NUMBER),
    },
)

# the keys every grasp-episode line has (a crash record's too) and those it may have
GRASP_REQUIRED: dict[str, Check] = {
    "object": TEXT,
    "planner": TEXT,
    "mu": POSITIVE,
    "success": BOOL,
}
GRASP_OPTIONAL: dict[str, Check] = {
    "seed": optional(INTEGER),
    "index": INDEX,
    "trial": INTEGER,
    "spec_key": TEXT,
    "concave": optional(BOOL),
    "failure": optional(FAILURE),
    "failure_reason": optional(TEXT),
    "mass": optional(NUMBER),
    "grip_force": optional(NUMBER),
    "camera_error": optional(obj({}, {"size": PAIR})),
    "visual": optional(obj({}, {"mode": optional(TEXT)})),
    "gallery": optional(GALLERY),
    "criteria": optional(obj({}, {"is_held": optional(CRITERION)})),
    "episode_wall_s": optional(NUMBER),
    "grip": optional(GRIP),
}
# a friction-sweep line: a grasp line with these
FRICTION_REQUIRED: dict[str, Check] = {"ratio": POSITIVE, "mu_required_reference": NUMBER}
FRICTION_OPTIONAL: dict[str, Check] = {
    "registered": optional(BOOL),
    "registration_rms": NUMBER,
    "contact_offset": optional(NUMBER),
    "held_as_planned": optional(BOOL),
}
PICK = obj(
    {"success": BOOL},
    {
        "object": optional(TEXT),
        "failure": optional(FAILURE),
        "attempted": optional(BOOL),
    },
)
CLEAR_REQUIRED: dict[str, Check] = {
    "task": TEXT,
    "object": TEXT,
    "planner": TEXT,
    "mu": POSITIVE,
    "success": BOOL,
    "scene": INDEX,
    "config": obj({"objects": list_of(TEXT)}),
    "picks": list_of(PICK),
    "left": list_of(TEXT),
    "knocked_off": list_of(TEXT),
    "picks_per_hour": NUMBER,
}
CLEAR_OPTIONAL: dict[str, Check] = {
    "index": INDEX,
    "spec_key": TEXT,
    "failure": optional(FAILURE),
    "failure_reason": optional(TEXT),
    "in_bin": list_of(TEXT),
}
_CHECKS = {
    "grasp": obj(GRASP_REQUIRED, GRASP_OPTIONAL),
    "friction": obj(
        {**GRASP_REQUIRED, **FRICTION_REQUIRED}, {**GRASP_OPTIONAL, **FRICTION_OPTIONAL}
    ),
    "clear": obj(CLEAR_REQUIRED, CLEAR_OPTIONAL),
}


def record_kind(record: dict[str, Any]) -> str:
    """ "clear", "friction" or "grasp": the schema a parsed line is checked against."""
    if record.get("task") == "clear":
        return "clear"
    return "friction" if "ratio" in record else "grasp"


def record_problem(record: Any) -> str | None:
    """What is wrong with one parsed results line, in one line, or None when it fits its
    kind's schema (module doc)."""
    if not isinstance(record, dict):
        return f"not a JSON object but {_JSON_TYPES.get(type(record), type(record).__name__)}"
    problem = _CHECKS[record_kind(record)](record)
    if problem is None:
        return None
    path, message = problem
    return f"{path}: {message}" if path else message


_JSON_TYPES = {list: "a list", str: "a string", int: "a number", float: "a number",
               bool: "true or false", type(None): "null"}  # fmt: skip
