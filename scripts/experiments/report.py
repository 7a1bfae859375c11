"""The evaluation summary: Markdown tables of success rates and failure kinds, and files.

`summary_text` reads the records alone; `write_summary` writes it and the plots
(`scripts.experiments.plots`) beside the results file.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from scripts.experiments.errors import EvaluationError
from scripts.experiments.plots import plot_per_object, plot_success_vs_mu
from scripts.experiments.statistics import SuccessRate, failure_kind, success_rates, unique


def summary_text(records: Sequence[dict[str, Any]]) -> str:
    """The evaluation summary as Markdown tables.

    Sections: per planner overall, on concave objects and on convex ones (rows planner,
    columns mu and all mu pooled); per object (rows object, columns planner, all mu
    pooled); the failure reasons per planner with their counts; and per object and planner
    the failures with their reasons.
    """
    if not records:
        raise EvaluationError("no episodes to summarise")
    planners = unique(r["planner"] for r in records)
    mus = sorted(unique(float(r["mu"]) for r in records))
    objects = unique(r["object"] for r in records)
    lines = [f"# Grasp-success evaluation: {len(records)} episodes", ""]
    lines.append("Success rate with 95% Wilson interval (successes/episodes).")
    for title, subset in (
        ("All objects", records),
        ("Concave objects", [r for r in records if r.get("concave")]),
        ("Convex objects", [r for r in records if not r.get("concave")]),
    ):
        if not subset:
            continue
        n_obj = len(unique(r["object"] for r in subset))
        lines += ["", f"## {title} ({n_obj} object{'' if n_obj == 1 else 's'})", ""]
        header = ["planner", *[f"mu={mu:g}" for mu in mus]] + (["all mu"] if len(mus) > 1 else [])
        by_mu = success_rates(subset, lambda r: (r["planner"], f"{float(r['mu']):g}"))
        pooled = success_rates(subset, lambda r: (r["planner"],))
        rows = []
        for planner in planners:
            row = [planner] + [_cell(by_mu, (planner, f"{mu:g}")) for mu in mus]
            if len(mus) > 1:
                row.append(_cell(pooled, (planner,)))
            rows.append(row)
        lines += markdown_table(header, rows)
    per_object = success_rates(records, lambda r: (r["object"], r["planner"]))
    concave = {r["object"]: bool(r.get("concave")) for r in records}
    lines += ["", "## Per object (all mu pooled; * = concave)", ""]
    rows = [
        [f"{name}{' *' if concave[name] else ''}"]
        + [_cell(per_object, (name, planner)) for planner in planners]
        for name in objects
    ]
    lines += markdown_table(["object", *planners], rows)
    lines += ["", "## Failure reasons", ""]
    failures = success_rates(
        [r for r in records if not r["success"]],
        lambda r: (r["planner"], failure_kind(r)),
    )
    rows = [[g[0], g[1], str(rate.n)] for g, rate in sorted(failures.items())]
    lines += markdown_table(["planner", "reason", "episodes"], rows) if rows else ["none"]
    lines += ["", "## Failures per object", ""]
    by_object: dict[tuple[str, str], dict[str, int]] = {}
    for r in records:
        if not r["success"]:
            reasons = by_object.setdefault((r["object"], r["planner"]), {})
            reason = failure_kind(r)
            reasons[reason] = reasons.get(reason, 0) + 1
    rows = []
    for (name, planner), reasons in by_object.items():
        counted = sorted(reasons.items(), key=lambda kv: -kv[1])
        text = "; ".join(f"{reason} x{n}" for reason, n in counted)
        rows.append([name, planner, str(sum(reasons.values())), text])
    header = ["object", "planner", "failures", "reasons"]
    lines += markdown_table(header, rows) if rows else ["none"]
    return "\n".join(lines) + "\n"


def summary_paths(out_path: str | Path) -> dict[str, Path]:
    """Where the summary and plots of a results file go: beside it, same stem."""
    out_path = Path(out_path)
    stem = out_path.with_suffix("")
    return {
        "summary": stem.with_name(stem.name + ".summary.md"),
        "mu_plot": stem.with_name(stem.name + ".success_vs_mu.png"),
        "object_plot": stem.with_name(stem.name + ".per_object.png"),
    }


def write_summary(records: Sequence[dict[str, Any]], out_path: str | Path) -> dict[str, Path]:
    """Writes the summary Markdown and both plots beside ``out_path``; returns their paths."""
    paths = summary_paths(out_path)
    paths["summary"].write_text(summary_text(records), encoding="utf-8")
    plot_success_vs_mu(records, paths["mu_plot"])
    plot_per_object(records, paths["object_plot"])
    return paths


def _cell(rates: dict[tuple[str, ...], SuccessRate], group: tuple[str, ...]) -> str:
    return rates[group].cell() if group in rates else "-"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(str(c)) for c in column) for column in zip(header, *rows, strict=True)]

    def fmt(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return [fmt(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *map(fmt, rows)]
