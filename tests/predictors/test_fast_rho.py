"""The fast engine's branch-free intercept rule against libsvm's.

``warm._rho`` reduces the bounds in one vector pass and sums the free values with
``+0.0`` in place of the others, in four interleaved partial sums.  The reference is the
sequential rule both engines share (:func:`sgeval.predictors._numba.smo.rho_add`),
applied variable by variable: the bounds and the count of free variables are the same,
the mean differs by rounding only; summed in the fast engine's documented order, it is
the same bit for bit.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.predictors._numba import smo, warm

C = 1.0
EPS = 0.1


def _reference(ap: np.ndarray, an: np.ndarray, py: np.ndarray, fv: np.ndarray) -> float:
    acc = smo.rho_start()
    for c in range(ap.size):
        acc = smo.rho_add(acc, EPS - py[c] + fv[c], smo.status(ap[c], C), True)
    for c in range(an.size):
        acc = smo.rho_add(acc, -(EPS + py[c] - fv[c]), smo.status(an[c], C), False)
    return float(smo.rho_final(acc))


multipliers = st.one_of(st.sampled_from([0.0, C, 0.5]), st.floats(0.0, C))
values = st.one_of(
    st.floats(-5.0, 5.0, allow_nan=False),
    st.sampled_from([-0.1, -0.0, 0.0, 0.1]),  # zeros and exact cancellations
)


@settings(max_examples=400, deadline=None)
@given(st.data(), st.integers(1, 100))
def test_rho_is_libsvm_rule_in_four_partial_sums(data: st.DataObject, n: int) -> None:
    def arr(s: st.SearchStrategy[float]) -> np.ndarray:
        return np.array(data.draw(st.lists(s, min_size=n, max_size=n)), dtype=np.float64)

    ap, an, py, fv = arr(multipliers), arr(multipliers), arr(values), arr(values)
    got = np.float64(warm._rho(n, ap, an, py, fv, C, EPS))
    want = np.float64(_reference(ap, an, py, fv))
    fa = (ap > 0.0) & (ap < C)
    fb = (an > 0.0) & (an < C)
    if fa.any() or fb.any():  # the mean of the free values
        ya = np.where(fa, EPS - py + fv, 0.0)
        yb = np.where(fb, -(EPS + py - fv), 0.0)
        lanes = [0.0, 0.0, 0.0, 0.0]  # the fast engine's order, in Python floats
        for c in range(n):
            lanes[2 * (c % 2)] += float(ya[c])
            lanes[2 * (c % 2) + 1] += float(yb[c])
        total = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
        ordered = np.float64(total / int(fa.sum() + fb.sum()))
        assert got.view(np.int64) == ordered.view(np.int64)  # every bit, a zero's sign too
        # libsvm's sequential sum differs by rounding only: each of the two sums of 2n
        # terms is within 2n u sum|terms| <= 4 n^2 u max|term| of the exact one
        scale = max(float(np.abs(ya).max()), float(np.abs(yb).max()))
        assert abs(got - want) <= 4 * n * n * np.spacing(scale)
    else:  # the midpoint: the value (a max or min may pick either zero)
        assert got == want


def test_rho_without_free_variables_is_the_midpoint() -> None:
    ap = np.array([0.0, C, 0.0])
    an = np.array([C, 0.0, 0.0])
    py = np.array([0.3, -0.2, 1.0])
    fv = np.zeros(3)
    # alpha: LOWER -> ub (y G = EPS - y), UPPER -> lb; alpha*: UPPER -> ub, LOWER -> lb
    ub = min(EPS - 0.3, EPS - 1.0, -(EPS + 0.3))
    lb = max(EPS + 0.2, -(EPS - 0.2), -(EPS + 1.0))
    assert warm._rho(3, ap, an, py, fv, C, EPS) == (ub + lb) / 2
