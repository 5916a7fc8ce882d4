"""Bad input: every rejected value raises a ValueError subclass (ConfigError / InputError)
whose message names the field and the value, and leaves the evaluator as it was."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval import formulas as F
from sgeval.errors import ConfigError, InputError, LifecycleError, SGEvalError
from sgeval.evaluators import (
    METHODS,
    CommonConstants,
    MultiSensorEvaluator,
    PreviousConstants,
    ProposedConstants,
    PrototypeConstants,
    SensorEvaluator,
    apply_reading,
    constants_for,
)
from sgeval.evaluators.multi import combine_rewards


def assert_names(exc: pytest.ExceptionInfo[BaseException], *parts: str) -> None:
    msg = str(exc.value)
    for part in parts:
        assert part in msg, f"{part!r} not in message {msg!r}"


def assert_state_equal(a: Any, b: Any) -> None:
    if isinstance(a, dict):
        assert isinstance(b, dict)
        assert a.keys() == b.keys()
        for k in a:
            assert_state_equal(a[k], b[k])
    elif isinstance(a, list | tuple):
        assert isinstance(b, list | tuple)
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_state_equal(x, y)
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    elif isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        pass
    else:
        assert a == b


def same(a: Any, b: Any) -> bool:
    """Records (or lists of them) equal, NaN equal to NaN."""
    try:
        assert_state_equal(a, b)
    except AssertionError:
        return False
    return True


def test_error_classes() -> None:
    assert issubclass(ConfigError, ValueError)
    assert issubclass(InputError, ValueError)
    assert issubclass(ConfigError, SGEvalError)
    assert issubclass(LifecycleError, RuntimeError)


# -- observe --------------------------------------------------------------------------------
PREFIX = [0.5, -0.25, 0.25, 0.25]


def _pair(method: str) -> tuple[SensorEvaluator, SensorEvaluator]:
    """Two evaluators in the same mid-action state."""
    evs = []
    for _ in range(2):
        ev = SensorEvaluator(method, predictor="last")
        ev.evaluate_action([1.0, 2.0, 2.0])
        ev.begin_action()
        for p in PREFIX:
            ev.observe(p)
        evs.append(ev)
    return evs[0], evs[1]


def _check_untouched_then_continue(ev: SensorEvaluator, twin: SensorEvaluator, before: Any) -> None:
    assert_state_equal(ev.state_dict(), before)
    for p in (0.75, 0.75, -3.0):
        assert same(ev.observe(p), twin.observe(p))
    assert ev.end_action() == twin.end_action()


@pytest.mark.parametrize(
    ("bad", "shown"),
    [(float("nan"), "nan"), (float("inf"), "inf"), (-float("inf"), "-inf"), (np.nan, "nan")],
)
@pytest.mark.parametrize("method", METHODS)
def test_observe_rejects_non_finite(method: str, bad: float, shown: str) -> None:
    ev, twin = _pair(method)
    before = ev.state_dict()
    with pytest.raises(InputError) as exc:
        ev.observe(bad)
    assert_names(exc, "psi", shown)
    _check_untouched_then_continue(ev, twin, before)


@pytest.mark.parametrize(
    "bad",
    [np.array([1.0]), [1.0], np.zeros((2, 2)), np.array([[0.5]]), (1.0, 2.0), True, "abc"],
    ids=["array1", "list1", "2d", "2d1", "tuple", "bool", "str"],
)
@pytest.mark.parametrize("method", METHODS)
def test_observe_rejects_non_scalars(method: str, bad: Any) -> None:
    ev, twin = _pair(method)
    before = ev.state_dict()
    with pytest.raises(InputError) as exc:
        ev.observe(bad)
    assert_names(exc, "psi")
    _check_untouched_then_continue(ev, twin, before)


def test_observe_accepts_numpy_and_0d_scalars() -> None:
    ev, twin = _pair("proposed")
    assert same(ev.observe(np.float32(0.5)), twin.observe(np.array(0.5)))


@settings(max_examples=200, deadline=None)
@given(
    value=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.floats(min_value=-2e100, max_value=2e100),
        st.sampled_from([0.0, -0.0, 5e-324, 1e100, -1e100, np.nextafter(1e100, 2e100)]),
    ),
    numpy=st.booleans(),
)
def test_observe_takes_a_float_as_a_0d_array(value: float, numpy: bool) -> None:
    # A float or np.float64 takes observe()'s short check; a 0-d array the full one. Both
    # accept the same values with the same records, and reject the same with one message.
    psi = np.float64(value) if numpy else value
    ev, twin = _pair("proposed")
    before = ev.state_dict()
    try:
        want = twin.observe(np.array(value))
    except InputError as exc:
        with pytest.raises(InputError) as got:
            ev.observe(psi)
        assert str(got.value) == str(exc)
        assert_state_equal(ev.state_dict(), before)
    else:
        assert same(ev.observe(psi), want)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(
    "bad",
    ["1.0", b"1", np.bool_(False), 1 + 2j, np.complex128(1.0)],
    ids=["str", "bytes", "np_bool", "complex", "np_complex"],
)
def test_observe_rejects_non_real_scalars(bad: Any) -> None:
    # observe() documents "InputError: psi is not a finite real scalar": a numeric string is
    # not parsed, a NumPy bool is rejected like a Python bool, and a complex number is not
    # silently cut to its real part.
    ev, twin = _pair("proposed")
    before = ev.state_dict()
    with pytest.raises(InputError) as exc:
        ev.observe(bad)
    assert_names(exc, "psi")
    _check_untouched_then_continue(ev, twin, before)


# -- evaluate_action ------------------------------------------------------------------------
def _pair_between_actions(method: str) -> tuple[SensorEvaluator, SensorEvaluator]:
    a = SensorEvaluator(method, predictor="mean")
    b = SensorEvaluator(method, predictor="mean")
    for ev in (a, b):
        ev.evaluate_action([1.0, 2.0, 2.0, -0.5])
    return a, b


def _check_action_untouched(ev: SensorEvaluator, twin: SensorEvaluator, before: Any) -> None:
    assert not ev.in_action
    assert_state_equal(ev.state_dict(), before)
    Ra, ra = ev.evaluate_action([0.3, 0.3, -2.0])
    Rb, rb = twin.evaluate_action([0.3, 0.3, -2.0])
    assert Ra == Rb
    for x, y in zip(ra, rb, strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize(
    ("bad", "parts"),
    [
        ([0.1, float("nan"), 0.3], ("psis", "nan")),
        ([0.1, float("inf")], ("psis", "inf")),
        (np.array([-np.inf, 0.0]), ("psis", "-inf")),
        (np.zeros((2, 3)), ("psis", "(2, 3)")),
        ([[0.5]], ("psis", "(1, 1)")),
        ([], ("psis", "(0,)")),
        (np.array([]), ("psis", "(0,)")),
        (0.5, ("psis", "()")),
        ("abc", ("psis", "'abc'")),
        ([0.5, None], ("psis",)),
    ],
    ids=["nan", "inf", "-inf", "2d", "2d1", "empty_list", "empty_array", "scalar", "str", "none"],
)
@pytest.mark.parametrize("method", METHODS)
def test_evaluate_action_rejects_bad_psis(method: str, bad: Any, parts: tuple[str, ...]) -> None:
    ev, twin = _pair_between_actions(method)
    before = ev.state_dict()
    with pytest.raises(InputError) as exc:
        ev.evaluate_action(bad)
    assert_names(exc, *parts)
    _check_action_untouched(ev, twin, before)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(
    "bad",
    [["1.0", "2.0"], np.array(["0.5"]), np.array([True, False]), np.array([1.0 + 1.0j, 2.0])],
    ids=["str_list", "str_array", "bool_array", "complex_array"],
)
def test_evaluate_action_rejects_non_real_arrays(bad: Any) -> None:
    # as for observe(): strings, booleans and complex numbers are not real inputs
    ev, twin = _pair_between_actions("proposed")
    before = ev.state_dict()
    with pytest.raises(InputError) as exc:
        ev.evaluate_action(bad)
    assert_names(exc, "psis")
    _check_action_untouched(ev, twin, before)


# -- lifecycle ------------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
def test_lifecycle_errors_leave_the_state(method: str) -> None:
    ev = SensorEvaluator(method, predictor="last")
    twin = SensorEvaluator(method, predictor="last")
    for e in (ev, twin):
        e.evaluate_action([0.5, 0.5])
    before = ev.state_dict()
    with pytest.raises(LifecycleError, match="observe"):
        ev.observe(0.5)
    with pytest.raises(LifecycleError, match="end_action"):
        ev.end_action()
    assert_state_equal(ev.state_dict(), before)

    ev.begin_action()
    twin.begin_action()
    with pytest.raises(LifecycleError, match="end_action"):
        ev.end_action()  # no input yet
    mid = ev.state_dict()
    with pytest.raises(LifecycleError, match="begin_action"):
        ev.begin_action()
    with pytest.raises(LifecycleError):
        ev.evaluate_action([1.0])
    assert_state_equal(ev.state_dict(), mid)
    assert ev.in_action
    assert same(ev.observe(2.0), twin.observe(2.0))
    assert ev.end_action() == twin.end_action()


def test_multi_lifecycle() -> None:
    m = MultiSensorEvaluator(2, "proposed", "last")
    with pytest.raises(LifecycleError):
        m.observe([0.1, 0.2])
    with pytest.raises(LifecycleError):
        m.end_action()
    m.begin_action()
    with pytest.raises(LifecycleError):
        m.begin_action()


# -- MultiSensorEvaluator inputs ------------------------------------------------------------
@pytest.mark.parametrize(
    ("bad", "parts"),
    [
        (np.zeros(3), ("psi", "2", "(3,)")),
        (np.zeros(1), ("psi", "2", "(1,)")),
        (np.zeros((2, 1)), ("psi", "(2, 1)")),
        (0.5, ("psi", "()")),
        ([0.1, float("nan")], ("psi", "nan")),
    ],
)
def test_multi_observe_rejects_bad_rows(bad: Any, parts: tuple[str, ...]) -> None:
    m = MultiSensorEvaluator(2, "proposed", "last")
    twin = MultiSensorEvaluator(2, "proposed", "last")
    for e in (m, twin):
        e.begin_action()
        e.observe([0.1, 0.2])
    before = m.state_dict()
    with pytest.raises(InputError) as exc:
        m.observe(bad)
    assert_names(exc, *parts)
    assert_state_equal(m.state_dict(), before)
    assert same(m.observe([0.3, -0.3]), twin.observe([0.3, -0.3]))
    assert m.end_action() == twin.end_action()


@pytest.mark.parametrize(
    ("bad", "parts"),
    [
        (np.zeros((3, 5)), ("psis", "2", "(3, 5)")),
        (np.zeros((1, 5)), ("psis", "2", "(1, 5)")),
        (np.zeros(5), ("psis", "(5,)")),
        (np.zeros((2, 5, 1)), ("psis", "(2, 5, 1)")),
        (np.zeros((2, 0)), ("psis", "(0,)")),
        ([[0.1, np.inf], [0.0, 0.0]], ("psis", "inf")),
    ],
)
def test_multi_evaluate_action_rejects_bad_arrays(bad: Any, parts: tuple[str, ...]) -> None:
    m = MultiSensorEvaluator(2, "prototype", "mean")
    twin = MultiSensorEvaluator(2, "prototype", "mean")
    for e in (m, twin):
        e.evaluate_action(np.ones((2, 4)))
    before = m.state_dict()
    with pytest.raises(InputError) as exc:
        m.evaluate_action(bad)
    assert_names(exc, *parts)
    assert_state_equal(m.state_dict(), before)
    assert not any(s.in_action for s in m.sensors)
    x = np.array([[0.5, -0.5, 0.0], [2.0, 2.0, 1.0]])
    assert m.evaluate_action(x)[0] == twin.evaluate_action(x)[0]


def test_combine_rewards_rejects_bad_input() -> None:
    with pytest.raises(ConfigError) as exc:
        combine_rewards([0.1], combine="max")  # type: ignore[arg-type]
    assert_names(exc, "combine", "'max'")
    with pytest.raises(InputError) as exc2:
        combine_rewards([0.1, float("nan")])
    assert_names(exc2, "rewards", "nan")


# -- constants ----------------------------------------------------------------------------------
P, T, Q = PreviousConstants, PrototypeConstants, ProposedConstants
ALL = (P, T, Q)

BAD_CONSTANTS: list[tuple[type[CommonConstants], str, Any]] = [
    *[(cls, "N", v) for cls in ALL for v in (0.0, -0.08)],
    *[(cls, "k", v) for cls in ALL for v in (0.0, -250.0)],
    *[(cls, "beta", v) for cls in ALL for v in (-0.001, 1.0, 2.0)],
    *[(cls, "gamma_t", v) for cls in ALL for v in (-0.01, 1.01)],
    *[(cls, "max_value", v) for cls in ALL for v in (5.0, 4.0, -10.0)],  # <= delta0 = 5
    *[(cls, "delta0", v) for cls in ALL for v in (10.0, 11.0)],  # >= max_value = 10
    *[(cls, "gamma_e", v) for cls in ALL for v in (0.0, -0.5, 1.5)],
    *[(cls, "d0", -1.0) for cls in ALL],
    *[(cls, "no_change_tolerance", -1e-3) for cls in ALL],
    *[(cls, "magnitude_input", "square") for cls in ALL],
    *[(cls, "magnitude_form", "log") for cls in ALL],
    *[(cls, "max_value", v) for cls in ALL for v in (float("nan"), float("inf"))],
    *[(cls, "N", v) for cls in ALL for v in (float("nan"), "0.08", None)],
    (P, "S", 0.0),
    (P, "S", -20.0),
    (T, "mC", 0.0),
    (T, "mC", -1.0),
    (T, "mF", 0.0),
    (T, "mF", -3.0),
    (T, "pC", float("nan")),
    (T, "pF", float("inf")),
    (Q, "mC1", 0.0),
    (Q, "mC1", -1.0),
    (Q, "mC2", 0.0),
    (Q, "mC2", -0.05),
    (Q, "mF1", 0.0),
    (Q, "mF1", -20.0),
    (Q, "mF2", 0.0),
    (Q, "mF2", -25.0),
    (Q, "pF", -0.1),
    (Q, "pF", 1.5),
    (Q, "b", 0),
    (Q, "b", -5),
    (Q, "b", 2.5),
    (Q, "b", True),
    (Q, "pC1", float("nan")),
    (Q, "pC2", float("inf")),
    (Q, "error_decay", 0.0),
    (Q, "error_decay", 1.5),
    (Q, "fear_form", "sum"),
    (Q, "error_weights", "quadratic"),
    (Q, "reset_error_window", 1),
    (Q, "reset_error_window", "yes"),
]


@pytest.mark.parametrize(
    ("cls", "field", "value"),
    BAD_CONSTANTS,
    ids=[f"{c.__name__}-{f}-{v!r}" for c, f, v in BAD_CONSTANTS],
)
def test_constants_out_of_range(cls: type[CommonConstants], field: str, value: Any) -> None:
    with pytest.raises(ConfigError) as exc:
        cls(**{field: value})
    assert isinstance(exc.value, ValueError)
    shown = repr(value)
    assert_names(exc, field, shown)
    # the same check runs through replace()
    with pytest.raises(ConfigError):
        cls().replace(**{field: value})


def test_boundary_values_are_accepted() -> None:
    # The closed ends of each interval are valid.
    Q(pF=0.0)
    Q(pF=1.0)
    Q(b=1)
    Q(error_decay=1.0)
    P(beta=0.0)
    P(gamma_t=0.0)
    P(gamma_t=1.0)
    P(gamma_e=1.0)
    P(d0=0.0)
    P(max_value=5.0001)


@pytest.mark.parametrize("method", METHODS)
def test_wrong_constants_class_for_the_method(method: str) -> None:
    for cls in ALL:
        if cls is constants_for(method):
            continue
        with pytest.raises(ConfigError) as exc:
            SensorEvaluator(method, predictor="last", constants=cls())
        assert_names(exc, "constants", method, constants_for(method).__name__, cls.__name__)
    with pytest.raises(ConfigError) as exc2:
        SensorEvaluator(method, predictor="last", constants=CommonConstants())
    assert_names(exc2, "constants")
    with pytest.raises(ConfigError) as exc3:
        SensorEvaluator(method, predictor="last", constants={"k": 1.0})  # type: ignore[arg-type]
    assert_names(exc3, "constants")


def test_unknown_method_and_predictor_names() -> None:
    with pytest.raises(ConfigError) as exc:
        SensorEvaluator("newest", predictor="last")
    assert_names(exc, "method", "'newest'")
    with pytest.raises(ConfigError) as exc2:
        SensorEvaluator("proposed", predictor="oracle")
    assert_names(exc2, "predictor", "'oracle'")
    with pytest.raises(ConfigError) as exc3:
        MultiSensorEvaluator(2, "proposed", predictor="oracle")
    assert_names(exc3, "predictor", "'oracle'")


class _NoReset:
    def predict_next(self) -> float:
        return 0.0

    def update(self, psi: float) -> None:
        pass


class _NoPredict:
    def reset(self) -> None:
        pass

    def update(self, psi: float) -> None:
        pass


class _NoUpdate:
    def reset(self) -> None:
        pass

    def predict_next(self) -> float:
        return 0.0


class _UpdateNotCallable(_NoUpdate):
    update = 3


@pytest.mark.parametrize(
    ("obj", "missing"),
    [
        (_NoReset(), "reset"),
        (_NoPredict(), "predict_next"),
        (_NoUpdate(), "update"),
        (_UpdateNotCallable(), "update"),
        (object(), "predict_next"),
        (3.5, "reset"),
    ],
)
def test_predictor_object_lacking_a_method(obj: Any, missing: str) -> None:
    with pytest.raises(ConfigError) as exc:
        SensorEvaluator("proposed", predictor=obj)
    assert_names(exc, "predictor", missing, type(obj).__name__)


def test_apply_reading_bad_names() -> None:
    with pytest.raises(ConfigError) as exc:
        apply_reading(Q(), "A7", "x")
    assert_names(exc, "register_id", "'A7'")
    with pytest.raises(ConfigError) as exc2:
        apply_reading(P(), "A5", "cube")
    assert_names(exc2, "A5", "'cube'")


# -- formula-level validation -------------------------------------------------------------
FORMULA_CASES: list[tuple[str, Any, str, str]] = [
    ("magnitude N", lambda: F.magnitude(1.0, 5.0, N=0.0), "N", "0.0"),
    ("magnitude form", lambda: F.magnitude(1.0, 5.0, form="cube"), "form", "'cube'"),
    ("magnitude max", lambda: F.magnitude(1.0, 11.0), "max_value", "11.0"),
    ("magnitude max nan", lambda: F.magnitude(1.0, 5.0, max_value=math.nan), "max_value", "nan"),
    ("predictability S", lambda: F.predictability(1.0, S=-2.0), "S", "-2.0"),
    ("time_variation k", lambda: F.time_variation(1.0, k=0.0), "k", "0.0"),
    ("time_variation d", lambda: F.time_variation(-1.0), "d", "-1.0"),
    ("habituation_step beta", lambda: F.habituation_step(5, 1, beta=1.5), "beta", "1.5"),
    ("habituation beta", lambda: F.habituation([1.0], beta=-0.1), "beta", "-0.1"),
    ("no_change gamma_t", lambda: F.no_change_count_step(0, 0, 0, gamma_t=2.0), "gamma_t", "2.0"),
    ("no_change tol", lambda: F.no_change_count_step(0, 0, 0, tolerance=-1.0), "tolerance", "-1.0"),
    ("evaluation_mean gamma_e", lambda: F.evaluation_mean([1.0], gamma_e=0.0), "gamma_e", "0.0"),
    ("evaluation_mean gamma_e>1", lambda: F.evaluation_mean([1.0], gamma_e=2.0), "gamma_e", "2.0"),
    ("eval step gamma_e", lambda: F.evaluation_mean_step(1, 1, gamma_e=-1.0), "gamma_e", "-1.0"),
    ("curiosity mC1", lambda: F.curiosity(1.0, 0.0, mC1=0.0), "mC1", "0.0"),
    ("curiosity mC2", lambda: F.curiosity(1.0, 0.0, mC2=-1.0), "mC2", "-1.0"),
    ("fear pF", lambda: F.fear(1.0, 0.0, pF=1.5), "pF", "1.5"),
    ("fear mF1", lambda: F.fear(1.0, 0.0, mF1=0.0), "mF1", "0.0"),
    ("fear mF2", lambda: F.fear(1.0, 0.0, mF2=-5.0), "mF2", "-5.0"),
    ("fear form", lambda: F.fear(1.0, 0.0, form="sum"), "form", "'sum'"),
    ("error_weights scheme", lambda: F.error_weights(3, scheme="cubic"), "scheme", "'cubic'"),
    (
        "error_weights decay",
        lambda: F.error_weights(3, scheme="exponential", decay=0.0),
        "decay",
        "0.0",
    ),
    (
        "average decay",
        lambda: F.average_prediction_error([1.0], scheme="exponential", decay=2.0),
        "decay",
        "2.0",
    ),
    ("curiosity_prototype mC", lambda: F.curiosity_prototype(1.0, mC=0.0), "mC", "0.0"),
    ("curiosity_prototype pC", lambda: F.curiosity_prototype(1.0, pC=math.inf), "pC", "inf"),
    ("fear_prototype mF", lambda: F.fear_prototype(1.0, mF=-3.0), "mF", "-3.0"),
    ("fear_prototype pF", lambda: F.fear_prototype(1.0, pF=math.nan), "pF", "nan"),
]


@pytest.mark.parametrize(
    ("call", "field", "shown"),
    [c[1:] for c in FORMULA_CASES],
    ids=[c[0] for c in FORMULA_CASES],
)
def test_formula_arguments_are_validated(call: Any, field: str, shown: str) -> None:
    with pytest.raises(ValueError) as exc:
        call()
    assert isinstance(exc.value, ConfigError | InputError)
    assert_names(exc, field, shown)


# -- issue 11: hardening ----------------------------------------------------------------------
def test_predictor_error_is_an_input_error_and_a_runtime_error() -> None:
    from sgeval.errors import PredictorError

    assert issubclass(PredictorError, InputError)
    assert issubclass(PredictorError, ValueError) and issubclass(PredictorError, RuntimeError)


def test_validators_catch_overflow() -> None:
    from sgeval._validation import check_finite_scalar, check_input, check_int

    with pytest.raises(ConfigError, match="N must be finite"):
        check_finite_scalar("N", 10**400)
    with pytest.raises(InputError, match="psi"):
        check_input("psi", 10**400)
    with pytest.raises(ConfigError, match="m must be <= 5"):
        check_int("m", 6, maximum=5)
    for cls in (CommonConstants, PreviousConstants, PrototypeConstants, ProposedConstants):
        with pytest.raises(ConfigError, match="N"):
            cls(N=10**400)


class _NaNAfter:
    """A predictor whose forecasts turn NaN after ``n`` inputs (a predictor failure)."""

    def __init__(self, n: int) -> None:
        self.n, self.seen = n, 0

    def reset(self) -> None:
        self.seen = 0

    def predict_next(self) -> float:
        return math.nan if self.seen >= self.n else 0.0

    def update(self, psi: float) -> None:
        self.seen += 1


@pytest.mark.parametrize("method", METHODS)
def test_predictor_failure_leaves_the_evaluator_unchanged(method: str) -> None:
    from sgeval.errors import PredictorError

    ev = SensorEvaluator(method, predictor=_NaNAfter(5))
    ev.evaluate_action([0.1, 0.2, 0.3])
    before = ev.state_dict()
    with pytest.raises(PredictorError, match="forecast"):
        ev.evaluate_action(np.linspace(0, 1, 10))
    after = ev.state_dict()
    np.testing.assert_array_equal(after["state"], before["state"])
    np.testing.assert_array_equal(after["window"], before["window"])
    assert after["n_actions"] == before["n_actions"] == 1 and not ev.in_action
    assert after["predictor"].seen == before["predictor"].seen  # the predictor too
    ev.begin_action()
    for psi in range(5):
        ev.observe(psi * 0.1)
    snap = ev.state_dict()
    with pytest.raises(PredictorError):
        ev.observe(0.6)
    np.testing.assert_array_equal(ev.state_dict()["state"], snap["state"])


def test_multi_sensor_is_all_or_nothing() -> None:
    from sgeval.errors import PredictorError

    ev = MultiSensorEvaluator(2, method="proposed", predictor=["last", _NaNAfter(2)])
    before = [s.state_dict()["state"].copy() for s in ev.sensors]
    with pytest.raises(PredictorError):
        ev.evaluate_action(np.ones((2, 5)))  # sensor 0 succeeds, sensor 1 fails
    for s, b in zip(ev.sensors, before, strict=True):
        np.testing.assert_array_equal(s.state_dict()["state"], b)


def test_state_dict_keys_and_types_are_checked_by_name() -> None:
    ev = SensorEvaluator("proposed", predictor="last")
    ev.evaluate_action([0.1, 0.2])
    good = ev.state_dict()
    cases = {
        "missing": ({k: v for k, v in good.items() if k != "window"}, "window"),
        "window shape": ({**good, "window": np.zeros(3)}, "window"),
        "count": ({**good, "state": np.r_[good["state"][:6], 51.0, good["state"][7:]]}, r"\[6\]"),
        "in_action": ({**good, "in_action": "yes"}, "in_action"),
        "mu_E": ({**good, "mu_E": 2.0}, "mu_E"),
        "n_actions": ({**good, "n_actions": -1}, "n_actions"),
        "predictor": ({**good, "predictor": {"last": "x"}}, "predictor"),
        "not a dict": ([1, 2], "dict"),
    }
    for name, (state, key) in cases.items():
        with pytest.raises(ConfigError, match=key):
            ev.load_state_dict(state)  # type: ignore[arg-type]
        assert np.array_equal(ev.state_dict()["state"], good["state"]), name
