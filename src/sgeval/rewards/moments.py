"""Running mean and variance, kept as pure functions apart from a small state record.

The update is the parallel (Chan et al.) combination of two sets of moments, the
same convention as Gymnasium's ``RunningMeanStd``: the state starts from a weak
prior (mean 0, variance 1, weight ``1e-4``) so the first division by the standard
deviation is defined. The prior's weight is tiny, so after a handful of samples
the moments are those of the data; with only one or two samples, the variance is
close to 0 and a division by the standard deviation gives large values.

>>> m = RunningMoments.initial()
>>> m = update_moments(m, np.array([1.0, 2.0, 3.0]))
>>> round(m.mean, 3), round(m.var, 3)
(2.0, 0.667)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sgeval._validation import MAX_INPUT
from sgeval.errors import InputError

__all__ = [
    "PRIOR_COUNT",
    "RunningMoments",
    "combine_moments",
    "moments_std",
    "update_moments",
]

_F = TypeVar("_F", float, NDArray[np.float64])

#: Weight of the prior (mean 0, variance 1) the running moments start from.
PRIOR_COUNT = 1e-4


@dataclass(frozen=True)
class RunningMoments:
    """Mean, (population) variance and sample weight of everything seen so far.

    Attributes:
        mean: running mean.
        var: running population variance.
        count: total weight (number of samples plus :data:`PRIOR_COUNT`).
    """

    mean: float
    var: float
    count: float

    @classmethod
    def initial(cls) -> RunningMoments:
        """The prior state: mean 0, variance 1, weight :data:`PRIOR_COUNT`."""
        return cls(mean=0.0, var=1.0, count=PRIOR_COUNT)

    def to_dict(self) -> dict[str, float]:
        """Plain-float form for ``state_dict``."""
        return {"mean": self.mean, "var": self.var, "count": self.count}

    @classmethod
    def from_dict(cls, state: dict[str, Any]) -> RunningMoments:
        """Inverse of :meth:`to_dict`.

        Raises:
            InputError: ``state`` is not such a dict: ``abs(mean) <= MAX_INPUT``,
                ``0 <= var <= MAX_INPUT**2``, ``0 < count <= 2**53`` (the ranges that
                updating from inputs within ``+-MAX_INPUT`` can reach, and within which
                the update's arithmetic cannot overflow).
        """
        keys = {"mean", "var", "count"}
        if not isinstance(state, dict) or set(state) != keys:
            detail = ""
            if isinstance(state, dict):  # name the offending keys (the repr may be cut)
                unexpected = sorted(map(repr, set(state) - keys))
                detail = f": missing {sorted(keys - set(state))}, unexpected {unexpected}"
            raise InputError(
                f"moments must be a dict with the keys mean, var, count{detail}, got {state!r:.80}"
            )
        values = {}
        for key in ("mean", "var", "count"):
            v = state[key]
            if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
                raise InputError(f"moments[{key!r}] must be a real number, got {v!r:.80}")
            try:
                values[key] = float(v)
            except OverflowError as exc:
                raise InputError(f"moments[{key!r}] must be finite") from exc
            if not np.isfinite(values[key]):
                raise InputError(f"moments[{key!r}] must be finite, got {v!r}")
        limits = {"mean": MAX_INPUT, "var": MAX_INPUT**2, "count": float(2**53)}
        for key, limit in limits.items():
            if abs(values[key]) > limit:
                raise InputError(f"moments[{key!r}] must be within +-{limit:g}, got {state[key]!r}")
        if values["var"] < 0 or values["count"] <= 0:
            raise InputError(f"moments must have var >= 0 and count > 0, got {state!r:.80}")
        return cls(mean=values["mean"], var=values["var"], count=values["count"])


def combine_moments(
    mean_a: _F, var_a: _F, count_a: float, mean_b: _F, var_b: _F, count_b: float
) -> tuple[_F, _F, float]:
    """Moments of the union of two sample sets from the moments of each.

    Works on floats, or elementwise on arrays of per-feature moments.

    Args:
        mean_a, var_a, count_a: mean, population variance and weight of set A.
        mean_b, var_b, count_b: the same for set B.

    Returns:
        ``(mean, var, count)`` of A and B together.
    """
    count = count_a + count_b
    delta = mean_b - mean_a
    mean = mean_a + delta * count_b / count
    # delta * delta, not delta**2: a Python float power raises OverflowError
    m2 = var_a * count_a + var_b * count_b + delta * delta * count_a * count_b / count
    return mean, m2 / count, count


def update_moments(moments: RunningMoments, values: ArrayLike) -> RunningMoments:
    """Return ``moments`` updated with ``values`` (any shape; flattened).

    An empty ``values`` returns ``moments`` unchanged.

    Raises:
        InputError: if ``values`` holds a non-finite number.
    """
    arr = np.asarray(values, dtype=np.float64).ravel()
    if arr.size == 0:
        return moments
    if not np.all(np.isfinite(arr)):
        raise InputError(f"values must be finite to update the running moments, got {arr!r}")
    mean, var, count = combine_moments(
        moments.mean, moments.var, moments.count, float(arr.mean()), float(arr.var()), arr.size
    )
    return RunningMoments(mean=mean, var=var, count=count)


def moments_std(moments: RunningMoments, epsilon: float = 1e-8) -> float:
    """``sqrt(var + epsilon)``: the divisor used to normalise by the running std."""
    return float(np.sqrt(moments.var + epsilon))
