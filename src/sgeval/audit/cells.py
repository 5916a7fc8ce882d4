"""Interval bounds of the three methods' predictability indices on grid cells.

A cell is a rectangle ``[a0, a1] x [g0, g1]`` of ``a = |D|`` and ``g = sign(D) dG``.
Every method's ``EP`` depends on the error only through ``(a, g)``: Eq. 4 and Eqs. 17-18
through ``a``, Eqs. 14-16 through ``(|D|, |dG|)`` and ``(D - dG)^2 = (a - g)^2``,
``(D + dG)^2 = (a + g)^2``. Each bound below holds for every point of the cell; the
argument is written next to it. The functions evaluate the library's own formulas
(:mod:`sgeval.formulas`) at the points the argument names, so a register reading changes
the bounds exactly as it changes the evaluators.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sgeval import formulas as F
from sgeval.evaluators.constants import PreviousConstants, ProposedConstants, PrototypeConstants

__all__ = ["PAD", "ep_points", "ep_previous", "ep_proposed", "ep_prototype"]

FloatArray = NDArray[np.float64]
Interval = tuple[FloatArray, FloatArray]
#: Widening of every bound, far above float64 rounding and far below the table's 5e-5.
PAD = 1e-12

Constants = PreviousConstants | PrototypeConstants | ProposedConstants


def _padded(lo: FloatArray, hi: FloatArray) -> Interval:
    return np.clip(lo - PAD, 0.0, 1.0), np.clip(hi + PAD, 0.0, 1.0)


def _abs_range(lo: FloatArray, hi: FloatArray) -> Interval:
    """``{|x| : lo <= x <= hi}``."""
    low = np.where((lo <= 0.0) & (hi >= 0.0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    return low, np.maximum(np.abs(lo), np.abs(hi))


def ep_previous(a0: FloatArray, a1: FloatArray, c: PreviousConstants) -> Interval:
    """Eq. 4 on ``[a0, a1]``: ``exp(-a^2 / S)`` falls with ``a >= 0``, so the ends bound it."""
    return _padded(F.predictability(a1, S=c.S), F.predictability(a0, S=c.S))


def _proto_ec(a: FloatArray, c: PrototypeConstants) -> FloatArray:
    return F.curiosity_prototype(a, pC=c.pC, mC=c.mC, denominator=c.curiosity_denominator)


def ep_prototype(a0: FloatArray, a1: FloatArray, c: PrototypeConstants) -> Interval:
    """Eqs. 16-18 on ``[a0, a1]``.

    Eq. 17 is a bump in ``a`` with its peak at ``pC`` (both readings of A16): its
    maximum on the interval is at ``clip(pC, a0, a1)`` and its minimum at an end. Eq. 18
    falls with ``a``. The sum of the two minima (maxima) bounds the minimum (maximum)
    of the sum.
    """
    ec_lo = np.minimum(_proto_ec(a0, c), _proto_ec(a1, c))
    ec_hi = _proto_ec(np.clip(c.pC, a0, a1), c)
    ef_lo = F.fear_prototype(a1, pF=c.pF, mF=c.mF)
    ef_hi = F.fear_prototype(a0, pF=c.pF, mF=c.mF)
    return _padded(
        F.predictability_from_curiosity_fear(ec_lo, ef_lo),
        F.predictability_from_curiosity_fear(ec_hi, ef_hi),
    )


def _prop_ec(a: FloatArray, h: FloatArray, c: ProposedConstants) -> FloatArray:
    return F.curiosity(a, h, pC1=c.pC1, mC1=c.mC1, pC2=c.pC2, mC2=c.mC2)


def _prop_ef(u: FloatArray, v: FloatArray, c: ProposedConstants) -> FloatArray:
    """Eq. 15 at ``D - dG = u``, ``D + dG = v``."""
    return F.fear((u + v) / 2.0, (v - u) / 2.0, pF=c.pF, mF1=c.mF1, mF2=c.mF2, form=c.fear_form)


def ep_proposed(
    a0: FloatArray, a1: FloatArray, g0: FloatArray, g1: FloatArray, c: ProposedConstants
) -> Interval:
    """Eqs. 14-16 on ``[a0, a1] x [g0, g1]``.

    Eq. 14 is ``u(a) + v(|g|)``, two bumps with peaks ``pC1`` and ``pC2``: its maximum is
    at ``(clip(pC1), clip(pC2))`` and, the sum being separable, its minimum at one of the
    four corners of ``[a0, a1] x range(|g|)``. Eq. 15 (all three forms of A1) falls with
    ``|D - dG| = |a - g|`` and with ``|D + dG| = |a + g|``; over the cell ``a - g`` lies in
    ``[a0 - g1, a1 - g0]`` and ``a + g`` in ``[a0 + g0, a1 + g1]``, so the smallest
    (largest) magnitudes of the two give an upper (lower) bound.
    """
    h_lo, h_hi = _abs_range(g0, g1)
    corners = [_prop_ec(a, h, c) for a in (a0, a1) for h in (h_lo, h_hi)]
    ec_lo = np.minimum.reduce(corners)
    ec_hi = _prop_ec(np.clip(c.pC1, a0, a1), np.clip(c.pC2, h_lo, h_hi), c)
    u_lo, u_hi = _abs_range(a0 - g1, a1 - g0)
    v_lo, v_hi = _abs_range(a0 + g0, a1 + g1)
    ef_hi = _prop_ef(u_lo, v_lo, c)
    ef_lo = _prop_ef(u_hi, v_hi, c)
    return _padded(
        F.predictability_from_curiosity_fear(ec_lo, ef_lo),
        F.predictability_from_curiosity_fear(ec_hi, ef_hi),
    )


def ep_points(method: str, a: FloatArray, g: FloatArray, c: Constants) -> FloatArray:
    """The method's ``EP`` at points ``(|D|, sign(D) dG) = (a, g)`` (exact, no interval)."""
    if isinstance(c, PreviousConstants):
        return F.predictability(a, S=c.S)
    if isinstance(c, PrototypeConstants):
        ec = _proto_ec(a, c)
        return F.predictability_from_curiosity_fear(ec, F.fear_prototype(a, pF=c.pF, mF=c.mF))
    assert isinstance(c, ProposedConstants), method
    ec = F.curiosity(a, g, pC1=c.pC1, mC1=c.mC1, pC2=c.pC2, mC2=c.mC2)
    ef = F.fear(a, g, pF=c.pF, mF1=c.mF1, mF2=c.mF2, form=c.fear_form)
    return F.predictability_from_curiosity_fear(ec, ef)
