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
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from sgeval._validation import check_int, check_interval, check_positive
from sgeval.errors import ConfigError, describe
from sgeval.predictors._compiled import CompiledLoop, JitFunctions
from sgeval.predictors._numba.borrow import borrowed
from sgeval.predictors._numba.numerics import dot_plain
from sgeval.predictors._numba.window import I_HLEN, I_N, I_NP, append_history, fallback_mean
from sgeval.predictors.base import BasePredictor

__all__ = ["RLSParams", "RLSPredictor", "RLSState"]


@njit(cache=True, error_model="numpy")
def _regressor(hist: Any, hlen: int, phi: Any, window: int, bias: bool) -> None:
    for d in range(window):
        phi[d] = hist[hlen - window + d]
    if bias:
        phi[window] = 1.0


class RLSState(NamedTuple):
    """The arrays of one RLS predictor (``hist`` and ``ints`` as in :mod:`._numba.window`).

    ``w`` (p,) are the weights and ``P`` (p, p) the recursion's matrix (``P_0 = delta I``),
    ``p = window + bias``; ``phi`` and ``Pphi`` (p,) are scratch (the regressor, ``P phi``).
    """

    hist: Any
    ints: Any
    w: Any
    P: Any
    phi: Any
    Pphi: Any


class RLSParams(NamedTuple):
    """The settings the compiled functions read."""

    window: int
    forgetting: float
    bias: bool


@njit(cache=True, error_model="numpy", inline="always")
def _push(psi: float, state: Any, params: Any) -> None:
    st, pr = RLSState(*state), RLSParams(*params)  # either form (._numba.window.as_state)
    ints, w, P, phi, Pphi = st.ints, st.w, st.P, st.phi, st.Pphi
    forgetting = pr.forgetting
    p = w.shape[0]
    if ints[I_N] >= pr.window:
        _regressor(st.hist, ints[I_HLEN], phi, pr.window, pr.bias)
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
    append_history(st.hist, ints, psi)


@njit(cache=True, error_model="numpy", inline="always")
def _forecast(state: Any, params: Any) -> float:
    st, pr = RLSState(*state), RLSParams(*params)
    if st.ints[I_NP] == 0:
        return fallback_mean(st.hist, st.ints)
    _regressor(st.hist, st.ints[I_HLEN], st.phi, pr.window, pr.bias)
    return dot_plain(st.w, st.phi, st.w.shape[0])


@njit(cache=True, error_model="numpy")
def _run(psis: Any, out: Any, state: Any, params: Any) -> None:
    st = borrowed(RLSState(*state))  # no reference counting in the loop (._numba.borrow)
    pr = RLSParams(*params)
    for j in range(psis.shape[0]):
        out[j] = _forecast(st, pr)
        _push(psis[j], st, pr)


class RLSPredictor(CompiledLoop, BasePredictor):
    """Recursive least squares forecaster of the next input from the last ``window`` inputs.

    Args:
        window: number of past inputs in the regressor, >= 1.
        forgetting: exponential forgetting factor in (0, 1] (1: ordinary least squares).
        delta: initial covariance scale ``P_0 = delta I`` (the ridge is ``1 / delta``), > 0.
        bias: include an intercept.

    Raises:
        ConfigError: an argument is out of range or of the wrong type.
    """

    _CONFIG_FIELDS = ("window", "forgetting", "delta", "bias")

    _jit = JitFunctions(_forecast, _push, _run)
    _st: RLSState  # set together by reset() and load_state_dict()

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
        self._pr = RLSParams(window=self.window, forgetting=self.forgetting, bias=self.bias)
        self.reset()

    def _allocated(self) -> RLSState:
        p = self._p
        return RLSState(
            hist=np.zeros(self.window, dtype=np.float64),
            ints=np.zeros(4, dtype=np.int64),
            w=np.zeros(p, dtype=np.float64),
            P=self.delta * np.eye(p, dtype=np.float64),
            phi=np.zeros(p, dtype=np.float64),
            Pphi=np.zeros(p, dtype=np.float64),
        )

    @property
    def weights(self) -> NDArray[np.float64]:
        """Current weights: shape ``(window + bias,)``, oldest input first, intercept last."""
        return self._st.w.copy()

    # ------------------------------------------------------------------ persistence

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: ``config``, ``n_inputs``, ``history``
        (the last ``window`` inputs), ``weights`` (p,) and ``P`` (p, p)."""
        return super().state_dict()

    def _state_keys(self) -> tuple[str, ...]:
        return ("n_inputs", "history", "weights", "P")

    def _state(self) -> dict[str, Any]:
        return {**self._history_state(), "weights": self.weights, "P": self._st.P.copy()}

    def _build_state(self, state: Mapping[str, Any]) -> dict[str, Any]:
        n, hist = self._checked_history(state, self.window)
        p = self._p
        # delta (hence P) may be any positive float: only finiteness is required here
        w = self._checked_array(state, "weights", (p,), bound=math.inf)
        P = self._checked_array(state, "P", (p, p), bound=math.inf)
        st = self._allocated()
        self._restore_history(st, n, hist)
        st.ints[I_NP] = max(0, n - self.window)
        st.w[:] = w
        st.P[:] = P
        return {"_st": st}
