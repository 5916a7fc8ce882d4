"""Trivial predictors for tests and ablations."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_finite_scalar, check_int
from sgeval.predictors.base import MAX_COUNT, BasePredictor

__all__ = ["LastValuePredictor", "MeanPredictor"]


class LastValuePredictor(BasePredictor):
    """Forecasts the last input seen since the reset (``initial`` before any).

    Its state dict holds ``config`` and ``last`` (the forecast).

    Example:
        >>> p = LastValuePredictor()
        >>> p.update(2.0); p.predict_next()
        2.0
    """

    _CONFIG_FIELDS = ("initial",)

    def __init__(self, initial: float = 0.0) -> None:
        self.initial = check_finite_scalar("initial", initial)
        self._last = self.initial

    def reset(self) -> None:
        """Forget the last input."""
        self._last = self.initial

    def predict_next(self) -> float:
        """The last input, or ``initial``."""
        return self._last

    def _learn(self, value: float) -> None:
        self._last = value

    def _run(self, psis: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        if len(psis):
            out[0] = self._last
            out[1:] = psis[:-1]
            self._last = float(psis[-1])

    def _state_keys(self) -> tuple[str, ...]:
        return ("last",)

    def _state(self) -> dict[str, Any]:
        return {"last": self._last}

    def _build_state(self, state: Mapping[str, Any]) -> dict[str, Any]:
        return {"_last": check_finite_scalar("state['last']", state["last"])}


class MeanPredictor(BasePredictor):
    """Forecasts the mean of the inputs seen since the reset (``initial`` before any).

    Its state dict holds ``config``, ``sum`` and ``n`` (the inputs' sum and count).

    Example:
        >>> p = MeanPredictor()
        >>> p.update(1.0); p.update(3.0); p.predict_next()
        2.0
    """

    _CONFIG_FIELDS = ("initial",)

    def __init__(self, initial: float = 0.0) -> None:
        self.initial = check_finite_scalar("initial", initial)
        self._sum = 0.0
        self._n = 0

    def reset(self) -> None:
        """Forget the inputs."""
        self._sum = 0.0
        self._n = 0

    def predict_next(self) -> float:
        """The mean so far, or ``initial``."""
        return self._sum / self._n if self._n else self.initial

    def _learn(self, value: float) -> None:
        self._sum += value
        self._n += 1

    def _state_keys(self) -> tuple[str, ...]:
        return ("sum", "n")

    def _state(self) -> dict[str, Any]:
        return {"sum": self._sum, "n": self._n}

    def _build_state(self, state: Mapping[str, Any]) -> dict[str, Any]:
        total = check_finite_scalar("state['sum']", state["sum"])
        n = check_int("state['n']", state["n"], minimum=0, maximum=MAX_COUNT)
        return {"_sum": total, "_n": n}
