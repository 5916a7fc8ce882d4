"""The predictor protocol used by :class:`~sgeval.SensorEvaluator`.

A predictor forecasts the next input of one sensor. The evaluator calls, for
every input ``psi`` of an action::

    f = predictor.predict_next()   # forecast before seeing psi
    predictor.update(psi)          # then learn from it

and ``reset()`` at the start of every action (the paper's protocol: the SVR is
trained only on the current action's inputs).

A predictor may also offer ``predict_sequence(psis)``: the forecasts it would
make for ``psis`` one after the other, updating itself as it goes, returned in
one call. :func:`predict_sequence` uses it when present (compiled fast paths)
and falls back to the loop otherwise.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_inputs

__all__ = ["Predictor", "predict_sequence"]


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
