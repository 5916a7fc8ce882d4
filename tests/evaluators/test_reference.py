"""SensorEvaluator's records equal the pure formulas applied by hand, input by input.

The reference below recomputes every quantity in plain Python loops: the forecast, mu,
delta, d, the Eq. 12 window with its weights, dG, ES, EP, ET, EC, EF, E and R, calling
only the functions of :mod:`sgeval.formulas`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from sgeval import formulas as F
from sgeval.evaluators import (
    METHODS,
    PreviousConstants,
    ProposedConstants,
    PrototypeConstants,
    SensorEvaluator,
    constants_for,
)

FIELDS = ("psi", "f", "D", "dG", "ES", "EP", "ET", "EC", "EF", "E")


def reference(
    method: str, c: Any, actions: list[list[float]], predictor: str
) -> list[tuple[float, dict[str, list[float]]]]:
    """(R, records) per action, computed by hand."""
    delta = c.delta0
    d = c.d0
    psi_prev: float | None = None
    window: list[float] = []
    P_prev: float | None = None
    out = []
    for psis in actions:
        if method == "proposed" and c.reset_error_window:
            window, P_prev = [], None
        seen: list[float] = []  # the predictor is reset at every action
        total = 0.0
        rec: dict[str, list[float]] = {k: [] for k in FIELDS}
        Es: list[float] = []
        for psi in psis:
            # Eq. 6: the forecast before psi arrives ("last" / "mean" of this action, 0 first).
            if not seen:
                f = 0.0
            elif predictor == "last":
                f = seen[-1]
            else:
                f = sum(seen) / len(seen)
            seen.append(psi)
            D = float(F.prediction_error(psi, f))
            # Eq. 2 on the saturated input (the sensor clips at +-max_value).
            sat = min(max(psi, -c.max_value), c.max_value)
            total += abs(sat) if c.magnitude_input == "abs" else sat
            mu = total / len(seen)
            delta = float(F.habituation_step(delta, mu, beta=c.beta))
            # Eq. 8: the first input of the stream counts as a change.
            if psi_prev is None:
                d = c.gamma_t * d
            else:
                d = float(
                    F.no_change_count_step(
                        d, psi_prev, psi, gamma_t=c.gamma_t, tolerance=c.no_change_tolerance
                    )
                )
            psi_prev = psi
            ES = float(F.magnitude(mu, delta, max_value=c.max_value, N=c.N, form=c.magnitude_form))
            ET = float(F.time_variation(d, k=c.k))
            dG = math.nan
            if method == "previous":
                EP = float(F.predictability(D, S=c.S))
                EC = EF = math.nan
            elif method == "prototype":
                EC = float(F.curiosity_prototype(D, pC=c.pC, mC=c.mC))
                EF = float(F.fear_prototype(D, pF=c.pF, mF=c.mF))
                EP = float(F.predictability_from_curiosity_fear(EC, EF))
            else:
                window.append(D)
                window = window[-c.b :]
                w = F.error_weights(len(window), scheme=c.error_weights, decay=c.error_decay)
                P = sum(wj * e for wj, e in zip(w, window, strict=True)) / sum(w)
                dG = 0.0 if P_prev is None else float(F.prediction_error_change(P, P_prev))
                P_prev = P
                EC = float(F.curiosity(D, dG, pC1=c.pC1, mC1=c.mC1, pC2=c.pC2, mC2=c.mC2))
                EF = float(F.fear(D, dG, pF=c.pF, mF1=c.mF1, mF2=c.mF2, form=c.fear_form))
                EP = float(F.predictability_from_curiosity_fear(EC, EF))
            E = float(F.integrate(ES, EP, ET))
            Es.append(E)
            for k, v in zip(FIELDS, (psi, f, D, dG, ES, EP, ET, EC, EF, E), strict=True):
                rec[k].append(v)
        mu_E = float(F.evaluation_mean(Es, gamma_e=c.gamma_e)[-1])
        out.append((float(F.reward(mu_E)), rec))
    return out


def run_evaluator(
    method: str, c: Any, actions: list[list[float]], predictor: str, *, stepwise: bool
) -> list[tuple[float, dict[str, np.ndarray]]]:
    ev = SensorEvaluator(method, predictor=predictor, constants=c)
    out = []
    for psis in actions:
        if stepwise:
            ev.begin_action()
            recs = [ev.observe(p) for p in psis]
            R = ev.end_action()
            rec = {k: np.array([getattr(r, k) for r in recs]) for k in FIELDS}
        else:
            R, ev_rec = ev.evaluate_action(np.array(psis))
            rec = {k: np.asarray(getattr(ev_rec, k)) for k in FIELDS}
        out.append((R, rec))
    return out


def assert_matches_reference(method: str, c: Any, actions: list[list[float]], pred: str) -> None:
    expected = reference(method, c, actions, pred)
    for stepwise in (False, True):
        got = run_evaluator(method, c, actions, pred, stepwise=stepwise)
        assert len(got) == len(expected)
        for a, ((R, rec), (R_ref, rec_ref)) in enumerate(zip(got, expected, strict=True)):
            for k in FIELDS:
                np.testing.assert_allclose(
                    rec[k],
                    rec_ref[k],
                    rtol=0,
                    atol=1e-12,
                    equal_nan=True,
                    err_msg=f"{k} of action {a} (stepwise={stepwise})",
                )
            assert abs(R - R_ref) <= 1e-12, f"R of action {a}"


def _stream(seed: int) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    a1 = list(rng.uniform(-9.5, 9.5, size=30))
    # repeats (Eq. 8 counts them), a tiny change, and saturated inputs beyond +-max
    a2 = [1.0, 1.0, 1.0, 1.0005, 1.0005, 14.0, -25.0, 3.0, 3.0, *rng.normal(0, 2.5, size=20)]
    a3 = [0.25] * 12 + list(rng.uniform(-0.5, 0.5, size=15))
    a4 = [7.0]
    return [a1, a2, a3, a4]


@pytest.mark.parametrize("predictor", ["last", "mean"])
@pytest.mark.parametrize("method", METHODS)
def test_default_constants_match_reference(method: str, predictor: str) -> None:
    assert_matches_reference(method, constants_for(method)(), _stream(0), predictor)


VARIANTS: dict[str, list[dict[str, Any]]] = {
    "previous": [
        {"S": 3.0, "k": 4.0, "gamma_t": 0.5, "d0": 2.0, "beta": 0.05, "delta0": 2.0},
        {"magnitude_input": "signed", "magnitude_form": "multiply", "gamma_e": 0.2},
        {"no_change_tolerance": 1e-3, "max_value": 12.0, "N": 0.3},
    ],
    "prototype": [
        {"pC": 2.0, "mC": 0.5, "pF": 3.0, "mF": 1.0, "k": 3.0},
        {"magnitude_input": "signed", "gamma_e": 0.5, "no_change_tolerance": 1e-3},
    ],
    "proposed": [
        {"b": 5},
        {"b": 1},
        {"b": 7, "reset_error_window": True},
        {"error_weights": "exponential", "error_decay": 0.6, "b": 10},
        {"fear_form": "additive", "pF": 0.8, "mF1": 3.0, "mF2": 6.0},
        {"fear_form": "literal", "pC1": 2.0, "mC1": 0.5, "pC2": 0.3, "mC2": 0.2},
        {"gamma_e": 0.05, "k": 2.0, "gamma_t": 0.3, "magnitude_form": "multiply"},
    ],
}


@pytest.mark.parametrize(
    ("method", "changes"), [(m, ch) for m, vs in VARIANTS.items() for ch in vs]
)
@pytest.mark.parametrize("predictor", ["last", "mean"])
def test_other_constants_match_reference(
    method: str, changes: dict[str, Any], predictor: str
) -> None:
    c = constants_for(method)(**changes)
    assert_matches_reference(method, c, _stream(1), predictor)


# -- the specific behaviours, checked directly -------------------------------------------
def test_first_input_of_the_stream() -> None:
    ev = SensorEvaluator("proposed", predictor="last", constants=ProposedConstants(d0=3.0))
    ev.begin_action()
    r = ev.observe(2.0)
    assert r.dG == 0.0  # no earlier P
    assert r.f == 0.0
    assert r.D == 2.0
    # the first input counts as a change: d = gamma_t * d0 = 0.99 * 3
    assert pytest.approx(math.exp(-0.99 * 3.0 / 250.0), rel=1e-15) == r.ET


def test_stream_state_crosses_actions() -> None:
    c = ProposedConstants(b=50)
    ev = SensorEvaluator("proposed", predictor="last", constants=c)
    ev.evaluate_action([1.0, 1.0, 1.0])
    _, rec = ev.evaluate_action([1.0, 4.0])
    # d after action 1: 0 (first input), 1, 2; action 2 starts with an unchanged input: 3
    assert rec.ET[0] == pytest.approx(math.exp(-3.0 / 250.0), rel=1e-15)
    # the predictor was reset: forecast 0 for the first input of the action
    assert rec.f[0] == 0.0
    # window carries: errors so far 1, 0, 0 then 1; P = (1 + 0 + 0 + 4 * 1) / 10, P_prev = 1 / 6
    assert rec.dG[0] == pytest.approx(0.5 - 1.0 / 6.0, rel=1e-14)
    # delta carries: an evaluator fed only the second action rates it differently
    fresh = SensorEvaluator("proposed", predictor="last", constants=c)
    _, rec_fresh = fresh.evaluate_action([1.0, 4.0])
    assert rec_fresh.ET[0] == 1.0
    assert rec_fresh.dG[0] == 0.0


def test_per_action_window_reset_a4() -> None:
    c = ProposedConstants(reset_error_window=True)
    ev = SensorEvaluator("proposed", predictor="last", constants=c)
    ev.evaluate_action([1.0, 1.0, 1.0])
    _, rec = ev.evaluate_action([1.0, 4.0])
    assert rec.dG[0] == 0.0  # the window was emptied
    # second input: errors 1, 3 -> P = (1 + 6) / 3; P_prev = 1
    assert rec.dG[1] == pytest.approx(7.0 / 3.0 - 1.0, rel=1e-14)
    # ... while the stream state of Eq. 8 still carried over
    assert rec.ET[0] == pytest.approx(math.exp(-3.0 / 250.0), rel=1e-15)


def test_window_keeps_only_the_last_b_errors() -> None:
    c = ProposedConstants(b=2)
    ev = SensorEvaluator("proposed", predictor="last", constants=c)
    _, rec = ev.evaluate_action([3.0, 3.0, 5.0, 5.0])
    # errors 3, 0, 2, 0 (last-value forecasts 0, 3, 3, 5); P over at most the last two,
    # weights 1, 2: 3, (3 + 2 * 0) / 3, (0 + 2 * 2) / 3, (2 + 2 * 0) / 3
    P = [3.0, (3.0 + 0.0 * 2) / 3.0, (0.0 + 2.0 * 2) / 3.0, (2.0 + 0.0 * 2) / 3.0]
    np.testing.assert_allclose(rec.dG, [0.0, P[1] - P[0], P[2] - P[1], P[3] - P[2]], atol=1e-15)


def test_saturation_beyond_max_value() -> None:
    # Inputs beyond +-max_value count as +-max_value for the magnitude perspective only.
    c = PreviousConstants()
    ev = SensorEvaluator("previous", predictor="last", constants=c)
    _, rec = ev.evaluate_action([25.0, -40.0])
    delta1 = 5.0 + 0.001 * (10.0 - 5.0)
    delta2 = delta1 + 0.001 * (10.0 - delta1)
    np.testing.assert_allclose(
        rec.ES,
        [float(F.magnitude(10.0, delta1)), float(F.magnitude(10.0, delta2))],
        rtol=0,
        atol=1e-15,
    )
    # the prediction error uses the raw input
    np.testing.assert_array_equal(rec.D, [25.0, -65.0])
    ev2 = SensorEvaluator("previous", predictor="last", constants=c)
    _, rec2 = ev2.evaluate_action([10.0, -10.0])
    np.testing.assert_array_equal(rec.ES, rec2.ES)


def test_saturation_keeps_habituation_below_max() -> None:
    c = PreviousConstants(beta=0.5)
    ev = SensorEvaluator("previous", predictor="last", constants=c)
    _, rec = ev.evaluate_action([1e6] * 60)
    assert np.all((rec.ES >= 0.0) & (rec.ES <= 1.0))
    assert not np.any(np.isnan(rec.E))


@pytest.mark.parametrize("method", METHODS)
def test_method_specific_nans(method: str) -> None:
    ev = SensorEvaluator(method, predictor="mean")
    _, rec = ev.evaluate_action([0.1, 0.4, -0.3])
    assert np.all(np.isnan(rec.EC)) == (method == "previous")
    assert np.all(np.isnan(rec.EF)) == (method == "previous")
    assert np.all(np.isnan(rec.dG)) == (method != "proposed")
    for k in ("psi", "f", "D", "ES", "EP", "ET", "E"):
        assert not np.any(np.isnan(getattr(rec, k))), k


def test_reward_is_the_mean_of_the_action_evaluations() -> None:
    ev = SensorEvaluator("prototype", predictor="last")
    R, rec = ev.evaluate_action([0.3, -0.2, 0.9, 0.9])
    assert pytest.approx(2.0 * float(np.mean(rec.E)) - 1.0, abs=1e-15) == R
    ev2 = SensorEvaluator("prototype", predictor="last", constants=PrototypeConstants(gamma_e=0.5))
    R2, rec2 = ev2.evaluate_action([0.3, -0.2, 0.9, 0.9])
    m = rec2.E[0]
    for e in rec2.E[1:]:
        m = 0.5 * m + 0.5 * e
    assert pytest.approx(2.0 * m - 1.0, abs=1e-15) == R2
