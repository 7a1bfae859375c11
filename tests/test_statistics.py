"""Statistics of episode records (`symgrasp.reporting.statistics`): Wilson intervals against
hand-computed values and the score test, success rates by group."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from symgrasp.reporting.statistics import success_rates, wilson_interval
from symgrasp.tasks.errors import EvaluationError


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        # Computed by hand from the count form of the interval,
        # (k + z^2/2 -+ z sqrt(k (n - k) / n + z^2 / 4)) / (n + z^2), z = 1.959964;
        # 0/10 -> 0.2775 and 95/100 -> 0.8882 are also the textbook values.
        (8, 10, 0.490162, 0.943318),
        (5, 10, 0.236593, 0.763407),
        (0, 10, 0.0, 0.277533),
        (10, 10, 0.722467, 1.0),
        (1, 1, 0.206549, 1.0),
        (95, 100, 0.888250, 0.978456),
    ],
)
def test_wilson_interval_against_hand_computed_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=2e-6)
    assert hi == pytest.approx(high, abs=2e-6)


@pytest.mark.parametrize(("k", "n"), [(3, 7), (1, 20), (19, 20), (250, 400)])
def test_wilson_endpoints_invert_the_score_test(k, n):
    # The Wilson interval is {p : |k/n - p| <= z sqrt(p (1 - p) / n)}; find its ends by root
    # finding on the score statistic, independently of the closed form.
    z = 1.959963984540054
    p_hat = k / n

    def score(p):
        return abs(p_hat - p) - z * math.sqrt(p * (1 - p) / n)

    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(brentq(score, 1e-12, p_hat), abs=1e-9)
    assert hi == pytest.approx(brentq(score, p_hat, 1 - 1e-12), abs=1e-9)


def test_wilson_rejects_impossible_counts():
    with pytest.raises(EvaluationError, match="successes"):
        wilson_interval(11, 10)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_success_rates_groups_and_intervals():
    records = [{"success": s, "planner": p} for s, p in [(1, "a"), (0, "a"), (1, "a"), (0, "b")]]
    rates = success_rates(records, lambda r: (r["planner"],))
    assert (rates[("a",)].successes, rates[("a",)].n) == (2, 3)
    assert (rates[("a",)].low, rates[("a",)].high) == wilson_interval(2, 3)
    assert rates[("b",)].rate == 0.0
