"""How the grasps let go, from the records' ``grip`` entries (`symgrasp.tasks.grip_probe`).

One table per evaluation: for each planner, the episodes by the event that ended the
grasp (held, turned about the closing line, tipped, slid down, squeezed up or out), and
the medians of the measured causes: the pads' contact tilt from the closing line at the
close, the height difference of the two pads' contacts, the weight's true moment arm
about the contacts' line and how far the planner's estimate of it was off.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from symgrasp.planner.quality3d import grip_per_weight_3d
from symgrasp.reporting.statistics import unique

G = 9.81  # [m/s^2]
TORSION_LENGTH = 0.005  # the simulated pads' torsion length [m] (`ParallelJawGripper`)
CAUSES = (
    "no hold attempted",  # the jaws never closed on it (blocked, missed, unreachable, ...)
    "weight's moment",  # the true arm alone needs more grip than there is
    "contacts at two heights",  # the measured height difference alone does
    "moment and heights",  # only both together do
    "not predicted",  # the 3-D model says the grasp should have held
)


def failure_cause(record: dict[str, Any]) -> str | None:
    """The measured cause of a failed grasp (`CAUSES`), or None for a success.

    The squeeze per unit weight the worse pad needed (`grip_per_weight_3d`), from what the
    simulation measured at the close: the true centre of mass's arm about the contacts'
    line and the pads' contact points (tan a: their offset across the closing line, tan
    b: their height difference, each over their distance along it); against what the
    gripper had, grip_force / (mass g). The cause is the term that alone
    needs more than that (the moment, or the heights), both together, or neither.
    """
    if record.get("success"):
        return None
    grip, grasp = record.get("grip"), record.get("grasp")
    measured = record.get("measured_contacts") or {}
    left, right = measured.get("left_point"), measured.get("right_point")
    if not grip or not grasp or left is None or right is None or grip.get("arm_true") is None:
        return CAUSES[0]
    yaw = float(grasp["closing_yaw"])
    chord = np.asarray(right, float) - np.asarray(left, float)
    along = abs(chord[0] * np.cos(yaw) + chord[1] * np.sin(yaw))
    if along <= 0:
        return CAUSES[0]
    tan_a = abs(chord[1] * np.cos(yaw) - chord[0] * np.sin(yaw)) / along
    tan_b = abs(chord[2]) / along
    mu, arm = float(record["mu"]), float(grip["arm_true"])
    have = float(record["grip_force"]) / (float(record["mass"]) * G)
    moment = grip_per_weight_3d(arm, tan_a, 0.0, mu, TORSION_LENGTH) > have
    heights = grip_per_weight_3d(0.0, tan_a, tan_b, mu, TORSION_LENGTH) > have
    if moment and not heights:
        return CAUSES[1]
    if heights and not moment:
        return CAUSES[2]
    if moment or grip_per_weight_3d(arm, tan_a, tan_b, mu, TORSION_LENGTH) > have:
        return CAUSES[3]
    return CAUSES[4]


def cause_lines(records: Sequence[dict[str, Any]]) -> list[str]:
    """The summary's table of failures by measured cause per planner (`failure_cause`;
    none without grip data)."""
    if not any(isinstance(r.get("grip"), dict) for r in records):
        return []
    header = ["planner", "episodes", "held", *CAUSES]
    lines = ["", "## Failures by measured cause (3-D model, true values)", ""]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for planner in unique(r["planner"] for r in records):
        mine = [r for r in records if r["planner"] == planner]
        causes = [failure_cause(r) for r in mine]
        counts = [str(causes.count(c)) for c in CAUSES]
        lines.append(
            f"| {planner} | {len(mine)} | {causes.count(None)} | " + " | ".join(counts) + " |"
        )
    return lines


def _median_mm(values: list[float]) -> str:
    return f"{1e3 * float(np.median(values)):.1f}" if values else "-"


def grip_lines(records: Sequence[dict[str, Any]]) -> list[str]:
    """The summary's Markdown section on how the grasps let go (none without grip data)."""
    gripped = [r for r in records if isinstance(r.get("grip"), dict)]
    if not gripped:
        return []
    kinds = unique(
        (r["grip"].get("event") or {}).get("kind", "no event") for r in gripped
    )  # fmt: skip
    header = [
        "planner",
        *kinds,
        "median tilt [deg]",
        "median height difference [mm]",
        "median arm [mm]",
        "median arm error [mm]",
    ]
    lines = ["", "## How the grasps let go (after the close)", "", "| " + " | ".join(header) + " |"]
    lines.append("|" + "---|" * len(header))
    for planner in unique(r["planner"] for r in gripped):
        mine = [r["grip"] for r in gripped if r["planner"] == planner]
        counts = [
            sum((g.get("event") or {}).get("kind", "no event") == k for g in mine) for k in kinds
        ]
        tilts = [p["tilt"] for g in mine for p in g.get("pads", []) if p]
        arms = [g["arm_true"] for g in mine if g.get("arm_true") is not None]
        errors = [
            abs(g["arm_true"] - g["arm_planned"])
            for g in mine
            if g.get("arm_true") is not None and g.get("arm_planned") is not None
        ]
        steps = [
            abs(g["pads"][0]["z"] - g["pads"][1]["z"])
            for g in mine
            if len(g.get("pads", [])) == 2 and all(g["pads"])
        ]
        tilt = f"{np.degrees(np.median(tilts)):.1f}" if tilts else "-"
        cells = [planner, *map(str, counts), tilt, _median_mm(steps), _median_mm(arms)]
        cells.append(_median_mm(errors))
        lines.append("| " + " | ".join(cells) + " |")
    return lines
