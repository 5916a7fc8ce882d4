"""Compiled recursions of one sensor's evaluation stream.

The recursions of Eqs. 2, 3, 8, 12 and 13 carry state from input to input, so
they cannot be vectorised; this kernel runs them for a whole chunk of inputs
in one compiled call. The closed-form indices (Eqs. 1, 4, 7, 9, 14-18) are then
applied to the returned arrays by the pure functions of :mod:`sgeval.formulas`.
Both ``SensorEvaluator.observe`` (a chunk of one input) and
``SensorEvaluator.evaluate_action`` (a whole action) go through here, so the
two paths share every operation.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

# Layout of the scalar state vector passed to and returned by the kernel.
S_DELTA = 0  # Eq. 3 habituation level
S_D = 1  # Eq. 8 no-change counter
S_PSI_PREV = 2  # previous input of the stream
S_HAS_PREV = 3  # 1.0 once the stream has an input
S_N = 4  # inputs so far in this action
S_SUM = 5  # running sum of (|)psi(|) in this action (Eq. 2)
S_COUNT = 6  # errors in the Eq. 12 window
S_HEAD = 7  # next write slot of the ring buffer
S_P_PREV = 8  # previous average prediction error
S_HAS_P = 9  # 1.0 once a P exists
N_STATE = 10


@njit(cache=True, nogil=True)  # released: batched evaluators run in threads
def stream_kernel(
    psis: FloatArray,
    f: FloatArray,
    state: FloatArray,
    window: FloatArray,
    absolute: bool,
    max_value: float,
    beta: float,
    gamma_t: float,
    tolerance: float,
    exponential: bool,
    decay: float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Run the recursions over a chunk; ``state`` and ``window`` are updated in place.

    Args:
        psis: shape ``(n,)`` inputs. f: shape ``(n,)`` forecasts made before each input.
        state: shape ``(N_STATE,)``, see the ``S_*`` indices. window: shape ``(b,)`` ring buffer.

    Returns:
        ``(D, mu, delta, d, dG)``, each of shape ``(n,)``.
    """
    n = psis.shape[0]
    b = window.shape[0]
    D = np.empty(n)
    mu = np.empty(n)
    delta = np.empty(n)
    dcount = np.empty(n)
    dG = np.empty(n)
    for j in range(n):
        psi = psis[j]
        err = psi - f[j]
        D[j] = err
        # Eq. 2: running mean of the action's inputs.
        state[S_N] += 1.0
        # The sensor saturates at +-max_value, which keeps delta below the maximum.
        sat = min(max(psi, -max_value), max_value)
        state[S_SUM] += abs(sat) if absolute else sat
        m = state[S_SUM] / state[S_N]
        mu[j] = m
        # Eq. 3: habituation.
        state[S_DELTA] = state[S_DELTA] + beta * (m - state[S_DELTA])
        delta[j] = state[S_DELTA]
        # Eq. 8: the first input of the stream counts as a change.
        if state[S_HAS_PREV] > 0.0 and abs(psi - state[S_PSI_PREV]) <= tolerance:
            state[S_D] = state[S_D] + 1.0
        else:
            state[S_D] = gamma_t * state[S_D]
        dcount[j] = state[S_D]
        state[S_PSI_PREV] = psi
        state[S_HAS_PREV] = 1.0
        # Eq. 12: weighted mean of the last b errors, newest weighted most.
        head = int(state[S_HEAD])
        window[head] = err
        head = (head + 1) % b
        state[S_HEAD] = head
        count = min(int(state[S_COUNT]) + 1, b)
        state[S_COUNT] = count
        num = 0.0
        den = 0.0
        for i in range(count):
            value = window[(head - count + i) % b]
            w = decay ** (count - 1 - i) if exponential else float(i + 1)
            num += w * value
            den += w
        p = num / den
        # Eq. 13: the change of P; 0 at the first error of the window.
        dG[j] = p - state[S_P_PREV] if state[S_HAS_P] > 0.0 else 0.0
        state[S_P_PREV] = p
        state[S_HAS_P] = 1.0
    return D, mu, delta, dcount, dG


@njit(cache=True, nogil=True)  # released: batched evaluators run in threads
def ema_continue(E: FloatArray, start: float, has_start: bool, gamma_e: float) -> FloatArray:
    """Eq. 10 with a fixed ``gamma_e``, continued from ``start``; the first
    evaluation of an action starts the average."""
    out = np.empty(E.shape[0])
    m = start
    for j in range(E.shape[0]):
        m = E[0] if j == 0 and not has_start else (1.0 - gamma_e) * m + gamma_e * E[j]
        out[j] = m
    return out
