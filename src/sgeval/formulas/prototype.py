"""Equations of the "proposed prototype" method, Eqs. 17-18: curiosity and fear
from the magnitude of the prediction error alone (no trend)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import expit

from sgeval._validation import check_finite_scalar, check_positive

__all__ = ["curiosity_prototype", "fear_prototype"]

FloatArray = NDArray[np.float64]


def curiosity_prototype(D: ArrayLike, *, pC: float = 1.0, mC: float = 1.0) -> FloatArray:
    """Eq. 17: ``EC = exp(-(|D| - pC)^2 / (2 mC^2))`` in [0, 1].

    Example:
        >>> float(curiosity_prototype(1.0))
        1.0
        >>> round(float(curiosity_prototype(0.0)), 3)
        0.607
    """
    pC = check_finite_scalar("pC", pC)
    mC = check_positive("mC", mC)
    with np.errstate(over="ignore", under="ignore"):
        z = (np.abs(np.asarray(D, np.float64)) - pC) / mC
        return np.asarray(np.exp(-0.5 * z * z), dtype=np.float64)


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
        x = mF * (np.abs(np.asarray(D, np.float64)) - pF)
    return np.asarray(expit(-x), dtype=np.float64)
