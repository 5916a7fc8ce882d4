"""The exact engine against scikit-learn: the solver, its arithmetic helpers and the protocol."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.linalg.blas import ddot
from sklearn.exceptions import ConvergenceWarning
from sklearn.svm import SVR

from sgeval.predictors._numba import libsvm, numerics, smo
from sgeval.predictors._numba.window import Params, allocate
from sgeval.predictors.blas import ddot_form
from sgeval.predictors.svr import SVRPredictor

TOL_DF = 1e-9  # the documented bound, for arbitrary streams (property test)


def actions(n_actions: int, amplitude: float, seed: int) -> np.ndarray:
    """i.i.d. psi = A U, U ~ Uniform(-1, 1), 100 inputs per action."""
    return amplitude * np.random.default_rng(seed).uniform(-1.0, 1.0, (n_actions, 100))


def run(engine: str, streams: np.ndarray, **kwargs: object) -> np.ndarray:
    p = SVRPredictor(engine=engine, **kwargs)  # type: ignore[arg-type]
    out = []
    for psis in streams:
        p.reset()
        out.append(p.predict_sequence(psis))
    return np.concatenate(out)


# --------------------------------------------------------------------------- protocol level

CONFIGS = [
    {"features": "ar", "window": 1},
    {"features": "ar", "window": 3},
    {"features": "time"},
]


@pytest.mark.parametrize("amplitude", [0.5, 2.5, 9.5])
@pytest.mark.parametrize("config", CONFIGS, ids=["ar1", "ar3", "time"])
@pytest.mark.parametrize("gamma", ["scale", 0.5])
def test_exact_matches_sklearn(amplitude: float, config: dict[str, object], gamma: object) -> None:
    # 18 configurations x 2 actions x 100 inputs = 3,600 forecasts in all
    streams = actions(2, amplitude, seed=int(amplitude * 10) + len(config))
    ref = run("sklearn", streams, gamma=gamma, **config)
    got = run("exact", streams, gamma=gamma, **config)
    np.testing.assert_array_equal(got, ref)  # max |df| = 0.0


def test_exact_matches_sklearn_with_shrinking_and_sliding_window() -> None:
    # large C and a thin tube need hundreds of SMO iterations per fit, so libsvm's
    # shrinking, gradient reconstruction and G_bar all take part; max_samples=30 slides
    streams = actions(1, 2.5, seed=99)
    kwargs = {"C": 200.0, "epsilon": 0.01, "max_samples": 30}
    ref = run("sklearn", streams, **kwargs)
    got = run("exact", streams, **kwargs)
    np.testing.assert_array_equal(got, ref)


@pytest.mark.parametrize("engine_kwargs", [{"C": 3.0, "epsilon": 0.0}, {"tol": 0.1}])
def test_exact_matches_sklearn_other_settings(engine_kwargs: dict[str, float]) -> None:
    streams = actions(1, 9.5, seed=5)
    ref = run("sklearn", streams, window=2, **engine_kwargs)
    got = run("exact", streams, window=2, **engine_kwargs)
    np.testing.assert_array_equal(got, ref)


@pytest.mark.slow
def test_exact_matches_sklearn_20000_inputs() -> None:
    n_total = 0
    worst = 0.0
    for k, (amplitude, config, gamma) in enumerate(
        [(a, c, g) for a in (0.5, 2.5, 9.5) for c in CONFIGS for g in ("scale", 0.5)]
    ):
        streams = actions(12, amplitude, seed=1000 + k)  # 18 x 1,200 = 21,600 inputs
        ref = run("sklearn", streams, gamma=gamma, **config)
        got = run("exact", streams, gamma=gamma, **config)
        worst = max(worst, float(np.max(np.abs(got - ref))))
        n_total += ref.size
    assert n_total >= 20_000
    assert worst == 0.0


# --------------------------------------------------------------------------- solver level


def libsvm_kernel(x: np.ndarray, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """The solver's float32-rounded RBF matrix and double diagonal for 1-D inputs, formed
    as libsvm does: (x_i^2 + x_j^2) - 2 x_i x_j, the C library's exp."""
    xsq = x * x
    D = (xsq[:, None] + xsq[None, :]) - 2.0 * np.outer(x, x)
    K = np.array([[np.float32(math.exp(-gamma * d)) for d in row] for row in D], dtype=np.float64)
    qdiag = np.array([math.exp(-gamma * D[i, i]) for i in range(len(x))])
    return K, qdiag


def solve(
    x: np.ndarray,
    y: np.ndarray,
    *,
    C: float,
    epsilon: float,
    gamma: float,
    tol: float = 1e-3,
    shrinking: bool = True,
    max_iter: int = -1,
) -> tuple[np.ndarray, float, int]:
    n = len(x)
    st, sc = allocate(n, 1, n)
    st.K[:], st.qdiag[:] = libsvm_kernel(x, gamma)
    st.Py[:] = y
    pr = Params(
        exact=True,
        time_features=False,
        window=1,
        min_samples=1,
        C=C,
        epsilon=epsilon,
        gamma=gamma,
        tol=tol,
        shrinking=shrinking,
        max_iter=max_iter,
        dot_fused=True,
    )
    rho, n_iter = libsvm.solve(st, sc, pr, n)
    return sc.coef.copy(), rho, n_iter


PROBLEMS = [
    # (n, C, epsilon, noise): the last three run into libsvm's shrinking
    (40, 1.0, 0.1, 0.3),
    (99, 1.0, 0.1, 1.0),
    (150, 10.0, 0.01, 0.3),
    (100, 100.0, 0.01, 0.3),
    (60, 1000.0, 0.001, 0.3),
]


@pytest.mark.parametrize(("n", "C", "epsilon", "noise"), PROBLEMS)
@pytest.mark.parametrize("shrinking", [True, False])
def test_solver_reproduces_libsvm_bit_for_bit(
    n: int, C: float, epsilon: float, noise: float, shrinking: bool
) -> None:
    rng = np.random.default_rng(n)
    x = rng.uniform(-3, 3, n)
    y = np.sin(x) + noise * rng.standard_normal(n)
    gamma = 0.7
    model = SVR(C=C, epsilon=epsilon, gamma=gamma, shrinking=shrinking).fit(x[:, None], y)
    coef, rho, n_iter = solve(x, y, C=C, epsilon=epsilon, gamma=gamma, shrinking=shrinking)
    # the same iterations, the same support vectors, the same coefficients and intercept
    assert n_iter == model.n_iter_
    np.testing.assert_array_equal(np.flatnonzero(coef), model.support_)
    np.testing.assert_array_equal(coef[model.support_], model.dual_coef_[0])
    assert -rho == model.intercept_[0]


def test_solver_problems_do_exercise_shrinking() -> None:
    # shrinking first runs after min(2l, 1000) + 1 iterations
    for n, C, epsilon, noise in PROBLEMS[2:]:
        rng = np.random.default_rng(n)
        x = rng.uniform(-3, 3, n)
        y = np.sin(x) + noise * rng.standard_normal(n)
        _, _, n_iter = solve(x, y, C=C, epsilon=epsilon, gamma=0.7)
        assert n_iter > min(2 * n, 1000) + 1


@pytest.mark.parametrize("max_iter", [1, 5, 50])
def test_solver_max_iter_like_sklearn(max_iter: int) -> None:
    rng = np.random.default_rng(7)
    x = rng.uniform(-3, 3, 80)
    y = np.sin(x) + 0.3 * rng.standard_normal(80)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = SVR(C=100.0, epsilon=0.01, gamma=0.7, max_iter=max_iter).fit(x[:, None], y)
    coef, rho, n_iter = solve(x, y, C=100.0, epsilon=0.01, gamma=0.7, max_iter=max_iter)
    assert n_iter == model.n_iter_ == max_iter
    np.testing.assert_array_equal(coef[model.support_], model.dual_coef_[0])
    assert -rho == model.intercept_[0]


def test_one_sample_like_sklearn() -> None:
    model = SVR(gamma="scale").fit(np.array([[0.3]]), np.array([-1.2]))
    coef, rho, n_iter = solve(np.array([0.3]), np.array([-1.2]), C=1.0, epsilon=0.1, gamma=1.0)
    assert model.support_.size == 0
    assert not np.any(coef)
    assert n_iter == model.n_iter_ == 0
    assert -rho == model.intercept_[0]
    assert model._gamma == 1.0  # X.var() == 0 -> gamma 1


# --------------------------------------------------------------------------- arithmetic


def libsvm_clip(
    ai: float, aj: float, gi: float, gj: float, same: bool, quad: float, C: float
) -> tuple[float, float]:
    """libsvm's two-variable update as its ``Solver::Solve`` writes it (``C_i = C_j = C``)."""
    if not same:
        delta = (-gi - gj) / quad
        diff = ai - aj
        ai += delta
        aj += delta
        if diff > 0:
            if aj < 0:
                aj, ai = 0.0, diff
        elif ai < 0:
            ai, aj = 0.0, -diff
        if diff > 0:
            if ai > C:
                ai, aj = C, C - diff
        elif aj > C:
            aj, ai = C, C + diff
        return ai, aj
    delta = (gi - gj) / quad
    total = ai + aj
    ai -= delta
    aj += delta
    if total > C:
        if ai > C:
            ai, aj = C, total - C
    elif aj < 0:
        aj, ai = 0.0, total
    if total > C:
        if aj > C:
            aj, ai = C, total - C
    elif ai < 0:
        ai, aj = 0.0, total
    return ai, aj


def test_clip_step_is_libsvms_update_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    C = 1.0
    alphas = [0.0, -0.0, 1e-300, 0.3, 0.5, 1.0 - 1e-16, 1.0]
    grads = [0.0, -0.0, 1e-12, -0.7, 0.7, 3.0, -3.0]
    cases = [
        (ai, aj, gi, gj, same, 0.9)
        for ai in alphas
        for aj in alphas
        for gi in grads
        for gj in grads[::2]
        for same in (False, True)
    ]
    cases += [
        (*rng.uniform(0, C, 2), *rng.normal(0, 2, 2), bool(rng.integers(2)), rng.uniform(1e-12, 2))
        for _ in range(2000)
    ]
    for ai, aj, gi, gj, same, quad in cases:
        got = smo.clip_step(ai, aj, gi, gj, same, quad, C)
        want = libsvm_clip(ai, aj, gi, gj, same, quad, C)
        case = (ai, aj, gi, gj, same, quad)
        assert np.array_equal(np.array(got).view(np.int64), np.array(want).view(np.int64)), case


@settings(max_examples=60, deadline=None)
@given(
    arrays(
        np.float64,
        st.integers(min_value=1, max_value=700),
        elements=st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False),
    )
)
def test_np_sum_var_mean_bit_for_bit(a: np.ndarray) -> None:
    n = a.shape[0]
    assert numerics.np_sum(a, 0, n) == a.sum()
    assert numerics.np_mean(a, n) == a.mean()
    assert numerics.np_var(a, n, np.empty(n)) == a.var()


def test_np_var_of_2d_array_like_numpy() -> None:
    rng = np.random.default_rng(3)
    for rows in (1, 7, 43, 100, 129, 300):
        X = rng.standard_normal((rows, 3)) * 4.0
        flat = np.ascontiguousarray(X).ravel()
        assert numerics.np_var(flat, flat.size, np.empty(flat.size)) == X.var()


def test_dot_products_as_the_installed_ddot_forms_them() -> None:
    form = ddot_form()
    assert form in ("fused", "plain"), (
        "this machine's BLAS forms short dot products in neither known way: the exact "
        "engine's AR windows of 2 or more cannot equal scikit-learn here"
    )
    rng = np.random.default_rng(4)
    for n in range(1, 16):
        for _ in range(200):
            a = rng.standard_normal(n)
            b = rng.standard_normal(n)
            ours = numerics.dot_fma(a, b) if form == "fused" else numerics.dot_plain(a, b, n)
            assert ours == ddot(a, b), (form, n)


def test_exp_fast_accuracy() -> None:
    xs = np.concatenate([np.linspace(-708.0, 0.0, 20001), -np.geomspace(1e-300, 50.0, 2001)])
    ref = np.array([math.exp(v) for v in xs])
    got = np.empty_like(xs)
    numerics.exp_fast_array(xs, got)
    assert np.max(np.abs(got - ref) / ref) <= 4 * np.finfo(np.float64).eps
    assert numerics.exp_fast(0.0) == 1.0


def test_float32_kernel_row_equals_c_library() -> None:
    rng = np.random.default_rng(5)
    # distances with exp(-g d) spread over float32's normal, subnormal and zero ranges
    d = np.concatenate([rng.uniform(0, 5, 20000), rng.uniform(80, 110, 5000), [0.0, 1e-300]])
    for gamma in (0.37, 1.0, 2.9):
        row = np.empty_like(d)
        libsvm.exp_row_f32(d, row, d.size, gamma)
        ref = np.array([np.float32(math.exp(-gamma * v)) for v in d], dtype=np.float64)
        np.testing.assert_array_equal(row, ref)


def test_float32_kernel_row_near_midpoints() -> None:
    # arguments whose exp lies within a few ulps of a float32 rounding midpoint
    rng = np.random.default_rng(6)
    f = rng.uniform(0.01, 1.0, 3000).astype(np.float32)
    mid = f.astype(np.float64) + np.spacing(f).astype(np.float64) / 2
    d = -np.log(mid)  # gamma = 1: exp(-d) ~ midpoint
    row = np.empty_like(d)
    libsvm.exp_row_f32(d, row, d.size, 1.0)
    ref = np.array([np.float32(math.exp(-v)) for v in d], dtype=np.float64)
    np.testing.assert_array_equal(row, ref)


@settings(max_examples=30, deadline=None)
@given(
    psis=st.lists(
        st.one_of(
            st.floats(-1e6, 1e6, allow_nan=False),
            st.sampled_from([0.0, 1.0, -1.0, 1e-300, 1e6]),
        ),
        min_size=1,
        max_size=20,
    ),
    window=st.integers(1, 3),
    features=st.sampled_from(["ar", "time"]),
)
def test_property_exact_matches_sklearn_on_any_stream(
    psis: list[float], window: int, features: str
) -> None:
    arr = np.array(psis)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ref = SVRPredictor(engine="sklearn", window=window, features=features).predict_sequence(arr)
        got = SVRPredictor(engine="exact", window=window, features=features).predict_sequence(arr)
        fast = SVRPredictor(engine="fast", window=window, features=features).predict_sequence(arr)
    assert np.all(np.isfinite(got)) and np.all(np.isfinite(fast))
    scale = max(1.0, float(np.max(np.abs(arr))))
    assert np.max(np.abs(got - ref)) <= TOL_DF + 1e-14 * scale  # noise at |psi| ~ 1e6
