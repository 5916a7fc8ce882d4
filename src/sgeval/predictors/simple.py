"""Trivial predictors for tests and ablations."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import (
    check_finite_scalar,
    check_input,
    check_inputs,
    check_int,
)
from sgeval.errors import ConfigError, describe

__all__ = ["LastValuePredictor", "MeanPredictor"]


def _check_psi(psi: Any) -> float:
    return check_input("psi", psi)


def _checked(state: Any, keys: tuple[str, ...]) -> Mapping[str, Any]:
    if not isinstance(state, Mapping) or set(state) != set(keys):
        raise ConfigError(f"state must be a dict with the keys {keys}, got {describe(state)}")
    return state


class LastValuePredictor:
    """Forecasts the last input seen since the reset (``initial`` before any).

    Example:
        >>> p = LastValuePredictor()
        >>> p.update(2.0); p.predict_next()
        2.0
    """

    def __init__(self, initial: float = 0.0) -> None:
        self.initial = check_finite_scalar("initial", initial)
        self._last = self.initial

    def reset(self) -> None:
        """Forget the last input."""
        self._last = self.initial

    def predict_next(self) -> float:
        """The last input, or ``initial``."""
        return self._last

    def update(self, psi: float) -> None:
        """Remember ``psi``."""
        self._last = _check_psi(psi)

    def predict_sequence(self, psis: NDArray[np.float64]) -> NDArray[np.float64]:
        """Forecasts for ``psis`` one after the other (shape ``(n,)``)."""
        x = check_inputs("psis", psis)
        out = np.empty_like(x)
        if len(x):
            out[0] = self._last
            out[1:] = x[:-1]
            self._last = float(x[-1])
        return out

    def state_dict(self) -> dict[str, Any]:
        """The state, for an exact round trip."""
        return {"last": self._last}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` (validated first; ConfigError naming the key)."""
        self._last = check_finite_scalar("state['last']", _checked(state, ("last",))["last"])

    def __repr__(self) -> str:
        return f"LastValuePredictor(initial={self.initial!r})"


class MeanPredictor:
    """Forecasts the mean of the inputs seen since the reset (``initial`` before any).

    Example:
        >>> p = MeanPredictor()
        >>> p.update(1.0); p.update(3.0); p.predict_next()
        2.0
    """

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

    def update(self, psi: float) -> None:
        """Add ``psi`` to the mean."""
        self._sum += _check_psi(psi)
        self._n += 1

    def state_dict(self) -> dict[str, Any]:
        """The state, for an exact round trip."""
        return {"sum": self._sum, "n": self._n}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` (validated first; ConfigError naming the key)."""
        checked = _checked(state, ("sum", "n"))
        total = check_finite_scalar("state['sum']", checked["sum"])
        n = check_int("state['n']", checked["n"], minimum=0)
        self._sum, self._n = total, n

    def __repr__(self) -> str:
        return f"MeanPredictor(initial={self.initial!r})"
