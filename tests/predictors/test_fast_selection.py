"""The fast engine's keyed working-set selection against a scan of the values.

Each pass reduces int64 keys: a value's ordered bits with the low ``b`` bits replaced by
the variable's position (``warm`` module docstring).  The reference here computes the
values with NumPy and applies the rule directly: among the variables whose values agree
with the extreme in all but their last ``b`` bits, the first in libsvm's scan order
(``alpha_0, alpha*_0, alpha_1, ...``); with exact ties that is libsvm's own rule.  The
first pass keys one variable per pair: alpha*_c where it is in ``I_up`` (its value is
never below alpha_c's), else alpha_c, so the reference drops alpha_c's candidacy there.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.predictors._numba import warm
from sgeval.predictors._numba.numerics import ordered_bits

MAG = np.int64(0x7FFFFFFFFFFFFFFF)
C = 1.0
TWO_EPS = 0.2


def _ordered(x: np.ndarray) -> np.ndarray:
    k = np.ascontiguousarray(x, dtype=np.float64).view(np.int64)
    return np.asarray(k ^ ((k >> 63) & MAG), dtype=np.int64)


def _first_in_bucket(values: np.ndarray, bits: int, largest: bool, sentinel: float) -> int:
    """Scan position of the first value in the extreme bucket; -1 if all are sentinels."""
    if np.all(values == sentinel):
        return -1
    top = _ordered(values) & ~np.int64((1 << bits) - 1)
    best = top.max() if largest else top.min()
    return int(np.flatnonzero(top == best)[0])


def _to_variable(pos: int, n: int) -> int:
    return -1 if pos < 0 else pos // 2 + n * (pos % 2)


def _state(draw_ap: list[int], draw_an: list[int], g: list[float]) -> tuple[np.ndarray, ...]:
    """Multipliers on a bound or free (codes 0, 1, 2) and the gradients ``g`` of the alphas."""
    levels = np.array([0.0, C, 0.4])
    ap = levels[np.asarray(draw_ap)]
    an = levels[np.asarray(draw_an)]
    return ap, an, np.asarray(g, dtype=np.float64)


def _violator_values(ap: np.ndarray, an: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``-y G`` over ``I_up`` in scan order, alpha_c left out where alpha*_c is in ``I_up``."""
    v = np.empty(2 * g.size)
    v[0::2] = np.where((ap < C) & ~(an > 0.0), -g, -np.inf)
    v[1::2] = np.where(an > 0.0, TWO_EPS - g, -np.inf)
    return v


def _low_max(ap: np.ndarray, an: np.ndarray, g: np.ndarray) -> float:
    """The maximum of ``y G`` over ``I_low`` (the stopping rule's second term)."""
    y = np.concatenate([np.where(ap > 0.0, g, -np.inf), np.where(an < C, -(TWO_EPS - g), -np.inf)])
    return float(y.max())


def _partner_gains(
    ap: np.ndarray, an: np.ndarray, g: np.ndarray, inv: np.ndarray, gmax: float
) -> np.ndarray:
    """Objective decreases in scan order; -1 where a variable would not decrease it."""
    gd1 = gmax + g
    gd2 = gmax - (TWO_EPS - g)
    o = np.empty(2 * g.size)
    o[0::2] = np.where((ap > 0.0) & (gd1 > 0.0), (gd1 * gd1) * inv, -1.0)
    o[1::2] = np.where((an < C) & (gd2 > 0.0), (gd2 * gd2) * inv, -1.0)
    return o


values = st.one_of(
    st.floats(-3.0, 3.0, allow_nan=False),
    st.sampled_from([-0.5, 0.0, 0.25, 1.0]),  # exact ties: libsvm's first-of-equal rule
    # so large that a pair's two values share a key's bucket (2 epsilon below 2^b ulps)
    st.sampled_from([-3e15, -1e13, 1e13, 3e15]),
)


@settings(max_examples=300, deadline=None)
@given(st.data(), st.integers(1, 100))
def test_violator_is_the_first_variable_of_the_largest_bucket(data: st.DataObject, n: int) -> None:
    codes = st.lists(st.integers(0, 2), min_size=n, max_size=n)
    ap, an, g = _state(
        data.draw(codes), data.draw(codes), data.draw(st.lists(values, min_size=n, max_size=n))
    )
    bits = warm._position_bits(2 * n)
    v = _violator_values(ap, an, g)
    expected = _to_variable(_first_in_bucket(v, bits, True, -np.inf), n)
    got, m2 = warm._violator(n, ap, an, g, C, TWO_EPS, bits)
    assert got == expected
    assert m2 == _low_max(ap, an, g)
    if got != -1:  # the chosen value is within 2^bits ulps of the maximum over I_up
        chosen = v[2 * (got % n) + (got >= n)]
        full = np.concatenate([np.where(ap < C, -g, -np.inf), v[1::2]]).max()
        assert 0.0 <= full - chosen <= 2.0**bits * np.spacing(abs(full))


@settings(max_examples=300, deadline=None)
@given(st.data(), st.integers(1, 100), st.floats(0.0, 3.0))
def test_partner_is_the_first_variable_of_the_largest_decrease_bucket(
    data: st.DataObject, n: int, gmax: float
) -> None:
    codes = st.lists(st.integers(0, 2), min_size=n, max_size=n)
    ap, an, g = _state(
        data.draw(codes), data.draw(codes), data.draw(st.lists(values, min_size=n, max_size=n))
    )
    inv = np.asarray(data.draw(st.lists(st.sampled_from([0.5, 1.0, 2.0]), min_size=n, max_size=n)))
    R = inv[None, :].copy()
    bits = warm._position_bits(2 * n)
    o = _partner_gains(ap, an, g, inv, gmax)
    expected = _to_variable(_first_in_bucket(o, bits, True, -1.0), n)
    assert warm._partner(n, ap, an, g, R, 0, gmax, C, TWO_EPS, bits) == expected


def test_distinct_values_give_the_plain_first_extreme() -> None:
    # values far apart in their last bits: the keys pick exactly the maximum / minimum
    rng = np.random.default_rng(3)
    for n in (1, 7, 50, 100):
        ap = rng.choice([0.0, 0.4], n)
        an = rng.choice([0.4, C], n)
        g = rng.uniform(-2.0, 2.0, n)
        bits = warm._position_bits(2 * n)
        v = _violator_values(ap, an, g)
        i, _ = warm._violator(n, ap, an, g, C, TWO_EPS, bits)
        assert i == _to_variable(int(np.argmax(v)), n)
        o = _partner_gains(ap, an, g, np.ones(n), 2.0)
        j = warm._partner(n, ap, an, g, np.ones((1, n)), 0, 2.0, C, TWO_EPS, bits)
        assert j == _to_variable(int(np.argmax(o)), n)


def test_empty_working_sets_return_minus_one() -> None:
    n = 4
    g = np.linspace(-1.0, 1.0, n)
    bits = warm._position_bits(2 * n)
    # I_up is empty when every alpha is at C and every alpha* at 0
    i, _ = warm._violator(n, np.full(n, C), np.zeros(n), g, C, TWO_EPS, bits)
    assert i == -1
    # I_low is empty when every alpha is 0 and every alpha* at C: its maximum is -inf
    # (so solve stops), and no partner decreases the objective
    _, m2 = warm._violator(n, np.zeros(n), np.full(n, C), g, C, TWO_EPS, bits)
    assert m2 == -np.inf
    R = np.ones((1, n))
    assert warm._partner(n, np.zeros(n), np.full(n, C), g, R, 0, 2.0, C, TWO_EPS, bits) == -1


@given(st.floats(allow_nan=False), st.floats(allow_nan=False))
def test_ordered_bits_keeps_the_order_of_floats(a: float, b: float) -> None:
    ka, kb = ordered_bits(a), ordered_bits(b)
    if a < b:
        assert ka < kb
    elif a > b:
        assert ka > kb
    else:  # equal floats: the same bits, except -0.0 before 0.0
        assert (ka == kb) or (a == 0.0 and (ka < kb) == (np.signbit(a) and not np.signbit(b)))


def test_position_bits_hold_every_position() -> None:
    for m in range(1, 600):
        b = warm._position_bits(m)
        assert (1 << b) >= m and (b == 1 or (1 << (b - 1)) < m)
