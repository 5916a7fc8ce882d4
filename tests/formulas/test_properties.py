"""Property tests: every index lies in [0, 1] and every reward in [-1, 1] for any finite
input, without a single warning, and arrays broadcast."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from sgeval import formulas as F

pytestmark = pytest.mark.filterwarnings("error")

SETTINGS = settings(max_examples=80, deadline=None)

# Any finite float, huge magnitudes and subnormals included.
finite = st.floats(allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=0.0, exclude_min=True, allow_nan=False, allow_infinity=False)
unit = st.floats(min_value=0.0, max_value=1.0)
# Constants over a wide but physical range (widths from 1e-6 to 1e6).
width = st.floats(min_value=1e-6, max_value=1e6)
moderate = st.floats(min_value=-1e6, max_value=1e6)


def finite_arrays(elements: Any = finite) -> Any:
    return hnp.arrays(
        np.float64, hnp.array_shapes(min_dims=0, max_dims=2, max_side=4), elements=elements
    )


def _in_unit(x: np.ndarray) -> bool:
    return bool(np.all((x >= 0.0) & (x <= 1.0)))


# -- inputs of any finite size, constants at their defaults or a wide physical range -----------
@SETTINGS
@given(mu=finite_arrays(), delta=st.floats(max_value=10.0, allow_nan=False, allow_infinity=False))
def test_magnitude_in_unit_interval_default_constants(mu: np.ndarray, delta: float) -> None:
    for form in ("divide", "multiply"):
        es = F.magnitude(mu, delta, form=form)  # type: ignore[arg-type]
        assert es.shape == mu.shape
        assert _in_unit(es)


@SETTINGS
@given(
    mu=finite,
    delta=finite,
    max_value=moderate,
    N=width,
    form=st.sampled_from(["divide", "multiply"]),
)
@example(mu=0.0, delta=-8.98846567431158e307, max_value=0.0, N=2.0, form="divide")
def test_magnitude_in_unit_interval_any_constants(
    mu: float, delta: float, max_value: float, N: float, form: str
) -> None:
    delta = min(delta, max_value)
    assert _in_unit(F.magnitude(mu, delta, max_value=max_value, N=N, form=form))  # type: ignore[arg-type]


@pytest.mark.parametrize("form", ["divide", "multiply"])
@pytest.mark.parametrize(
    ("mu", "delta", "max_value", "N"),
    [
        (0.0, -1e308, 1e308, 0.08),  # max - delta overflows
        (0.0, 1e308, 1.5e308, 0.08),  # max + delta overflows
        (-1.7e308, 1e308, 1e308, 0.08),  # delta == max with an overflowing offset
        (0.0, 5.0, 10.0, 1e308),  # N * (max - delta) overflows
    ],
)
def test_magnitude_huge_constants_no_warning(
    mu: float, delta: float, max_value: float, N: float, form: str
) -> None:
    es = F.magnitude(mu, delta, max_value=max_value, N=N, form=form)  # type: ignore[arg-type]
    assert not np.isnan(es)
    assert _in_unit(es)


@SETTINGS
@given(D=finite_arrays(), S=positive)
def test_predictability_in_unit_interval(D: np.ndarray, S: float) -> None:
    ep = F.predictability(D, S=S)
    assert ep.shape == D.shape
    assert _in_unit(ep)


@SETTINGS
@given(d=finite_arrays(st.floats(min_value=0.0, allow_nan=False, allow_infinity=False)), k=width)
@example(d=np.array(8.98846567431158e307), k=0.5)
def test_time_variation_in_unit_interval(d: np.ndarray, k: float) -> None:
    et = F.time_variation(d, k=k)
    assert et.shape == d.shape
    assert _in_unit(et)


@SETTINGS
@given(
    d=st.floats(min_value=0.0, allow_nan=False, allow_infinity=False),
    k=positive,
)
@example(d=8.98846567431158e307, k=0.5)
def test_time_variation_in_unit_interval_any_k(d: float, k: float) -> None:
    assert _in_unit(F.time_variation(d, k=k))


@SETTINGS
@given(
    D=finite_arrays(),
    dG=finite,
    pC1=finite,
    mC1=positive,
    pC2=finite,
    mC2=positive,
)
def test_curiosity_in_unit_interval(
    D: np.ndarray, dG: float, pC1: float, mC1: float, pC2: float, mC2: float
) -> None:
    ec = F.curiosity(D, dG, pC1=pC1, mC1=mC1, pC2=pC2, mC2=mC2)
    assert ec.shape == D.shape
    assert _in_unit(ec)


@SETTINGS
@given(
    D=finite_arrays(),
    dG=finite,
    pF=unit,
    mF1=positive,
    mF2=positive,
    form=st.sampled_from(["multiplicative", "additive", "literal"]),
)
def test_fear_in_unit_interval(
    D: np.ndarray, dG: float, pF: float, mF1: float, mF2: float, form: str
) -> None:
    ef = F.fear(D, dG, pF=pF, mF1=mF1, mF2=mF2, form=form)  # type: ignore[arg-type]
    assert ef.shape == D.shape
    assert _in_unit(ef)


@SETTINGS
@given(D=finite_arrays(), pC=finite, mC=positive, pF=finite, mF=positive)
def test_prototype_indices_in_unit_interval(
    D: np.ndarray, pC: float, mC: float, pF: float, mF: float
) -> None:
    ec = F.curiosity_prototype(D, pC=pC, mC=mC)
    ef = F.fear_prototype(D, pF=pF, mF=mF)
    assert ec.shape == ef.shape == D.shape
    assert _in_unit(ec)
    assert _in_unit(ef)
    assert _in_unit(F.predictability_from_curiosity_fear(ec, ef))


@SETTINGS
@given(ES=finite_arrays(unit), EP=unit, ET=unit)
def test_integrate_in_unit_interval_and_between_min_and_max(
    ES: np.ndarray, EP: float, ET: float
) -> None:
    e = F.integrate(ES, EP, ET)
    assert e.shape == ES.shape
    assert _in_unit(e)
    lo = np.minimum(np.minimum(ES, EP), ET)
    hi = np.maximum(np.maximum(ES, EP), ET)
    # (the product of three subnormals may underflow to 0, hence the absolute slack)
    assert np.all(e >= lo * (1 - 1e-12) - 1e-100)
    assert np.all(e <= hi * (1 + 1e-12))


@SETTINGS
@given(
    E=st.lists(unit, min_size=1, max_size=40),
    gamma_e=st.one_of(st.none(), st.floats(min_value=0.0, max_value=1.0, exclude_min=True)),
)
def test_evaluation_mean_and_reward_in_range(E: list[float], gamma_e: float | None) -> None:
    mu_E = F.evaluation_mean(E, gamma_e=gamma_e)
    assert mu_E.shape == (len(E),)
    assert _in_unit(mu_E)
    R = F.reward(mu_E)
    assert np.all((R >= -1.0) & (R <= 1.0))


@SETTINGS
@given(mu_E=unit, E=unit, gamma_e=unit)
def test_evaluation_mean_step_and_reward_in_range(mu_E: float, E: float, gamma_e: float) -> None:
    m = F.evaluation_mean_step(mu_E, E, gamma_e=gamma_e)
    assert _in_unit(m)
    assert -1.0 <= float(F.reward(m)) <= 1.0


@SETTINGS
@given(d=st.floats(min_value=0.0, max_value=1e300), a=finite, b=finite, gamma_t=unit)
def test_no_change_counter_stays_non_negative(d: float, a: float, b: float, gamma_t: float) -> None:
    out = float(F.no_change_count_step(d, a, b, gamma_t=gamma_t))
    assert out >= 0.0
    assert np.isfinite(out)


@SETTINGS
@given(errors=hnp.arrays(np.float64, st.integers(1, 50), elements=moderate))
def test_average_prediction_error_between_min_and_max(errors: np.ndarray) -> None:
    for scheme in ("linear", "exponential"):
        p = float(F.average_prediction_error(errors, scheme=scheme))  # type: ignore[arg-type]
        span = 1e-9 * (1.0 + np.abs(errors).max())
        assert errors.min() - span <= p <= errors.max() + span


# -- broadcasting --------------------------------------------------------------------------
SHAPE_PAIRS = [((), ()), ((3,), ()), ((3, 1), (1, 4)), ((2, 3, 1), (4,)), ((5,), (5,))]


@pytest.mark.parametrize(("sa", "sb"), SHAPE_PAIRS)
def test_two_argument_functions_broadcast(sa: tuple[int, ...], sb: tuple[int, ...]) -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=sa)
    b = rng.normal(size=sb)
    expected = np.broadcast_shapes(sa, sb)
    outputs = {
        "magnitude": F.magnitude(np.abs(a) * 5, np.minimum(b, 9.0)),
        "curiosity": F.curiosity(a, b),
        "fear": F.fear(a, b),
        "fear additive": F.fear(a, b, form="additive"),
        "fear literal": F.fear(a, b, form="literal"),
        "prediction_error": F.prediction_error(a, b),
        "prediction_error_change": F.prediction_error_change(a, b),
        "predictability_from_curiosity_fear": F.predictability_from_curiosity_fear(
            np.abs(a) % 1, np.abs(b) % 1
        ),
        "habituation_step": F.habituation_step(a, b),
        "evaluation_mean_step": F.evaluation_mean_step(a, b, gamma_e=0.5),
        "no_change_count_step": F.no_change_count_step(np.abs(a), a, b),
        "integrate": F.integrate(np.abs(a) % 1, np.abs(b) % 1, 0.5),
    }
    for name, out in outputs.items():
        assert isinstance(out, np.ndarray), name
        assert out.dtype == np.float64, name
        assert out.shape == expected, name


@pytest.mark.parametrize("shape", [(), (4,), (2, 3), (2, 1, 3)])
def test_one_argument_functions_keep_the_shape(shape: tuple[int, ...]) -> None:
    x = np.random.default_rng(1).normal(size=shape)
    outputs = {
        "predictability": F.predictability(x),
        "time_variation": F.time_variation(np.abs(x)),
        "curiosity_prototype": F.curiosity_prototype(x),
        "fear_prototype": F.fear_prototype(x),
        "reward": F.reward(np.abs(x) % 1),
    }
    for name, out in outputs.items():
        assert isinstance(out, np.ndarray), name
        assert out.dtype == np.float64, name
        assert out.shape == shape, name


def test_window_functions_reduce_the_last_axis() -> None:
    e = np.arange(24.0).reshape(2, 3, 4)
    assert F.average_prediction_error(e).shape == (2, 3)
    assert F.action_mean(e).shape == (2, 3, 4)
