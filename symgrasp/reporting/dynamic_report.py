"""What an evaluation of moving objects says: the loops side by side, paired by episode.

Records that carry a ``loop`` key (`symgrasp.tasks.dynamics`) get this section in the
summary (`symgrasp.reporting.report.summary_text`): success per loop with its 95 % Wilson
interval, overall and per kind of motion (belt or push); the episodes paired by object,
pose seed, mu and planner (every loop of an evaluation runs the same pose and motion): how
many each loop alone grasped; the failures per loop by kind; and the tracking error at the
close (median and largest, closed loop).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from symgrasp.reporting.statistics import failure_kind, success_rates, unique


def _motion_kind(record: dict[str, Any]) -> str:
    motion = record.get("motion")
    return "still" if not motion else str(motion.get("kind"))


def _pair_key(record: dict[str, Any]) -> tuple:
    return (record["object"], record["seed"], record["mu"], record["planner"])


def dynamic_text(records: Sequence[dict[str, Any]], table) -> list[str]:
    """The section's Markdown lines (``table(header, rows)`` makes a table); [] when no
    record has a loop."""
    records = [r for r in records if "loop" in r]
    if not records:
        return []
    loops = unique(r["loop"] for r in records)
    kinds = unique(_motion_kind(r) for r in records)
    lines = ["", "## Moving objects: open and closed loop", ""]
    overall = success_rates(records, lambda r: (r["loop"],))
    by_kind = success_rates(records, lambda r: (r["loop"], _motion_kind(r)))
    rows = []
    for loop in loops:
        row = [loop, overall[(loop,)].cell() if (loop,) in overall else "-"]
        row += [by_kind[(loop, k)].cell() if (loop, k) in by_kind else "-" for k in kinds]
        rows.append(row)
    lines += table(["loop", "all", *kinds], rows)
    if len(loops) == 2:
        pairs: dict[tuple, dict[str, bool]] = {}
        for r in records:
            pairs.setdefault(_pair_key(r), {})[r["loop"]] = bool(r["success"])
        complete = [p for p in pairs.values() if len(p) == 2]
        a, b = loops
        counts = {
            "both": sum(p[a] and p[b] for p in complete),
            f"{a} only": sum(p[a] and not p[b] for p in complete),
            f"{b} only": sum(p[b] and not p[a] for p in complete),
            "neither": sum(not p[a] and not p[b] for p in complete),
        }
        lines += ["", f"Paired by episode ({len(complete)} pairs):", ""]
        lines += table(list(counts), [[str(v) for v in counts.values()]])
    failures: dict[tuple[str, str], int] = {}
    for r in records:
        if not r["success"]:
            key = (r["loop"], failure_kind(r))
            failures[key] = failures.get(key, 0) + 1
    lines += ["", "Failures by kind:", ""]
    rows = [[loop, kind, str(n)] for (loop, kind), n in sorted(failures.items())]
    lines += table(["loop", "kind", "episodes"], rows) if rows else ["none"]
    errors = [
        r["tracking"]["error_mm"]
        for r in records
        if r.get("tracking") and r["tracking"].get("error_mm") is not None
    ]
    if errors:
        lines += [
            "",
            f"Tracking error at the close (closed loop, {len(errors)} closes): median "
            f"{float(np.median(errors)):.2f} mm, largest {float(np.max(errors)):.2f} mm.",
        ]
    return lines
