"""Evaluation plots (PNG, matplotlib's Agg backend): success against mu, per object."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from symgrasp.reporting.statistics import SuccessRate, success_rates, unique

# Conditions an evaluation can vary besides mu: name -> (axis label, value of a record).
CONDITIONS: dict[str, tuple[str, Callable[[dict[str, Any]], float | None]]] = {
    "mu": ("simulated friction coefficient mu", lambda r: r.get("mu")),
    "mass": ("object mass [kg]", lambda r: r.get("mass")),
    "grip_force": ("grip force limit per pad [N]", lambda r: r.get("grip_force")),
    "camera_error": (
        "hand-eye camera error [mm]",
        lambda r: 1e3 * float((r.get("camera_error") or {}).get("size", [0.0])[0]),
    ),
}


def condition_values(records: Sequence[dict[str, Any]], name: str) -> list[float]:
    """The distinct values (rounded to 4 significant digits) of a condition, sorted."""
    value = CONDITIONS[name][1]
    found = {_round(value(r)) for r in records if value(r) is not None}
    return sorted(found)


def _round(v: float) -> float:
    return float(f"{float(v):.4g}")


def plot_success_vs(records: Sequence[dict[str, Any]], name: str, path: str | Path) -> None:
    """Success rate against one of `CONDITIONS`, a line per planner, Wilson bars (PNG)."""
    label, value = CONDITIONS[name]
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    for planner in unique(r["planner"] for r in records):
        mine = [r for r in records if r["planner"] == planner and value(r) is not None]
        rates = success_rates(mine, lambda r: (repr(_round(value(r))),))
        items = sorted(rates.items(), key=lambda item: float(item[0][0]))
        x = np.array([float(g[0]) for g, _ in items])
        rate = np.array([q.rate for _, q in items])
        ax.errorbar(x, rate, yerr=error_bars([q for _, q in items]), marker="o", capsize=3,
                    label=planner)  # fmt: skip
    ax.set_xlabel(label)
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(f"Grasp success against {label.split(' [')[0]} (95% Wilson intervals)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_success_vs_mu(records: Sequence[dict[str, Any]], path: str | Path) -> None:
    """Success rate against mu, one line per planner with Wilson error bars (PNG)."""
    plot_success_vs(records, "mu", path)


def plot_per_object(records: Sequence[dict[str, Any]], path: str | Path) -> None:
    """Success rate per object, grouped bars per planner (all mu pooled, PNG)."""
    plt = pyplot()
    objects = unique(r["object"] for r in records)
    planners = unique(r["planner"] for r in records)
    rates = success_rates(records, lambda r: (r["object"], r["planner"]))
    concave = {r["object"]: bool(r.get("concave")) for r in records}
    width_in = max(6.4, 0.13 * len(objects) * len(planners) + 1.5)
    fig, ax = plt.subplots(figsize=(width_in, 4.4))
    width = 0.8 / len(planners)
    x = np.arange(len(objects))
    for j, planner in enumerate(planners):
        values = [rates[(o, planner)].rate if (o, planner) in rates else 0.0 for o in objects]
        ax.bar(x + (j - (len(planners) - 1) / 2) * width, values, width, label=planner)
    ax.set_xticks(x, [f"{o}{'*' if concave[o] else ''}" for o in objects], rotation=60, ha="right")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.15)
    ax.legend(ncols=len(planners), fontsize="small", loc="upper center")
    ax.set_title("Success per object, all mu pooled (* = concave)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def error_bars(rates: Sequence[SuccessRate]) -> np.ndarray:
    """Matplotlib ``yerr`` of success rates: distances to the Wilson bounds, shape (2, K)."""
    low = [r.rate - r.low for r in rates]
    high = [r.high - r.rate for r in rates]
    return np.clip(np.array([low, high]), 0.0, None)  # rounding can leave -1e-17


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
