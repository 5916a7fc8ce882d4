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
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from sgeval._validation import MAX_INPUT, check_positive
from sgeval.errors import ConfigError
from sgeval.predictors._numba.window import (
    I_HLEN,
    I_N,
    I_NP,
    append_history,
    fallback_mean,
    query_point,
)
from sgeval.predictors.base import WindowedPredictor

__all__ = ["KRRPredictor"]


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


@njit(cache=True, error_model="numpy")
def _push(
    psi: float,
    hist: Any,
    ints: Any,
    PX: Any,
    Py: Any,
    L: Any,
    z: Any,
    tmp: Any,
    time_features: bool,
    window: int,
    gamma: float,
    alpha: float,
) -> None:
    ms = Py.shape[0]
    n = ints[I_N]
    hlen = ints[I_HLEN]
    if time_features or (n >= window and hlen >= window):
        npairs = ints[I_NP]
        slid = npairs == ms
        if slid:
            _drop_first(PX, Py, L, npairs, tmp)
            npairs -= 1
        s = npairs
        if time_features:
            PX[s, 0] = float(n)
        else:
            for d in range(window):
                PX[s, d] = hist[hlen - window + d]
        Py[s] = psi
        _append_row(PX, L, s, gamma, alpha, tmp)
        if slid:
            _forward(L, Py, z, s + 1)
        else:
            v = psi
            for t in range(s):
                v -= L[s, t] * z[t]
            z[s] = v / L[s, s]
        ints[I_NP] = s + 1
    append_history(hist, ints, psi)


@njit(cache=True, error_model="numpy")
def _forecast(
    hist: Any,
    ints: Any,
    PX: Any,
    L: Any,
    z: Any,
    q: Any,
    kq: Any,
    u: Any,
    time_features: bool,
    min_samples: int,
    gamma: float,
) -> float:
    npairs = ints[I_NP]
    if npairs < min_samples:
        return fallback_mean(hist, ints)
    query_point(hist, ints, q, time_features)
    for t in range(npairs):
        kq[t] = _rbf(q, PX[t], gamma)
    _forward(L, kq, u, npairs)
    f = 0.0
    for t in range(npairs):
        f += u[t] * z[t]
    return f


@njit(cache=True, error_model="numpy")
def _run(
    psis: Any,
    out: Any,
    hist: Any,
    ints: Any,
    PX: Any,
    Py: Any,
    L: Any,
    z: Any,
    q: Any,
    kq: Any,
    u: Any,
    time_features: bool,
    window: int,
    min_samples: int,
    gamma: float,
    alpha: float,
) -> None:
    for j in range(psis.shape[0]):
        out[j] = _forecast(hist, ints, PX, L, z, q, kq, u, time_features, min_samples, gamma)
        _push(psis[j], hist, ints, PX, Py, L, z, u, time_features, window, gamma, alpha)


class KRRPredictor(WindowedPredictor):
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

    # the state arrays (set together by reset() and load_state_dict())
    _hist: NDArray[np.float64]
    _ints: NDArray[np.int64]
    _PX: NDArray[np.float64]
    _Py: NDArray[np.float64]
    _L: NDArray[np.float64]
    _z: NDArray[np.float64]
    _q: NDArray[np.float64]
    _kq: NDArray[np.float64]
    _u: NDArray[np.float64]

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
        vars(self).update(self._allocated())

    def _allocated(self) -> dict[str, Any]:
        ms, d = self.max_samples, self._dim
        return {
            "_hist": np.zeros(self._cap, dtype=np.float64),
            "_ints": np.zeros(4, dtype=np.int64),
            "_PX": np.zeros((ms, d), dtype=np.float64),
            "_Py": np.zeros(ms, dtype=np.float64),
            "_L": np.zeros((ms, ms), dtype=np.float64),
            "_z": np.zeros(ms, dtype=np.float64),
            "_q": np.zeros(d, dtype=np.float64),
            "_kq": np.zeros(ms, dtype=np.float64),
            "_u": np.zeros(ms, dtype=np.float64),
        }

    @property
    def n_inputs(self) -> int:
        """Inputs seen since the last reset."""
        return int(self._ints[I_N])

    @property
    def n_pairs(self) -> int:
        """Training pairs currently held."""
        return int(self._ints[I_NP])

    def reset(self) -> None:
        """Forget every input (called at the start of each action)."""
        vars(self).update(self._allocated())

    def predict_next(self) -> float:
        """Forecast the next input from the inputs seen since the last reset."""
        return float(
            _forecast(
                self._hist,
                self._ints,
                self._PX,
                self._L,
                self._z,
                self._q,
                self._kq,
                self._u,
                self.features == "time",
                self.min_samples,
                self.gamma,
            )
        )

    def _learn(self, value: float) -> None:
        _push(
            value,
            self._hist,
            self._ints,
            self._PX,
            self._Py,
            self._L,
            self._z,
            self._u,
            self.features == "time",
            self.window,
            self.gamma,
            self.alpha,
        )

    def _run(self, psis: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        _run(
            psis,
            out,
            self._hist,
            self._ints,
            self._PX,
            self._Py,
            self._L,
            self._z,
            self._q,
            self._kq,
            self._u,
            self.features == "time",
            self.window,
            self.min_samples,
            self.gamma,
            self.alpha,
        )

    def training_data(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The current training pairs: X of shape ``(n_pairs, d)``, y of shape ``(n_pairs,)``."""
        m = self.n_pairs
        return self._PX[:m].copy(), self._Py[:m].copy()

    # ------------------------------------------------------------------ persistence

    def _config(self) -> dict[str, Any]:
        return {
            "features": self.features,
            "window": self.window,
            "gamma": self.gamma,
            "alpha": self.alpha,
            "max_samples": self.max_samples,
            "min_samples": self.min_samples,
        }

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: ``config``, ``n_inputs``, ``history``
        (the last inputs kept), and the factor ``L`` (n_pairs, n_pairs), ``z`` (n_pairs,),
        ``X`` and ``y`` of the training pairs."""
        return super().state_dict()

    def _state_keys(self) -> tuple[str, ...]:
        return ("n_inputs", "history", "L", "z", "X", "y")

    def _state(self) -> dict[str, Any]:
        m = self.n_pairs
        return {
            "n_inputs": self.n_inputs,
            "history": self._hist[: int(self._ints[I_HLEN])].copy(),
            "L": self._L[:m, :m].copy(),
            "z": self._z[:m].copy(),
            "X": self._PX[:m].copy(),
            "y": self._Py[:m].copy(),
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
        attrs = self._allocated()
        attrs["_hist"][: hist.shape[0]] = hist
        ints = attrs["_ints"]
        ints[I_N] = n
        ints[I_HLEN] = hist.shape[0]
        ints[I_NP] = m
        attrs["_L"][:m, :m] = L
        attrs["_z"][:m] = z
        attrs["_PX"][:m] = X
        attrs["_Py"][:m] = y
        return attrs
