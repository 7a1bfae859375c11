"""The record of one clear episode (`ClearRecord`) and of each of its picks
(`PickRecord`), JSON-able through their ``to_dict``."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from symgrasp.controllers.failures import Failure
from symgrasp.tasks.clear_config import ClearConfig


@dataclass(frozen=True)
class PickRecord:
    """One pick.

    Attributes:
        object: the name of the object the jaws went for, or None (none found there).
        success: the object ended in the bin.
        failure: why not, or None.
        grasp: the executed grasp (`symgrasp.controllers.state.WorldGrasp.to_dict`), or None.
        attempted: the jaws went for the object (the pick got past planning); a pick that
            failed in looking or planning moved nothing.
        neighbours: how many neighbours the plan was judged among.
        sim_time: simulated time of the pick [s].
    """

    object: str | None
    success: bool
    failure: Failure | None
    grasp: dict[str, Any] | None
    attempted: bool
    neighbours: int
    sim_time: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "object": self.object,
            "success": self.success,
            "failure": None if self.failure is None else self.failure.to_dict(),
            "grasp": self.grasp,
            "attempted": self.attempted,
            "neighbours": self.neighbours,
            "sim_time": self.sim_time,
        }


@dataclass(frozen=True)
class ClearRecord:
    """What happened in one clear episode (JSON-able through `to_dict`).

    Attributes:
        config: the episode.
        picks: every pick tried, in order.
        in_bin: the objects in the bin at the end.
        left: the objects still on the table.
        knocked_off: the objects neither on the table nor in the bin.
        left_workspace: the objects not in the bin and outside the workspace at the end
            (on a belt: carried away unpicked).
        success: every object in the bin.
        failure: the world's failure before the robot moved, or one that ended the
            episode (a physics blow-up), else None.
        picks_per_hour: successful picks per hour of simulated time.
        sim_time: simulated time from the first look to the end [s].
        wall_time: wall time of the whole episode [s].
    """

    config: ClearConfig
    picks: tuple[PickRecord, ...]
    in_bin: tuple[str, ...]
    left: tuple[str, ...]
    knocked_off: tuple[str, ...]
    success: bool
    failure: Failure | None
    picks_per_hour: float
    sim_time: float
    wall_time: float
    left_workspace: tuple[str, ...] = ()

    @property
    def failure_reason(self) -> str | None:
        """Why the table was not cleared, as text: the episode's failure, else what is
        left and knocked off; None when cleared."""
        if self.failure is not None:
            return self.failure.text
        if self.success:
            return None
        parts = [f"left {', '.join(self.left)}" if self.left else ""]
        parts.append(f"knocked off {', '.join(self.knocked_off)}" if self.knocked_off else "")
        return "; ".join(p for p in parts if p) or "not cleared"

    @property
    def pick_success(self) -> tuple[int, int]:
        """(successful picks, picks whose jaws went for an object)."""
        tried = [p for p in self.picks if p.attempted]
        return sum(p.success for p in tried), len(tried)

    def to_dict(self) -> dict[str, Any]:
        return {
            "task": "clear",
            "config": {**asdict(self.config), "objects": list(self.config.objects)},
            "success": self.success,
            "failure": None if self.failure is None else self.failure.to_dict(),
            "failure_reason": self.failure_reason,
            "picks": [p.to_dict() for p in self.picks],
            "in_bin": list(self.in_bin),
            "left": list(self.left),
            "knocked_off": list(self.knocked_off),
            "left_workspace": list(self.left_workspace),
            "picks_per_hour": self.picks_per_hour,
            "sim_time": self.sim_time,
            "wall_time": self.wall_time,
        }
