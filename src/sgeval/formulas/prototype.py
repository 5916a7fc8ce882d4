"""Equations of the "proposed prototype" method, Eqs. 17-18: curiosity and fear
from the magnitude of the prediction error alone (no trend)."""

from __future__ import annotations

import math
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import expit

from sgeval._validation import (
    as_bounded_array,
    check_choice,
    check_finite_scalar,
    check_positive,
)
from sgeval.formulas.base import FloatArray

__all__ = ["CURIOSITY_DENOMINATORS", "curiosity_prototype", "fear_prototype"]


#: Readings of the denominator of Eq. 17 (ambiguity A16).
CuriosityDenominator = Literal["2mC^2", "mC"]
CURIOSITY_DENOMINATORS: tuple[str, ...] = get_args(CuriosityDenominator)


def curiosity_prototype(
    D: ArrayLike, *, pC: float = 1.0, mC: float = 1.0, denominator: str = "2mC^2"
) -> FloatArray:
    """Eq. 17: ``EC = exp(-(|D| - pC)^2 / (2 mC^2))`` in [0, 1].

    Args:
        D: signed prediction error, any shape.
        pC: the error magnitude at which curiosity peaks.
        mC: width (> 0).
        denominator: ambiguity A16, the extracted text's "2 m C 2". ``"2mC^2"``
            (default) divides by ``2 mC^2``, a Gaussian of standard deviation ``mC``;
            ``"mC"`` divides by ``mC`` itself.

    Example:
        >>> float(curiosity_prototype(1.0))
        1.0
        >>> round(float(curiosity_prototype(0.0)), 3)
        0.607
        >>> round(float(curiosity_prototype(0.0, denominator="mC")), 3)
        0.368
    """
    pC = check_finite_scalar("pC", pC)
    mC = check_positive("mC", mC)
    check_choice("denominator", denominator, CURIOSITY_DENOMINATORS)
    d = as_bounded_array("D", D, bound=math.inf)
    with np.errstate(over="ignore", under="ignore"):
        if denominator == "2mC^2":
            z = (np.abs(d) - pC) / mC
            return np.asarray(np.exp(-0.5 * z * z), dtype=np.float64)
        u = np.abs(d) - pC
        return np.asarray(np.exp(-(u * u) / mC), dtype=np.float64)


def fear_prototype(D: ArrayLike, *, pF: float = 2.0, mF: float = 3.0) -> FloatArray:
    """Eq. 18: ``EF = 1 - 1 / (1 + exp(-mF * (|D| - pF)))`` in [0, 1].

    Computed as ``expit(-mF * (|D| - pF))``, which is the same value without overflow.

    Example:
        >>> float(fear_prototype(2.0))
        0.5
    """
    pF = check_finite_scalar("pF", pF)
    mF = check_positive("mF", mF)
    with np.errstate(over="ignore"):
        x = mF * (np.abs(as_bounded_array("D", D, bound=math.inf)) - pF)
    return np.asarray(expit(-x), dtype=np.float64)
