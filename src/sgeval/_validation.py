"""Small validators shared by constructors and configs.

Each raises :class:`~sgeval.errors.ConfigError` or :class:`~sgeval.errors.InputError`
naming the field and the value it received.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval.errors import ConfigError, InputError, describe

__all__ = [
    "MAX_DATA",
    "MAX_INPUT",
    "as_bounded_array",
    "as_finite_array",
    "broadcast_shape",
    "check_choice",
    "check_finite_scalar",
    "check_input",
    "check_inputs",
    "check_int",
    "check_interval",
    "check_positive",
    "check_probability",
    "plain_equal",
]


#: Largest magnitude of a sensor input (and of a forecast) the evaluators accept. Within
#: it every intermediate of the evaluation (errors up to ``2e100``, their weighted means
#: and changes) stays within :data:`MAX_DATA`, so finite inputs never give NaN.
MAX_INPUT = 1e100
#: Largest magnitude of a data argument the pure formulas (:mod:`sgeval.formulas`) accept:
#: their squares and products of two such values (``<= 1e300``) stay finite.
MAX_DATA = 1e150


def check_finite_scalar(name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ConfigError(f"{name} must be a real number, got {describe(value)}")
    try:
        out = float(value)
    except OverflowError as exc:  # an int beyond the float range
        raise ConfigError(f"{name} must be finite, got {describe(value)}") from exc
    if not math.isfinite(out):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    return out


def check_positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float, or raise unless it is > 0 (>= 0 with ``allow_zero``)."""
    out = check_finite_scalar(name, value)
    if out < 0 or (out == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ConfigError(f"{name} must be {bound}, got {value!r}")
    return out


def check_interval(
    name: str,
    value: Any,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float, or raise unless it lies in the given interval."""
    out = check_finite_scalar(name, value)
    too_low = out <= low if low_open else out < low
    too_high = out >= high if high_open else out > high
    if too_low or too_high:
        lb = "(" if low_open else "["
        rb = ")" if high_open else "]"
        raise ConfigError(f"{name} must lie in {lb}{low}, {high}{rb}, got {value!r}")
    return out


def check_probability(name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise unless it lies in [0, 1]."""
    return check_interval(name, value, 0.0, 1.0)


def check_int(
    name: str, value: Any, *, minimum: int | None = None, maximum: int | None = None
) -> int:
    """Return ``value`` as an int, or raise unless it is an integer in
    ``[minimum, maximum]`` (either bound may be None)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ConfigError(f"{name} must be an integer, got {describe(value)}")
    out = int(value)
    if minimum is not None and out < minimum:
        raise ConfigError(f"{name} must be >= {minimum}, got {describe(value)}")
    if maximum is not None and out > maximum:
        raise ConfigError(f"{name} must be <= {maximum}, got {describe(value)}")
    return out


def check_choice(name: str, value: Any, choices: Iterable[str]) -> str:
    """Return ``value`` or raise unless it is one of ``choices``."""
    options = tuple(choices)
    if not isinstance(value, str) or value not in options:
        raise ConfigError(f"{name} must be one of {options}, got {describe(value)}")
    return value


def as_finite_array(name: str, value: Any, *, ndim: int | None = None) -> NDArray[np.float64]:
    """Convert ``value`` to a float64 array, or raise if it is non-numeric, non-finite or
    of the wrong number of dimensions."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{name} must be numeric, got {describe(value)}") from exc
    # Only real numbers: no strings, bytes, booleans, complex numbers or objects.
    if raw.dtype.kind not in "iuf":
        if raw.dtype.kind == "O":
            try:
                raw = raw.astype(np.float64)
            except (TypeError, ValueError, OverflowError) as exc:
                raise InputError(f"{name} must be real numbers, got {describe(value)}") from exc
        else:
            raise InputError(
                f"{name} must be real numbers, got {describe(value)} of dtype {raw.dtype}"
            )
    arr = raw.astype(np.float64, copy=False)
    if ndim is not None and arr.ndim != ndim:
        raise InputError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].ravel()[0]
        raise InputError(f"{name} must be finite, got a value {bad!r}")
    return arr


def as_bounded_array(
    name: str, value: Any, *, bound: float = MAX_DATA, min_ndim: int = 0
) -> NDArray[np.float64]:
    """:func:`as_finite_array`, also requiring ``|value| <= bound`` elementwise and at
    least ``min_ndim`` dimensions; raises :class:`InputError`."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.ndim >= min_ndim:
        # fast path (the evaluators' hot loop): one reduction (the ufunc's own, without
        # np.max's dispatch); NaN propagates and fails the test, as does inf
        top = float(np.maximum.reduce(np.abs(value), axis=None)) if value.size else 0.0
        if top <= bound and math.isfinite(top):
            return value
    arr = as_finite_array(name, value)
    if arr.ndim < min_ndim:
        raise InputError(
            f"{name} must have at least {min_ndim} dimension(s), got shape {arr.shape}"
        )
    if arr.size and not float(np.max(np.abs(arr))) <= bound:
        raise InputError(
            f"{name} must lie within +-{bound:g}, got a value {float(np.max(np.abs(arr)))!r}"
        )
    return arr


def broadcast_shape(**arrays: NDArray[Any]) -> tuple[int, ...]:
    """The broadcast shape of the named arrays, or :class:`InputError` naming them."""
    try:
        return tuple(np.broadcast_shapes(*(a.shape for a in arrays.values())))
    except ValueError as exc:
        shapes = ", ".join(f"{k} {a.shape}" for k, a in arrays.items())
        raise InputError(f"{' and '.join(arrays)} must broadcast, got shapes {shapes}") from exc


def check_input(name: str, value: Any) -> float:
    """Return a sensor input as a float, or raise :class:`InputError` unless it is a real
    number within ``+-MAX_INPUT``."""
    if isinstance(value, bool | np.bool_) or not isinstance(
        value, int | float | np.integer | np.floating
    ):
        raise InputError(f"{name} must be a real number, got {describe(value)}")
    try:
        out = float(value)
    except OverflowError as exc:
        raise InputError(f"{name} must lie within +-{MAX_INPUT:g}, got {describe(value)}") from exc
    if not abs(out) <= MAX_INPUT:  # NaN fails too
        raise InputError(f"{name} must be finite and within +-{MAX_INPUT:g}, got {value!r}")
    return out


def plain_equal(a: Any, b: Any) -> bool:
    """``a == b`` for plain data (dicts, lists, numbers, strings); False when the
    comparison itself fails (arrays inside a tampered state, odd objects)."""
    try:
        return type(a) is type(b) and bool(a == b)
    except Exception:
        return False


def check_inputs(name: str, value: Any) -> NDArray[np.float64]:
    """A 1-D float64 array of sensor inputs within ``+-MAX_INPUT``, or :class:`InputError`."""
    arr = as_bounded_array(name, value, bound=MAX_INPUT, min_ndim=1)
    if arr.ndim != 1:
        raise InputError(f"{name} must have 1 dimension(s), got shape {arr.shape}")
    return arr
