"""What the two SMO solvers share: the variables' status, the two-variable step and the
intercept rule, each as libsvm computes it (Fan, Chen & Lin, JMLR 6, 2005).

Both solvers work on the ``2l`` variables of the epsilon-SVR dual, ``alpha_c``
(``y = +1``) and ``alpha*_c`` (``y = -1``), in the box ``[0, C]``.  The helpers are
``inline="always"``: each solver keeps its own loops and memory layout (the exact one
libsvm's, the fast one vectorised), and the helpers give both the same floating-point
operations in the same order.  The fast engine computes the intercept rule branch-free
(``warm._rho``): the same bounds and count as :func:`rho_add`, and the mean summed in four
partial sums, so within rounding of it (``tests/predictors/test_fast_rho.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "FREE",
    "LOWER",
    "TAU",
    "UPPER",
    "clip_step",
    "rho_add",
    "rho_final",
    "rho_start",
    "status",
]

TAU = 1e-12  # libsvm's replacement for a non-positive curvature
LOWER = 0
UPPER = 1
FREE = 2


@njit(cache=True, error_model="numpy", inline="always")
def status(a: float, C: float) -> int:
    """LOWER, UPPER or FREE: where the multiplier ``a`` lies in ``[0, C]``."""
    if a >= C:
        return UPPER
    if a <= 0.0:
        return LOWER
    return FREE


@njit(cache=True, error_model="numpy", inline="always")
def _clip_gap(lo: float, hi: float, gap: float, C: float) -> tuple[float, float]:
    """A step's ends on the line ``hi - lo = gap >= 0`` brought into the box: ``lo``
    below 0 first, then ``hi`` above ``C``, each moving the other along the line."""
    if lo < 0.0:
        lo = 0.0
        hi = gap
    if hi > C:
        hi = C
        lo = C - gap
    return lo, hi


@njit(cache=True, error_model="numpy", inline="always")
def _clip_sum(a: float, b: float, total: float, C: float) -> tuple[float, float]:
    """One of libsvm's two clips on the line ``a + b = total``: ``a`` above ``C`` when
    ``total > C``, else ``b`` below 0, moving the other along the line."""
    if total > C:
        if a > C:
            a = C
            b = total - C
    elif b < 0.0:
        b = 0.0
        a = total
    return a, b


@njit(cache=True, error_model="numpy", inline="always")
def clip_step(
    ai: float, aj: float, gi: float, gj: float, same: bool, quad: float, C: float
) -> tuple[float, float]:
    """libsvm's two-variable step on ``(alpha_i, alpha_j)`` with gradients ``gi``, ``gj``
    and curvature ``quad > 0``, clipped to the box (``same``: ``y_i == y_j``).

    libsvm's clipping, in its order: for ``y_i != y_j`` (``alpha_i - alpha_j = diff``)
    the smaller end to 0, then the larger to ``C`` (``C - (-diff)`` is ``C + diff``
    exactly); for ``y_i == y_j`` two :func:`_clip_sum`, ``(i, j)`` then ``(j, i)``."""
    if not same:
        delta = (-gi - gj) / quad
        diff = ai - aj
        ai += delta
        aj += delta
        if diff > 0.0:  # libsvm: diff > C_i - C_j, and C_i = C_j
            aj, ai = _clip_gap(aj, ai, diff, C)
        else:
            ai, aj = _clip_gap(ai, aj, -diff, C)
        return ai, aj
    delta = (gi - gj) / quad
    total = ai + aj
    ai -= delta
    aj += delta
    ai, aj = _clip_sum(ai, aj, total, C)
    aj, ai = _clip_sum(aj, ai, total, C)
    return ai, aj


@njit(cache=True, error_model="numpy", inline="always")
def rho_add(
    acc: tuple[float, float, int, float], yg: float, st: int, positive: bool
) -> tuple[float, float, int, float]:
    """One variable's part of libsvm's ``calculate_rho``: ``acc = (ub, lb, nr_free,
    sum_free)``, ``yg = y G``, ``st`` its status, ``positive``: ``y = +1``."""
    ub, lb, nr_free, sum_free = acc
    if st == UPPER:
        if positive:
            lb = max(lb, yg)
        else:
            ub = min(ub, yg)
    elif st == LOWER:
        if positive:
            ub = min(ub, yg)
        else:
            lb = max(lb, yg)
    else:
        nr_free += 1
        sum_free += yg
    return ub, lb, nr_free, sum_free


@njit(cache=True, error_model="numpy", inline="always")
def rho_start() -> tuple[float, float, int, float]:
    """The empty accumulator of :func:`rho_add`."""
    return np.inf, -np.inf, 0, 0.0


@njit(cache=True, error_model="numpy", inline="always")
def rho_final(acc: tuple[float, float, int, float]) -> float:
    """The intercept: the mean of ``y G`` over the free variables, else the midpoint of
    the bounds."""
    ub, lb, nr_free, sum_free = acc
    if nr_free > 0:
        return sum_free / nr_free
    return (ub + lb) / 2
