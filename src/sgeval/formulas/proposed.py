"""Equations of the proposed method: curiosity and fear from the prediction error
and its trend, Eqs. 12-16.

All functions are pure and vectorised and emit no warnings for finite input. Data
arguments are validated as in :mod:`sgeval.formulas.base` (finite and broadcastable,
and within ``+-MAX_DATA`` for the weighted mean of Eq. 12; else
:class:`~sgeval.errors.InputError`).
"""

from __future__ import annotations

import math
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike

from sgeval._validation import (
    MAX_DATA,
    as_bounded_array,
    broadcast_shape,
    check_choice,
    check_finite_scalar,
    check_int,
    check_interval,
    check_positive,
    check_probability,
)
from sgeval.errors import InputError
from sgeval.formulas.base import FloatArray

__all__ = [
    "average_prediction_error",
    "curiosity",
    "error_weights",
    "fear",
    "predictability_from_curiosity_fear",
    "prediction_error_change",
]

WeightScheme = Literal["linear", "exponential"]
FearForm = Literal["multiplicative", "additive", "literal"]

#: Longest error window :func:`error_weights` builds (the paper's ``b`` is 50).
MAX_WINDOW = 1_000_000


def error_weights(m: int, *, scheme: WeightScheme = "linear", decay: float = 0.9) -> FloatArray:
    """Weights ``w_1..w_m`` of Eq. 12, oldest error first, newest weighted most.

    Ambiguity A3: ``"linear"`` (default) gives ``w_j = j``; ``"exponential"`` gives
    ``w_j = decay ** (m - j)`` with ``decay`` in (0, 1].

    Example:
        >>> error_weights(3).tolist()
        [1.0, 2.0, 3.0]
        >>> error_weights(3, scheme="exponential", decay=0.5).tolist()
        [0.25, 0.5, 1.0]
    """
    m = check_int("m", m, minimum=1, maximum=MAX_WINDOW)
    check_choice("scheme", scheme, get_args(WeightScheme))
    if scheme == "linear":
        return np.arange(1, m + 1, dtype=np.float64)
    decay = check_interval("decay", decay, 0.0, 1.0, low_open=True)
    return np.asarray(decay ** np.arange(m - 1, -1, -1, dtype=np.float64), dtype=np.float64)


def average_prediction_error(
    errors: ArrayLike, *, scheme: WeightScheme = "linear", decay: float = 0.9
) -> FloatArray:
    """Eq. 12: the average prediction error ``P``, a weighted mean of the last errors.

    Args:
        errors: shape ``(..., m)``, the last ``m <= b`` signed errors, oldest first.
        scheme: weights of Eq. 12 (ambiguity A3), see :func:`error_weights`.
        decay: decay of the exponential scheme.

    Returns:
        shape ``(...)``.

    Example:
        >>> float(average_prediction_error([0.0, 3.0]))
        2.0
    """
    e = as_bounded_array("errors", errors, min_ndim=1, bound=MAX_DATA)
    if e.shape[-1] == 0:
        raise InputError(f"errors must hold at least one error on the last axis, got {e.shape}")
    w = error_weights(e.shape[-1], scheme=scheme, decay=decay)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.asarray((e * w).sum(axis=-1) / w.sum(), dtype=np.float64)


def prediction_error_change(P: ArrayLike, P_prev: ArrayLike) -> FloatArray:
    """Eq. 13: the change of the average prediction error, ``dG = P(n) - P(n-1)``.

    Example:
        >>> float(prediction_error_change(0.5, 0.25))
        0.25
    """
    p, q = _data(P=P, P_prev=P_prev)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.asarray(p - q)


def _data(**values: ArrayLike) -> tuple[FloatArray, ...]:
    """The named data arguments as finite float64 arrays, in order; their shapes must
    broadcast (else :class:`~sgeval.errors.InputError` naming them)."""
    arrays = {name: as_bounded_array(name, v, bound=math.inf) for name, v in values.items()}
    broadcast_shape(**arrays)
    return tuple(arrays.values())


def _bump(x: FloatArray, centre: float, width: float) -> FloatArray:
    with np.errstate(over="ignore", under="ignore"):
        z = (x - centre) / width
        return np.asarray(np.exp(-0.5 * z * z), dtype=np.float64)


def curiosity(
    D: ArrayLike,
    dG: ArrayLike,
    *,
    pC1: float = 1.0,
    mC1: float = 1.0,
    pC2: float = 0.05,
    mC2: float = 0.05,
) -> FloatArray:
    """Eq. 14: the curiosity index ``EC`` in [0, 1], two Gaussian bumps.

    ``EC = 0.5 * exp(-(|D| - pC1)^2 / (2 mC1^2)) + 0.5 * exp(-(|dG| - pC2)^2 / (2 mC2^2))``:
    high when the error and its change are moderate (the predictor is still
    learning), low when both are near zero (learnt) or both large (unlearnable).

    Args:
        D: signed prediction error, any shape.
        dG: change of the average prediction error (Eq. 13), broadcastable with ``D``.
        pC1, mC1: centre and width (> 0) of the bump on ``|D|``.
        pC2, mC2: centre and width (> 0) of the bump on ``|dG|`` (ambiguity A2).

    Example (Table 1, all constants 1):
        >>> round(float(curiosity(0.0, 0.0, pC1=1, mC1=1, pC2=1, mC2=1)), 2)
        0.61
    """
    pC1 = check_finite_scalar("pC1", pC1)
    mC1 = check_positive("mC1", mC1)
    pC2 = check_finite_scalar("pC2", pC2)
    mC2 = check_positive("mC2", mC2)
    d, g = _data(D=D, dG=dG)
    a = _bump(np.abs(d), pC1, mC1)
    b = _bump(np.abs(g), pC2, mC2)
    return np.asarray(0.5 * a + 0.5 * b, dtype=np.float64)


def fear(
    D: ArrayLike,
    dG: ArrayLike,
    *,
    pF: float = 0.35,
    mF1: float = 20.0,
    mF2: float = 25.0,
    form: FearForm = "multiplicative",
) -> FloatArray:
    """Eq. 15: the fear index ``EF`` in [0, 1] from the signed ``D`` and ``dG``.

    Ambiguity A1, ``form``:

    * ``"multiplicative"`` (default, reproduces all 25 cells of Table 2):
      ``(pF * exp(-(D - dG)^2 / mF1) + (1 - pF)) * exp(-(D + dG)^2 / mF2)``.
    * ``"additive"``:
      ``pF * exp(-((D - dG)^2 + (D + dG)^2) / mF1) + (1 - pF) * exp(-(D + dG)^2 / mF2)``
      (equal to the default when ``mF1 == mF2``).
    * ``"literal"``: ``pF * exp(-(D - dG)^2 / mF1) + (1 - pF) * exp(-(D + dG)^2 / mF2)``, the
      extracted text read literally; it misses Table 2 by up to 0.75.

    Args:
        D: signed prediction error, any shape.
        dG: change of the average prediction error, broadcastable with ``D``.
        pF: weight in [0, 1] of the opposite-sign term; ``1 - pF`` bounds fear when
            the error is large but shrinking.
        mF1, mF2: widths (> 0).
        form: see above.

    Example (Table 2: pF = 0.75, mF1 = mF2 = 15):
        >>> round(float(fear(6.0, -6.0, pF=0.75, mF1=15, mF2=15)), 2)
        0.25
    """
    pF = check_probability("pF", pF)
    mF1 = check_positive("mF1", mF1)
    mF2 = check_positive("mF2", mF2)
    check_choice("form", form, get_args(FearForm))
    d, g = _data(D=D, dG=dG)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        diff2 = (d - g) ** 2
        sum2 = (d + g) ** 2
        same = np.exp(-sum2 / mF2)
        if form == "multiplicative":
            out = (pF * np.exp(-diff2 / mF1) + (1.0 - pF)) * same
        elif form == "additive":
            out = pF * np.exp(-(diff2 + sum2) / mF1) + (1.0 - pF) * same
        else:
            out = pF * np.exp(-diff2 / mF1) + (1.0 - pF) * same
    # (d - g)**2 of two huge finite values can be inf - inf = nan only if both are inf;
    # finite inputs give +inf at worst, and exp(-inf) = 0.
    return np.asarray(out, dtype=np.float64)


def predictability_from_curiosity_fear(EC: ArrayLike, EF: ArrayLike) -> FloatArray:
    """Eq. 16: the predictability perspective ``EP = (EC + EF) / 2``.

    Example:
        >>> float(predictability_from_curiosity_fear(1.0, 0.5))
        0.75
    """
    c, f = _data(EC=EC, EF=EF)
    with np.errstate(over="ignore"):  # inf at worst, for huge finite input
        return np.asarray(0.5 * (c + f))
