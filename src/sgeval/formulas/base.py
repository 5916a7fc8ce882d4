"""Equations of the base SGE method (the paper's "previous method"), Eqs. 1-11.

Every function is pure and vectorised: it takes scalars or arrays that
broadcast and returns a float64 array (a 0-d array for scalar input). None of
them emits an overflow or invalid-value warning for finite input.

Data arguments must be finite real numbers whose shapes broadcast; anything else
raises :class:`~sgeval.errors.InputError` naming the argument. The functions that
accumulate (Eqs. 2, 3 and 10 over a sequence) also require ``|x| <= MAX_DATA``
(``1e150``, see :mod:`sgeval._validation`), so that no sum can reach ``inf - inf``.
No function returns NaN for valid input.
"""

from __future__ import annotations

import math
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import expit

from sgeval._validation import (
    MAX_DATA,
    as_bounded_array,
    broadcast_shape,
    check_choice,
    check_finite_scalar,
    check_interval,
    check_positive,
    check_probability,
)
from sgeval.errors import ConfigError, InputError

__all__ = [
    "action_mean",
    "evaluation_mean",
    "evaluation_mean_step",
    "habituation",
    "habituation_step",
    "integrate",
    "magnitude",
    "no_change_count_step",
    "predictability",
    "prediction_error",
    "reward",
    "time_variation",
]

FloatArray = NDArray[np.float64]
#: Ambiguity A6: the two readings of Eq. 1.
MagnitudeForm = Literal["divide", "multiply"]


def _f64(x: ArrayLike, name: str, *, min_ndim: int = 0, bound: float = math.inf) -> FloatArray:
    return as_bounded_array(name, x, min_ndim=min_ndim, bound=bound)


def magnitude(
    mu: ArrayLike,
    delta: ArrayLike,
    *,
    max_value: float = 10.0,
    N: float = 0.08,
    form: MagnitudeForm = "divide",
) -> FloatArray:
    """Eq. 1: evaluation of the magnitude of the input, ``ES`` in [0, 1].

    ``ES = 1 / (1 + exp((mu - (max + delta) / 2) / (N * (max - delta))))``: a
    sigmoid that falls as the action's mean input ``mu`` rises past the
    midpoint between the habituation level ``delta`` and the sensor maximum.

    Args:
        mu: mean input of the current action (Eq. 2), any shape.
        delta: habituation level (Eq. 3), broadcastable with ``mu``; must be <= ``max_value``
            (at ``delta == max_value`` the sigmoid's limit, a step at ``mu = max``, is used).
        max_value: the sensor's maximum (10 m/s^2 for the paper's accelerometer).
        N: steepness constant (> 0).
        form: ambiguity A6. ``"divide"`` (default) divides by ``N * (max - delta)``,
            ``"multiply"`` multiplies by it (a shallow sigmoid).

    Returns:
        ``ES`` with the broadcast shape of ``mu`` and ``delta``.

    Example:
        >>> round(float(magnitude(0.25, 5.0)), 4)
        1.0
        >>> float(magnitude(7.5, 5.0))
        0.5
    """
    max_value = check_finite_scalar("max_value", max_value)
    N = check_positive("N", N)
    check_choice("form", form, get_args(MagnitudeForm))
    mu_a, delta_a = _f64(mu, "mu"), _f64(delta, "delta")
    broadcast_shape(mu=mu_a, delta=delta_a)
    if np.any(delta_a > max_value):
        raise ConfigError(
            f"max_value must not be below delta, got max_value={max_value!r} and delta up to "
            f"{float(np.max(delta_a))!r}"
        )
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        width = N * (max_value - delta_a)
        centre = (max_value + delta_a) / 2.0
        offset = mu_a - centre
        if form == "divide":
            # delta == max is the limit of a step at mu = max.
            safe = np.where(width > 0, width, 1.0)
            x = np.where(width > 0, offset / safe, np.sign(offset) * np.inf)
        else:
            x = offset * width
        # inf - inf or inf * 0 from huge finite constants: take the sigmoid's midpoint.
        x = np.where(np.isnan(x), 0.0, x)
    return np.asarray(expit(-x), dtype=np.float64)


def action_mean(psis: ArrayLike, *, absolute: bool = True) -> FloatArray:
    """Eq. 2: the running mean of the action's inputs, ``mu(n)`` for every ``n``.

    Args:
        psis: shape ``(..., n)``, the inputs of one action in arrival order.
        absolute: ambiguity A5. ``True`` (default) averages ``|psi|``, a magnitude;
            ``False`` averages the signed input as the paper writes it.

    Returns:
        shape ``(..., n)``: element ``j`` is the mean of the first ``j + 1`` inputs.

    Example:
        >>> action_mean([1.0, -3.0]).tolist()
        [1.0, 2.0]
    """
    x = _f64(psis, "psis", min_ndim=1, bound=MAX_DATA)
    if not isinstance(absolute, bool | np.bool_):
        raise ConfigError(f"absolute must be a bool, got {absolute!r:.80}")
    if absolute:
        x = np.abs(x)
    count = np.arange(1, x.shape[-1] + 1, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.cumsum(x, axis=-1) / count
    return np.asarray(np.clip(out, -np.finfo(np.float64).max, np.finfo(np.float64).max))


def habituation_step(delta_prev: ArrayLike, mu: ArrayLike, *, beta: float = 0.001) -> FloatArray:
    """Eq. 3, one step: ``delta(n) = delta(n-1) + beta * (mu(n) - delta(n-1))``.

    Example:
        >>> float(habituation_step(5.0, 1.0, beta=0.5))
        3.0
    """
    beta = check_probability("beta", beta)
    d, m = _f64(delta_prev, "delta_prev", bound=MAX_DATA), _f64(mu, "mu", bound=MAX_DATA)
    broadcast_shape(delta_prev=d, mu=m)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.asarray(d + beta * (m - d), dtype=np.float64)


def habituation(mu: ArrayLike, *, delta0: float = 5.0, beta: float = 0.001) -> FloatArray:
    """Eq. 3 over a sequence: ``delta(n)`` for every element of ``mu`` (shape ``(n,)``),
    starting from ``delta(0) = delta0``.

    Example:
        >>> habituation([1.0, 1.0], delta0=5.0, beta=0.5).tolist()
        [3.0, 2.0]
    """
    beta = check_probability("beta", beta)
    mu_a = _f64(mu, "mu", min_ndim=1, bound=MAX_DATA)
    if mu_a.ndim != 1:
        raise InputError(f"mu must have shape (n,), got shape {mu_a.shape}")
    out = np.empty(mu_a.shape, dtype=np.float64)
    d = float(_f64(check_finite_scalar("delta0", delta0), "delta0", bound=MAX_DATA))
    for j, m in enumerate(mu_a):
        d = d + beta * (float(m) - d)
        out[j] = d
    return out


def predictability(D: ArrayLike, *, S: float = 20.0) -> FloatArray:
    """Eq. 4: evaluation of predictability, ``EP = exp(-D^2 / S)`` in [0, 1].

    Args:
        D: signed prediction error (Eq. 5), any shape.
        S: width (> 0).

    Example:
        >>> float(predictability(0.0))
        1.0
        >>> round(float(predictability(2.0, S=4.0)), 6)
        0.367879
    """
    S = check_positive("S", S)
    d = _f64(D, "D")
    with np.errstate(over="ignore"):
        return np.asarray(np.exp(-(d * d) / S), dtype=np.float64)


def prediction_error(psi: ArrayLike, f: ArrayLike) -> FloatArray:
    """Eq. 5: the signed prediction error ``D = psi - f``.

    Example:
        >>> float(prediction_error(1.5, 0.5))
        1.0
    """
    p, fa = _f64(psi, "psi"), _f64(f, "f")
    broadcast_shape(psi=p, f=fa)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.asarray(p - fa, dtype=np.float64)


def time_variation(d: ArrayLike, *, k: float = 250.0) -> FloatArray:
    """Eq. 7: evaluation of time variation, ``ET = exp(-d / k)`` in [0, 1].

    Args:
        d: the no-change counter of Eq. 8 (>= 0), any shape.
        k: time constant (> 0).

    Example:
        >>> float(time_variation(0.0))
        1.0
    """
    k = check_positive("k", k)
    arr = _f64(d, "d")
    if np.any(arr < 0):
        raise InputError(f"d must be >= 0, got a value {float(np.min(arr))!r}")
    with np.errstate(over="ignore", under="ignore"):
        return np.asarray(np.exp(-arr / k), dtype=np.float64)


def no_change_count_step(
    d_prev: ArrayLike,
    psi_prev: ArrayLike,
    psi: ArrayLike,
    *,
    gamma_t: float = 0.99,
    tolerance: float = 0.0,
) -> FloatArray:
    """Eq. 8, one step of the no-change counter.

    ``d(n) = gamma_t * d(n-1)`` if the input changed, ``d(n-1) + 1`` if it did not.
    "Did not change" means ``|psi - psi_prev| <= tolerance`` (ambiguity A13; the
    default 0 is exact equality).

    Example:
        >>> no_change_count_step([2.0, 2.0], [1.0, 1.0], [1.0, 3.0], gamma_t=0.5).tolist()
        [3.0, 1.0]
    """
    gamma_t = check_probability("gamma_t", gamma_t)
    tolerance = check_positive("tolerance", tolerance, allow_zero=True)
    d, p_prev, p = _f64(d_prev, "d_prev"), _f64(psi_prev, "psi_prev"), _f64(psi, "psi")
    broadcast_shape(d_prev=d, psi_prev=p_prev, psi=p)
    with np.errstate(over="ignore", invalid="ignore"):
        same = np.abs(p - p_prev) <= tolerance
    return np.asarray(np.where(same, d + 1.0, gamma_t * d), dtype=np.float64)


def integrate(ES: ArrayLike, EP: ArrayLike, ET: ArrayLike) -> FloatArray:
    """Eq. 9: the sensor evaluation ``E``, the geometric mean of the three perspectives.

    The cube root is NumPy's ``cbrt``, which is within an ulp of the exact root but not
    always exact, even for an exact cube: it depends on the CPU (``cbrt(0.125)`` is
    ``0.5 - 2^-54`` on an AMD EPYC, 0.5 on the Intel machine this was first run on).

    Example:
        >>> round(float(integrate(1.0, 0.125, 1.0)), 12)
        0.5
    """
    es, ep, et = _f64(ES, "ES"), _f64(EP, "EP"), _f64(ET, "ET")
    broadcast_shape(ES=es, EP=ep, ET=et)
    with np.errstate(over="ignore", invalid="ignore"):
        prod = es * ep * et
        # inf * 0 from two huge factors and a zero: the product is 0
        prod = np.where(np.isnan(prod), 0.0, prod)
    return np.asarray(np.cbrt(prod), dtype=np.float64)


def evaluation_mean_step(mu_E: ArrayLike, E: ArrayLike, *, gamma_e: float) -> FloatArray:
    """Eq. 10, one step: ``mu_E <- (1 - gamma_e) * mu_E + gamma_e * E``.

    Example:
        >>> float(evaluation_mean_step(1.0, 0.0, gamma_e=0.25))
        0.75
    """
    gamma_e = check_probability("gamma_e", gamma_e)
    m, e = _f64(mu_E, "mu_E"), _f64(E, "E")
    broadcast_shape(mu_E=m, E=e)
    return np.asarray((1.0 - gamma_e) * m + gamma_e * e, dtype=np.float64)


def evaluation_mean(E: ArrayLike, *, gamma_e: float | None = None) -> FloatArray:
    """Eq. 10 over one action: ``mu_E`` after each evaluation (shape ``(n,)`` in, ``(n,)`` out).

    Ambiguity A10: with ``gamma_e=None`` (default) ``mu_E`` is the plain mean of the
    action's evaluations so far (``gamma_e = 1/n`` at the n-th input); a float gives
    a fixed exponential average started at the first evaluation.

    Example:
        >>> evaluation_mean([1.0, 0.0, 0.5]).tolist()
        [1.0, 0.5, 0.5]
    """
    e = _f64(E, "E", min_ndim=1, bound=MAX_DATA)
    if e.ndim != 1:
        raise InputError(f"E must have shape (n,), got shape {e.shape}")
    if gamma_e is None:
        return action_mean(e, absolute=False)
    gamma_e = check_interval("gamma_e", gamma_e, 0.0, 1.0, low_open=True)
    out = np.empty_like(e)
    m = 0.0
    for j, value in enumerate(e):
        m = float(value) if j == 0 else (1.0 - gamma_e) * m + gamma_e * float(value)
        out[j] = m
    return out


def reward(mu_E: ArrayLike) -> FloatArray:
    """Eq. 11: the action's reward ``R = 2 * mu_E - 1`` in [-1, 1].

    Example:
        >>> float(reward(0.75))
        0.5
    """
    m = _f64(mu_E, "mu_E")
    with np.errstate(over="ignore"):  # inf at worst, for huge finite input
        return np.asarray(2.0 * m - 1.0, dtype=np.float64)
