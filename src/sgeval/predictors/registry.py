"""Choosing a predictor by name, and the names of the SVR engines (no numba imported)."""

from __future__ import annotations

import importlib
from typing import Any

from sgeval._validation import check_choice
from sgeval.errors import ConfigError

__all__ = ["ENGINES", "PREDICTORS", "check_predictor", "make_predictor", "predictor_class"]

#: Engines of :class:`~sgeval.predictors.svr.SVRPredictor`: ``"exact"`` (the default, a
#: bit-exact numba port of libsvm), ``"fast"`` (warm-started) and ``"sklearn"`` (the
#: reference, slow).
ENGINES: tuple[str, ...] = ("exact", "fast", "sklearn")

#: name -> (module, class); imported on demand so that numba compiles only what is used.
PREDICTORS: dict[str, tuple[str, str]] = {
    "svr": ("sgeval.predictors.svr", "SVRPredictor"),
    "krr": ("sgeval.predictors.krr", "KRRPredictor"),
    "rls": ("sgeval.predictors.rls", "RLSPredictor"),
    "last": ("sgeval.predictors.simple", "LastValuePredictor"),
    "mean": ("sgeval.predictors.simple", "MeanPredictor"),
}


def predictor_class(name: str) -> Any:
    """The class registered under ``name`` (imported on first use).

    Raises:
        ConfigError: ``name`` is not in :data:`PREDICTORS`.
    """
    check_choice("predictor", name, tuple(PREDICTORS))
    module, cls = PREDICTORS[name]
    return getattr(importlib.import_module(module), cls)


def make_predictor(name: str, **options: Any) -> Any:
    """A new predictor chosen by name, with keyword options for its constructor.

    Example:
        >>> make_predictor("last")
        LastValuePredictor(initial=0.0)
    """
    return predictor_class(name)(**options)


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
