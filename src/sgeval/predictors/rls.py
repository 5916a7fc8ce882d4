"""Recursive least squares on the AR window: the cheapest forecaster (ablations).

The model is linear in the last ``window`` inputs, with an optional intercept:
``f = w^T phi`` with ``phi = [h[n-k], ..., h[n-1], 1]``.  After the pairs
``(phi_j, y_j)``, ``j = 1..m``, the weights minimise

    sum_j forgetting^(m - j) (y_j - w^T phi_j)^2 + forgetting^m / delta |w|^2,

updated in O(p^2) per input by the usual RLS recursion (``P_0 = delta I``,
``w_0 = 0``).  Before the first pair (fewer than ``window + 1`` inputs) the
forecast is the A9 fallback: the mean of the inputs so far, 0 before any.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from sgeval._validation import check_int, check_interval, check_positive
from sgeval.errors import ConfigError, describe
from sgeval.predictors._numba.window import I_HLEN, I_N, I_NP, append_history, fallback_mean
from sgeval.predictors.base import BasePredictor

__all__ = ["RLSPredictor"]


@njit(cache=True, error_model="numpy")
def _regressor(hist: Any, hlen: int, phi: Any, window: int, bias: bool) -> None:
    for d in range(window):
        phi[d] = hist[hlen - window + d]
    if bias:
        phi[window] = 1.0


@njit(cache=True, error_model="numpy")
def _push(
    psi: float,
    hist: Any,
    ints: Any,
    w: Any,
    P: Any,
    phi: Any,
    Pphi: Any,
    window: int,
    forgetting: float,
    bias: bool,
) -> None:
    n = ints[I_N]
    hlen = ints[I_HLEN]
    p = w.shape[0]
    if n >= window:
        _regressor(hist, hlen, phi, window, bias)
        denom = forgetting
        err = psi
        for i in range(p):
            v = 0.0
            for j in range(p):
                v += P[i, j] * phi[j]
            Pphi[i] = v
            denom += phi[i] * v
            err -= w[i] * phi[i]
        for i in range(p):
            gain = Pphi[i] / denom
            w[i] += gain * err
            for j in range(p):
                P[i, j] = (P[i, j] - gain * Pphi[j]) / forgetting
        ints[I_NP] += 1
    append_history(hist, ints, psi)


@njit(cache=True, error_model="numpy")
def _forecast(hist: Any, ints: Any, w: Any, phi: Any, window: int, bias: bool) -> float:
    if ints[I_NP] == 0:
        return fallback_mean(hist, ints)
    _regressor(hist, ints[I_HLEN], phi, window, bias)
    f = 0.0
    for i in range(w.shape[0]):
        f += w[i] * phi[i]
    return f


@njit(cache=True, error_model="numpy")
def _run(
    psis: Any,
    out: Any,
    hist: Any,
    ints: Any,
    w: Any,
    P: Any,
    phi: Any,
    Pphi: Any,
    window: int,
    forgetting: float,
    bias: bool,
) -> None:
    for j in range(psis.shape[0]):
        out[j] = _forecast(hist, ints, w, phi, window, bias)
        _push(psis[j], hist, ints, w, P, phi, Pphi, window, forgetting, bias)


class RLSPredictor(BasePredictor):
    """Recursive least squares forecaster of the next input from the last ``window`` inputs.

    Args:
        window: number of past inputs in the regressor, >= 1.
        forgetting: exponential forgetting factor in (0, 1] (1: ordinary least squares).
        delta: initial covariance scale ``P_0 = delta I`` (the ridge is ``1 / delta``), > 0.
        bias: include an intercept.

    Raises:
        ConfigError: an argument is out of range or of the wrong type.
    """

    # the state arrays (set together by reset() and load_state_dict())
    _hist: NDArray[np.float64]
    _ints: NDArray[np.int64]
    _w: NDArray[np.float64]
    _P: NDArray[np.float64]
    _phi: NDArray[np.float64]
    _Pphi: NDArray[np.float64]

    def __init__(
        self,
        *,
        window: int = 1,
        forgetting: float = 1.0,
        delta: float = 100.0,
        bias: bool = True,
    ) -> None:
        self.window = check_int("window", window, minimum=1)
        self.forgetting = check_interval("forgetting", forgetting, 0.0, 1.0, low_open=True)
        self.delta = check_positive("delta", delta)
        if not isinstance(bias, bool | np.bool_):
            raise ConfigError(f"bias must be a bool, got {describe(bias)}")
        self.bias = bool(bias)
        self._p = self.window + (1 if self.bias else 0)
        vars(self).update(self._allocated())

    def _allocated(self) -> dict[str, Any]:
        p = self._p
        return {
            "_hist": np.zeros(self.window, dtype=np.float64),
            "_ints": np.zeros(4, dtype=np.int64),
            "_w": np.zeros(p, dtype=np.float64),
            "_P": self.delta * np.eye(p, dtype=np.float64),
            "_phi": np.zeros(p, dtype=np.float64),
            "_Pphi": np.zeros(p, dtype=np.float64),
        }

    @property
    def n_inputs(self) -> int:
        """Inputs seen since the last reset."""
        return int(self._ints[I_N])

    @property
    def weights(self) -> NDArray[np.float64]:
        """Current weights: shape ``(window + bias,)``, oldest input first, intercept last."""
        return self._w.copy()

    def reset(self) -> None:
        """Forget every input (called at the start of each action)."""
        vars(self).update(self._allocated())

    def predict_next(self) -> float:
        """Forecast the next input."""
        return float(_forecast(self._hist, self._ints, self._w, self._phi, self.window, self.bias))

    def _learn(self, value: float) -> None:
        _push(
            value,
            self._hist,
            self._ints,
            self._w,
            self._P,
            self._phi,
            self._Pphi,
            self.window,
            self.forgetting,
            self.bias,
        )

    def _run(self, psis: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        _run(
            psis,
            out,
            self._hist,
            self._ints,
            self._w,
            self._P,
            self._phi,
            self._Pphi,
            self.window,
            self.forgetting,
            self.bias,
        )

    # ------------------------------------------------------------------ persistence

    def _config(self) -> dict[str, Any]:
        return {
            "window": self.window,
            "forgetting": self.forgetting,
            "delta": self.delta,
            "bias": self.bias,
        }

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: ``config``, ``n_inputs``, ``history``
        (the last ``window`` inputs), ``weights`` (p,) and ``P`` (p, p)."""
        return super().state_dict()

    def _state_keys(self) -> tuple[str, ...]:
        return ("n_inputs", "history", "weights", "P")

    def _state(self) -> dict[str, Any]:
        return {
            "n_inputs": self.n_inputs,
            "history": self._hist[: int(self._ints[I_HLEN])].copy(),
            "weights": self._w.copy(),
            "P": self._P.copy(),
        }

    def _build_state(self, state: Mapping[str, Any]) -> dict[str, Any]:
        n, hist = self._checked_history(state, self.window)
        p = self._p
        # delta (hence P) may be any positive float: only finiteness is required here
        w = self._checked_array(state, "weights", (p,), bound=math.inf)
        P = self._checked_array(state, "P", (p, p), bound=math.inf)
        attrs = self._allocated()
        attrs["_hist"][: hist.shape[0]] = hist
        ints = attrs["_ints"]
        ints[I_N] = n
        ints[I_HLEN] = hist.shape[0]
        ints[I_NP] = max(0, n - self.window)
        attrs["_w"][:] = w
        attrs["_P"][:] = P
        return attrs
