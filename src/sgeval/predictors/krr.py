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
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from sgeval._validation import (
    as_finite_array,
    check_choice,
    check_input,
    check_inputs,
    check_int,
    check_positive,
    plain_equal,
)
from sgeval.errors import ConfigError, InputError, describe
from sgeval.predictors._smo import np_mean

__all__ = ["KRRPredictor"]

_I_N = 0  # inputs since reset
_I_HLEN = 1  # valid entries of hist
_I_NP = 2  # training pairs held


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
    n = ints[_I_N]
    hlen = ints[_I_HLEN]
    cap = hist.shape[0]
    if time_features or (n >= window and hlen >= window):
        npairs = ints[_I_NP]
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
        ints[_I_NP] = s + 1
    if hlen < cap:
        hist[hlen] = psi
        ints[_I_HLEN] = hlen + 1
    else:
        for i in range(cap - 1):
            hist[i] = hist[i + 1]
        hist[cap - 1] = psi
    ints[_I_N] = n + 1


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
    npairs = ints[_I_NP]
    if npairs < min_samples:
        if ints[_I_N] == 0:
            return 0.0
        return np_mean(hist, ints[_I_HLEN])
    if time_features:
        q[0] = float(ints[_I_N])
    else:
        k = q.shape[0]
        hlen = ints[_I_HLEN]
        for d in range(k):
            q[d] = hist[hlen - k + d]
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


class KRRPredictor:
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
        self.features = check_choice("features", features, ("ar", "time"))
        self.window = check_int("window", window, minimum=1)
        self.gamma = check_positive("gamma", gamma)
        self.alpha = check_positive("alpha", alpha)
        self.max_samples = check_int("max_samples", max_samples, minimum=1)
        self.min_samples = check_int("min_samples", min_samples, minimum=1)
        if self.min_samples > self.max_samples:
            raise ConfigError(
                f"min_samples must be <= max_samples={self.max_samples}, got {min_samples!r}"
            )
        self._dim = self.window if self.features == "ar" else 1
        self._cap = self.max_samples + (self.window if self.features == "ar" else 0)
        self._alloc()

    def _alloc(self) -> None:
        ms, d = self.max_samples, self._dim
        self._hist = np.zeros(self._cap, dtype=np.float64)
        self._ints = np.zeros(4, dtype=np.int64)
        self._PX = np.zeros((ms, d), dtype=np.float64)
        self._Py = np.zeros(ms, dtype=np.float64)
        self._L = np.zeros((ms, ms), dtype=np.float64)
        self._z = np.zeros(ms, dtype=np.float64)
        self._q = np.zeros(d, dtype=np.float64)
        self._kq = np.zeros(ms, dtype=np.float64)
        self._u = np.zeros(ms, dtype=np.float64)

    @property
    def n_inputs(self) -> int:
        """Inputs seen since the last reset."""
        return int(self._ints[_I_N])

    @property
    def n_pairs(self) -> int:
        """Training pairs currently held."""
        return int(self._ints[_I_NP])

    def reset(self) -> None:
        """Forget every input (called at the start of each action)."""
        self._alloc()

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

    def update(self, psi: float) -> None:
        """Learn from the input that has just arrived.

        Raises:
            InputError: ``psi`` is not a finite real number.
        """
        value = check_input("psi", psi)
        self._push(value)

    def _push(self, value: float) -> None:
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
        return out

    def training_data(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The current training pairs: X of shape ``(n_pairs, d)``, y of shape ``(n_pairs,)``."""
        m = self.n_pairs
        return self._PX[:m].copy(), self._Py[:m].copy()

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
        m = self.n_pairs
        return {
            "config": self._config(),
            "n_inputs": self.n_inputs,
            "history": self._hist[: int(self._ints[_I_HLEN])].copy(),
            "L": self._L[:m, :m].copy(),
            "z": self._z[:m].copy(),
            "X": self._PX[:m].copy(),
            "y": self._Py[:m].copy(),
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
        for key in ("config", "n_inputs", "history", "L", "z", "X", "y"):
            if key not in state:
                raise InputError(f"state is missing the key {key!r}")
        if not plain_equal(state["config"], self._config()):
            raise ConfigError(
                f"state config must equal this predictor's {self._config()}, "
                f"got {describe(state['config'])}"
            )
        n = check_int("state['n_inputs']", state["n_inputs"], minimum=0)
        hist = as_finite_array("state['history']", state["history"], ndim=1)
        if hist.shape[0] != min(n, self._cap):
            raise InputError(
                f"state['history'] must hold min(n_inputs, {self._cap}) inputs, got {hist.shape[0]}"
            )
        m = self._pairs_for(n)
        L = as_finite_array("state['L']", state["L"], ndim=2)
        z = as_finite_array("state['z']", state["z"], ndim=1)
        X = as_finite_array("state['X']", state["X"], ndim=2)
        y = as_finite_array("state['y']", state["y"], ndim=1)
        if L.shape != (m, m) or z.shape != (m,) or X.shape != (m, self._dim) or y.shape != (m,):
            raise InputError(
                f"state['L'], ['z'], ['X'], ['y'] must have shapes {(m, m)}, {(m,)}, "
                f"{(m, self._dim)}, {(m,)}, got {L.shape}, {z.shape}, {X.shape}, {y.shape}"
            )
        self._alloc()
        self._hist[: hist.shape[0]] = hist
        self._ints[_I_N] = n
        self._ints[_I_HLEN] = hist.shape[0]
        self._ints[_I_NP] = m
        self._L[:m, :m] = L
        self._z[:m] = z
        self._PX[:m] = X
        self._Py[:m] = y

    def _pairs_for(self, n: int) -> int:
        if self.features == "ar":
            return max(0, min(n - self.window, self.max_samples))
        return min(n, self.max_samples)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._config().items())
        return f"{type(self).__name__}({args})"
