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
    "as_finite_array",
    "check_choice",
    "check_finite_scalar",
    "check_int",
    "check_interval",
    "check_positive",
    "check_probability",
]


def check_finite_scalar(name: str, value: Any) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ConfigError(f"{name} must be a real number, got {describe(value)}")
    out = float(value)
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


def check_int(name: str, value: Any, *, minimum: int | None = None) -> int:
    """Return ``value`` as an int, or raise unless it is an integer >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ConfigError(f"{name} must be an integer, got {describe(value)}")
    out = int(value)
    if minimum is not None and out < minimum:
        raise ConfigError(f"{name} must be >= {minimum}, got {value!r}")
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
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numeric, got {describe(value)}") from exc
    # Only real numbers: no strings, bytes, booleans, complex numbers or objects.
    if raw.dtype.kind not in "iuf":
        if raw.dtype.kind == "O":
            try:
                raw = raw.astype(np.float64)
            except (TypeError, ValueError) as exc:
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
