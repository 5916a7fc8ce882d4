"""Predictors of the next sensor input (Eq. 6), and choosing one by name.

================  ==========================================================
name              class
================  ==========================================================
``"svr"``         :class:`~sgeval.predictors.svr.SVRPredictor` (the paper's)
``"krr"``         :class:`~sgeval.predictors.krr.KRRPredictor`
``"rls"``         :class:`~sgeval.predictors.rls.RLSPredictor`
``"last"``        :class:`LastValuePredictor`
``"mean"``        :class:`MeanPredictor`
================  ==========================================================
"""

from __future__ import annotations

import importlib
from typing import Any

from sgeval._validation import check_choice
from sgeval.errors import ConfigError
from sgeval.predictors.base import Predictor, predict_sequence
from sgeval.predictors.simple import LastValuePredictor, MeanPredictor

__all__ = [
    "PREDICTORS",
    "KRRPredictor",
    "LastValuePredictor",
    "MeanPredictor",
    "Predictor",
    "RLSPredictor",
    "SVRPredictor",
    "make_predictor",
    "predict_sequence",
]

# name -> (module, class); imported on demand so numba compiles only what is used.
PREDICTORS: dict[str, tuple[str, str]] = {
    "svr": ("sgeval.predictors.svr", "SVRPredictor"),
    "krr": ("sgeval.predictors.krr", "KRRPredictor"),
    "rls": ("sgeval.predictors.rls", "RLSPredictor"),
    "last": ("sgeval.predictors.simple", "LastValuePredictor"),
    "mean": ("sgeval.predictors.simple", "MeanPredictor"),
}


_LAZY = {"SVRPredictor": "svr", "KRRPredictor": "krr", "RLSPredictor": "rls"}


def __getattr__(name: str) -> Any:
    """``SVRPredictor``, ``KRRPredictor`` and ``RLSPredictor`` on first use (PEP 562), so
    that importing the package compiles no numba code."""
    if name in _LAZY:
        module, cls = PREDICTORS[_LAZY[name]]
        return getattr(importlib.import_module(module), cls)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_predictor(name: str, **options: Any) -> Any:
    """A new predictor chosen by name, with keyword options for its constructor.

    Example:
        >>> make_predictor("last")
        LastValuePredictor(initial=0.0)
    """
    check_choice("predictor", name, tuple(PREDICTORS))
    module, cls = PREDICTORS[name]
    return getattr(importlib.import_module(module), cls)(**options)


def check_predictor(obj: Any) -> Any:
    """Return ``obj`` if it has the three protocol methods, else raise :class:`ConfigError`."""
    protocol = ("reset", "predict_next", "update")
    missing = [m for m in protocol if not callable(getattr(obj, m, None))]
    if missing:
        raise ConfigError(
            f"predictor must be a name in {tuple(PREDICTORS)} or an object with reset(), "
            f"predict_next() and update(psi); got {type(obj).__name__} missing {missing}"
        )
    return obj
