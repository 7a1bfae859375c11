"""Statistics of episode records: Wilson intervals, success rates by group, failure kinds,
bootstrap intervals of a mean (the paired differences of `symgrasp.reporting.paired`).

Everything here reads the JSON-line records alone (`symgrasp.running.batch`), so a
summary can be recomputed from a results file.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from symgrasp.tasks.errors import EvaluationError

Z_95 = 1.959963984540054  # two-sided 95 % standard normal quantile


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion.

    Args:
        successes: number of successes, 0 <= successes <= n.
        n: number of trials; n = 0 gives the uninformative interval (0, 1).
        z: standard normal quantile (1.96 for 95 %).

    Returns:
        (low, high), both in [0, 1].
    """
    if n < 0 or not 0 <= successes <= n:
        raise EvaluationError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class SuccessRate:
    """Success count of one group of episodes with its 95 % Wilson interval.

    Attributes:
        group: the group's label, e.g. ("smile", "symmetry").
        n: episodes.
        successes: successful episodes.
        low: Wilson interval lower bound.
        high: Wilson interval upper bound.
    """

    group: tuple[str, ...]
    n: int
    successes: int
    low: float
    high: float

    @property
    def rate(self) -> float:
        """successes / n (nan for an empty group)."""
        return self.successes / self.n if self.n else math.nan

    def cell(self) -> str:
        """Text such as ``"90% [60-98] (9/10)"``."""
        if not self.n:
            return "-"
        return (
            f"{100 * self.rate:.0f}% [{100 * self.low:.0f}-{100 * self.high:.0f}] "
            f"({self.successes}/{self.n})"
        )


def success_rates(
    records: Iterable[dict[str, Any]], key: Callable[[dict[str, Any]], tuple[str, ...]]
) -> dict[tuple[str, ...], SuccessRate]:
    """Success rates of the records grouped by ``key(record)``, groups in first-seen order."""
    counts: dict[tuple[str, ...], list[int]] = {}
    for record in records:
        n_k = counts.setdefault(key(record), [0, 0])
        n_k[0] += 1
        n_k[1] += bool(record["success"])
    return {
        group: SuccessRate(group, n, k, *wilson_interval(k, n)) for group, (n, k) in counts.items()
    }


def failure_kind(record: dict[str, Any]) -> str:
    """The failure kind of a record (its typed ``failure``), e.g. ``"slip"``.

    A crash keeps the exception type (``"crash: RuntimeError"``); a record without a
    typed failure (success, or a file written before failures were typed) gives
    ``"unknown"``.
    """
    failure = record.get("failure") or {}
    kind = failure.get("kind") or "unknown"
    crashed = (failure.get("values") or {}).get("type")
    return f"{kind}: {crashed}" if kind == "crash" and crashed else kind


def unique(values: Iterable[Any]) -> list[Any]:
    """The distinct values in first-seen order."""
    return list(dict.fromkeys(values))


BOOTSTRAP_RESAMPLES = 10_000


def bootstrap_interval(
    values: Sequence[float], seed: int = 0, resamples: int = BOOTSTRAP_RESAMPLES
) -> tuple[float, float]:
    """95 % percentile bootstrap interval of the mean of ``values`` (resampled with
    replacement, `resamples` times, from the given seed); (nan, nan) for no values."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return (float("nan"), float("nan"))
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    low, high = np.quantile(means, [0.025, 0.975])
    return float(low), float(high)
