"""What the compiled predictors (SVR, KRR, RLS) share: their arrays live in one
NamedTuple, ``_st``, whose ``hist`` and ``ints`` follow the layout of
:mod:`._numba.window` (``hist[:ints[I_HLEN]]`` the inputs held, oldest first;
``ints[I_N]`` the inputs seen since the reset): :class:`ArrayState`.  The predictors
that are all numba (KRR, RLS) also share the Python side of their compiled functions:
:class:`CompiledLoop`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar, NamedTuple

import numpy as np
from numpy.typing import NDArray

from sgeval.predictors._numba.window import I_HLEN, I_N

__all__ = ["ArrayState", "CompiledLoop", "JitFunctions"]


class JitFunctions(NamedTuple):
    """The numba functions of a compiled predictor, on its arrays ``st`` and settings
    ``pr``: each takes them as its NamedTuples or as plain tuples of their members, which
    :class:`CompiledLoop` passes (numba's dispatcher types a plain tuple in C and a
    NamedTuple in Python; the cost of each: docs/performance.md)."""

    forecast: Callable[[Any, Any], float]
    """``forecast(st, pr)``: the forecast of the next input."""
    push: Callable[[float, Any, Any], None]
    """``push(psi, st, pr)``: learn one input."""
    run: Callable[[Any, Any, Any, Any], None]
    """``run(psis, out, st, pr)``: ``out[j] = forecast(st, pr); push(psis[j], st, pr)``
    for each input, in one compiled loop."""


class ArrayState:
    """Mixin of a :class:`~sgeval.predictors.base.BasePredictor` whose arrays are ``_st``:
    ``n_inputs`` and the ``n_inputs``/``history`` entries of its state."""

    _st: Any

    @property
    def n_inputs(self) -> int:
        """Inputs seen since the last reset."""
        return int(self._st.ints[I_N])

    def _history(self) -> NDArray[np.float64]:
        """The inputs held, oldest first (a view)."""
        return self._st.hist[: int(self._st.ints[I_HLEN])]

    def _history_state(self) -> dict[str, Any]:
        """The state entries ``n_inputs`` and ``history`` (a copy)."""
        return {"n_inputs": self.n_inputs, "history": self._history().copy()}

    @staticmethod
    def _restore_history(st: Any, n: int, hist: NDArray[np.float64]) -> None:
        """Put a checked ``n_inputs`` and ``history`` into the fresh arrays ``st``."""
        st.hist[: hist.shape[0]] = hist
        st.ints[I_HLEN] = hist.shape[0]
        st.ints[I_N] = n


class CompiledLoop(ArrayState):
    """:class:`ArrayState` of a predictor that is all numba (KRR, RLS): ``_st`` and its
    settings ``_pr`` (a NamedTuple) are all its compiled functions read.

    A subclass provides ``_allocated()``, its zeroed arrays (no input seen), which
    ``reset()`` installs and ``_build_state`` fills, and ``_jit``, which give
    ``predict_next``, ``update`` and ``predict_sequence``.
    """

    _jit: ClassVar[JitFunctions]
    _pr: Any

    def _allocated(self) -> Any:
        raise NotImplementedError

    def reset(self) -> None:
        """Forget every input (called at the start of each action)."""
        self._st = self._allocated()

    def predict_next(self) -> float:
        """Forecast the next input from the inputs seen since the last reset."""
        return float(self._jit.forecast(tuple(self._st), tuple(self._pr)))

    def _learn(self, value: float) -> None:
        self._jit.push(value, tuple(self._st), tuple(self._pr))

    def _run(self, psis: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        self._jit.run(psis, out, tuple(self._st), tuple(self._pr))
