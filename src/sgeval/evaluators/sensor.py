"""The stateful evaluator of one sensor: the paper's SGE loop around the pure formulas."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

import sgeval.evaluators._kernel as K
from sgeval._validation import MAX_INPUT, as_bounded_array, check_choice
from sgeval.errors import ConfigError, InputError, LifecycleError, PredictorError, describe
from sgeval.evaluators._checks import action_inputs, check_evaluator_state
from sgeval.evaluators.constants import (
    CommonConstants,
    ProposedConstants,
    constants_for,
)
from sgeval.predictors import check_predictor, make_predictor, predict_sequence

__all__ = ["METHODS", "Evaluation", "SensorEvaluator"]

METHODS = ("previous", "prototype", "proposed")
FloatArray = NDArray[np.float64]


class Evaluation(NamedTuple):
    """The evaluation of one input (floats) or of a whole action (arrays of shape ``(n,)``).

    ``EC`` and ``EF`` are NaN for the previous method, which has neither, and ``dG``
    is NaN for the previous and prototype methods, which do not use the error trend.
    """

    psi: Any
    """Sensor input."""
    f: Any
    """Forecast made before the input arrived (Eq. 6)."""
    D: Any
    """Signed prediction error ``psi - f`` (Eq. 5)."""
    dG: Any
    """Change of the average prediction error (Eq. 13); NaN for the methods that do not use it."""
    ES: Any
    """Magnitude index (Eq. 1)."""
    EP: Any
    """Predictability index (Eq. 4, or Eq. 16 from EC and EF)."""
    ET: Any
    """Time-variation index (Eq. 7)."""
    EC: Any
    """Curiosity index (Eq. 14 or 17)."""
    EF: Any
    """Fear index (Eq. 15 or 18)."""
    E: Any
    """Sensor evaluation (Eq. 9)."""


class SensorEvaluator:
    """Self-generating evaluation of one sensor.

    Lifecycle, per action: :meth:`begin_action` (resets the predictor, as in the
    paper), :meth:`observe` for each input, :meth:`end_action` for the reward.
    :meth:`evaluate_action` does all three for a whole action in compiled code.
    Stream state (habituation ``delta``, the no-change counter ``d`` and the
    window of past errors for ``dG``) carries across actions; :meth:`reset`
    restores the initial state.

    Args:
        method: ``"proposed"`` (curiosity + fear, Eqs. 12-16), ``"prototype"``
            (Eqs. 17-18) or ``"previous"`` (Eq. 4).
        predictor: a name (``"svr"``, ``"krr"``, ``"rls"``, ``"last"``, ``"mean"``; see
            :mod:`sgeval.predictors`) or any object with ``reset()``,
            ``predict_next()`` and ``update(psi)``.
        constants: the method's constants dataclass; ``None`` takes the paper's defaults.

    Example:
        >>> import numpy as np
        >>> ev = SensorEvaluator("proposed", predictor="last")
        >>> R, rec = ev.evaluate_action(0.5 * np.sin(np.arange(100)))
        >>> bool(-1.0 <= R <= 1.0), rec.E.shape
        (True, (100,))
    """

    def __init__(
        self,
        method: str = "proposed",
        predictor: Any = "svr",
        constants: CommonConstants | None = None,
    ) -> None:
        check_choice("method", method, METHODS)
        cls = constants_for(method)
        if constants is None:
            constants = cls()
        elif type(constants) is not cls:
            raise ConfigError(
                f"constants for method {method!r} must be {cls.__name__}, got {describe(constants)}"
            )
        self.method = method
        self.constants = constants
        self.predictor = make_predictor(predictor) if isinstance(predictor, str) else predictor
        check_predictor(self.predictor)
        self._b = constants.b if isinstance(constants, ProposedConstants) else 1
        self._params = (K.kernel_params(constants), K.index_params(constants))
        self._params_of = constants
        self._dict: dict[str, Any] = {}
        self._dict_of: CommonConstants | None = None
        self._init_state()

    # -- state -----------------------------------------------------------------
    def _init_state(self) -> None:
        c = self.constants
        self._state = np.zeros(K.N_STATE, dtype=np.float64)
        self._state[K.S_DELTA] = c.delta0
        self._state[K.S_D] = c.d0
        self._window = np.zeros(self._b, dtype=np.float64)
        self._in_action = False
        self._sum_E = 0.0  # plain-mean accumulator of Eq. 10
        self._mu_E = float("nan")
        self._n_actions = 0

    def reset(self) -> None:
        """Restore the initial state (stream and action) and reset the predictor."""
        self._init_state()
        self.predictor.reset()

    @property
    def in_action(self) -> bool:
        """Whether an action is open (between :meth:`begin_action` and :meth:`end_action`)."""
        return self._in_action

    @property
    def n_actions(self) -> int:
        """Actions completed since the last reset."""
        return self._n_actions

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue the stream exactly (arrays are copied)."""
        pred = self.predictor
        has_sd = callable(getattr(pred, "state_dict", None))
        return {
            "method": self.method,
            "constants": self._constants_dict(),
            "state": self._state.copy(),
            "window": self._window.copy(),
            "in_action": self._in_action,
            "sum_E": self._sum_E,
            "mu_E": self._mu_E,
            "n_actions": self._n_actions,
            "predictor": pred.state_dict() if has_sd else copy.deepcopy(pred),
        }

    def _constants_dict(self) -> dict[str, Any]:
        """``constants.to_dict()``, built once per constants object (``asdict`` is slow)."""
        c = self.constants
        if self._dict_of is not c:
            plain = c.to_dict()
            # a shallow copy equals a new to_dict() only while every value is immutable
            immutable = all(v is None or type(v) in (bool, int, float, str) for v in plain.values())
            self._dict, self._dict_of = plain, (c if immutable else None)
            return dict(plain)
        return dict(self._dict)

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore a :meth:`state_dict` taken from an evaluator of the same method and constants.

        The whole dict is validated first (keys, types, shapes, ranges, the ring-buffer
        indices against the window size) and the predictor's state is loaded into a
        copy; the evaluator changes only when everything is valid.

        Raises:
            ConfigError: naming the first invalid key; the evaluator is unchanged.
        """
        *stream, predictor = check_evaluator_state(
            state, method=self.method, constants=self.constants, b=self._b, predictor=self.predictor
        )
        self._set_stream(tuple(stream))
        self.predictor = predictor

    def _stream(self) -> tuple[Any, ...]:
        """The evaluator's own state (arrays copied), in the order of
        :func:`check_evaluator_state`: ``(state, window, in_action, sum_E, mu_E, n_actions)``."""
        return (
            self._state.copy(),
            self._window.copy(),
            self._in_action,
            self._sum_E,
            self._mu_E,
            self._n_actions,
        )

    def _set_stream(self, stream: tuple[Any, ...]) -> None:
        """Install a tuple of :meth:`_stream`'s layout."""
        (
            self._state,
            self._window,
            self._in_action,
            self._sum_E,
            self._mu_E,
            self._n_actions,
        ) = stream

    def _snapshot(self) -> tuple[Any, ...]:
        pred = self.predictor
        if callable(getattr(pred, "state_dict", None)) and callable(
            getattr(pred, "load_state_dict", None)
        ):
            saved: tuple[str, Any] = ("state", pred.state_dict())
        else:
            saved = ("object", copy.deepcopy(pred))
        return (*self._stream(), saved)

    def _restore(self, snap: tuple[Any, ...]) -> None:
        *stream, (kind, saved) = snap
        self._set_stream(tuple(stream))
        if kind == "state":
            self.predictor.load_state_dict(saved)
        else:
            self.predictor = saved

    # -- lifecycle -------------------------------------------------------------
    def begin_action(self) -> None:
        """Start an action: reset the predictor and the action's means."""
        if self._in_action:
            raise LifecycleError("begin_action() called while an action is open; end it first")
        self.predictor.reset()
        self._state[K.S_N] = 0.0
        self._state[K.S_SUM] = 0.0
        self._sum_E = 0.0
        self._mu_E = float("nan")
        if isinstance(self.constants, ProposedConstants) and self.constants.reset_error_window:
            self._state[K.S_COUNT] = 0.0
            self._state[K.S_HEAD] = 0.0
            self._state[K.S_HAS_P] = 0.0
        self._in_action = True

    def observe(self, psi: float) -> Evaluation:
        """Evaluate one input of the open action.

        Raises:
            LifecycleError: outside an action.
            InputError: ``psi`` is not a finite real scalar within ``+-MAX_INPUT``
                (``1e100``), or the predictor's forecast is not (a :class:`PredictorError`);
                nothing changes.
        """
        if not self._in_action:
            raise LifecycleError("observe() called outside an action; call begin_action() first")
        x = _scalar_input(psi)
        snap = self._snapshot()
        try:
            f = np.array([_forecast(self.predictor.predict_next())])
            rec = self._process(x, f)
            self.predictor.update(float(x[0]))
        except Exception:
            self._restore(snap)  # a failed input changes nothing
            raise
        return Evaluation(*(float(v[0]) for v in rec))

    def end_action(self) -> float:
        """Close the action and return its reward ``R = 2 mu_E - 1`` (Eqs. 10-11)."""
        if not self._in_action:
            raise LifecycleError("end_action() called outside an action")
        if self._state[K.S_N] == 0:
            raise LifecycleError("end_action() called before any input was observed")
        self._in_action = False
        self._n_actions += 1
        return 2.0 * self._mu_E - 1.0  # Eq. 11, F.reward's operations on a float

    def evaluate_action(self, psis: Any) -> tuple[float, Evaluation]:
        """Evaluate a whole action: begin, observe every input, end.

        The predictor runs through its compiled ``predict_sequence`` where it has one
        and the recursions through one compiled kernel, so no Python runs per input.
        Gives the same records as :meth:`observe` input by input.

        Args:
            psis: shape ``(n,)``, ``n >= 1``, the action's inputs in arrival order.

        Returns:
            ``(R, records)``: the reward and an :class:`Evaluation` of arrays of shape ``(n,)``.

        Raises:
            InputError: ``psis`` is not a non-empty 1-D array of finite numbers within
                ``+-MAX_INPUT`` (``1e100``), or a forecast is not (:class:`PredictorError`);
                the evaluator is then exactly as it was.
        """
        x = action_inputs("psis", psis)
        if self._in_action:
            raise LifecycleError("begin_action() called while an action is open; end it first")
        snap = self._snapshot()
        self.begin_action()
        pred = self.predictor
        try:
            # x is checked: the predictor's own fast path, as predict_sequence() calls it
            fast = getattr(pred, "predict_sequence", None)
            f = np.asarray(fast(x), dtype=np.float64) if fast else predict_sequence(pred, x)
            rec = self._process(x, f)
        except BaseException:
            self._restore(snap)  # a rejected action changes nothing
            raise
        return self.end_action(), rec

    # -- the evaluation --------------------------------------------------------
    def _process(self, x: FloatArray, f: FloatArray) -> Evaluation:
        if f.shape != x.shape:  # the kernels index f as x
            raise PredictorError(
                f"predictor {self.predictor!r} gave forecasts of shape {f.shape} for "
                f"inputs of shape {x.shape}"
            )
        bad = K.first_unbounded(f, MAX_INPUT)  # NaN fails too
        if bad >= 0:
            raise PredictorError(
                f"predictor {self.predictor!r} forecast {f[bad]!r}, not a finite number "
                f"within +-{MAX_INPUT:g}"
            )
        c = self.constants
        if self._params_of is not c:  # the kernels' constants, packed once
            self._params = (K.kernel_params(c), K.index_params(c))
            self._params_of = c
        params, q = self._params
        D, dG, args = K.stream_kernel(x, f, self._state, self._window, params, q)
        dG, ES, EP, ET, EC, EF, E = K.closed_form(D, dG, args, q)
        self._update_mean(E)
        return Evaluation(x, f, D, dG, ES, EP, ET, EC, EF, E)

    def _update_mean(self, E: FloatArray) -> None:
        n_before = int(self._state[K.S_N]) - E.shape[0]
        g = self.constants.gamma_e
        if g is None:
            # Sequential sum, as the input-by-input path accumulates it.
            self._sum_E = float(K.running_sum(self._sum_E, E))
            self._mu_E = self._sum_E / (n_before + E.shape[0])
        else:
            means = K.ema_continue(E, self._mu_E, n_before > 0, g)
            self._mu_E = float(means[-1])

    def __repr__(self) -> str:
        return (
            f"SensorEvaluator(method={self.method!r}, predictor={self.predictor!r}, "
            f"constants={self.constants!r})"
        )


def _scalar_input(psi: Any) -> FloatArray:
    if (type(psi) is float or type(psi) is np.float64) and abs(psi) <= MAX_INPUT:
        # the step-by-step path's usual input, as the checks below would return it
        # (NaN and inf fail the bound and go on to be named)
        return np.array([psi], dtype=np.float64)
    try:
        scalar = np.ndim(psi) == 0
    except (TypeError, ValueError, OverflowError):
        scalar = False
    if psi is None or isinstance(psi, bool | np.bool_) or not scalar:
        raise InputError(f"psi must be a real scalar, got {describe(psi)}")
    return as_bounded_array("psi", np.reshape(np.asarray(psi), (1,)), bound=MAX_INPUT)


def _forecast(value: Any) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise PredictorError(f"predictor forecast {describe(value)}, not a number") from exc
    return out
