"""The benchmark's intervals: t for counts, a bootstrap kept inside the range for rates."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.benchmark.stats import METRIC_BOUNDS, bounded_ci, summarize_metrics
from sgeval.errors import InputError


def test_bounded_ci_known_answer_for_binary_values() -> None:
    # The resampled mean of [0, 0, 0, 1, 1] is Binomial(5, 0.4) / 5: P(0) = 0.078 > 0.025
    # and P(<= 3) = 0.913 < 0.975 <= P(<= 4) = 0.990, so the interval is [0, 0.8].
    out = bounded_ci([0.0, 0.0, 0.0, 1.0, 1.0], 0.0, 1.0)
    assert out["ci95"] == [0.0, 0.8]
    assert out["mean"] == pytest.approx(0.4) and out["interval"] == "bootstrap"
    assert out["n"] == 5 and out["std"] == pytest.approx(np.std([0, 0, 0, 1, 1], ddof=1))


def test_bounded_ci_of_a_rate_near_one_stays_below_one() -> None:
    values = [1.0, 1.0, 1.0, 0.7, 1.0]
    lo, hi = bounded_ci(values, 0.0, 1.0)["ci95"]
    assert 0.7 <= lo <= hi <= 1.0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=12))
def test_bounded_ci_lies_within_the_values_and_is_deterministic(values: list[float]) -> None:
    out = bounded_ci(values, 0.0, 1.0)
    lo, hi = out["ci95"]
    assert min(values) <= lo <= hi <= max(values)
    assert bounded_ci(values, 0.0, 1.0) == out


@pytest.mark.parametrize(
    ("values", "low", "high", "match"),
    [
        ([0.5], 0.0, 1.0, "at least 2"),
        ([0.5, 1.5], 0.0, 1.0, "1.5"),
        ([0.5, float("nan")], 0.0, 1.0, "values"),
        ([0.5, 0.6], 1.0, 0.0, "low < high"),
    ],
)
def test_bounded_ci_rejects_bad_input(
    values: list[float], low: float, high: float, match: str
) -> None:
    with pytest.raises(InputError, match=match):
        bounded_ci(values, low, high)


def test_summarize_metrics_uses_the_bootstrap_for_rates_only() -> None:
    rows = [{"goal_rate": 1.0, "total_actions": 10.0}, {"goal_rate": 0.9, "total_actions": 30.0}]
    out = summarize_metrics(rows, ["goal_rate", "total_actions"])
    assert "goal_rate" in METRIC_BOUNDS
    assert out["goal_rate"]["interval"] == "bootstrap"
    assert 0.9 <= out["goal_rate"]["ci95"][0] <= out["goal_rate"]["ci95"][1] <= 1.0
    assert out["total_actions"]["interval"] == "t"
    assert out["total_actions"]["ci95"][0] < 10.0  # the t-interval is wide with 2 seeds
