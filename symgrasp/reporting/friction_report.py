"""The friction experiment's report: success against mu / mu_required, tables and a plot.

Reads the JSON lines of `symgrasp.tasks.friction` alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from symgrasp.reporting.plots import error_bars, pyplot
from symgrasp.reporting.report import markdown_table, summary_folder
from symgrasp.reporting.statistics import failure_kind, success_rates, unique
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.friction import CONTACT_MATCH


def report_text(records: Sequence[dict[str, Any]]) -> str:
    """Markdown: success against mu / mu_required per object and pooled, with the
    reference mu_required, the registration residual and the failure reasons."""
    if not records:
        raise EvaluationError("no episodes to summarise")
    excluded = [r for r in records if not r.get("registered")]
    records = [r for r in records if r.get("registered")]
    lines = [f"# Friction experiment: {len(records)} episodes", ""]
    if excluded:
        counts: dict[str, int] = {}
        for r in excluded:
            reason = failure_kind(r)
            counts[reason] = counts.get(reason, 0) + 1
        listed = "; ".join(f"{reason} x{n}" for reason, n in counts.items())
        lines += [f"Left out (no registered grasp): {len(excluded)} episodes: {listed}.", ""]
    if not records:
        return "\n".join(lines) + "\n"
    ratios = sorted({float(r["ratio"]) for r in records})
    objects = unique(r["object"] for r in records)
    lines += [
        "Type 2a (jaws) or 2s (thin fingers) grasps executed at mu = ratio x mu_required; "
        "columns are the ratio; cells",
        "are success with the 95% Wilson interval.",
    ]
    for title, outcome in (
        ("Squeezed at the planned contacts (after closing, both pads within 3 mm)", "closed"),
        ("Held at the planned contacts (lifted and held, pads within 3 mm)", "held"),
        ("Lifted and held (the episode's success, wherever the pads ended)", "success"),
    ):
        lines += ["", f"## {title}", ""]
        lines += _ratio_table(records, ratios, objects, outcome)
    lines += ["", "## Medians per ratio [mm]", ""]
    rows = []
    for name in objects:
        mine = [r for r in records if r["object"] == name]
        rows.append(
            [name, "pad contact offset from the plan after closing"]
            + [_median_mm(mine, x, lambda r: r.get("contact_offset")) for x in ratios]
        )
        rows.append(
            [name, "object slip relative to the pads in the hold"]
            + [_median_mm(mine, x, _hold_slip) for x in ratios]
        )
    lines += markdown_table(["object", "quantity", *[f"{x:g}" for x in ratios]], rows)
    failures = success_rates(
        [r for r in records if not r["success"]],
        lambda r: (f"{float(r['ratio']):g}", failure_kind(r)),
    )
    lines += ["", "## Failure reasons by ratio", ""]
    rows = [[g[0], g[1], str(rate.n)] for g, rate in sorted(failures.items())]
    lines += markdown_table(["ratio", "reason", "episodes"], rows) if rows else ["none"]
    return "\n".join(lines) + "\n"


def _hold_slip(record: dict[str, Any]) -> float | None:
    held = (record.get("criteria") or {}).get("is_held") or {}
    return held.get("value")


def _median_mm(records: Sequence[dict[str, Any]], ratio: float, value) -> str:
    """Median of ``value(record)`` [m] over the records at ``ratio``, in mm ("-" if none)."""
    values = [value(r) for r in records if float(r["ratio"]) == ratio]
    values = [v for v in values if v is not None]
    return f"{1e3 * float(np.median(values)):.1f}" if values else "-"


def records_mu(records: Sequence[dict[str, Any]], name: str) -> float:
    """The reference mu_required of object ``name`` in the records."""
    return float(next(r["mu_required_reference"] for r in records if r["object"] == name))


def _ratio_table(
    records: Sequence[dict[str, Any]], ratios: list[float], objects: list[str], outcome: str
) -> list[str]:
    """Rows object (and "all"), columns ratio, cells the outcome's success rate."""

    def score(r: dict[str, Any]) -> bool:
        if outcome == "closed":
            return r.get("contact_offset") is not None and r["contact_offset"] < CONTACT_MATCH
        return bool(r.get("held_as_planned")) if outcome == "held" else bool(r["success"])

    scored = [{**r, "success": score(r)} for r in records]
    by_ratio = success_rates(scored, lambda r: (r["object"], f"{float(r['ratio']):g}"))
    pooled = success_rates(scored, lambda r: ("all", f"{float(r['ratio']):g}"))
    header = ["object", "mu_required", "registration rms [mm]"] + [f"{x:g}" for x in ratios]
    rows = []
    for name in [*objects, "all"]:
        subset = [r for r in records if name in ("all", r["object"])]
        ref = sorted({round(float(r["mu_required_reference"]), 4) for r in subset})
        rms = [r["registration_rms"] for r in subset if "registration_rms" in r]
        table = pooled if name == "all" else by_ratio
        rows.append(
            [
                name,
                ", ".join(f"{x:.3f}" for x in ref),
                f"{1e3 * np.median(rms):.2f} (max {1e3 * np.max(rms):.2f})" if rms else "-",
                *[
                    table[(name, f"{x:g}")].cell() if (name, f"{x:g}") in table else "-"
                    for x in ratios
                ],
            ]
        )
    return markdown_table(header, rows)


def write_report(records: Sequence[dict[str, Any]], out_path: str | Path) -> dict[str, Path]:
    """Writes ``<out>.summary.md`` and ``<out>.success_vs_ratio.png``; returns the paths.

    Both are written together, atomically, and only over files of symgrasp's
    (`symgrasp.reporting.owned_files`, as the evaluation's summary is).
    """
    stem = Path(out_path).with_suffix("")
    paths = {
        "summary": stem.with_name(stem.name + ".summary.md"),
        "plot": stem.with_name(stem.name + ".success_vs_ratio.png"),
    }
    text = report_text(records)
    with summary_folder(out_path).updating() as update:
        update.write_text(paths["summary"].name, text)
        update.write(paths["plot"].name, lambda tmp: _plot(records, tmp))
    return paths


def _plot(records: Sequence[dict[str, Any]], path: Path) -> None:
    """Success against mu / mu_required, one panel per object (PNG)."""
    records = [r for r in records if r.get("registered")]
    plt = pyplot()
    names = unique(r["object"] for r in records)
    if not names:
        fig = plt.figure(figsize=(4.2, 4.0), dpi=110)
        fig.text(0.5, 0.5, "no registered grasp", ha="center", va="center")
        fig.savefig(path)
        plt.close(fig)
        return
    fig, axes = plt.subplots(
        1, len(names), figsize=(4.2 * len(names), 4.0), dpi=110, sharey=True, squeeze=False
    )
    outcomes = {
        "squeezed at the planned contacts": (
            lambda r: r.get("contact_offset") is not None and r["contact_offset"] < CONTACT_MATCH,
            "--",
        ),
        "held at the planned contacts": (lambda r: bool(r.get("held_as_planned")), "-"),
        "lifted and held anywhere": (lambda r: bool(r["success"]), ":"),
    }
    for ax, name in zip(axes[0], names, strict=True):
        for k, (label, (outcome, style)) in enumerate(outcomes.items()):
            subset = [{**r, "success": outcome(r)} for r in records if r["object"] == name]
            items = sorted(success_rates(subset, lambda r: (float(r["ratio"]),)).items())
            x = np.array([g[0] for g, _ in items])
            y = np.array([q.rate for _, q in items])
            err = error_bars([q for _, q in items])
            ax.errorbar(x + 0.01 * (k - 1), y, yerr=err, marker="o", capsize=3, ls=style,
                        label=label)  # fmt: skip
        ax.axvline(1.0, color="grey", ls="--", lw=1)
        ax.set_xlabel("simulated mu / mu_required")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        kind = str(records[0].get("planner", "type2a"))[4:] if records else "2a"
        ax.set_title(f"{name} (type {kind}, mu_required {records_mu(records, name):.3f})")
    axes[0, 0].set_ylabel("fraction of episodes (95% Wilson)")
    axes[0, 0].legend(fontsize="x-small", loc="center right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
