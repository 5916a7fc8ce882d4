"""Validation of a :class:`~sgeval.evaluators.SensorEvaluator` ``state_dict``, and of
an action's inputs (:func:`action_inputs`).

:func:`check_evaluator_state` validates every key of the dict (types, shapes, ranges,
and the ring-buffer indices against the window size, which the compiled kernel
indexes with) and builds the new state aside, loading the predictor's state into a
copy of the predictor. The evaluator swaps the result in only when all of it is valid.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

import sgeval.evaluators._kernel as K
from sgeval._validation import MAX_INPUT, check_finite_scalar, check_inputs, plain_equal
from sgeval.errors import ConfigError, InputError, SGEvalError, describe
from sgeval.evaluators.constants import CommonConstants
from sgeval.predictors import check_predictor

__all__ = ["STATE_KEYS", "action_inputs", "check_evaluator_state"]

#: The keys of a SensorEvaluator state_dict, all required.
STATE_KEYS = (
    "method",
    "constants",
    "state",
    "window",
    "in_action",
    "sum_E",
    "mu_E",
    "n_actions",
    "predictor",
)
# Errors are at most twice an input, their weighted means too.
_ERROR_BOUND = 2.0 * MAX_INPUT
_MAX_COUNT = 2.0**53  # counters held in float64 stay exact integers below this


def action_inputs(name: str, value: Any) -> NDArray[np.float64]:
    """``value`` as a non-empty 1-D float64 array of inputs within ``+-MAX_INPUT``.

    Raises:
        InputError: naming ``name`` and the value.
    """
    if (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and value.ndim == 1
        and value.shape[0] > 0
        and K.first_unbounded(value, MAX_INPUT) < 0
    ):
        return value  # what check_inputs returns for it, in one compiled pass
    x = check_inputs(name, value)
    if x.shape[0] == 0:
        raise InputError(f"{name} must hold at least one input, got shape (0,)")
    return x


def _array(key: str, value: Any, shape: tuple[int, ...], bound: float) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=np.float64)  # a copy, never a view of the caller's data
    except (TypeError, ValueError, OverflowError) as exc:
        raise ConfigError(f"state_dict[{key!r}] must be numeric, got {describe(value)}") from exc
    if arr.shape != shape:
        raise ConfigError(f"state_dict[{key!r}] must have shape {shape}, got shape {arr.shape}")
    if arr.size and not float(np.max(np.abs(arr))) <= bound:  # NaN fails too
        raise ConfigError(
            f"state_dict[{key!r}] must hold finite values within +-{bound:g}, got {describe(value)}"
        )
    return arr


def _real(key: str, value: Any, *, allow_nan: bool = False) -> float:
    if allow_nan and isinstance(value, float | np.floating) and math.isnan(value):
        return math.nan
    return check_finite_scalar(f"state_dict[{key!r}]", value)  # ConfigError


def _flag(key: str, value: float) -> None:
    if value not in (0.0, 1.0):
        raise ConfigError(f"{key} must be 0 or 1, got {value!r}")


def _count(key: str, value: float, high: float) -> None:
    if not (value == math.floor(value) and 0 <= value <= high):
        raise ConfigError(f"{key} must be an integer in [0, {high:g}], got {value!r}")


def _check_vector(vector: NDArray[np.float64], constants: CommonConstants, b: int) -> None:
    name = "state_dict['state']"
    if vector[K.S_DELTA] > constants.max_value:
        raise ConfigError(
            f"{name}[{K.S_DELTA}] (habituation delta) must be <= max_value "
            f"{constants.max_value!r}, got {vector[K.S_DELTA]!r}"
        )
    if vector[K.S_D] < 0:
        raise ConfigError(f"{name}[{K.S_D}] (no-change counter d) must be >= 0")
    if abs(vector[K.S_PSI_PREV]) > MAX_INPUT:
        raise ConfigError(
            f"{name}[{K.S_PSI_PREV}] (previous input) must lie within +-{MAX_INPUT:g}"
        )
    _flag(f"{name}[{K.S_HAS_PREV}] (has-previous flag)", vector[K.S_HAS_PREV])
    _count(f"{name}[{K.S_N}] (inputs in the action)", vector[K.S_N], _MAX_COUNT)
    _count(f"{name}[{K.S_COUNT}] (errors in the window)", vector[K.S_COUNT], b)
    # the kernel writes window[head]: head must index the ring buffer
    _count(f"{name}[{K.S_HEAD}] (ring-buffer head)", vector[K.S_HEAD], b - 1)
    _flag(f"{name}[{K.S_HAS_P}] (has-P flag)", vector[K.S_HAS_P])


def _predictor(value: Any, current: Any) -> Any:
    loader = getattr(current, "load_state_dict", None)
    if isinstance(value, Mapping):
        if not callable(loader):
            raise ConfigError(
                f"state_dict['predictor'] is a dict, but the predictor {current!r} has no "
                "load_state_dict()"
            )
        candidate = copy.deepcopy(current)
        try:
            candidate.load_state_dict(dict(value))
        except SGEvalError as exc:
            raise ConfigError(f"state_dict['predictor'] is invalid: {exc}") from exc
        except Exception as exc:  # a predictor of the user's that validates less
            raise ConfigError(
                f"state_dict['predictor'] is invalid: {type(exc).__name__}: {exc}"
            ) from exc
        return candidate
    try:
        check_predictor(value)
    except ConfigError as exc:
        raise ConfigError(f"state_dict['predictor'] is invalid: {exc}") from exc
    return copy.deepcopy(value)


def check_evaluator_state(
    state: Any, *, method: str, constants: CommonConstants, b: int, predictor: Any
) -> tuple[Any, ...]:
    """Validate an evaluator ``state_dict`` and build the new state.

    Args:
        state: the dict to load.
        method, constants, b, predictor: the evaluator's method, constants, window size
            and current predictor (never modified).

    Returns:
        ``(state_vector, window, in_action, sum_E, mu_E, n_actions, predictor)``, all new
        objects.

    Raises:
        ConfigError: naming the first invalid key.
    """
    if not isinstance(state, Mapping):
        raise ConfigError(f"state_dict must be a dict from state_dict(), got {describe(state)}")
    missing = [k for k in STATE_KEYS if k not in state]
    if missing:
        raise ConfigError(f"state_dict is missing the key(s) {missing}")
    unknown = sorted(str(k) for k in state if k not in STATE_KEYS)
    if unknown:
        raise ConfigError(f"state_dict has unknown key(s) {unknown}")
    if not plain_equal(state["method"], method):
        raise ConfigError(
            f"state_dict['method'] must be {method!r}, got {describe(state['method'])}"
        )
    if not plain_equal(state["constants"], constants.to_dict()):
        raise ConfigError("state_dict['constants'] differ from this evaluator's constants")
    vector = _array("state", state["state"], (K.N_STATE,), _ERROR_BOUND)
    _check_vector(vector, constants, b)
    window = _array("window", state["window"], (b,), _ERROR_BOUND)
    in_action = state["in_action"]
    if not isinstance(in_action, bool | np.bool_):
        raise ConfigError(f"state_dict['in_action'] must be a bool, got {describe(in_action)}")
    sum_E = _real("sum_E", state["sum_E"])
    mu_E = _real("mu_E", state["mu_E"], allow_nan=True)
    if not math.isnan(mu_E) and not 0.0 <= mu_E <= 1.0:
        raise ConfigError(f"state_dict['mu_E'] must be NaN or lie in [0, 1], got {mu_E!r}")
    if bool(in_action) and vector[K.S_N] > 0 and math.isnan(mu_E):
        raise ConfigError("state_dict['mu_E'] must be a number once the open action has an input")
    n_actions = state["n_actions"]
    if isinstance(n_actions, bool | np.bool_) or not isinstance(n_actions, int | np.integer):
        raise ConfigError(f"state_dict['n_actions'] must be an integer, got {describe(n_actions)}")
    if n_actions < 0:
        raise ConfigError(f"state_dict['n_actions'] must be >= 0, got {n_actions!r}")
    new_predictor = _predictor(state["predictor"], predictor)
    return vector, window, bool(in_action), sum_E, mu_E, int(n_actions), new_predictor
