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

The protocol and the template every built-in predictor follows are in
:mod:`sgeval.predictors.base`; :data:`ENGINES` names the SVR's engines.
"""

from __future__ import annotations

import importlib
from typing import Any

from sgeval.predictors.base import BasePredictor, Predictor, StatefulPredictor, predict_sequence
from sgeval.predictors.registry import ENGINES, PREDICTORS, check_predictor, make_predictor
from sgeval.predictors.simple import LastValuePredictor, MeanPredictor

__all__ = [
    "ENGINES",
    "PREDICTORS",
    "BasePredictor",
    "KRRPredictor",
    "LastValuePredictor",
    "MeanPredictor",
    "Predictor",
    "RLSPredictor",
    "SVRPredictor",
    "StatefulPredictor",
    "check_predictor",
    "make_predictor",
    "predict_sequence",
]

_LAZY = {"SVRPredictor": "svr", "KRRPredictor": "krr", "RLSPredictor": "rls"}


def __getattr__(name: str) -> Any:
    """``SVRPredictor``, ``KRRPredictor`` and ``RLSPredictor`` on first use (PEP 562), so
    that importing the package compiles no numba code."""
    if name in _LAZY:
        module, cls = PREDICTORS[_LAZY[name]]
        return getattr(importlib.import_module(module), cls)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
