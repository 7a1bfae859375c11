"""The evaluation summary: Markdown tables of success rates and failure kinds, and files.

`summary_text` reads the records alone; `write_summary` writes it and the plots
(`symgrasp.reporting.plots`) beside the results file, saying which results they describe.
Those files are written and removed through `symgrasp.reporting.owned_files`: a file of the
user's that happens to have a summary's name is never replaced or removed.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from symgrasp.reporting.dynamic_report import dynamic_text
from symgrasp.reporting.grip_report import cause_lines, grip_lines
from symgrasp.reporting.owned_files import OwnedFolder
from symgrasp.reporting.paired import paired_lines
from symgrasp.reporting.plots import (
    CONDITIONS,
    condition_values,
    plot_per_object,
    plot_success_vs,
    plot_success_vs_mu,
)
from symgrasp.reporting.results_reader import read_results
from symgrasp.reporting.statistics import SuccessRate, failure_kind, success_rates, unique
from symgrasp.tasks.errors import EvaluationError


def summary_text(records: Sequence[dict[str, Any]]) -> str:
    """The evaluation summary as Markdown tables.

    Sections: per planner overall, on concave objects and on convex ones (rows planner,
    columns mu and all mu pooled); per varied mass, grip force and camera error (rows
    planner, columns its values); per object (rows object, columns planner, all mu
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
    lines += _condition_tables(records, planners)
    lines += paired_lines(records)
    lines += grip_lines(records)
    lines += cause_lines(records)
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
    lines += dynamic_text(records, markdown_table)  # moving objects: the loops side by side
    return "\n".join(lines) + "\n"


def _condition_tables(records: Sequence[dict[str, Any]], planners: list[str]) -> list[str]:
    """A table per varied condition of `VARIED`: rows planner, columns its values."""
    lines = []
    for name in VARIED:
        values = condition_values(records, name)
        if len(values) < 2:
            continue
        label, value = CONDITIONS[name]
        rates = success_rates(
            [r for r in records if value(r) is not None],
            lambda r, v=value: (r["planner"], f"{float(f'{float(v(r)):.4g}'):g}"),
        )
        lines += ["", f"## By {label}", ""]
        rows = [[p] + [_cell(rates, (p, f"{x:g}")) for x in values] for p in planners]
        lines += markdown_table(["planner", *[f"{x:g}" for x in values]], rows)
    return lines


def summary_paths(out_path: str | Path) -> dict[str, Path]:
    """Where the summary and plots of a results file go: beside it, same stem."""
    out_path = Path(out_path)
    stem = out_path.with_suffix("")
    return {
        "summary": stem.with_name(stem.name + ".summary.md"),
        "mu_plot": stem.with_name(stem.name + ".success_vs_mu.png"),
        "object_plot": stem.with_name(stem.name + ".per_object.png"),
    }


# every file a summary of ``<out>`` may have beside it (this module's and the friction
# report's), removed when ``<out>`` changes
_SUMMARY_SUFFIXES = (
    ".summary.md",
    ".success_vs_mu.png",
    ".per_object.png",
    ".success_vs_ratio.png",
    ".success_vs_mass.png",
    ".success_vs_grip_force.png",
    ".success_vs_camera_error.png",
)
VARIED = ("mass", "grip_force", "camera_error")  # conditions tabulated and plotted if varied


def summary_folder(out_path: str | Path) -> OwnedFolder:
    """The folder of a results file, whose summary files are symgrasp's (`OwnedFolder`)."""
    return OwnedFolder(Path(out_path).parent, "--out")


def _summary_names(out_path: str | Path) -> list[str]:
    stem = Path(out_path).with_suffix("").name
    return [stem + suffix for suffix in _SUMMARY_SUFFIXES]


def check_summary(out_path: str | Path) -> None:
    """Refuses, before any work, a results file whose summary names are taken by files
    that are not symgrasp's (`symgrasp.reporting.owned_files.OwnershipError`)."""
    summary_folder(out_path).check(_summary_names(out_path))


def discard_summary(out_path: str | Path) -> None:
    """Removes the summary and plots of ``out_path`` (before a run changes the results):
    only files symgrasp wrote."""
    folder = summary_folder(out_path)
    names = [n for n in _summary_names(out_path) if (folder.folder / n).exists()]
    if not names:
        return
    with folder.updating() as update:
        for name in names:
            update.remove(name)


def results_provenance(out_path: str | Path, n_records: int) -> str:
    """The line saying which results a summary describes: file, line count, SHA-256.

    Raises:
        EvaluationError: when the file's records are not the ``n_records`` summarised.
    """
    path = Path(out_path)
    read = read_results(path)
    if len(read.records) != n_records:
        raise EvaluationError(
            f"{path} has {len(read.records)} results but the summary has {n_records}: "
            "rerun the evaluation (it resumes) or summarise with --summary-of"
        )
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    skipped = f" ({len(read.skipped)} malformed, skipped)" if read.skipped else ""
    return f"Results: `{path.name}`, {read.lines} lines{skipped}, sha256 {digest}."


def write_summary(records: Sequence[dict[str, Any]], out_path: str | Path) -> dict[str, Path]:
    """Writes the summary Markdown and both plots beside ``out_path``; returns their paths.

    The summary names the results file with its line count and SHA-256
    (`results_provenance`), so a summary left beside a changed file is visibly stale; the
    files are written together, atomically, and only over files of symgrasp's
    (`symgrasp.reporting.owned_files`).
    """
    paths = summary_paths(out_path)
    text = summary_text(records)
    head, _, rest = text.partition("\n")
    text = f"{head}\n\n{results_provenance(out_path, len(records))}\n{rest}"
    stem = Path(out_path).with_suffix("")
    with summary_folder(out_path).updating() as update:
        update.write_text(paths["summary"].name, text)
        update.write(paths["mu_plot"].name, lambda tmp: plot_success_vs_mu(records, tmp))
        update.write(paths["object_plot"].name, lambda tmp: plot_per_object(records, tmp))
        for name in VARIED:
            if len(condition_values(records, name)) > 1:
                paths[f"{name}_plot"] = stem.with_name(f"{stem.name}.success_vs_{name}.png")
                update.write(
                    paths[f"{name}_plot"].name,
                    lambda tmp, name=name: plot_success_vs(records, name, tmp),
                )
    return paths


def _cell(rates: dict[tuple[str, ...], SuccessRate], group: tuple[str, ...]) -> str:
    return rates[group].cell() if group in rates else "-"


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(str(c)) for c in column) for column in zip(header, *rows, strict=True)]

    def fmt(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return [fmt(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *map(fmt, rows)]
