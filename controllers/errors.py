"""Errors of the controllers: a motion or grasp that cannot be carried out."""

from __future__ import annotations

from typing import Any

from symgrasp.controllers.failures import Failure, FailureKind
from symgrasp.planner.errors import SymgraspError


class ControlError(SymgraspError):
    """A target the arm cannot reach, an IK that does not converge, a bad gripper command.

    Args:
        detail: one line for a person (without the kind's own words).
        kind: the failure kind when this error ends a grasp attempt; None for bad
            commands and models (a programming or input error, not an episode outcome).
        **values: the measured numbers behind it (JSON-able) [SI units].

    ``str(err)`` is ``"kind: detail"`` (the `Failure.text`), or the detail without a kind.
    """

    def __init__(self, detail: str, kind: FailureKind | None = None, **values: Any):
        self.failure = None if kind is None else Failure(kind, detail, values)
        super().__init__(detail if self.failure is None else self.failure.text)
