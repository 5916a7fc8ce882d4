"""Confidence intervals over seeds for the benchmark tables.

Unbounded metrics (action counts) get the Student t-interval of the mean
(:func:`mean_ci`). Metrics with a known range, the rates and fractions of
:data:`METRIC_BOUNDS`, get a percentile bootstrap interval over seeds
(:func:`bounded_ci`), which stays inside the range of the per-seed values and so
inside the metric's range: a t-interval around a goal rate of 0.9 can run above 1.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

from sgeval._validation import as_finite_array
from sgeval.errors import InputError

__all__ = ["BOOTSTRAP_RESAMPLES", "METRIC_BOUNDS", "bounded_ci", "mean_ci", "summarize_metrics"]

#: Metrics with a known range ``(low, high)``; :func:`summarize_metrics` gives them
#: :func:`bounded_ci`.
METRIC_BOUNDS: dict[str, tuple[float, float]] = {
    "goal_rate": (0.0, 1.0),
    "tv_fraction": (0.0, 1.0),
    "success_rate": (0.0, 1.0),
}

#: Bootstrap resamples of :func:`bounded_ci` (a fixed generator seed makes it deterministic).
BOOTSTRAP_RESAMPLES = 10_000


def mean_ci(values: Any) -> dict[str, Any]:
    """Mean and two-sided 95% Student t confidence interval of the mean.

    ``mean +- t_{0.975, n - 1} * s / sqrt(n)``, with ``s`` the sample standard
    deviation (``ddof=1``). The interval treats the seeds as independent draws and the
    per-seed value as roughly normal; with few seeds it is wide, as it should be.

    Args:
        values: the per-seed values, shape ``(n,)``, ``n >= 2``, finite.

    Returns:
        ``{"mean": float, "ci95": [lo, hi], "std": float, "n": int}``. A zero spread
        gives ``lo == hi == mean``.

    Example:
        >>> out = mean_ci([1.0, 2.0, 3.0])
        >>> out["mean"], [round(x, 4) for x in out["ci95"]]
        (2.0, [-0.4841, 4.4841])
    """
    arr = as_finite_array("values", values, ndim=1)
    n = int(arr.shape[0])
    if n < 2:
        raise InputError(f"values must hold at least 2 values for an interval, got {n}")
    mean = float(arr.mean())
    std = float(arr.std(ddof=1))
    half = float(stats.t.ppf(0.975, df=n - 1)) * std / math.sqrt(n)
    return {"mean": mean, "ci95": [mean - half, mean + half], "std": std, "n": n, "interval": "t"}


def bounded_ci(values: Any, low: float, high: float) -> dict[str, Any]:
    """Mean and 95% percentile-bootstrap interval of the mean, for a metric in ``[low, high]``.

    The seeds are resampled with replacement :data:`BOOTSTRAP_RESAMPLES` times (generator
    ``numpy.random.default_rng(0)``, so the interval is a function of the values alone)
    and the 2.5% and 97.5% quantiles of the resampled means are the interval. It lies
    within ``[min(values), max(values)]``, hence within the metric's range. With few
    seeds it is narrower than its nominal 95% (the percentile bootstrap under-covers for
    small ``n``); the report says which interval each metric has.

    Args:
        values: the per-seed values, shape ``(n,)``, ``n >= 2``, each in ``[low, high]``.
        low, high: the metric's range, ``low < high``.

    Returns:
        ``{"mean", "ci95": [lo, hi], "std", "n", "interval": "bootstrap"}``.

    Raises:
        InputError: fewer than 2 values, a value that is not finite or lies outside
            ``[low, high]``, or ``low >= high``.

    Example:
        >>> out = bounded_ci([1.0, 1.0, 0.9, 1.0, 0.8], 0.0, 1.0)
        >>> out["ci95"][1] <= 1.0, round(out["mean"], 2)
        (True, 0.94)
    """
    arr = as_finite_array("values", values, ndim=1)
    n = int(arr.shape[0])
    if n < 2:
        raise InputError(f"values must hold at least 2 values for an interval, got {n}")
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise InputError(f"the range must satisfy low < high, got ({low!r}, {high!r})")
    outside = arr[(arr < low) | (arr > high)]
    if outside.size:
        raise InputError(f"values must lie in [{low:g}, {high:g}], got {float(outside[0])!r}")
    rng = np.random.default_rng(0)
    means = arr[rng.integers(0, n, size=(BOOTSTRAP_RESAMPLES, n))].mean(axis=1)
    # the quantiles of means cannot leave the values' range but for rounding; clipping
    # both ends is monotone, so lo <= hi is kept
    lo, hi = (float(q) for q in np.clip(np.quantile(means, [0.025, 0.975]), arr.min(), arr.max()))
    return {
        "mean": float(arr.mean()),
        "ci95": [lo, hi],
        "std": float(arr.std(ddof=1)),
        "n": n,
        "interval": "bootstrap",
    }


def summarize_metrics(
    per_seed: Sequence[Mapping[str, float]], metrics: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """``{metric: interval over seeds}`` for the named metrics: :func:`bounded_ci` for
    those in :data:`METRIC_BOUNDS`, :func:`mean_ci` for the others.

    Args:
        per_seed: one mapping ``metric -> value`` per seed, in seed order.
        metrics: the metric names to summarise (each must be in every mapping).
    """
    out: dict[str, dict[str, Any]] = {}
    for name in metrics:
        missing = [i for i, row in enumerate(per_seed) if name not in row]
        if missing:
            raise InputError(f"per_seed rows {missing} have no metric {name!r}")
        values = np.array([float(row[name]) for row in per_seed])
        if name in METRIC_BOUNDS:
            out[name] = bounded_ci(values, *METRIC_BOUNDS[name])
        else:
            out[name] = mean_ci(values)
    return out
