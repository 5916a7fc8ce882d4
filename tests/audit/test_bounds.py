"""The audit's interval bounds hold on every point of a cell, and the physical bounds
hold on the SVR engine (a small measurement; docs/audit_table5.md has the larger one)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.audit import magnitude_range, measure_error_bounds
from sgeval.audit.bounds import dg_band, dg_box
from sgeval.audit.cells import ep_points, ep_previous, ep_proposed, ep_prototype
from sgeval.evaluators import (
    CommonConstants,
    PreviousConstants,
    ProposedConstants,
    PrototypeConstants,
    apply_reading,
)
from sgeval.formulas import average_prediction_error, magnitude


@settings(max_examples=60, deadline=None)
@given(
    a0=st.floats(0.0, 20.0),
    da=st.floats(0.0, 3.0),
    g0=st.floats(-3.0, 3.0),
    dg=st.floats(0.0, 2.0),
    a2=st.sampled_from(["split", "literal"]),
    a1=st.sampled_from(["multiplicative", "additive", "literal"]),
    a16=st.sampled_from(["2mC^2", "mC"]),
    seed=st.integers(0, 2**16),
)
def test_cell_bounds_contain_every_point(a0, da, g0, dg, a2, a1, a16, seed) -> None:
    prop = apply_reading(apply_reading(ProposedConstants(), "A2", a2), "A1", a1)
    proto = apply_reading(PrototypeConstants(), "A16", a16)
    prev = PreviousConstants()
    rng = np.random.default_rng(seed)
    a = a0 + da * rng.random(200)
    g = g0 + dg * rng.random(200)
    one = np.ones(1)
    boxes = {
        "previous": (ep_previous(a0 * one, (a0 + da) * one, prev), prev),
        "prototype": (ep_prototype(a0 * one, (a0 + da) * one, proto), proto),
        "proposed": (ep_proposed(a0 * one, (a0 + da) * one, g0 * one, (g0 + dg) * one, prop), prop),
    }
    for method, ((lo, hi), c) in boxes.items():
        v = ep_points(method, a, g, c)
        assert np.all(v >= lo[0]) and np.all(v <= hi[0]), method


def test_proposed_depends_on_abs_d_and_sign_times_dg() -> None:
    # EP(D, dG) = EP(|D|, sign(D) dG): the audit's change of variables.
    from sgeval.formulas import curiosity, fear, predictability_from_curiosity_fear

    c = ProposedConstants()
    rng = np.random.default_rng(3)
    D, dG = rng.normal(0, 3, 500), rng.normal(0, 0.3, 500)
    direct = predictability_from_curiosity_fear(
        curiosity(D, dG, pC1=c.pC1, mC1=c.mC1, pC2=c.pC2, mC2=c.mC2),
        fear(D, dG, pF=c.pF, mF1=c.mF1, mF2=c.mF2, form=c.fear_form),
    )
    np.testing.assert_allclose(ep_points("proposed", np.abs(D), np.sign(D) * dG, c), direct)


def test_dg_band_and_box_hold_for_eq_12() -> None:
    # dG = 2/(b+1) (D(n) - mean of the b errors before) for a full window; |dG| <= 4/3 Dmax.
    b, d_max = 50, 1.0
    rng = np.random.default_rng(0)
    errors = rng.uniform(-d_max, d_max, 400)
    P = [float(average_prediction_error(errors[max(0, n - b + 1) : n + 1])) for n in range(400)]
    dG = np.diff(P)
    for n in range(b, 399):
        expected = dg_band(b) * (errors[n + 1] - errors[n + 1 - b : n + 1].mean())
        assert dG[n] == pytest.approx(expected, abs=1e-12)
    assert np.max(np.abs(dG)) <= dg_box(d_max)


def test_magnitude_range_by_hand() -> None:
    # divide: ES falls with mu and rises with delta, so the extremes are ES(A, 0) and ES(0, 9.5)
    c = CommonConstants()
    lo, hi = magnitude_range(0.5, c)
    assert lo == pytest.approx(1.0 / (1.0 + math.exp((0.5 - 5.0) / 0.8)))
    assert hi == pytest.approx(float(magnitude(0.0, 9.5)))
    # multiply: the exponent 0.08 ((10 + delta)/2 - mu)(10 - delta) peaks at delta = mu
    m = c.replace(magnitude_form="multiply")
    _lo, hi_m = magnitude_range(0.5, m)
    assert hi_m == pytest.approx(1.0 / (1.0 + math.exp(-4.0)))
    deltas = np.linspace(0.0, 9.5, 2001)
    for mu in (0.0, 0.25, 0.5):
        es = magnitude(mu, deltas, form="multiply")
        assert np.all(es <= hi_m + 1e-12) and np.all(es >= _lo - 1e-12)


def test_error_bound_holds_on_the_exact_svr() -> None:
    rows = measure_error_bounds(seeds=(0,), signals=("iid", "per_action"))
    assert {r["zone"] for r in rows} == {"small", "medium", "large"}
    for r in rows:
        assert r["n"] >= 1000
        assert r["frac_over_bound"] == 0.0, r
        assert r["max_abs_D_over_A"] < 2.25
