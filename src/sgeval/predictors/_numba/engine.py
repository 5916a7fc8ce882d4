"""The per-input protocol of both numba engines: forecast (cached per state) and run.

:func:`forecast` is the SVR's forecast of the next input for the current state: the A9
mean while there are fewer than ``min_samples`` pairs, else a fit on the pairs
(:func:`.libsvm.fit` for the exact engine, :func:`.warm.fit` for the fast one) evaluated
at the query point.  :func:`run` is ``out[j] = forecast(); push(psis[j])`` for a whole
sequence in one compiled call (and without the GIL), and :func:`learn` pushes one input.
These are what Python calls; each takes the state either as the NamedTuples of
:mod:`.window` or as plain tuples of their members, which numba types faster
(:func:`.window.as_state`).  Both work on borrowed views of the state
(:func:`.borrow.borrowed`), so the compiled code does no reference counting; the
arithmetic is the same.
"""

from __future__ import annotations

from typing import Any

from numba import njit

from sgeval.predictors._numba import libsvm, warm
from sgeval.predictors._numba.borrow import borrowed
from sgeval.predictors._numba.window import (
    F_FORECAST,
    I_CACHED,
    I_NP,
    Params,
    Scratch,
    State,
    as_params,
    as_scratch,
    as_state,
    fallback_mean,
    push,
    query_point,
    scale_gamma,
)

__all__ = ["forecast", "learn", "run"]


@njit(cache=True, error_model="numpy")
def forecast(st: Any, sc: Any, pr: Any) -> float:
    """Forecast of the next input (cached until the next :func:`.window.push`).

    ``pr.gamma <= 0`` selects scikit-learn's ``"scale"`` rule.  ``st``, ``sc`` and
    ``pr`` are the :class:`.window.State`, :class:`.window.Scratch` and
    :class:`.window.Params` or plain tuples of their members (:func:`.window.as_state`),
    as for every entry point here.
    """
    return _forecast(borrowed(as_state(st)), borrowed(as_scratch(sc)), as_params(pr))


@njit(cache=True, error_model="numpy")
def learn(st: Any, pr: Any, psi: float) -> None:
    """:func:`.window.push` of one input (the step-by-step path)."""
    push(as_state(st), as_params(pr), psi)


@njit(cache=True, error_model="numpy", inline="always")
def _forecast(st: State, sc: Scratch, pr: Params) -> float:
    """:func:`forecast` on views that are already borrowed."""
    if st.ints[I_CACHED] == 1:
        return st.fl[F_FORECAST]
    n = st.ints[I_NP]
    if n < pr.min_samples:
        f = fallback_mean(st.hist, st.ints)
    else:
        g = pr.gamma if pr.gamma > 0.0 else scale_gamma(st.PX, n, sc.v0, sc.v1)
        rho = libsvm.fit(st, sc, pr, n, g) if pr.exact else warm.fit(st, sc, pr, n, g)
        q = sc.v0[: st.PX.shape[1]]
        query_point(st.hist, st.ints, q, pr.time_features)
        f = (
            libsvm.predict(st, sc, q, n, g, rho, pr.dot_fused)
            if pr.exact
            else warm.predict(st, sc, q, n, g, rho)
        )
    st.fl[F_FORECAST] = f
    st.ints[I_CACHED] = 1
    return f


@njit(cache=True, error_model="numpy", nogil=True)
def run(psis: Any, out: Any, state: Any, scratch: Any, params: Any) -> None:
    """``out[j] = forecast(); push(psis[j])`` for every input, in one compiled loop."""
    st = borrowed(as_state(state))
    sc = borrowed(as_scratch(scratch))
    pr = as_params(params)
    for j in range(psis.shape[0]):
        out[j] = _forecast(st, sc, pr)
        push(st, pr, psis[j])
