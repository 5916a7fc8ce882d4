"""Confidence intervals over seeds for the benchmark tables (Student t-interval)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

from sgeval._validation import as_finite_array
from sgeval.errors import InputError

__all__ = ["mean_ci", "summarize_metrics"]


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
    return {"mean": mean, "ci95": [mean - half, mean + half], "std": std, "n": n}


def summarize_metrics(
    per_seed: Sequence[Mapping[str, float]], metrics: Sequence[str]
) -> dict[str, dict[str, Any]]:
    """``{metric: mean_ci(values over seeds)}`` for the named metrics.

    Args:
        per_seed: one mapping ``metric -> value`` per seed, in seed order.
        metrics: the metric names to summarise (each must be in every mapping).
    """
    out: dict[str, dict[str, Any]] = {}
    for name in metrics:
        missing = [i for i, row in enumerate(per_seed) if name not in row]
        if missing:
            raise InputError(f"per_seed rows {missing} have no metric {name!r}")
        out[name] = mean_ci(np.array([float(row[name]) for row in per_seed]))
    return out
