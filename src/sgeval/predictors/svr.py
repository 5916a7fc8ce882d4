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
* ``"exact"`` (default): a numba port of libsvm's SMO (see :mod:`._numba.libsvm`),
  operation by operation, meant to give the reference's forecasts bit for bit
  (``tests/predictors/test_smo_exact.py`` asserts equality on fixed streams and
  ``1e-9`` on arbitrary ones).  With two or more features (AR windows of 2 or more)
  that takes the installed BLAS's way of forming short dot products, which depends on
  the CPU: the engine probes it once per process (:func:`.blas.ddot_form`) and forms
  its own the same way.  A BLAS that forms them in neither of the two known ways
  (``"other"``) leaves those windows within about 1e-15 of the reference, not equal.
* ``"fast"``: the same dual problem warm-started from the previous forecast's
  multipliers (a new pair enters with ``alpha = alpha* = 0``; when the oldest
  pair leaves a full window the newcomer takes over its coefficient, which keeps
  ``sum(alpha - alpha*) = 0``), stopped by the same rule (maximal KKT violation
  below ``tol``), with the kernel in double precision and a vectorised ``exp``
  (see :mod:`._numba.warm`: branch-free working-set selection, no shrinking).
  It agrees with ``"exact"`` to the solver's tolerance, not bit for bit (the
  measured gaps are in ``docs/performance.md``).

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
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import (
    check_choice,
    check_finite_scalar,
    check_int,
    check_positive,
)
from sgeval.errors import ConfigError, describe
from sgeval.predictors._compiled import ArrayState
from sgeval.predictors._numba import engine, warm
from sgeval.predictors._numba.window import (
    F_FORECAST,
    F_KGAMMA,
    I_CACHED,
    I_FV,
    I_N,
    I_NP,
    Params,
    allocate,
    clear,
    push_history,
)
from sgeval.predictors.base import WindowedPredictor
from sgeval.predictors.blas import ddot_form
from sgeval.predictors.registry import ENGINES

__all__ = ["ENGINES", "FEATURES", "SVRPredictor"]

FEATURES = ("ar", "time")
_BASE_KEYS = ("n_inputs", "history", "cached_forecast")
_WARM_KEYS = ("alpha", "alpha_star", "f", "f_valid", "kernel_gamma")


class SVRPredictor(ArrayState, WindowedPredictor):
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

    _CONFIG_FIELDS = (
        "engine",
        "features",
        "window",
        "C",
        "epsilon",
        "gamma",
        "tol",
        "max_samples",
        "min_samples",
    )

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
        self._init_window(features, window, max_samples, min_samples)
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
        self._pr = Params(
            exact=self.engine == "exact",
            time_features=self.features == "time",
            window=self.window,
            min_samples=self.min_samples,
            C=self.C,
            epsilon=self.epsilon,
            gamma=-1.0 if isinstance(self.gamma, str) else float(self.gamma),  # <= 0: "scale"
            tol=self.tol,
            shrinking=True,
            max_iter=-1,
            dot_fused=self.engine != "exact" or ddot_form() == "fused",
        )
        self._st, self._sc = allocate(self.max_samples, self._dim, self._cap)

    # ------------------------------------------------------------------ state

    @property
    def n_pairs(self) -> int:
        """Training pairs currently held (at most ``max_samples``)."""
        return self.n_pairs_for(self.n_inputs)

    def reset(self) -> None:
        """Forget every input (called at the start of each action).  In place: the arrays
        are kept, so a reset neither allocates nor needs the GIL."""
        clear(tuple(self._st))

    # ------------------------------------------------------------------ protocol

    def predict_next(self) -> float:
        """Forecast the next input from the inputs seen since the last reset."""
        if self.engine == "sklearn":
            return self._forecast_sklearn()
        return float(engine.forecast(tuple(self._st), tuple(self._sc), tuple(self._pr)))

    def _learn(self, value: float) -> None:
        if self.engine == "sklearn":
            push_history(tuple(self._st), value)
        else:
            engine.learn(tuple(self._st), tuple(self._pr), value)

    def _run(self, psis: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        if self.engine == "sklearn":
            super()._run(psis, out)
        else:
            # plain tuples: numba types them in C (window.as_state)
            engine.run(psis, out, tuple(self._st), tuple(self._sc), tuple(self._pr))

    # ------------------------------------------------------------------ reference engine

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
        ints, fl = self._st.ints, self._st.fl
        if ints[I_CACHED] == 1:
            return float(fl[F_FORECAST])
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
        fl[F_FORECAST] = f
        ints[I_CACHED] = 1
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

    def _state_keys(self) -> tuple[str, ...]:
        return _BASE_KEYS + (_WARM_KEYS if self.engine == "fast" else ())

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly where this predictor is.

        Returns:
            a dict of plain values and arrays: ``config``, ``n_inputs``, ``history``
            (the last inputs kept, oldest first), ``cached_forecast`` (the forecast
            already made for the current state, or None) and, for ``engine="fast"``,
            ``alpha``/``alpha_star`` (warm-start multipliers of the pairs, oldest first),
            ``f`` (their kernel expansion ``K (alpha - alpha*)``, kept across forecasts),
            ``f_valid`` (how many leading entries of ``f`` are up to date) and
            ``kernel_gamma`` (the gamma of the kernel values held, or None).
        """
        return super().state_dict()

    def _state(self) -> dict[str, Any]:
        st = self._st
        cached = float(st.fl[F_FORECAST]) if st.ints[I_CACHED] == 1 else None
        state = {**self._history_state(), "cached_forecast": cached}
        if self.engine == "fast":
            npairs = int(st.ints[I_NP])
            state["alpha"] = st.ap[:npairs].copy()
            state["alpha_star"] = st.an[:npairs].copy()
            state["f"] = st.fv[:npairs].copy()
            state["f_valid"] = int(st.ints[I_FV])
            kg = float(st.fl[F_KGAMMA])
            state["kernel_gamma"] = None if math.isnan(kg) else kg
        return state

    def _build_state(self, state: Mapping[str, Any]) -> dict[str, Any]:
        n, hist = self._checked_window_history(state)
        cached = state["cached_forecast"]
        if cached is not None:
            cached = check_finite_scalar("state['cached_forecast']", cached)
        kept_pairs = self.n_pairs_for(n)
        warm_state = self._check_warm_state(state, kept_pairs) if self.engine == "fast" else None
        st, sc = allocate(self.max_samples, self._dim, self._cap)
        if self.engine == "sklearn":
            self._restore_history(st, n, hist)
        else:
            # Replay the kept inputs: pairs and squared distances are deterministic
            # functions of them, computed entry by entry as before.
            st.ints[I_N] = n - hist.shape[0]
            plain, params = tuple(st), tuple(self._pr)
            for value in hist:
                engine.learn(plain, params, float(value))
        if warm_state is not None:
            ap, an, fv, f_valid, kernel_gamma = warm_state
            if kernel_gamma is not None:
                # kernel values are a deterministic function of (D, gamma): recomputing
                # them gives the values held before (f is overwritten just below)
                warm.kernel(st, sc, kept_pairs, kernel_gamma, self.features == "time")
            st.ap[:kept_pairs] = ap
            st.an[:kept_pairs] = an
            st.fv[:kept_pairs] = fv
            st.ints[I_FV] = f_valid
        if cached is not None:
            st.fl[F_FORECAST] = cached
            st.ints[I_CACHED] = 1
        return {"_st": st, "_sc": sc}

    def _check_warm_state(
        self, state: Mapping[str, Any], kept_pairs: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int, float | None]:
        shape = (kept_pairs,)
        ap = self._checked_array(state, "alpha", shape)
        an = self._checked_array(state, "alpha_star", shape)
        fv = self._checked_array(state, "f", shape)
        for key, arr in (("alpha", ap), ("alpha_star", an)):
            if np.any((arr < 0) | (arr > self.C)):
                raise ConfigError(f"state[{key!r}] must lie in [0, C={self.C}]")
        f_valid = check_int("state['f_valid']", state["f_valid"], minimum=0, maximum=kept_pairs)
        kernel_gamma = state["kernel_gamma"]
        if kernel_gamma is not None:
            kernel_gamma = check_positive("state['kernel_gamma']", kernel_gamma)
        return ap, an, fv, f_valid, kernel_gamma
