"""Exceptions raised by sgeval.

Every error raised for bad user input subclasses :class:`ValueError`, so
``except ValueError`` keeps working, and names the field and the value received.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "ConfigError",
    "InputError",
    "LifecycleError",
    "PredictorError",
    "SGEvalError",
    "describe",
]


class SGEvalError(ValueError):
    """Base class of every sgeval error about a value the caller passed."""


class ConfigError(SGEvalError):
    """A constant, option or config field is out of range or malformed."""


class InputError(SGEvalError):
    """A sensor input or array argument is non-finite or has the wrong shape."""


class LifecycleError(RuntimeError):
    """A stateful object was used out of order (e.g. ``observe`` outside an action)."""


class PredictorError(InputError, RuntimeError):
    """A predictor returned a forecast that is not a finite number within the input bound.

    Within the documented input bound (:data:`sgeval._validation.MAX_INPUT`) the built-in
    predictors give finite forecasts, so this error means that the input drove the
    predictor out of range: it is an :class:`InputError` (hence a ``ValueError``). It is
    also a ``RuntimeError``, as it was before, so ``except RuntimeError`` keeps working.
    """


def describe(value: Any) -> str:
    """Short ``repr`` of a value for error messages (arrays are summarised)."""
    shape = getattr(value, "shape", None)
    if shape is not None and len(shape) > 0:
        return f"array of shape {tuple(shape)} and dtype {getattr(value, 'dtype', '?')}"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
