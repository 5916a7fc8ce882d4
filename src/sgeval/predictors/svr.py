"""The paper's predictor: an epsilon-SVR refitted on the current action's inputs.

Protocol (what every engine computes).  Let ``h`` be the inputs seen since the
last :meth:`~SVRPredictor.reset` and ``n = len(h)``.

* ``features="ar"`` (ambiguity A7, default), window ``k``: training pairs
  ``X_j = h[j-k:j]``, ``y_j = h[j]`` for ``j = k .. n-1``, query ``h[n-k:n]``.
* ``features="time"``: ``X_j = [j]``, ``y_j = h[j]`` for ``j = 0 .. n-1``, query ``[n]``.
* Only the last ``max_samples`` pairs are kept.
* While there are fewer than ``min_samples`` pairs (A9) the forecast is
  ``mean(h)``, or 0 before the first input.
* Otherwise an epsilon-SVR with an RBF kernel (A8: ``C=1``, ``epsilon=0.1``,
  ``gamma="scale"``, ``tol=1e-3``, shrinking on) is fitted to the pairs and
  evaluated at the query.  ``gamma="scale"`` is scikit-learn's rule
  ``1 / (d * X.var())`` (1 when the variance is 0, and here also when it is so
  small, below about 1e-308 / d, that the quotient overflows: scikit-learn itself
  would then fit with an infinite gamma and fail).

Engines:

* ``"sklearn"``: refits :class:`sklearn.svm.SVR` at every forecast (the reference).
* ``"exact"`` (default): a numba port of libsvm's SMO (see :mod:`._smo`) that
  reproduces the reference to floating-point noise (tested to ``1e-9``; on every
  stream tried so far, over 20,000 benchmark inputs and the tests, the forecasts
  and even libsvm's iteration counts were identical bit for bit).
* ``"fast"``: the same dual problem warm-started from the previous forecast's
  multipliers (a new pair enters with ``alpha = alpha* = 0``; when the oldest
  pair leaves a full window the newcomer takes over its coefficient, which keeps
  ``sum(alpha - alpha*) = 0``), stopped by the same rule (maximal KKT violation
  below ``tol``), with the kernel in double precision and a vectorised ``exp``
  (see :mod:`._smo_fast`: branch-free working-set selection, no shrinking).
  It agrees with ``"exact"`` to the solver's tolerance, not bit for bit: on the
  benchmark streams (amplitudes 0.5 to 9.5) the forecasts differ by about 1e-4
  (median), 7e-3 (99th percentile) and at most 0.04.

For the numba engines :meth:`SVRPredictor.predict_sequence` runs a whole action
in one compiled call.

Example:
    >>> import numpy as np
    >>> p = SVRPredictor(engine="exact")
    >>> f = p.predict_sequence(np.array([0.0, 1.0, 0.5, 0.25]))
    >>> float(f[0]), float(f[1])  # A9: nothing seen yet, then the mean of one input
    (0.0, 0.0)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import (
    as_finite_array,
    check_choice,
    check_finite_scalar,
    check_input,
    check_inputs,
    check_int,
    check_positive,
    plain_equal,
)
from sgeval.errors import ConfigError, InputError, describe
from sgeval.predictors import _smo, _smo_fast

__all__ = ["SVRPredictor"]

ENGINES = ("sklearn", "exact", "fast")
FEATURES = ("ar", "time")


class SVRPredictor:
    """Epsilon-SVR forecaster of the next sensor input, trained on the current action.

    Args:
        engine: ``"exact"`` (numba port of libsvm, default), ``"fast"`` (warm-started
            numba solver) or ``"sklearn"`` (reference, slow).
        features: ``"ar"`` (the last ``window`` inputs) or ``"time"`` (the input's index).
        window: AR window ``k`` (``features="ar"`` only), >= 1.
        C: box constraint of the dual, > 0.
        epsilon: half-width of the insensitive tube, >= 0.
        gamma: RBF width: ``"scale"`` or a positive float.
        tol: stopping tolerance of the solver, > 0.
        max_samples: number of most recent training pairs kept, >= 1.
        min_samples: fewest pairs for which an SVR is fitted (fewer: A9 mean),
            1 <= min_samples <= max_samples.

    Raises:
        ConfigError: an argument is out of range or of the wrong type.
    """

    def __init__(
        self,
        *,
        engine: str = "exact",
        features: str = "ar",
        window: int = 1,
        C: float = 1.0,
        epsilon: float = 0.1,
        gamma: str | float = "scale",
        tol: float = 1e-3,
        max_samples: int = 100,
        min_samples: int = 1,
    ) -> None:
        self.engine = check_choice("engine", engine, ENGINES)
        self.features = check_choice("features", features, FEATURES)
        self.window = check_int("window", window, minimum=1)
        self.C = check_positive("C", C)
        self.epsilon = check_positive("epsilon", epsilon, allow_zero=True)
        if isinstance(gamma, str):
            self.gamma: str | float = check_choice("gamma", gamma, ("scale",))
        else:
            try:
                self.gamma = check_positive("gamma", gamma)
            except ConfigError as exc:
                raise ConfigError(
                    f"gamma must be 'scale' or a positive float, got {describe(gamma)}"
                ) from exc
        self.tol = check_positive("tol", tol)
        self.max_samples = check_int("max_samples", max_samples, minimum=1)
        self.min_samples = check_int("min_samples", min_samples, minimum=1)
        if self.min_samples > self.max_samples:
            raise ConfigError(
                f"min_samples must be <= max_samples={self.max_samples}, got {min_samples!r}"
            )
        self._dim = self.window if self.features == "ar" else 1
        # enough history for the query and the oldest kept pair (and for A9's mean)
        self._cap = self.max_samples + (self.window if self.features == "ar" else 0)
        self._alloc()

    # ------------------------------------------------------------------ state

    def _alloc(self) -> None:
        ms, d = self.max_samples, self._dim
        self._hist = np.zeros(self._cap, dtype=np.float64)
        self._ints = np.zeros(8, dtype=np.int64)
        self._fl = np.full(4, np.nan, dtype=np.float64)
        if self.engine == "sklearn":
            return
        self._PX = np.zeros((ms, d), dtype=np.float64)
        self._Py = np.zeros(ms, dtype=np.float64)
        self._xsq = np.zeros(ms, dtype=np.float64)
        self._D = np.zeros((ms, ms), dtype=np.float64)
        # exact engine: float32-rounded kernel values (libsvm's Qfloat) held in float64
        self._K = np.zeros((ms, ms), dtype=np.float64)
        self._qdiag = np.zeros(ms, dtype=np.float64)
        self._kvalid = np.zeros(ms, dtype=np.int8)
        self._ap = np.zeros(ms, dtype=np.float64)
        self._an = np.zeros(ms, dtype=np.float64)
        self._fv = np.zeros(ms, dtype=np.float64)  # fast engine: K (alpha - alpha*)
        self._R = np.zeros((ms, ms), dtype=np.float64)  # fast engine: 1 / curvature
        self._rvalid = np.zeros(ms, dtype=np.int8)
        self._wf = np.zeros((8, 2 * ms), dtype=np.float64)
        self._wi = np.zeros((3, 2 * ms), dtype=np.int64)
        self._wb = np.zeros((2, 2 * ms), dtype=np.int8)
        self._wv = np.zeros((2, ms * d), dtype=np.float64)

    @property
    def n_inputs(self) -> int:
        """Inputs seen since the last reset."""
        return int(self._ints[_smo.I_N])

    @property
    def n_pairs(self) -> int:
        """Training pairs currently held (at most ``max_samples``)."""
        return self.n_pairs_for(self.n_inputs)

    def reset(self) -> None:
        """Forget every input (called at the start of each action)."""
        self._alloc()

    def _history(self) -> NDArray[np.float64]:
        return self._hist[: int(self._ints[_smo.I_HLEN])]

    # ------------------------------------------------------------------ protocol

    def predict_next(self) -> float:
        """Forecast the next input from the inputs seen since the last reset."""
        if self.engine == "sklearn":
            return self._forecast_sklearn()
        if self.engine == "exact":
            return float(
                _smo.forecast_exact(
                    self._hist,
                    self._ints,
                    self._fl,
                    self._PX,
                    self._Py,
                    self._D,
                    self._K,
                    self._qdiag,
                    self._kvalid,
                    self._wf,
                    self._wi,
                    self._wb,
                    self._wv,
                    self.features == "time",
                    self.min_samples,
                    self.C,
                    self.epsilon,
                    self._gamma_arg(),
                    self.tol,
                    True,
                    -1,
                )
            )
        return float(_smo_fast.forecast(self._fast_state(), self._fast_params()))

    def update(self, psi: float) -> None:
        """Learn from the input that has just arrived.

        Raises:
            InputError: ``psi`` is not a finite real number.
        """
        value = check_input("psi", psi)
        if self.engine == "sklearn":
            self._push_python(value)
        else:
            self._push_compiled(value)

    def predict_sequence(self, psis: Any) -> NDArray[np.float64]:
        """Forecasts for ``psis`` one after the other, learning each as it arrives.

        Equal to ``[predict_next(); update(psi)]`` for each ``psi`` in turn, continuing
        from the current state; for the numba engines the whole sequence runs in one
        compiled call.

        Args:
            psis: shape ``(m,)``, the inputs in arrival order.

        Returns:
            shape ``(m,)``: element ``j`` is the forecast made before ``psis[j]`` arrived.

        Raises:
            InputError: ``psis`` is not a finite 1-D array (the state is then unchanged).
        """
        arr = np.ascontiguousarray(check_inputs("psis", psis))
        out = np.empty(arr.shape[0], dtype=np.float64)
        if self.engine == "sklearn":
            for j in range(arr.shape[0]):
                out[j] = self._forecast_sklearn()
                self._push_python(float(arr[j]))
        elif self.engine == "exact":
            _smo.run_exact(
                arr,
                out,
                self._hist,
                self._ints,
                self._fl,
                self._PX,
                self._Py,
                self._xsq,
                self._D,
                self._K,
                self._qdiag,
                self._kvalid,
                self._ap,
                self._an,
                self._wf,
                self._wi,
                self._wb,
                self._wv,
                self.features == "time",
                self.window,
                self.min_samples,
                self.C,
                self.epsilon,
                self._gamma_arg(),
                self.tol,
                True,
                -1,
            )
        else:
            _smo_fast.run(arr, out, self._fast_state(), self._fast_params())
        return out

    # ------------------------------------------------------------------ engines

    def _gamma_arg(self) -> float:
        """gamma for the compiled kernels: <= 0 selects the "scale" rule."""
        return -1.0 if isinstance(self.gamma, str) else float(self.gamma)

    def _fast_state(self) -> _smo_fast.FastState:
        return _smo_fast.FastState(
            self._hist,
            self._ints,
            self._fl,
            self._PX,
            self._Py,
            self._xsq,
            self._D,
            self._K,
            self._qdiag,
            self._kvalid,
            self._ap,
            self._an,
            self._fv,
            self._R,
            self._rvalid,
            self._wf,
            self._wv,
        )

    def _fast_params(self) -> _smo_fast.FastParams:
        return _smo_fast.FastParams(
            self.features == "time",
            self.window,
            self.min_samples,
            self.C,
            self.epsilon,
            self._gamma_arg(),
            self.tol,
            -1,
        )

    def _push_python(self, value: float) -> None:
        hlen = int(self._ints[_smo.I_HLEN])
        if hlen < self._cap:
            self._hist[hlen] = value
            self._ints[_smo.I_HLEN] = hlen + 1
        else:
            self._hist[:-1] = self._hist[1:]
            self._hist[-1] = value
        self._ints[_smo.I_N] += 1
        self._ints[_smo.I_CACHED] = 0

    def _push_compiled(self, value: float) -> None:
        _smo.push_input(
            value,
            self._hist,
            self._ints,
            self._PX,
            self._Py,
            self._xsq,
            self._D,
            self._K,
            self._qdiag,
            self._kvalid,
            self._ap,
            self._an,
            self.features == "time",
            self.window,
        )

    def training_data(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The current training pairs and query.

        Returns:
            ``(X, y, q)``: X of shape ``(n_pairs, d)``, y of shape ``(n_pairs,)``, q of
            shape ``(d,)``, where ``d = window`` for AR features and 1 for time features.
        """
        n = self.n_inputs
        h = self._history()
        offset = n - h.shape[0]  # absolute index of h[0]
        npairs = self.n_pairs
        if self.features == "time":
            X = np.arange(n - npairs, n, dtype=np.float64).reshape(-1, 1)
            y = h[h.shape[0] - npairs :].copy()
            q = np.array([float(n)])
            return X, y, q
        k = self.window
        X = np.empty((npairs, k), dtype=np.float64)
        y = np.empty(npairs, dtype=np.float64)
        for row, j in enumerate(range(n - npairs, n)):
            X[row] = h[j - k - offset : j - offset]
            y[row] = h[j - offset]
        q = h[h.shape[0] - k :].copy() if n >= k else np.empty(0)
        return X, y, q

    def _forecast_sklearn(self) -> float:
        if self._ints[_smo.I_CACHED] == 1:
            return float(self._fl[_smo.F_FORECAST])
        if self.n_pairs < self.min_samples:
            h = self._history()
            f = float(np.mean(h)) if h.shape[0] > 0 else 0.0
        else:
            from sklearn.svm import SVR  # the reference engine only

            X, y, q = self.training_data()
            model = SVR(
                kernel="rbf",
                C=self.C,
                epsilon=self.epsilon,
                gamma=self._sklearn_gamma(X),
                tol=self.tol,
                shrinking=True,
            )
            model.fit(X, y)
            f = float(model.predict(q.reshape(1, -1))[0])
        self._fl[_smo.F_FORECAST] = f
        self._ints[_smo.I_CACHED] = 1
        return f

    def _sklearn_gamma(self, X: NDArray[np.float64]) -> str | float:
        """``gamma`` for :class:`sklearn.svm.SVR`: ``"scale"`` (its own rule) unless
        ``1 / (d * X.var())`` overflows, where the protocol uses 1 as for zero variance."""
        if not isinstance(self.gamma, str):
            return self.gamma
        var = float(X.var())
        with np.errstate(over="ignore", divide="ignore"):
            g = 1.0 / (X.shape[1] * var) if var != 0.0 else 1.0
        return "scale" if math.isfinite(g) else 1.0

    # ------------------------------------------------------------------ persistence

    def _config(self) -> dict[str, Any]:
        return {
            "engine": self.engine,
            "features": self.features,
            "window": self.window,
            "C": self.C,
            "epsilon": self.epsilon,
            "gamma": self.gamma,
            "tol": self.tol,
            "max_samples": self.max_samples,
            "min_samples": self.min_samples,
        }

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly where this predictor is.

        Returns:
            a dict of plain values and arrays: ``config``, ``n_inputs``, ``history``
            (the last inputs kept, oldest first), ``cached_forecast`` (the forecast
            already made for the current state, or None) and, for ``engine="fast"``,
            ``alpha``/``alpha_star`` (warm-start multipliers of the pairs, oldest first),
            ``f`` (their kernel expansion ``K (alpha - alpha*)``, kept across forecasts)
            ``f_valid`` (how many leading entries of ``f`` are up to date) and
            ``kernel_gamma`` (the gamma of the kernel values held, or None).
        """
        cached = float(self._fl[_smo.F_FORECAST]) if self._ints[_smo.I_CACHED] == 1 else None
        state: dict[str, Any] = {
            "config": self._config(),
            "n_inputs": self.n_inputs,
            "history": self._history().copy(),
            "cached_forecast": cached,
        }
        if self.engine == "fast":
            npairs = int(self._ints[_smo.I_NP])
            state["alpha"] = self._ap[:npairs].copy()
            state["alpha_star"] = self._an[:npairs].copy()
            state["f"] = self._fv[:npairs].copy()
            state["f_valid"] = int(self._ints[_smo.I_FV])
            kg = float(self._fl[_smo.F_KGAMMA])
            state["kernel_gamma"] = None if math.isnan(kg) else kg
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state produced by :meth:`state_dict` of an identically configured
        predictor; forecasts then continue exactly as they would have.

        Raises:
            ConfigError: the state was made by a predictor with another configuration.
            InputError: the state is malformed.
        """
        if not isinstance(state, dict):
            raise InputError(f"state must be a dict, got {describe(state)}")
        for key in ("config", "n_inputs", "history", "cached_forecast"):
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
                f"state['history'] must hold min(n_inputs, {self._cap}) = "
                f"{min(n, self._cap)} inputs, got {hist.shape[0]}"
            )
        cached = state["cached_forecast"]
        if cached is not None:
            cached = check_finite_scalar("state['cached_forecast']", cached)
        kept_pairs = self.n_pairs_for(n)
        warm = self._check_warm_state(state, kept_pairs) if self.engine == "fast" else None
        self._alloc()
        if self.engine == "sklearn":
            self._hist[: hist.shape[0]] = hist
            self._ints[_smo.I_HLEN] = hist.shape[0]
            self._ints[_smo.I_N] = n
        else:
            # Replay the kept inputs: pairs and squared distances are deterministic
            # functions of them, computed entry by entry as before.
            self._ints[_smo.I_N] = n - hist.shape[0]
            for value in hist:
                self._push_compiled(float(value))
        if warm is not None:
            ap, an, fv, f_valid, kernel_gamma = warm
            if kernel_gamma is not None:
                # kernel values are a deterministic function of (D, gamma): recomputing
                # them gives the values held before (f is overwritten just below)
                _smo_fast.kernel(
                    self._fast_state(), kept_pairs, kernel_gamma, self.features == "time"
                )
            self._ap[:kept_pairs] = ap
            self._an[:kept_pairs] = an
            self._fv[:kept_pairs] = fv
            self._ints[_smo.I_FV] = f_valid
        if cached is not None:
            self._fl[_smo.F_FORECAST] = cached
            self._ints[_smo.I_CACHED] = 1

    def _check_warm_state(
        self, state: dict[str, Any], kept_pairs: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int, float | None]:
        for key in ("alpha", "alpha_star", "f", "f_valid", "kernel_gamma"):
            if key not in state:
                raise InputError(f"state is missing the key {key!r}")
        ap = as_finite_array("state['alpha']", state["alpha"], ndim=1)
        an = as_finite_array("state['alpha_star']", state["alpha_star"], ndim=1)
        fv = as_finite_array("state['f']", state["f"], ndim=1)
        shapes = (ap.shape[0], an.shape[0], fv.shape[0])
        if shapes != (kept_pairs,) * 3:
            raise InputError(
                f"state['alpha'], ['alpha_star'] and ['f'] must have {kept_pairs} "
                f"entries, got {shapes}"
            )
        if np.any((ap < 0) | (ap > self.C) | (an < 0) | (an > self.C)):
            raise InputError(f"state['alpha'] and ['alpha_star'] must lie in [0, C={self.C}]")
        f_valid = check_int("state['f_valid']", state["f_valid"], minimum=0)
        if f_valid > kept_pairs:
            raise InputError(f"state['f_valid'] must be <= {kept_pairs}, got {f_valid!r}")
        kernel_gamma = state["kernel_gamma"]
        if kernel_gamma is not None:
            kernel_gamma = check_positive("state['kernel_gamma']", kernel_gamma)
        return ap, an, fv, f_valid, kernel_gamma

    def n_pairs_for(self, n: int) -> int:
        """Number of training pairs after ``n`` inputs."""
        if self.features == "ar":
            return max(0, min(n - self.window, self.max_samples))
        return min(n, self.max_samples)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._config().items())
        return f"{type(self).__name__}({args})"
