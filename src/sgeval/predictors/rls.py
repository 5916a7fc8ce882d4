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

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from sgeval._validation import (
    as_finite_array,
    check_input,
    check_inputs,
    check_int,
    check_interval,
    check_positive,
    plain_equal,
)
from sgeval.errors import ConfigError, InputError, describe
from sgeval.predictors._smo import np_mean

__all__ = ["RLSPredictor"]

_I_N = 0  # inputs since reset
_I_HLEN = 1  # valid entries of hist
_I_NP = 2  # pairs learned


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
    n = ints[_I_N]
    hlen = ints[_I_HLEN]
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
        ints[_I_NP] += 1
    cap = hist.shape[0]
    if hlen < cap:
        hist[hlen] = psi
        ints[_I_HLEN] = hlen + 1
    else:
        for i in range(cap - 1):
            hist[i] = hist[i + 1]
        hist[cap - 1] = psi
    ints[_I_N] = n + 1


@njit(cache=True, error_model="numpy")
def _forecast(hist: Any, ints: Any, w: Any, phi: Any, window: int, bias: bool) -> float:
    if ints[_I_NP] == 0:
        if ints[_I_N] == 0:
            return 0.0
        return np_mean(hist, ints[_I_HLEN])
    _regressor(hist, ints[_I_HLEN], phi, window, bias)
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


class RLSPredictor:
    """Recursive least squares forecaster of the next input from the last ``window`` inputs.

    Args:
        window: number of past inputs in the regressor, >= 1.
        forgetting: exponential forgetting factor in (0, 1] (1: ordinary least squares).
        delta: initial covariance scale ``P_0 = delta I`` (the ridge is ``1 / delta``), > 0.
        bias: include an intercept.

    Raises:
        ConfigError: an argument is out of range or of the wrong type.
    """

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
        self._alloc()

    def _alloc(self) -> None:
        p = self._p
        self._hist = np.zeros(self.window, dtype=np.float64)
        self._ints = np.zeros(4, dtype=np.int64)
        self._w = np.zeros(p, dtype=np.float64)
        self._P = self.delta * np.eye(p, dtype=np.float64)
        self._phi = np.zeros(p, dtype=np.float64)
        self._Pphi = np.zeros(p, dtype=np.float64)

    @property
    def n_inputs(self) -> int:
        """Inputs seen since the last reset."""
        return int(self._ints[_I_N])

    @property
    def weights(self) -> NDArray[np.float64]:
        """Current weights: shape ``(window + bias,)``, oldest input first, intercept last."""
        return self._w.copy()

    def reset(self) -> None:
        """Forget every input (called at the start of each action)."""
        self._alloc()

    def predict_next(self) -> float:
        """Forecast the next input."""
        return float(_forecast(self._hist, self._ints, self._w, self._phi, self.window, self.bias))

    def update(self, psi: float) -> None:
        """Learn from the input that has just arrived.

        Raises:
            InputError: ``psi`` is not a finite real number.
        """
        value = check_input("psi", psi)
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

    def predict_sequence(self, psis: Any) -> NDArray[np.float64]:
        """Forecasts for ``psis`` one after the other (one compiled call), equal to
        ``[predict_next(); update(psi)]`` for each ``psi`` in turn.

        Args:
            psis: shape ``(m,)``, the inputs in arrival order.

        Returns:
            shape ``(m,)``: element ``j`` is the forecast made before ``psis[j]`` arrived.

        Raises:
            InputError: ``psis`` is not a finite 1-D array (the state is then unchanged).
        """
        arr = np.ascontiguousarray(check_inputs("psis", psis))
        out = np.empty(arr.shape[0], dtype=np.float64)
        _run(
            arr,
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
        return out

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
        return {
            "config": self._config(),
            "n_inputs": self.n_inputs,
            "history": self._hist[: int(self._ints[_I_HLEN])].copy(),
            "weights": self._w.copy(),
            "P": self._P.copy(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state produced by :meth:`state_dict` of an identically configured
        predictor.

        Raises:
            ConfigError: the state was made with another configuration.
            InputError: the state is malformed.
        """
        if not isinstance(state, dict):
            raise InputError(f"state must be a dict, got {describe(state)}")
        for key in ("config", "n_inputs", "history", "weights", "P"):
            if key not in state:
                raise InputError(f"state is missing the key {key!r}")
        if not plain_equal(state["config"], self._config()):
            raise ConfigError(
                f"state config must equal this predictor's {self._config()}, "
                f"got {describe(state['config'])}"
            )
        n = check_int("state['n_inputs']", state["n_inputs"], minimum=0)
        hist = as_finite_array("state['history']", state["history"], ndim=1)
        w = as_finite_array("state['weights']", state["weights"], ndim=1)
        P = as_finite_array("state['P']", state["P"], ndim=2)
        if hist.shape[0] != min(n, self.window):
            raise InputError(
                f"state['history'] must hold min(n_inputs, {self.window}) inputs, "
                f"got {hist.shape[0]}"
            )
        if w.shape != (self._p,) or P.shape != (self._p, self._p):
            raise InputError(
                f"state['weights'] and state['P'] must have shapes {(self._p,)} and "
                f"{(self._p, self._p)}, got {w.shape} and {P.shape}"
            )
        self._alloc()
        self._hist[: hist.shape[0]] = hist
        self._ints[_I_N] = n
        self._ints[_I_HLEN] = hist.shape[0]
        self._ints[_I_NP] = max(0, n - self.window)
        self._w[:] = w
        self._P[:] = P

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._config().items())
        return f"{type(self).__name__}({args})"
