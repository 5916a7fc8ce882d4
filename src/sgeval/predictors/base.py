"""The predictor protocol used by :class:`~sgeval.SensorEvaluator`, and the template
that every built-in predictor follows.

A predictor forecasts the next input of one sensor. The evaluator calls, for
every input ``psi`` of an action::

    f = predictor.predict_next()   # forecast before seeing psi
    predictor.update(psi)          # then learn from it

and ``reset()`` at the start of every action (the paper's protocol: the SVR is
trained only on the current action's inputs).

Optional methods, which every built-in predictor provides (through
:class:`BasePredictor`):

* ``predict_sequence(psis)``: the forecasts it would make for ``psis`` one after
  the other, updating itself as it goes, returned in one call;
  :func:`predict_sequence` uses it when present (compiled fast paths) and falls
  back to the loop otherwise.
* ``state_dict()`` / ``load_state_dict(state)``: a plain dict from which an
  identically configured predictor continues exactly; the evaluator saves the
  predictor with them (and with ``copy.deepcopy`` when they are missing).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import (
    MAX_INPUT,
    as_bounded_array,
    check_choice,
    check_input,
    check_inputs,
    check_int,
    plain_equal,
)
from sgeval.errors import ConfigError, InputError, describe

__all__ = [
    "MAX_COUNT",
    "BasePredictor",
    "Predictor",
    "StatefulPredictor",
    "WindowedPredictor",
    "predict_sequence",
]

#: Largest ``n_inputs`` a state may hold: counters stay exact integers in float64.
MAX_COUNT = 2**53


@runtime_checkable
class Predictor(Protocol):
    """Anything with these three methods can be passed as ``predictor=``."""

    def reset(self) -> None:
        """Forget everything learned (called at the start of every action)."""

    def predict_next(self) -> float:
        """Forecast the next input from the inputs seen since the last reset."""
        ...

    def update(self, psi: float) -> None:
        """Learn from the input that has just arrived."""


@runtime_checkable
class StatefulPredictor(Predictor, Protocol):
    """A :class:`Predictor` with the optional methods (every built-in predictor)."""

    def predict_sequence(self, psis: Any) -> NDArray[np.float64]:
        """Forecasts for ``psis`` one after the other, learning each as it arrives."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Plain values and arrays from which :meth:`load_state_dict` continues exactly."""
        ...

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` of an identically configured predictor."""


class BasePredictor:
    """Template of the built-in predictors: input checks, persistence, ``repr``.

    A subclass provides

    * ``_CONFIG_FIELDS``: the names of its constructor arguments, in order, each held in
      the attribute of that name (``_config()``, their values, gives ``repr`` and the
      state's ``"config"`` entry);
    * ``predict_next()``, ``reset()`` and ``_learn(value)`` (``update`` after the check);
    * optionally ``_run(psis, out)``, a compiled ``predict_sequence`` (the default loops);
    * ``_state()``: the state dict less ``"config"``; ``_state_keys()``: its keys;
    * ``_build_state(state)``: validate the (already key-checked) state and build the new
      attributes aside, without touching ``self``; they are swapped in only when all of
      it is valid.

    Every rejected call leaves the predictor as it was.  ``load_state_dict`` raises only
    :class:`~sgeval.errors.ConfigError`, naming the key; ``update`` and
    ``predict_sequence`` raise :class:`~sgeval.errors.InputError` naming ``psi``/``psis``.
    """

    #: The constructor arguments, in order (attributes of the same names).
    _CONFIG_FIELDS: ClassVar[tuple[str, ...]] = ()

    # ------------------------------------------------------------------ subclass hooks

    def _config(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self._CONFIG_FIELDS}

    def _state(self) -> dict[str, Any]:
        raise NotImplementedError

    def _state_keys(self) -> tuple[str, ...]:
        raise NotImplementedError

    def _build_state(self, state: Mapping[str, Any]) -> dict[str, Any]:
        raise NotImplementedError

    def _learn(self, value: float) -> None:
        raise NotImplementedError

    def predict_next(self) -> float:
        """Forecast the next input from the inputs seen since the last reset."""
        raise NotImplementedError

    def _run(self, psis: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        for j in range(psis.shape[0]):
            out[j] = self.predict_next()
            self._learn(float(psis[j]))

    # ------------------------------------------------------------------ protocol

    def update(self, psi: float) -> None:
        """Learn from the input that has just arrived.

        Raises:
            InputError: ``psi`` is not a real number within ``+-1e100`` (nothing changes).
        """
        self._learn(check_input("psi", psi))

    def predict_sequence(self, psis: Any) -> NDArray[np.float64]:
        """Forecasts for ``psis`` one after the other, learning each as it arrives:
        equal to ``[predict_next(); update(psi)]`` for each ``psi`` in turn, continuing
        from the current state.

        Args:
            psis: shape ``(m,)``, the inputs in arrival order.

        Returns:
            shape ``(m,)``: element ``j`` is the forecast made before ``psis[j]`` arrived.

        Raises:
            InputError: ``psis`` is not a 1-D array of real numbers within ``+-1e100``
                (the state is then unchanged).
        """
        arr = np.ascontiguousarray(check_inputs("psis", psis))
        out = np.empty(arr.shape[0], dtype=np.float64)
        self._run(arr, out)
        return out

    # ------------------------------------------------------------------ persistence

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly where this predictor is: ``config``
        (the constructor arguments) and the entries the class documents."""
        return {"config": self._config(), **self._state()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state produced by :meth:`state_dict` of an identically configured
        predictor; forecasts then continue exactly as they would have.

        The whole dict is validated and the new state built aside before anything is
        replaced, so a rejected state changes nothing.

        Raises:
            ConfigError: ``state`` is not such a dict (missing or unknown key, another
                configuration, a value of the wrong type, shape or range), naming the key.
        """
        if not isinstance(state, Mapping):
            raise ConfigError(f"state must be a dict from state_dict(), got {describe(state)}")
        keys = ("config", *self._state_keys())
        missing = [k for k in keys if k not in state]
        if missing:
            raise ConfigError(f"state is missing the key(s) {missing}")
        unknown = [k for k in state if k not in keys]
        if unknown:
            raise ConfigError(f"state has unknown key(s) {unknown!r:.200}")
        if not plain_equal(state["config"], self._config()):
            raise ConfigError(
                f"state['config'] must equal this predictor's {self._config()}, "
                f"got {describe(state['config'])}"
            )
        try:
            attrs = self._build_state(state)
        except InputError as exc:  # the array checks of sgeval._validation
            raise ConfigError(str(exc)) from exc
        vars(self).update(attrs)

    # ------------------------------------------------------------------ helpers

    @staticmethod
    def _checked_history(
        state: Mapping[str, Any], cap: int, max_count: int = MAX_COUNT
    ) -> tuple[int, NDArray[np.float64]]:
        """``n_inputs`` and ``history`` of a state: ``0 <= n_inputs <= max_count`` and the
        last ``min(n_inputs, cap)`` inputs, each within ``+-1e100``."""
        n = check_int("state['n_inputs']", state["n_inputs"], minimum=0, maximum=max_count)
        hist = _array("history", state["history"], (min(n, cap),), bound=MAX_INPUT)
        return n, hist

    @staticmethod
    def _checked_array(
        state: Mapping[str, Any], key: str, shape: tuple[int, ...], bound: float = 1e150
    ) -> NDArray[np.float64]:
        """``state[key]`` as a float64 array of ``shape`` with entries within ``+-bound``."""
        return _array(key, state[key], shape, bound=bound)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._config().items())
        return f"{type(self).__name__}({args})"


class WindowedPredictor(BasePredictor):
    """:class:`BasePredictor` with the training window of the kernel forecasters (SVR, KRR).

    Pairs are ``X_j = h[j-k:j], y_j = h[j]`` (``features="ar"``, window ``k``) or
    ``X_j = [j], y_j = h[j]`` (``features="time"``); the last ``max_samples`` are kept, and
    below ``min_samples`` pairs the forecast is the A9 mean.  The history holds
    ``max_samples + k`` inputs (AR) or ``max_samples`` (time).
    """

    #: Largest ``n_inputs`` of a state with time features: beyond it the solvers' squared
    #: distances ``(|x_i|^2 + |x_j|^2) - 2 x_i x_j`` of the indices lose their precision.
    MAX_TIME_INDEX = 2**25

    features: str
    window: int
    max_samples: int
    min_samples: int

    def _init_window(self, features: str, window: int, max_samples: int, min_samples: int) -> None:
        """Validate and set the window settings (ConfigError naming the argument)."""
        self.features = check_choice("features", features, ("ar", "time"))
        self.window = check_int("window", window, minimum=1)
        self.max_samples = check_int("max_samples", max_samples, minimum=1)
        self.min_samples = check_int("min_samples", min_samples, minimum=1)
        if self.min_samples > self.max_samples:
            raise ConfigError(
                f"min_samples must be <= max_samples={self.max_samples}, got {min_samples!r}"
            )
        self._dim = self.window if self.features == "ar" else 1
        # enough history for the query and the oldest kept pair (and for A9's mean)
        self._cap = self.max_samples + (self.window if self.features == "ar" else 0)

    def n_pairs_for(self, n: int) -> int:
        """Number of training pairs after ``n`` inputs."""
        if self.features == "ar":
            return max(0, min(n - self.window, self.max_samples))
        return min(n, self.max_samples)

    def _checked_window_history(self, state: Mapping[str, Any]) -> tuple[int, NDArray[np.float64]]:
        """``n_inputs`` and ``history`` of a state, the time index bounded."""
        limit = self.MAX_TIME_INDEX if self.features == "time" else MAX_COUNT
        return self._checked_history(state, self._cap, limit)


def _array(key: str, value: Any, shape: tuple[int, ...], *, bound: float) -> NDArray[np.float64]:
    name = f"state[{key!r}]"
    arr = as_bounded_array(name, value, bound=bound)
    if arr.shape != shape:
        raise ConfigError(f"{name} must have shape {shape}, got shape {arr.shape}")
    # a copy: the state dict's arrays are the caller's, and may change after the load
    return np.array(arr, dtype=np.float64, copy=True)


def predict_sequence(predictor: Any, psis: NDArray[np.float64]) -> NDArray[np.float64]:
    """Forecasts for ``psis`` one after the other, updating ``predictor`` as it goes.

    Args:
        predictor: a :class:`Predictor`; its ``predict_sequence`` is used if it has one.
        psis: shape ``(n,)``, the inputs in arrival order.

    Returns:
        shape ``(n,)``: element ``j`` is the forecast made before ``psis[j]`` arrived.

    Raises:
        InputError: ``psis`` is not a 1-D array of finite numbers within ``+-1e100``.
    """
    psis = check_inputs("psis", psis)
    fast = getattr(predictor, "predict_sequence", None)
    if fast is not None:
        return np.asarray(fast(psis), dtype=np.float64)
    out = np.empty(len(psis), dtype=np.float64)
    for j, psi in enumerate(psis):
        out[j] = float(predictor.predict_next())
        predictor.update(float(psi))
    return out
