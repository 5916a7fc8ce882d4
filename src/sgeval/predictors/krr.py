"""Kernel ridge regression forecaster: a cheap stand-in for the SVR (ablations).

It uses the SVR's protocol (:mod:`sgeval.predictors.svr`): the same training
pairs (``features="ar"`` window or ``features="time"`` index), the last
``max_samples`` of them, and the A9 fallback (mean of the inputs so far) while
there are fewer than ``min_samples`` pairs.  The forecast is

    f(q) = k(q)^T (K + alpha I)^{-1} y,    K_ij = exp(-gamma |x_i - x_j|^2),

with no intercept.  The Cholesky factor ``L L^T = K + alpha I`` grows by one
row per training pair (a forward substitution, O(n^2)), and ``z = L^{-1} y`` by
one entry, so a forecast costs one more forward substitution, O(n^2).  When the
oldest pair leaves the window, the factor of the remaining pairs is obtained
from the old one by a rank-one update, O(n^2), and ``z`` is recomputed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from sgeval._validation import MAX_INPUT, check_positive
from sgeval.errors import ConfigError
from sgeval.predictors._compiled import CompiledLoop, JitFunctions
from sgeval.predictors._numba.borrow import borrowed
from sgeval.predictors._numba.numerics import dot_plain
from sgeval.predictors._numba.window import (
    I_NP,
    append_history,
    completes_pair,
    fallback_mean,
    query_point,
    store_pair,
)
from sgeval.predictors.base import WindowedPredictor

__all__ = ["KRRParams", "KRRPredictor", "KRRState"]


@njit(cache=True, error_model="numpy")
def _rbf(a: Any, b: Any, gamma: float) -> float:
    s = 0.0
    for j in range(a.shape[0]):
        d = a[j] - b[j]
        s += d * d
    return math.exp(-gamma * s)


@njit(cache=True, error_model="numpy")
def _append_row(PX: Any, L: Any, s: int, gamma: float, alpha: float, tmp: Any) -> None:
    """Row ``s`` of the Cholesky factor of ``K + alpha I`` (rows ``< s`` are done)."""
    for t in range(s):
        tmp[t] = _rbf(PX[s], PX[t], gamma)
    sq = 0.0
    for t in range(s):
        v = tmp[t]
        for r in range(t):
            v -= L[s, r] * L[t, r]
        v /= L[t, t]
        L[s, t] = v
        sq += v * v
    d2 = 1.0 + alpha - sq  # K(x, x) = 1
    L[s, s] = math.sqrt(d2 if d2 > 1e-300 else 1e-300)


@njit(cache=True, error_model="numpy")
def _drop_first(PX: Any, Py: Any, L: Any, n: int, v: Any) -> None:
    """Remove pair 0: the factor of the other pairs is ``L22`` updated by ``l21 l21^T``."""
    for i in range(1, n):
        v[i] = L[i, 0]
    for k in range(1, n):
        lkk = L[k, k]
        r = math.sqrt(lkk * lkk + v[k] * v[k])
        c = r / lkk
        s = v[k] / lkk
        L[k, k] = r
        for i in range(k + 1, n):
            L[i, k] = (L[i, k] + s * v[i]) / c
            v[i] = c * v[i] - s * L[i, k]
    for i in range(n - 1):
        for j in range(i + 1):
            L[i, j] = L[i + 1, j + 1]
        for j in range(PX.shape[1]):
            PX[i, j] = PX[i + 1, j]
        Py[i] = Py[i + 1]


@njit(cache=True, error_model="numpy")
def _forward(L: Any, b: Any, out: Any, n: int) -> None:
    """``out = L^{-1} b`` for the leading ``n x n`` block."""
    for i in range(n):
        v = b[i]
        for r in range(i):
            v -= L[i, r] * out[r]
        out[i] = v / L[i, i]


class KRRState(NamedTuple):
    """The arrays of one KRR predictor (``hist`` and ``ints`` as in :mod:`._numba.window`).

    ``PX`` (ms, d) and ``Py`` (ms,) are the pairs, oldest first; ``L`` (ms, ms) the
    factor of their ``K + alpha I`` and ``z`` (ms,) ``L^{-1} y``; ``q`` (d,), ``kq`` and
    ``u`` (ms,) are scratch (the query, its kernel row and ``L^{-1} k(q)``).
    """

    hist: Any
    ints: Any
    PX: Any
    Py: Any
    L: Any
    z: Any
    q: Any
    kq: Any
    u: Any


class KRRParams(NamedTuple):
    """The settings the compiled functions read."""

    time_features: bool
    window: int
    min_samples: int
    gamma: float
    alpha: float


@njit(cache=True, error_model="numpy", inline="always")
def _push(psi: float, state: Any, params: Any) -> None:
    st, pr = KRRState(*state), KRRParams(*params)  # either form (._numba.window.as_state)
    ints, PX, Py, L, z = st.ints, st.PX, st.Py, st.L, st.z
    if completes_pair(ints, pr.time_features, pr.window):
        npairs = ints[I_NP]
        slid = npairs == Py.shape[0]
        if slid:
            _drop_first(PX, Py, L, npairs, st.u)
            npairs -= 1
        s = npairs
        store_pair(PX, Py, s, st.hist, ints, psi, pr.time_features, pr.window)
        _append_row(PX, L, s, pr.gamma, pr.alpha, st.u)
        if slid:
            _forward(L, Py, z, s + 1)
        else:
            v = psi
            for t in range(s):
                v -= L[s, t] * z[t]
            z[s] = v / L[s, s]
        ints[I_NP] = s + 1
    append_history(st.hist, ints, psi)


@njit(cache=True, error_model="numpy", inline="always")
def _forecast(state: Any, params: Any) -> float:
    st, pr = KRRState(*state), KRRParams(*params)
    npairs = st.ints[I_NP]
    if npairs < pr.min_samples:
        return fallback_mean(st.hist, st.ints)
    q, kq, u = st.q, st.kq, st.u
    query_point(st.hist, st.ints, q, pr.time_features)
    for t in range(npairs):
        kq[t] = _rbf(q, st.PX[t], pr.gamma)
    _forward(st.L, kq, u, npairs)
    return dot_plain(u, st.z, npairs)


@njit(cache=True, error_model="numpy")
def _run(psis: Any, out: Any, state: Any, params: Any) -> None:
    st = borrowed(KRRState(*state))  # no reference counting in the loop (._numba.borrow)
    pr = KRRParams(*params)
    for j in range(psis.shape[0]):
        out[j] = _forecast(st, pr)
        _push(psis[j], st, pr)


class KRRPredictor(CompiledLoop, WindowedPredictor):
    """Kernel ridge regression (RBF kernel) on the SVR's training pairs.

    Args:
        features: ``"ar"`` (the last ``window`` inputs) or ``"time"`` (the input's index).
        window: AR window, >= 1.
        gamma: RBF width, > 0.
        alpha: ridge added to the kernel diagonal, > 0.
        max_samples: number of most recent training pairs kept, >= 1.
        min_samples: fewest pairs for a kernel forecast (fewer: the A9 mean),
            1 <= min_samples <= max_samples.

    Raises:
        ConfigError: an argument is out of range or of the wrong type.
    """

    _CONFIG_FIELDS = ("features", "window", "gamma", "alpha", "max_samples", "min_samples")

    _jit = JitFunctions(_forecast, _push, _run)
    _st: KRRState  # set together by reset() and load_state_dict()

    def __init__(
        self,
        *,
        features: str = "ar",
        window: int = 1,
        gamma: float = 1.0,
        alpha: float = 1.0,
        max_samples: int = 100,
        min_samples: int = 1,
    ) -> None:
        self._init_window(features, window, max_samples, min_samples)
        self.gamma = check_positive("gamma", gamma)
        self.alpha = check_positive("alpha", alpha)
        self._pr = KRRParams(
            time_features=self.features == "time",
            window=self.window,
            min_samples=self.min_samples,
            gamma=self.gamma,
            alpha=self.alpha,
        )
        self.reset()

    def _allocated(self) -> KRRState:
        ms, d = self.max_samples, self._dim
        return KRRState(
            hist=np.zeros(self._cap, dtype=np.float64),
            ints=np.zeros(4, dtype=np.int64),
            PX=np.zeros((ms, d), dtype=np.float64),
            Py=np.zeros(ms, dtype=np.float64),
            L=np.zeros((ms, ms), dtype=np.float64),
            z=np.zeros(ms, dtype=np.float64),
            q=np.zeros(d, dtype=np.float64),
            kq=np.zeros(ms, dtype=np.float64),
            u=np.zeros(ms, dtype=np.float64),
        )

    @property
    def n_pairs(self) -> int:
        """Training pairs currently held."""
        return int(self._st.ints[I_NP])

    def training_data(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The current training pairs: X of shape ``(n_pairs, d)``, y of shape ``(n_pairs,)``."""
        m = self.n_pairs
        return self._st.PX[:m].copy(), self._st.Py[:m].copy()

    # ------------------------------------------------------------------ persistence

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: ``config``, ``n_inputs``, ``history``
        (the last inputs kept), and the factor ``L`` (n_pairs, n_pairs), ``z`` (n_pairs,),
        ``X`` and ``y`` of the training pairs."""
        return super().state_dict()

    def _state_keys(self) -> tuple[str, ...]:
        return ("n_inputs", "history", "L", "z", "X", "y")

    def _state(self) -> dict[str, Any]:
        m = self.n_pairs
        X, y = self.training_data()
        return {
            **self._history_state(),
            "L": self._st.L[:m, :m].copy(),
            "z": self._st.z[:m].copy(),
            "X": X,
            "y": y,
        }

    def _build_state(self, state: Mapping[str, Any]) -> dict[str, Any]:
        n, hist = self._checked_window_history(state)
        m = self.n_pairs_for(n)
        L = self._checked_array(state, "L", (m, m))
        z = self._checked_array(state, "z", (m,))
        X = self._checked_array(state, "X", (m, self._dim), bound=MAX_INPUT)
        y = self._checked_array(state, "y", (m,), bound=MAX_INPUT)
        if np.any(np.diagonal(L) <= 0.0):
            # the forecast divides by the factor's diagonal
            raise ConfigError("state['L'] must have a positive diagonal (a Cholesky factor)")
        st = self._allocated()
        self._restore_history(st, n, hist)
        st.ints[I_NP] = m
        st.L[:m, :m] = L
        st.z[:m] = z
        st.PX[:m] = X
        st.Py[:m] = y
        return {"_st": st}
