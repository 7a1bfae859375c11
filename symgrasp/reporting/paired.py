"""Paired differences between planners run on the same episodes.

When several planners ran on the same episodes (object, trial, pose seed, mu, mass, grip
force, camera error, look: a results line's ``spec_key`` without its index and planner),
the difference of a reference planner's success and another's on each such episode is
a paired sample: its mean is the difference of the success rates on those episodes, and
its 95 % interval is a percentile bootstrap over the episodes
(`symgrasp.reporting.statistics.bootstrap_interval`), tighter than two independent
Wilson intervals because the episodes' difficulty cancels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from symgrasp.reporting.statistics import bootstrap_interval, unique


@dataclass(frozen=True)
class PairedDifference:
    """reference - other on their shared episodes.

    Attributes:
        reference, other: the planners.
        n: episodes both ran.
        difference: mean of (reference success - other success), in [-1, 1].
        low, high: its 95 % bootstrap interval.
        wins, losses: episodes only the reference held, and only the other.
    """

    reference: str
    other: str
    n: int
    difference: float
    low: float
    high: float
    wins: int
    losses: int


def episode_key(record: dict[str, Any]) -> str | None:
    """What a record shares with the same episode under another planner, or None without
    a ``spec_key``."""
    key = record.get("spec_key")
    if not isinstance(key, str):
        return None
    parts = key.split("|")
    return "|".join(parts[1:5] + parts[6:]) if len(parts) >= 6 else None


def paired_differences(
    records: Sequence[dict[str, Any]], reference: str = "symmetry", seed: int = 0
) -> list[PairedDifference]:
    """The reference planner against every other planner of the records, on their shared
    episodes (module doc); empty when the reference did not run or shares none."""
    outcome: dict[tuple[str, str], bool] = {}
    for r in records:
        key = episode_key(r)
        if key is not None:
            outcome[(r["planner"], key)] = bool(r.get("success"))
    out = []
    for other in unique(r["planner"] for r in records):
        if other == reference:
            continue
        shared = [k for (p, k) in outcome if p == reference and (other, k) in outcome]
        if not shared:
            continue
        diffs = [int(outcome[(reference, k)]) - int(outcome[(other, k)]) for k in shared]
        low, high = bootstrap_interval(diffs, seed)
        out.append(
            PairedDifference(
                reference, other, len(diffs), sum(diffs) / len(diffs), low, high,
                wins=diffs.count(1), losses=diffs.count(-1),
            )
        )  # fmt: skip
    return out


def paired_lines(records: Sequence[dict[str, Any]], reference: str = "symmetry") -> list[str]:
    """The summary's Markdown section of paired differences (none when nothing pairs)."""
    rows = paired_differences(records, reference)
    if not rows:
        return []
    lines = [
        "",
        f"## Paired differences ({reference} - other, same episodes)",
        "",
        "| other | episodes | difference [points] | 95 % bootstrap interval | only "
        f"{reference} held | only other held |",
        "|---|---|---|---|---|---|",
    ]
    for d in rows:
        lines.append(
            f"| {d.other} | {d.n} | {100 * d.difference:+.1f} | "
            f"[{100 * d.low:+.1f}, {100 * d.high:+.1f}] | {d.wins} | {d.losses} |"
        )
    return lines
