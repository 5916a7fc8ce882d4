"""SVRPredictor: the protocol, the three engines' bookkeeping, validation and persistence."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.svm import SVR

from sgeval.errors import ConfigError, InputError
from sgeval.predictors import ENGINES
from sgeval.predictors.base import Predictor
from sgeval.predictors.base import predict_sequence as base_predict_sequence
from sgeval.predictors.svr import SVRPredictor


def stream(n: int, amplitude: float = 2.5, seed: int = 0) -> np.ndarray:
    return amplitude * np.random.default_rng(seed).uniform(-1.0, 1.0, n)


def loop(p: SVRPredictor, psis: np.ndarray) -> np.ndarray:
    out = np.empty(len(psis))
    for j, psi in enumerate(psis):
        out[j] = p.predict_next()
        p.update(float(psi))
    return out


# --------------------------------------------------------------------------- protocol


def test_is_a_predictor() -> None:
    assert isinstance(SVRPredictor(), Predictor)


def test_training_data_ar_known_answer() -> None:
    p = SVRPredictor(engine="sklearn", window=2, max_samples=3)
    for v in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]:
        p.update(v)
    X, y, q = p.training_data()
    # pairs j = 2..5 are ([1,2]->3, [2,3]->4, [3,4]->5, [4,5]->6); the last 3 are kept
    np.testing.assert_array_equal(X, [[2.0, 3.0], [3.0, 4.0], [4.0, 5.0]])
    np.testing.assert_array_equal(y, [4.0, 5.0, 6.0])
    np.testing.assert_array_equal(q, [5.0, 6.0])


def test_training_data_time_known_answer() -> None:
    p = SVRPredictor(engine="sklearn", features="time", max_samples=2)
    for v in [7.0, 8.0, 9.0]:
        p.update(v)
    X, y, q = p.training_data()
    np.testing.assert_array_equal(X, [[1.0], [2.0]])
    np.testing.assert_array_equal(y, [8.0, 9.0])
    np.testing.assert_array_equal(q, [3.0])


@pytest.mark.parametrize("engine", ENGINES)
def test_a9_fallback_first_inputs(engine: str) -> None:
    p = SVRPredictor(engine=engine, window=3)
    psis = [1.0, 2.0, 6.0, 4.0]
    f = loop(p, np.array(psis))
    # no input yet -> 0; then the mean of the inputs so far while there is no pair
    assert f[0] == 0.0
    assert f[1] == 1.0
    assert f[2] == 1.5
    assert f[3] == 3.0


@pytest.mark.parametrize("engine", ENGINES)
def test_min_samples_extends_fallback(engine: str) -> None:
    psis = stream(8, seed=3)
    p = SVRPredictor(engine=engine, min_samples=4)
    f = loop(p, psis)
    for n in range(5):  # n inputs give n-1 pairs < 4
        expected = float(np.mean(psis[:n])) if n else 0.0
        assert f[n] == expected
    assert f[5] != float(np.mean(psis[:5]))


def test_sklearn_engine_equals_direct_fit() -> None:
    psis = stream(12, seed=4)
    p = SVRPredictor(engine="sklearn", window=2)
    for v in psis:
        p.update(float(v))
    X = np.array([psis[j - 2 : j] for j in range(2, 12)])
    y = psis[2:12]
    model = SVR(kernel="rbf", C=1.0, epsilon=0.1, gamma="scale", tol=1e-3).fit(X, y)
    assert p.predict_next() == float(model.predict(psis[10:12].reshape(1, -1))[0])


@pytest.mark.parametrize("engine", ENGINES)
def test_predict_sequence_equals_loop(engine: str) -> None:
    psis = stream(130, amplitude=9.5, seed=5)
    a = SVRPredictor(engine=engine, max_samples=40)
    b = SVRPredictor(engine=engine, max_samples=40)
    np.testing.assert_array_equal(a.predict_sequence(psis), loop(b, psis))
    # and the states agree afterwards
    assert a.predict_next() == b.predict_next()


@pytest.mark.parametrize("engine", ENGINES)
def test_predict_sequence_continues_from_state(engine: str) -> None:
    psis = stream(60, seed=6)
    a = SVRPredictor(engine=engine)
    b = SVRPredictor(engine=engine)
    whole = a.predict_sequence(psis)
    first = b.predict_sequence(psis[:25])
    rest = b.predict_sequence(psis[25:])
    np.testing.assert_array_equal(whole, np.concatenate([first, rest]))


@pytest.mark.parametrize("engine", ENGINES)
def test_base_predict_sequence_uses_fast_path(engine: str) -> None:
    psis = stream(30, seed=7)
    a = SVRPredictor(engine=engine)
    b = SVRPredictor(engine=engine)
    np.testing.assert_array_equal(base_predict_sequence(a, psis), b.predict_sequence(psis))


@pytest.mark.parametrize("engine", ENGINES)
def test_repeated_predict_next_is_stable(engine: str) -> None:
    p = SVRPredictor(engine=engine)
    for v in stream(20, seed=8):
        p.update(float(v))
    first = p.predict_next()
    assert p.predict_next() == first


@pytest.mark.parametrize("engine", ENGINES)
def test_reset_forgets(engine: str) -> None:
    psis = stream(50, seed=9)
    p = SVRPredictor(engine=engine)
    p.predict_sequence(stream(70, amplitude=9.5, seed=10))
    p.reset()
    assert p.n_inputs == 0
    assert p.predict_next() == 0.0
    np.testing.assert_array_equal(
        p.predict_sequence(psis), SVRPredictor(engine=engine).predict_sequence(psis)
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_same_seed_determinism(engine: str) -> None:
    a = SVRPredictor(engine=engine).predict_sequence(stream(40, seed=11))
    b = SVRPredictor(engine=engine).predict_sequence(stream(40, seed=11))
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("engine", ENGINES)
def test_window_sliding_keeps_last_pairs(engine: str) -> None:
    # with max_samples pairs kept, the forecast only depends on the last max_samples + k inputs
    psis = stream(40, seed=12)
    long = SVRPredictor(engine=engine, max_samples=10, window=2)
    long.predict_sequence(psis)
    short = SVRPredictor(engine="sklearn", max_samples=10, window=2)
    X_long, y_long, q_long = long.training_data()
    short_hist = psis[-12:]
    X = np.array([short_hist[j - 2 : j] for j in range(2, 12)])
    np.testing.assert_array_equal(X_long, X)
    np.testing.assert_array_equal(y_long, short_hist[2:])
    np.testing.assert_array_equal(q_long, psis[-2:])
    assert short.n_pairs == 0
    assert long.n_pairs == 10


# --------------------------------------------------------------------------- edge cases


@pytest.mark.parametrize("engine", ENGINES)
def test_constant_input(engine: str) -> None:
    # zero variance: gamma="scale" falls back to 1, and every residual is inside the tube
    p = SVRPredictor(engine=engine)
    f = p.predict_sequence(np.full(30, 1.7))
    assert np.all(np.abs(f[1:] - 1.7) < 1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_tiny_spread_overflowing_scale_gamma(engine: str) -> None:
    # X.var() = 7.7e-311: 1 / var overflows; the protocol then uses gamma = 1 as for
    # zero variance (scikit-learn alone would fit with gamma = inf and fail)
    psis = np.array([0.0, 1.7554336979636665e-155, 1.0, 0.0, 0.5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f = SVRPredictor(engine=engine).predict_sequence(psis)
    assert np.all(np.isfinite(f))
    ref = SVRPredictor(engine="sklearn").predict_sequence(psis)
    assert np.max(np.abs(f - ref)) <= (1e-9 if engine != "fast" else 0.05)


@pytest.mark.parametrize("engine", ENGINES)
def test_one_training_pair(engine: str) -> None:
    # one pair: no support vector, rho is the midpoint of the bounds, the forecast is y_0
    p = SVRPredictor(engine=engine)
    p.update(0.3)
    p.update(-1.2)
    assert math.isclose(p.predict_next(), -1.2, abs_tol=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_window_larger_than_history(engine: str) -> None:
    p = SVRPredictor(engine=engine, window=6)
    psis = stream(7, seed=13)
    f = loop(p, psis)
    for n in range(1, 7):
        assert f[n] == float(np.mean(psis[:n]))
    assert p.n_pairs == 1


@pytest.mark.parametrize("engine", ENGINES)
def test_time_features_run(engine: str) -> None:
    psis = stream(50, seed=14)
    a = SVRPredictor(engine=engine, features="time")
    b = SVRPredictor(engine=engine, features="time")
    np.testing.assert_array_equal(a.predict_sequence(psis), loop(b, psis))


def test_fast_engine_close_to_exact() -> None:
    psis = stream(300, amplitude=2.5, seed=15)
    exact = SVRPredictor(engine="exact")
    fast = SVRPredictor(engine="fast")
    fe = np.concatenate([_action(exact, psis[i : i + 100]) for i in range(0, 300, 100)])
    ff = np.concatenate([_action(fast, psis[i : i + 100]) for i in range(0, 300, 100)])
    # both stop once the maximal KKT violation is below tol, from different starting
    # points; the documented agreement: typically ~1e-4, at most 0.05
    diff = np.abs(fe - ff)
    assert np.max(diff) <= 0.05
    assert np.median(diff) <= 1e-3
    assert np.max(diff) > 0.0  # a different solver path, not a copy of the exact engine


def _action(p: SVRPredictor, psis: np.ndarray) -> np.ndarray:
    p.reset()
    return p.predict_sequence(psis)


# --------------------------------------------------------------------------- persistence


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("split", [0, 1, 17, 45])
@pytest.mark.parametrize("cached", [False, True])
@pytest.mark.parametrize("gamma", ["scale", 0.5])
def test_state_dict_round_trip(engine: str, split: int, cached: bool, gamma: object) -> None:
    psis = stream(70, amplitude=9.5, seed=16)
    a = SVRPredictor(engine=engine, max_samples=20, window=2, gamma=gamma)  # type: ignore[arg-type]
    a.predict_sequence(psis[:split])
    if cached:
        a.predict_next()
    state = a.state_dict()
    b = SVRPredictor(engine=engine, max_samples=20, window=2, gamma=gamma)  # type: ignore[arg-type]
    b.predict_sequence(stream(9, seed=17))  # state to be overwritten
    b.load_state_dict(state)
    assert b.n_inputs == a.n_inputs
    np.testing.assert_array_equal(
        a.predict_sequence(psis[split:]), b.predict_sequence(psis[split:])
    )


def test_state_dict_contents() -> None:
    p = SVRPredictor(engine="fast", max_samples=5)
    p.predict_sequence(stream(12, seed=18))
    state = p.state_dict()
    assert state["n_inputs"] == 12
    np.testing.assert_array_equal(state["history"], stream(12, seed=18)[-6:])
    assert state["alpha"].shape == (5,)
    assert state["alpha_star"].shape == (5,)
    assert np.all((state["alpha"] >= 0) & (state["alpha"] <= p.C))
    assert state["f"].shape == (5,)
    assert 0 <= state["f_valid"] <= 5
    assert state["cached_forecast"] is None


def test_load_state_dict_rejects_other_config() -> None:
    state = SVRPredictor(engine="exact").state_dict()
    with pytest.raises(ConfigError, match="config"):
        SVRPredictor(engine="exact", window=2).load_state_dict(state)


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda s: s.pop("history"), "history"),
        (lambda s: s.update(history=np.array([np.nan])), "history"),
        (lambda s: s.update(n_inputs=-1), "n_inputs"),
        (lambda s: s.update(history=np.zeros(3)), "history"),
        (lambda s: s.pop("alpha"), "alpha"),
        (lambda s: s.update(alpha=np.zeros(1)), "alpha"),
        (lambda s: s.pop("f"), "f"),
        (lambda s: s.update(f=np.zeros(2)), "f"),
        (lambda s: s.update(f_valid=99), "f_valid"),
        (lambda s: s.update(alpha=np.full(4, 2.0)), "alpha"),  # outside [0, C]
        (lambda s: s.pop("kernel_gamma"), "kernel_gamma"),
        (lambda s: s.update(kernel_gamma=-1.0), "kernel_gamma"),
        (lambda s: s.update(cached_forecast=math.inf), "cached_forecast"),
    ],
)
def test_load_state_dict_rejects_malformed(mutate: object, field: str) -> None:
    p = SVRPredictor(engine="fast")
    p.predict_sequence(stream(5, seed=19))
    state = p.state_dict()
    mutate(state)  # type: ignore[operator]
    with pytest.raises(ConfigError, match=field):
        SVRPredictor(engine="fast").load_state_dict(state)


def test_load_state_dict_rejects_non_dict() -> None:
    with pytest.raises(ConfigError, match="state"):
        SVRPredictor().load_state_dict([1, 2])  # type: ignore[arg-type]


# --------------------------------------------------------------------------- configuration


def test_defaults_and_repr() -> None:
    p = SVRPredictor()
    assert (p.engine, p.features, p.window, p.C, p.epsilon, p.gamma, p.tol) == (
        "exact",
        "ar",
        1,
        1.0,
        0.1,
        "scale",
        1e-3,
    )
    assert (p.max_samples, p.min_samples) == (100, 1)
    q = eval(repr(SVRPredictor(engine="fast", gamma=0.5, window=3)), {"SVRPredictor": SVRPredictor})
    assert repr(q) == repr(SVRPredictor(engine="fast", gamma=0.5, window=3))
    assert q.gamma == 0.5


BASE_STREAM = stream(140, amplitude=2.5, seed=20)


def _run(**kwargs: object) -> np.ndarray:
    p = SVRPredictor(**kwargs)  # type: ignore[arg-type]
    return p.predict_sequence(BASE_STREAM)


@pytest.mark.parametrize(
    "change",
    [
        {"engine": "fast"},
        {"features": "time"},
        {"window": 2},
        {"C": 0.3},
        {"epsilon": 0.5},
        {"gamma": 3.0},
        {"tol": 0.5},
        {"max_samples": 20},
        {"min_samples": 10},
    ],
)
def test_each_argument_changes_behaviour(change: dict[str, object]) -> None:
    assert not np.array_equal(_run(engine="exact"), _run(**{"engine": "exact", **change}))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"engine": "libsvm"}, "engine"),
        ({"engine": 1}, "engine"),
        ({"features": "lags"}, "features"),
        ({"window": 0}, "window"),
        ({"window": 1.5}, "window"),
        ({"window": True}, "window"),
        ({"C": 0.0}, "C"),
        ({"C": -1.0}, "C"),
        ({"C": math.nan}, "C"),
        ({"C": "1"}, "C"),
        ({"epsilon": -0.1}, "epsilon"),
        ({"epsilon": math.inf}, "epsilon"),
        ({"gamma": "auto"}, "gamma"),
        ({"gamma": 0.0}, "gamma"),
        ({"gamma": -2.0}, "gamma"),
        ({"gamma": None}, "gamma"),
        ({"tol": 0.0}, "tol"),
        ({"max_samples": 0}, "max_samples"),
        ({"max_samples": 2.0}, "max_samples"),
        ({"min_samples": 0}, "min_samples"),
        ({"min_samples": 101}, "min_samples"),
    ],
)
def test_bad_arguments_raise_config_error(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field) as info:
        SVRPredictor(**kwargs)  # type: ignore[arg-type]
    value = next(iter(kwargs.values()))
    assert repr(value) in str(info.value) or str(value) in str(info.value)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "1.0", None, True])
def test_bad_psi_raises_input_error(engine: str, bad: object) -> None:
    p = SVRPredictor(engine=engine)
    with pytest.raises(InputError, match="psi"):
        p.update(bad)  # type: ignore[arg-type]
    assert p.n_inputs == 0


@pytest.mark.parametrize("engine", ENGINES)
def test_bad_sequence_raises_and_keeps_state(engine: str) -> None:
    p = SVRPredictor(engine=engine)
    p.predict_sequence(np.array([0.1, 0.2]))
    with pytest.raises(InputError, match="psis"):
        p.predict_sequence(np.array([0.3, np.nan]))
    with pytest.raises(InputError, match="psis"):
        p.predict_sequence(np.zeros((2, 2)))
    assert p.n_inputs == 2


# --------------------------------------------------------------------------- properties


@settings(max_examples=25, deadline=None)
@given(
    psis=st.lists(
        st.floats(min_value=-10, max_value=10, allow_nan=False, allow_infinity=False),
        min_size=0,
        max_size=40,
    ),
    engine=st.sampled_from(["exact", "fast"]),
    window=st.integers(min_value=1, max_value=4),
    features=st.sampled_from(["ar", "time"]),
)
def test_property_sequence_equals_loop(
    psis: list[float], engine: str, window: int, features: str
) -> None:
    arr = np.array(psis, dtype=np.float64)
    a = SVRPredictor(engine=engine, window=window, features=features, max_samples=15)
    b = SVRPredictor(engine=engine, window=window, features=features, max_samples=15)
    fa = a.predict_sequence(arr)
    fb = loop(b, arr)
    np.testing.assert_array_equal(fa, fb)
    assert np.all(np.isfinite(fa))


@settings(max_examples=30, deadline=None)
@given(
    before=st.lists(st.floats(min_value=-10, max_value=10), min_size=0, max_size=40),
    after=st.lists(st.floats(min_value=-10, max_value=10), min_size=0, max_size=40),
    engine=st.sampled_from(["exact", "fast"]),
    window=st.integers(min_value=1, max_value=3),
    features=st.sampled_from(["ar", "time"]),
    gamma=st.sampled_from(["scale", 0.5]),
)
def test_property_reset_in_place_is_a_fresh_predictor(
    before: list[float], after: list[float], engine: str, window: int, features: str, gamma: object
) -> None:
    # reset() keeps the arrays and their stale entries: nothing may read them (the
    # window of 12 pairs also covers the shifting of a full window before the reset)
    kw = {"engine": engine, "window": window, "features": features, "gamma": gamma}
    used = SVRPredictor(max_samples=12, **kw)  # type: ignore[arg-type]
    used.predict_sequence(np.array(before, dtype=np.float64))
    used.predict_next()
    used.reset()
    fresh = SVRPredictor(max_samples=12, **kw)  # type: ignore[arg-type]
    arr = np.array(after, dtype=np.float64)
    np.testing.assert_array_equal(used.predict_sequence(arr), fresh.predict_sequence(arr))
    a, b = used.state_dict(), fresh.state_dict()
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(
            np.asarray(a[key], dtype=object), np.asarray(b[key], dtype=object), err_msg=key
        )


@pytest.mark.parametrize("gamma", [0.5, "scale"])
def test_fast_warm_start_state_is_consistent(gamma: object) -> None:
    # 80 inputs through a window of 30 pairs: the leaving pairs hand over their coefficients
    p = SVRPredictor(engine="fast", gamma=gamma, max_samples=30)  # type: ignore[arg-type]
    p.predict_sequence(stream(80, amplitude=2.5, seed=21))
    p.predict_next()
    state = p.state_dict()
    beta = state["alpha"] - state["alpha_star"]
    assert np.all((state["alpha"] >= 0) & (state["alpha"] <= p.C))
    assert np.all((state["alpha_star"] >= 0) & (state["alpha_star"] <= p.C))
    assert abs(beta.sum()) <= 1e-9  # the equality constraint of the dual
    X, _, _ = p.training_data()
    g = 0.5 if gamma == 0.5 else 1.0 / X.var()
    K = np.exp(-g * (X - X.T) ** 2)
    m = state["f_valid"]
    assert m == 30
    # the fast kernel's exp has a relative error below 7.5e-9 (exp_poly7)
    bound = 7.5e-9 * float(np.abs(beta).sum()) + 1e-12
    np.testing.assert_allclose(state["f"][:m], (K @ beta)[:m], rtol=0, atol=bound)


def test_fast_exp_poly7_accuracy() -> None:
    from sgeval.predictors._numba import numerics

    xs = np.concatenate([np.linspace(-708.0, 0.0, 20001), -np.geomspace(1e-300, 50.0, 2001)])
    ref = np.exp(xs)
    got = np.empty_like(xs)
    numerics.exp_poly7_array(xs, got)
    assert np.max(np.abs(got - ref) / ref) <= 7.5e-9  # the documented bound
    got0 = np.empty(1)
    numerics.exp_poly7_array(np.zeros(1), got0)
    assert got0[0] == 1.0  # the kernel diagonal is exactly 1


@given(
    engine=st.sampled_from(["exact", "fast"]),
    window=st.sampled_from([1, 3]),
    max_samples=st.integers(2, 12),
    n=st.integers(0, 40),
    seed=st.integers(0, 2**16),
)
@settings(max_examples=40, deadline=None)
def test_distance_triangle_is_the_lower_triangle_of_d(
    engine: str, window: int, max_samples: int, n: int, seed: int
) -> None:
    # The fast engine's kernel pass reads the squared distances from the packed triangle
    # that push() keeps beside D, also while the window is full and shifts, and after a
    # state round trip (which replays the inputs).
    from sgeval.predictors._numba.window import I_NP

    x = np.random.default_rng(seed).uniform(-3.0, 3.0, n)
    p = SVRPredictor(engine=engine, window=window, max_samples=max_samples)
    p.predict_sequence(x)
    q = SVRPredictor(engine=engine, window=window, max_samples=max_samples)
    q.load_state_dict(p.state_dict())
    for pred in (p, q):
        st_ = pred._st
        npairs = int(st_.ints[I_NP])
        want = np.concatenate([st_.D[s, : s + 1] for s in range(npairs)] or [np.empty(0)])
        assert st_.Dtri[: want.shape[0]].tobytes() == want.tobytes()
        assert np.array_equal(st_.D[:npairs, :npairs], st_.D[:npairs, :npairs].T)


@given(
    gamma=st.one_of(st.just("scale"), st.floats(0.01, 5.0)),
    max_samples=st.integers(2, 40),
    n=st.integers(0, 60),
    seed=st.integers(0, 2**16),
)
@settings(max_examples=40, deadline=None)
def test_toeplitz_rows_are_the_kernel_rows(
    gamma: str | float, max_samples: int, n: int, seed: int
) -> None:
    # With time features a new gamma leaves the kernel in Scratch.toe; its row views are
    # bit for bit the rows that K holds once the same gamma computes them there.
    from sgeval.predictors._numba import warm
    from sgeval.predictors._numba.window import F_KGAMMA, I_NP, scale_gamma

    x = np.random.default_rng(seed).uniform(-3.0, 3.0, n)
    p = SVRPredictor(engine="fast", features="time", gamma=gamma, max_samples=max_samples)
    p.predict_sequence(x)
    st_, sc_ = p._st, p._sc
    npairs = int(st_.ints[I_NP])
    g = p._pr.gamma if p._pr.gamma > 0 else scale_gamma(st_.PX, npairs, sc_.v0, sc_.v1)
    st_.fl[F_KGAMMA] = np.nan  # a new gamma
    assert warm.kernel(st_, sc_, npairs, g, True) == (npairs > 0)
    rows = [warm.row_of(st_.K, sc_.toe, True, s)[:npairs].copy() for s in range(npairs)]
    assert not warm.kernel(st_, sc_, npairs, g, True)  # the same gamma: the rows go to K
    for s in range(npairs):
        assert rows[s].tobytes() == st_.K[s, :npairs].tobytes()


def test_fast_kernel_value_is_exp_poly7_above_its_floor() -> None:
    from sgeval.predictors._numba import numerics, warm

    xs = np.concatenate([np.linspace(-460.0, 0.0, 4001), -np.geomspace(1e-300, 50.0, 201), [1e-15]])
    want = np.empty_like(xs)
    numerics.exp_poly7_array(xs, want)
    got = np.array([warm._kval(float(x)) for x in xs])
    np.testing.assert_array_equal(got, want)  # the same bits where the kernel is stored
    floor = warm._kval(-460.0)
    assert 1e-200 < floor < 2e-200  # a normal number: no subnormal reaches the solver
    below = np.array([warm._kval(float(x)) for x in (-460.5, -708.0, -1e6, -np.inf)])
    np.testing.assert_array_equal(below, floor)
