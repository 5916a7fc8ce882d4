"""Compiled recursions of one sensor's evaluation stream, and its closed-form indices.

The recursions of Eqs. 2, 3, 8, 12 and 13 carry state from input to input, so
they cannot be vectorised; :func:`stream_kernel` runs them for a whole chunk of
inputs in one compiled call without the GIL, and also forms the arguments of the
closed forms' ``exp``/``expit`` (:func:`index_args`). :func:`closed_form` then
finishes the indices (Eqs. 1, 4, 7, 9, 14-18): the same IEEE operations as
:mod:`sgeval.formulas`, in the same order, so the same bits, without their argument
checks, which the kernel's arrays pass by construction. ``exp``, ``expit`` and
``cbrt`` stay the formulas' NumPy/SciPy calls: a compiled ``exp`` need not give
NumPy's SIMD bits. Per action that is a handful of Python-level calls instead of
the formulas' few dozen checked ones (the Python part holds the GIL, which caps
:class:`~sgeval.evaluators.BatchedSensorEvaluator`'s threads).
Both ``SensorEvaluator.observe`` (a chunk of one input) and
``SensorEvaluator.evaluate_action`` (a whole action) go through here, so the
two paths share every operation."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.special import expit

from sgeval.evaluators.constants import (
    CommonConstants,
    PreviousConstants,
    ProposedConstants,
    PrototypeConstants,
)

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


# Layout of the kernel's constants vector (kernel_params).
P_ABSOLUTE = 0  # 1.0: Eq. 2 averages |psi| (A5)
P_MAX = 1  # the sensor's maximum
P_BETA = 2  # Eq. 3 habituation rate
P_GAMMA_T = 3  # Eq. 8 decay of the no-change counter
P_TOLERANCE = 4  # Eq. 8 no-change tolerance (A13)
P_EXPONENTIAL = 5  # 1.0: exponential error weights in Eq. 12 (A3)
P_DECAY = 6  # their decay
N_PARAMS = 7


def kernel_params(c: CommonConstants) -> FloatArray:
    """The constants :func:`stream_kernel` reads, as one vector (``P_*`` layout)."""
    out = np.empty(N_PARAMS, dtype=np.float64)
    out[P_ABSOLUTE] = 1.0 if c.magnitude_input == "abs" else 0.0
    out[P_MAX] = c.max_value
    out[P_BETA] = c.beta
    out[P_GAMMA_T] = c.gamma_t
    out[P_TOLERANCE] = c.no_change_tolerance
    out[P_EXPONENTIAL] = 0.0
    out[P_DECAY] = 1.0
    if isinstance(c, ProposedConstants):
        out[P_EXPONENTIAL] = 1.0 if c.error_weights == "exponential" else 0.0
        out[P_DECAY] = c.error_decay
    return out


@njit(cache=True)  # a few operations: holding the GIL costs less than handing it over
def first_unbounded(values: FloatArray, bound: float) -> int:
    """Index of the first entry not within ``+-bound`` (NaN included), or -1."""
    for j in range(values.shape[0]):
        if not abs(values[j]) <= bound:
            return j
    return -1


@njit(cache=True, nogil=True)  # released: batched evaluators run in threads
def stream_kernel(
    psis: FloatArray,
    f: FloatArray,
    state: FloatArray,
    window: FloatArray,
    params: FloatArray,
    q: FloatArray,
) -> tuple[FloatArray, FloatArray, tuple[FloatArray, ...]]:
    """Run the recursions over a chunk; ``state`` and ``window`` are updated in place.

    Args:
        psis: shape ``(n,)`` inputs. f: shape ``(n,)`` forecasts made before each input.
        state: shape ``(N_STATE,)``, see the ``S_*`` indices. window: shape ``(b,)`` ring buffer.
        params: shape ``(N_PARAMS,)``, :func:`kernel_params`.
        q: shape ``(N_INDEX_PARAMS,)``, :func:`index_params`.

    Returns:
        ``(D, dG, args)``: ``D`` and ``dG`` of shape ``(n,)`` and ``args``, what
        :func:`index_args` makes of ``(D, mu, delta, d, dG)`` for :func:`closed_form`.
    """
    absolute = params[P_ABSOLUTE] > 0.0
    max_value = params[P_MAX]
    beta = params[P_BETA]
    gamma_t = params[P_GAMMA_T]
    tolerance = params[P_TOLERANCE]
    exponential = params[P_EXPONENTIAL] > 0.0
    decay = params[P_DECAY]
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
        slot = head - count  # the oldest error's slot, (head - count) mod b
        if slot < 0:
            slot += b
        for i in range(count):
            value = window[slot]
            slot = slot + 1 if slot + 1 < b else 0
            w = decay ** (count - 1 - i) if exponential else float(i + 1)
            num += w * value
            den += w
        p = num / den
        # Eq. 13: the change of P; 0 at the first error of the window.
        dG[j] = p - state[S_P_PREV] if state[S_HAS_P] > 0.0 else 0.0
        state[S_P_PREV] = p
        state[S_HAS_P] = 1.0
    return D, dG, index_args(D, mu, delta, dcount, dG, q)


@njit(cache=True)
def running_sum(start: float, values: FloatArray) -> float:
    """``start + values[0] + values[1] + ...``, added left to right (as ``np.cumsum``)."""
    total = start
    for j in range(values.shape[0]):
        total += values[j]
    return total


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


# Layout of the closed-form constants vector (index_params).
Q_METHOD = 0  # M_PREVIOUS, M_PROTOTYPE or M_PROPOSED
Q_MAX = 1  # Eq. 1: max_value
Q_N = 2  # Eq. 1: N
Q_DIVIDE = 3  # 1.0: Eq. 1 divides by N (max - delta) (A6)
Q_K = 4  # Eq. 7: k
Q_S = 5  # Eq. 4: S (previous)
Q_PC = 6  # Eqs. 17-18: pC, mC, pF, mF (prototype)
Q_MC = 7
Q_PF = 8  # also Eq. 15's pF (proposed)
Q_MF = 9
Q_SQUARED = 10  # 1.0: Eq. 17 divides by 2 mC^2 (A16)
Q_PC1 = 11  # Eq. 14: pC1, mC1, pC2, mC2 (proposed)
Q_MC1 = 12
Q_PC2 = 13
Q_MC2 = 14
Q_MF1 = 15  # Eq. 15: mF1, mF2
Q_MF2 = 16
Q_FEAR = 17  # FEAR_MULTIPLICATIVE, FEAR_ADDITIVE or FEAR_LITERAL (A1)
N_INDEX_PARAMS = 18
M_PREVIOUS, M_PROTOTYPE, M_PROPOSED = 0.0, 1.0, 2.0
FEAR_MULTIPLICATIVE, FEAR_ADDITIVE, FEAR_LITERAL = 0.0, 1.0, 2.0
_FEAR_FORMS = {"multiplicative": FEAR_MULTIPLICATIVE, "additive": FEAR_ADDITIVE}


def index_params(c: CommonConstants) -> FloatArray:
    """The constants :func:`closed_form` reads, as one vector (``Q_*`` layout)."""
    q = np.zeros(N_INDEX_PARAMS, dtype=np.float64)
    q[Q_MAX], q[Q_N], q[Q_K] = c.max_value, c.N, c.k
    q[Q_DIVIDE] = 1.0 if c.magnitude_form == "divide" else 0.0
    if isinstance(c, PreviousConstants):
        q[Q_METHOD], q[Q_S] = M_PREVIOUS, c.S
    elif isinstance(c, PrototypeConstants):
        q[Q_METHOD] = M_PROTOTYPE
        q[Q_PC], q[Q_MC], q[Q_PF], q[Q_MF] = c.pC, c.mC, c.pF, c.mF
        q[Q_SQUARED] = 1.0 if c.curiosity_denominator == "2mC^2" else 0.0
    else:
        assert isinstance(c, ProposedConstants)  # narrows the type for mypy
        q[Q_METHOD] = M_PROPOSED
        q[Q_PC1], q[Q_MC1], q[Q_PC2], q[Q_MC2] = c.pC1, c.mC1, c.pC2, c.mC2
        q[Q_PF], q[Q_MF1], q[Q_MF2] = c.pF, c.mF1, c.mF2
        q[Q_FEAR] = _FEAR_FORMS.get(c.fear_form, FEAR_LITERAL)
    return q


def closed_form(D: FloatArray, dG: Any, args: tuple[Any, ...], q: FloatArray) -> tuple[Any, ...]:
    """``(dG, ES, EP, ET, EC, EF, E)`` from ``D``, ``dG`` and ``args``, the result of
    :func:`index_args` on the kernel's arrays, for the constants ``q`` (:func:`index_params`).

    Equal bit for bit to ``F.magnitude``, ``F.time_variation``, ``F.predictability``,
    ``F.curiosity_prototype``/``F.fear_prototype`` or ``F.curiosity``/``F.fear``, then
    ``F.predictability_from_curiosity_fear`` and ``F.integrate`` with the same constants
    (``tests/evaluators/test_closed_form.py``): the additions, products and quotients
    are the same IEEE operations in the same order, compiled (:func:`index_args`,
    :func:`combine`), and ``exp``, ``expit`` and ``cbrt`` are the formulas' own NumPy
    and SciPy calls, elementwise, each on one contiguous array that holds all of the
    action's arguments of that function (a compiled ``exp`` need not give NumPy's SIMD
    bits). ``dG`` (and ``EC``, ``EF``) are NaN where the method has none; ``ES`` and
    ``ET`` are rows of those arrays.
    """
    method = q[Q_METHOD]
    sig_args, exp_args = args
    with np.errstate(all="ignore"):  # the formulas' own errstates, taken together
        S = expit(sig_args)
        X = np.exp(exp_args)
        EC, EF, EP, prod = combine(S, X, q)
        E = np.cbrt(prod)
    if method != M_PROPOSED:
        dG = np.full_like(D, np.nan)  # only the proposed method uses the error trend
        if method == M_PREVIOUS:
            EC = EF = np.full_like(D, np.nan)
    return dG, S[0], EP, X[0], EC, EF, E


@njit(cache=True, error_model="numpy")  # called inside stream_kernel, without the GIL
def index_args(
    D: FloatArray, mu: FloatArray, delta: FloatArray, d: FloatArray, dG: Any, q: FloatArray
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The arguments of the closed forms' ``expit`` and ``exp``, as two arrays of shape
    ``(rows, n)``: ``(sig, ex)``.  ``ES = expit(sig[0])`` (Eq. 1, ``sig[0] = -x``) and
    ``ET = exp(ex[0])`` (Eq. 7, ``ex[0] = -d / k``); then, by method, previous
    ``EP = exp(ex[1])`` (Eq. 4); prototype ``EC = exp(ex[1])``, ``EF = expit(sig[1])``
    (Eqs. 17-18); proposed the two bumps of Eq. 14 ``exp(ex[1])``, ``exp(ex[2])`` and
    the two factors of Eq. 15 ``exp(ex[3])``, ``exp(ex[4])``.  One array per function
    makes one NumPy call per function (:func:`closed_form`).

    Inputs are not checked: they are the kernel's finite 1-D arrays of one shape,
    ``delta <= max_value`` (the kernel saturates inputs at ``+-max_value``), ``d >= 0``."""
    n = D.shape[0]
    method = q[Q_METHOD]
    max_value, N, k = q[Q_MAX], q[Q_N], q[Q_K]
    divide = q[Q_DIVIDE] > 0.0
    sig = np.empty((2 if method == M_PROTOTYPE else 1, n))
    ex = np.empty((5 if method == M_PROPOSED else 2, n))
    for j in range(n):
        # Eq. 1; at delta == max (width 0) the limit of a step at mu = max
        width = N * (max_value - delta[j])
        centre = (max_value + delta[j]) / 2.0
        offset = mu[j] - centre
        if not divide:
            x = offset * width
        elif width > 0:
            x = offset / width
        else:
            x = np.sign(offset) * np.inf
        if np.isnan(x):  # inf - inf or inf * 0: the sigmoid's midpoint
            x = 0.0
        sig[0, j] = -x
        ex[0, j] = -d[j] / k
        e = D[j]
        if method == M_PREVIOUS:
            ex[1, j] = -(e * e) / q[Q_S]
        elif method == M_PROTOTYPE:
            if q[Q_SQUARED] > 0.0:
                t = (abs(e) - q[Q_PC]) / q[Q_MC]
                ex[1, j] = -0.5 * t * t
            else:
                t = abs(e) - q[Q_PC]
                ex[1, j] = -(t * t) / q[Q_MC]
            sig[1, j] = -(q[Q_MF] * (abs(e) - q[Q_PF]))
        else:
            g = dG[j]
            t = (abs(e) - q[Q_PC1]) / q[Q_MC1]
            ex[1, j] = -0.5 * t * t
            t = (abs(g) - q[Q_PC2]) / q[Q_MC2]
            ex[2, j] = -0.5 * t * t
            diff2 = (e - g) * (e - g)
            sum2 = (e + g) * (e + g)
            if q[Q_FEAR] == FEAR_ADDITIVE:
                ex[3, j] = -(diff2 + sum2) / q[Q_MF1]
            else:
                ex[3, j] = -diff2 / q[Q_MF1]
            ex[4, j] = -sum2 / q[Q_MF2]
    return sig, ex


@njit(cache=True, error_model="numpy")  # a few operations: keeps the GIL (no hand-over)
def combine(
    S: FloatArray, X: FloatArray, q: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(EC, EF, EP, ES EP ET)`` from ``S = expit(sig)`` and ``X = exp(ex)`` of
    :func:`index_args`' arguments (Eqs. 14-16, the product of Eq. 9, 0 where it is NaN);
    EC and EF are empty for the previous method, whose ``EP`` is ``X[1]``."""
    n = S.shape[1]
    method = q[Q_METHOD]
    m = n if method != M_PREVIOUS else 0
    EC = np.empty(m)
    EF = np.empty(m)
    EP = np.empty(n)
    prod = np.empty(n)
    pF = q[Q_PF]
    for j in range(n):
        if method == M_PREVIOUS:
            ep = X[1, j]
        else:
            if method == M_PROTOTYPE:
                ec, ef = X[1, j], S[1, j]
            else:
                ec = 0.5 * X[1, j] + 0.5 * X[2, j]
                if q[Q_FEAR] == FEAR_MULTIPLICATIVE:
                    ef = (pF * X[3, j] + (1.0 - pF)) * X[4, j]
                else:
                    ef = pF * X[3, j] + (1.0 - pF) * X[4, j]
            EC[j] = ec
            EF[j] = ef
            ep = 0.5 * (ec + ef)
        EP[j] = ep
        p = S[0, j] * ep * X[0, j]
        prod[j] = 0.0 if np.isnan(p) else p  # inf * 0 from two huge factors and a zero
    return EC, EF, EP, prod
