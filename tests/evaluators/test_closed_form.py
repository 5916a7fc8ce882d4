"""The evaluator's fast paths (unchecked index chain, compiled checks, cached dicts)
equal the checked ones bit for bit."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import sgeval.evaluators._kernel as K
import sgeval.formulas as F
from sgeval.errors import InputError, PredictorError
from sgeval.evaluators import SensorEvaluator
from sgeval.evaluators._checks import action_inputs
from sgeval.evaluators.constants import (
    CommonConstants,
    PreviousConstants,
    PrototypeConstants,
)
from sgeval.evaluators.constants import ProposedConstants as Prop

CONSTANTS: list[CommonConstants] = [
    PreviousConstants(),
    PreviousConstants(magnitude_form="multiply", S=0.5, k=3.0),
    PrototypeConstants(),
    PrototypeConstants(curiosity_denominator="mC", pC=0.3, mC=2.5, pF=1.0, mF=7.0),
    Prop(),
    Prop(fear_form="additive", pC1=0.2, mC1=3.0, pC2=1.5, mC2=0.01),
    Prop(fear_form="literal", pF=0.9, mF1=0.5, mF2=1e-3, magnitude_form="multiply"),
    Prop(max_value=1e300, delta0=1e299, N=1e10, k=1e-300),  # huge: inf - inf paths
    Prop(max_value=1, delta0=0, N=1, k=250, pF=1, mF1=20, mF2=25),  # integer constants
]


def reference(c: CommonConstants, D: Any, mu: Any, delta: Any, d: Any, dG: Any) -> tuple[Any, ...]:
    """The chain as the public formulas compute it."""
    ES = F.magnitude(mu, delta, max_value=c.max_value, N=c.N, form=c.magnitude_form)
    ET = F.time_variation(d, k=c.k)
    if isinstance(c, PreviousConstants):
        dG = np.full_like(D, np.nan)
        EP = F.predictability(D, S=c.S)
        EC = EF = np.full_like(D, np.nan)
    elif isinstance(c, PrototypeConstants):
        dG = np.full_like(D, np.nan)
        EC = F.curiosity_prototype(D, pC=c.pC, mC=c.mC, denominator=c.curiosity_denominator)
        EF = F.fear_prototype(D, pF=c.pF, mF=c.mF)
        EP = F.predictability_from_curiosity_fear(EC, EF)
    else:
        assert isinstance(c, Prop)
        EC = F.curiosity(D, dG, pC1=c.pC1, mC1=c.mC1, pC2=c.pC2, mC2=c.mC2)
        EF = F.fear(D, dG, pF=c.pF, mF1=c.mF1, mF2=c.mF2, form=c.fear_form)
        EP = F.predictability_from_curiosity_fear(EC, EF)
    return dG, ES, EP, ET, EC, EF, F.integrate(ES, EP, ET)


def arrays(rng: np.random.Generator, c: CommonConstants, n: int, scale: float) -> list[Any]:
    top = float(c.max_value)
    D = scale * rng.standard_normal(n)
    dG = scale * rng.standard_normal(n) / 10.0
    mu = rng.uniform(-1.0, 1.0, n) * top
    delta = np.minimum(rng.uniform(-1.0, 1.0, n) * top, top)
    delta[rng.uniform(size=n) < 0.2] = top  # the step limit of Eq. 1
    d = np.abs(rng.standard_normal(n)) * 300.0
    d[rng.uniform(size=n) < 0.1] = 0.0
    D[rng.uniform(size=n) < 0.1] = 0.0
    return [D, mu, delta, d, dG]


def same_bits(a: Any, b: Any) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("c", CONSTANTS, ids=lambda c: type(c).__name__)
@pytest.mark.parametrize("scale", [1e-3, 1.0, 30.0, 1e100])
def test_closed_form_equals_the_formulas(c: CommonConstants, scale: float) -> None:
    rng = np.random.default_rng(int(scale) % 1000 + len(repr(c)))
    for n in (1, 2, 7, 100, 333):
        args = arrays(rng, c, n, scale)
        q = K.index_params(c)
        D, mu, delta, d, dG = args
        got = K.closed_form(D, dG, K.index_args(D, mu, delta, d, dG, q), q)
        ref = reference(c, *args)
        for name, g, r in zip(("dG", "ES", "EP", "ET", "EC", "EF", "E"), got, ref, strict=True):
            assert same_bits(g, r), (name, n)


def test_running_sum_is_the_sequential_cumsum() -> None:
    rng = np.random.default_rng(5)
    for n in (0, 1, 10, 1000):
        values = rng.uniform(0.0, 1.0, n) * 10.0 ** rng.integers(-8, 8, n)
        start = float(rng.uniform())
        ref = float(np.cumsum(np.concatenate(([start], values)))[-1])
        assert K.running_sum(start, values) == ref


def test_first_unbounded() -> None:
    x = np.array([0.0, -1e100, 1e100, 3.0])
    assert K.first_unbounded(x, 1e100) == -1
    assert K.first_unbounded(np.empty(0), 1.0) == -1
    for bad in (np.nan, np.inf, -np.inf, 1.0000001e100):
        y = x.copy()
        y[2] = bad
        assert K.first_unbounded(y, 1e100) == 2


def test_kernel_params_layout() -> None:
    p = K.kernel_params(Prop(error_weights="exponential", error_decay=0.5, beta=0.25))
    assert p.shape == (K.N_PARAMS,) and p.dtype == np.float64
    assert p[K.P_EXPONENTIAL] == 1.0 and p[K.P_DECAY] == 0.5 and p[K.P_BETA] == 0.25
    q = K.kernel_params(PreviousConstants(magnitude_input="signed", no_change_tolerance=0.1))
    assert q[K.P_ABSOLUTE] == 0.0 and q[K.P_EXPONENTIAL] == 0.0 and q[K.P_DECAY] == 1.0
    assert q[K.P_TOLERANCE] == 0.1 and q[K.P_MAX] == 10.0 and q[K.P_GAMMA_T] == 0.99


def test_action_inputs_fast_path_and_fallback() -> None:
    x = np.linspace(-1.0, 1.0, 9)
    assert action_inputs("psis", x) is x  # checked in place, not copied
    strided = np.linspace(0.0, 1.0, 20)[::2]
    np.testing.assert_array_equal(action_inputs("psis", strided), strided)
    np.testing.assert_array_equal(action_inputs("psis", [1, 2, 3]), [1.0, 2.0, 3.0])
    assert action_inputs("psis", np.ones(3, dtype=np.float32)).dtype == np.float64
    for bad, match in [
        (np.array([1.0, np.nan]), "psis must be finite"),
        (np.array([2e100]), r"psis must lie within \+-1e\+100"),
        (np.zeros(0), r"psis must hold at least one input, got shape \(0,\)"),
        (np.zeros((2, 2)), r"psis must have 1 dimension\(s\), got shape \(2, 2\)"),
        ("abc", "psis must be real numbers"),
    ]:
        with pytest.raises(InputError, match=match):
            action_inputs("psis", bad)


class ShortForecasts:
    """A predictor whose ``predict_sequence`` drops the last forecast."""

    def reset(self) -> None:
        pass

    def predict_next(self) -> float:
        return 0.0

    def update(self, psi: float) -> None:
        pass

    def predict_sequence(self, psis: Any) -> Any:
        return np.zeros(len(psis) - 1)


def test_forecasts_of_the_wrong_shape_are_refused() -> None:
    ev = SensorEvaluator("proposed", predictor=ShortForecasts())
    before = ev.state_dict()
    with pytest.raises(PredictorError, match=r"shape \(4,\) for inputs of shape \(5,\)"):
        ev.evaluate_action(np.ones(5))
    after = ev.state_dict()
    assert after["n_actions"] == before["n_actions"] == 0 and not after["in_action"]
    np.testing.assert_array_equal(after["state"], before["state"])


def test_state_dict_constants_are_fresh_copies() -> None:
    c = Prop(fear_form="additive", gamma_e=0.1)
    ev = SensorEvaluator("proposed", predictor="last", constants=c)
    first = ev.state_dict()["constants"]
    assert first == c.to_dict()
    first["pF"] = -1.0  # the caller's copy: the next state_dict is unaffected
    assert ev.state_dict()["constants"] == c.to_dict()
    other = SensorEvaluator("proposed", predictor="last")
    other.load_state_dict(other.state_dict())
    assert other.state_dict()["constants"] == Prop().to_dict()
