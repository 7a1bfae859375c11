"""Why a grasp attempt failed, as a value: a kind, a detail and the measured numbers.

Failures are values, not prose: summary tables, tests and the friction experiment group
episodes by `FailureKind`; the text a person reads (``"slip: 7.2 mm"``) is derived from the
value by `Failure.text` and is never parsed. Controllers raise `ControlError` carrying a
`Failure`; the episode records ``failure.to_dict()`` beside the derived text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any


class FailureKind(StrEnum):
    """Every way a grasp episode can fail; the value is the short text of the kind."""

    # looking
    NO_OBJECT_IN_VIEW = "no object in view"
    LOST_OBJECT = "lost the object"
    OUT_OF_VIEW = "object partly out of view"
    VISION = "vision failed"
    # planning
    NO_ACCESSIBLE_GRASP = "no accessible grasp"
    PLANNING = "planning failed"
    TOO_WIDE = "object too wide"
    # moving
    UNREACHABLE = "unreachable"
    IK_NOT_CONVERGED = "ik did not converge"
    ARM_NOT_SETTLED = "arm did not settle"
    BLOCKED = "blocked on the way down"
    TIMED_OUT = "timed out"
    TOO_FAST = "object too fast"  # a moving object faster than the closed loop follows
    CONTROL = "control error"  # a command the controllers refused (no kind of its own)
    # grasping, judged by the pads and the object
    MISSED = "missed"
    DROPPED = "dropped"
    NOT_LIFTED = "not lifted"
    SLIP = "slip"
    # clearing a table
    MISSED_BIN = "dropped outside the bin"
    # the world
    BLOW_UP = "physics blow-up"
    OFF_TABLE = "object fell off the table"
    NOT_SETTLED = "object did not settle"
    # the episode itself raised (recorded by the evaluation, the batch goes on)
    CRASH = "crash"


@dataclass(frozen=True)
class Failure:
    """One failure.

    Attributes:
        kind: what went wrong.
        detail: one line of specifics for a person ("jaws closed to 13.6 mm"), may be "".
        values: the measured numbers behind it, JSON-able (e.g. ``{"slip": 0.0072}`` [m]).
        phase: the phase of the sequence it happened in, or "" (decided after the phases).
    """

    kind: FailureKind
    detail: str = ""
    values: dict[str, Any] = field(default_factory=dict)
    phase: str = ""

    @property
    def text(self) -> str:
        """``"kind: detail"`` (or the kind alone): the line shown to people."""
        return f"{self.kind.value}: {self.detail}" if self.detail else self.kind.value

    def in_phase(self, phase: str) -> Failure:
        """The same failure, located in `phase` (kept if it already has one)."""
        if self.phase:
            return self
        return Failure(self.kind, self.detail, dict(self.values), phase)

    def to_dict(self) -> dict[str, Any]:
        """JSON form: kind (its value), detail, values, phase."""
        return {
            "kind": self.kind.value,
            "detail": self.detail,
            "values": {k: _plain(v) for k, v in self.values.items()},
            "phase": self.phase,
        }


def _plain(v: Any) -> Any:
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, int):
        return int(v)
    f = float(v)
    return f if math.isfinite(f) else None
