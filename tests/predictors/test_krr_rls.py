"""KRRPredictor and RLSPredictor against direct solutions, plus their bookkeeping."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.errors import ConfigError, InputError
from sgeval.predictors.base import Predictor
from sgeval.predictors.krr import KRRPredictor
from sgeval.predictors.rls import RLSPredictor


def stream(n: int, amplitude: float = 2.5, seed: int = 0) -> np.ndarray:
    return amplitude * np.random.default_rng(seed).uniform(-1.0, 1.0, n)


def loop(p: KRRPredictor | RLSPredictor, psis: np.ndarray) -> np.ndarray:
    out = np.empty(len(psis))
    for j, psi in enumerate(psis):
        out[j] = p.predict_next()
        p.update(float(psi))
    return out


# --------------------------------------------------------------------------- KRR


def krr_direct(
    h: np.ndarray, *, features: str, window: int, gamma: float, alpha: float, max_samples: int
) -> float:
    """k(q)^T (K + alpha I)^{-1} y on the protocol's pairs, by np.linalg.solve."""
    n = len(h)
    if features == "ar":
        js = list(range(window, n))[-max_samples:]
        X = np.array([h[j - window : j] for j in js])
        q = h[n - window :]
    else:
        js = list(range(n))[-max_samples:]
        X = np.array([[float(j)] for j in js])
        q = np.array([float(n)])
    y = h[js]
    K = np.exp(-gamma * ((X[:, None, :] - X[None, :, :]) ** 2).sum(-1))
    a = np.linalg.solve(K + alpha * np.eye(len(y)), y)
    return float(np.exp(-gamma * ((X - q) ** 2).sum(-1)) @ a)


@pytest.mark.parametrize(
    ("features", "window", "max_samples"),
    [("ar", 1, 100), ("ar", 3, 100), ("ar", 2, 12), ("time", 1, 100), ("time", 1, 9)],
)
def test_krr_equals_direct_solve(features: str, window: int, max_samples: int) -> None:
    psis = stream(45, seed=1)
    p = KRRPredictor(
        features=features, window=window, gamma=0.8, alpha=0.5, max_samples=max_samples
    )
    f = loop(p, psis)
    for n in range(len(psis)):
        pairs = max(0, n - window) if features == "ar" else n
        if pairs == 0:
            continue
        ref = krr_direct(
            psis[:n],
            features=features,
            window=window,
            gamma=0.8,
            alpha=0.5,
            max_samples=max_samples,
        )
        assert math.isclose(f[n], ref, rel_tol=1e-9, abs_tol=1e-12)


def test_krr_a9_fallback() -> None:
    p = KRRPredictor(window=2, min_samples=3)
    f = loop(p, np.array([1.0, 3.0, 2.0, 6.0, 0.0]))
    np.testing.assert_array_equal(f, [0.0, 1.0, 2.0, 2.0, 3.0])


def test_krr_is_a_predictor_and_repr() -> None:
    p = KRRPredictor(gamma=2.0)
    assert isinstance(p, Predictor)
    q = eval(repr(p), {"KRRPredictor": KRRPredictor})
    assert repr(q) == repr(p)


def test_krr_sequence_equals_loop_and_continues() -> None:
    psis = stream(130, amplitude=9.5, seed=2)
    a = KRRPredictor(max_samples=30)
    b = KRRPredictor(max_samples=30)
    whole = a.predict_sequence(psis)
    np.testing.assert_array_equal(whole, loop(b, psis))
    c = KRRPredictor(max_samples=30)
    np.testing.assert_array_equal(
        whole, np.concatenate([c.predict_sequence(psis[:50]), c.predict_sequence(psis[50:])])
    )


@pytest.mark.parametrize("split", [0, 3, 40, 75])
def test_krr_state_dict_round_trip(split: int) -> None:
    psis = stream(100, seed=3)
    a = KRRPredictor(window=2, max_samples=25)
    a.predict_sequence(psis[:split])
    b = KRRPredictor(window=2, max_samples=25)
    b.predict_sequence(stream(7, seed=4))
    b.load_state_dict(a.state_dict())
    np.testing.assert_array_equal(
        a.predict_sequence(psis[split:]), b.predict_sequence(psis[split:])
    )


def test_krr_reset_and_determinism() -> None:
    psis = stream(40, seed=5)
    a = KRRPredictor()
    a.predict_sequence(stream(60, seed=6))
    a.reset()
    assert a.n_inputs == 0 and a.n_pairs == 0
    np.testing.assert_array_equal(a.predict_sequence(psis), KRRPredictor().predict_sequence(psis))


def test_krr_constant_input() -> None:
    # K = ones: the forecast is n / (n + alpha) times the constant
    f = KRRPredictor(alpha=1.0).predict_sequence(np.full(10, 2.0))
    for n in range(2, 10):
        m = n - 1
        assert math.isclose(f[n], 2.0 * m / (m + 1.0), rel_tol=1e-12)


@pytest.mark.parametrize(
    "change",
    [
        {"features": "time"},
        {"window": 2},
        {"gamma": 3.0},
        {"alpha": 0.1},
        {"max_samples": 10},
        {"min_samples": 5},
    ],
)
def test_krr_each_argument_changes_behaviour(change: dict[str, object]) -> None:
    psis = stream(60, seed=7)
    base = KRRPredictor().predict_sequence(psis)
    assert not np.array_equal(base, KRRPredictor(**change).predict_sequence(psis))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"features": "x"}, "features"),
        ({"window": 0}, "window"),
        ({"gamma": 0.0}, "gamma"),
        ({"gamma": "scale"}, "gamma"),
        ({"alpha": -1.0}, "alpha"),
        ({"alpha": 0.0}, "alpha"),
        ({"max_samples": 0}, "max_samples"),
        ({"min_samples": 0}, "min_samples"),
        ({"min_samples": 200}, "min_samples"),
    ],
)
def test_krr_bad_arguments(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        KRRPredictor(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [math.nan, math.inf, "x", None])
def test_krr_bad_psi(bad: object) -> None:
    p = KRRPredictor()
    with pytest.raises(InputError, match="psi"):
        p.update(bad)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="psis"):
        p.predict_sequence(np.array([0.0, math.nan]))
    assert p.n_inputs == 0


def test_krr_bad_state() -> None:
    p = KRRPredictor()
    state = p.state_dict()
    with pytest.raises(ConfigError, match="config"):
        KRRPredictor(alpha=2.0).load_state_dict(state)
    state["L"] = np.zeros((3, 3))
    with pytest.raises(ConfigError, match="L"):
        p.load_state_dict(state)
    with pytest.raises(ConfigError, match="state"):
        p.load_state_dict("no")  # type: ignore[arg-type]


# --------------------------------------------------------------------------- RLS


def rls_batch(
    h: np.ndarray, *, window: int, forgetting: float, delta: float, bias: bool
) -> np.ndarray:
    """argmin sum_j lam^(m-j) (y_j - w.phi_j)^2 + lam^m / delta |w|^2, by np.linalg.solve."""
    rows = [list(h[j - window : j]) + ([1.0] if bias else []) for j in range(window, len(h))]
    Phi = np.array(rows)
    y = h[window:]
    m = len(y)
    wts = forgetting ** np.arange(m - 1, -1, -1)
    A = Phi.T @ (wts[:, None] * Phi) + (forgetting**m / delta) * np.eye(Phi.shape[1])
    return np.linalg.solve(A, Phi.T @ (wts * y))


@pytest.mark.parametrize(
    ("window", "forgetting", "delta", "bias"),
    [(1, 1.0, 100.0, True), (3, 1.0, 10.0, False), (2, 0.95, 100.0, True), (4, 0.9, 1.0, True)],
)
def test_rls_equals_batch_least_squares(
    window: int, forgetting: float, delta: float, bias: bool
) -> None:
    psis = stream(60, seed=8) + 0.5
    p = RLSPredictor(window=window, forgetting=forgetting, delta=delta, bias=bias)
    for n, psi in enumerate(psis):
        if n > window:
            w = rls_batch(psis[:n], window=window, forgetting=forgetting, delta=delta, bias=bias)
            np.testing.assert_allclose(p.weights, w, rtol=1e-7, atol=1e-9)
            phi = np.concatenate([psis[n - window : n], [1.0] if bias else []])
            assert math.isclose(
                p.predict_next(), float(phi @ p.weights), rel_tol=1e-12, abs_tol=1e-12
            )
        p.update(float(psi))


def test_rls_learns_an_ar_process() -> None:
    rng = np.random.default_rng(9)
    # unit-variance innovations keep the regressors well excited
    h = np.zeros(2000)
    for t in range(2, 2000):
        h[t] = 0.6 * h[t - 1] - 0.3 * h[t - 2] + 0.2 + rng.standard_normal()
    p = RLSPredictor(window=2)
    p.predict_sequence(h)
    np.testing.assert_allclose(p.weights, [-0.3, 0.6, 0.2], atol=0.06)


def test_rls_a9_fallback() -> None:
    p = RLSPredictor(window=3)
    f = loop(p, np.array([1.0, 2.0, 6.0, 4.0]))
    np.testing.assert_array_equal(f[:4], [0.0, 1.0, 1.5, 3.0])


def test_rls_sequence_equals_loop_and_state() -> None:
    psis = stream(80, seed=10)
    a = RLSPredictor(window=2, forgetting=0.97)
    b = RLSPredictor(window=2, forgetting=0.97)
    np.testing.assert_array_equal(a.predict_sequence(psis), loop(b, psis))
    c = RLSPredictor(window=2, forgetting=0.97)
    c.predict_sequence(psis[:33])
    d = RLSPredictor(window=2, forgetting=0.97)
    d.load_state_dict(c.state_dict())
    np.testing.assert_array_equal(c.predict_sequence(psis[33:]), d.predict_sequence(psis[33:]))
    c.reset()
    assert c.n_inputs == 0 and c.predict_next() == 0.0
    assert isinstance(c, Predictor)
    assert repr(eval(repr(c), {"RLSPredictor": RLSPredictor})) == repr(c)


@pytest.mark.parametrize(
    "change", [{"window": 2}, {"forgetting": 0.9}, {"delta": 0.01}, {"bias": False}]
)
def test_rls_each_argument_changes_behaviour(change: dict[str, object]) -> None:
    psis = stream(50, seed=11) + 1.0
    base = RLSPredictor().predict_sequence(psis)
    assert not np.array_equal(base, RLSPredictor(**change).predict_sequence(psis))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"window": 0}, "window"),
        ({"forgetting": 0.0}, "forgetting"),
        ({"forgetting": 1.5}, "forgetting"),
        ({"delta": 0.0}, "delta"),
        ({"delta": math.nan}, "delta"),
        ({"bias": 1}, "bias"),
    ],
)
def test_rls_bad_arguments(kwargs: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        RLSPredictor(**kwargs)  # type: ignore[arg-type]


def test_rls_bad_psi_and_state() -> None:
    p = RLSPredictor()
    with pytest.raises(InputError, match="psi"):
        p.update(math.inf)
    with pytest.raises(InputError, match="psis"):
        p.predict_sequence([[1.0]])
    state = p.state_dict()
    state["P"] = np.eye(5)
    with pytest.raises(ConfigError, match="P"):
        p.load_state_dict(state)
    with pytest.raises(ConfigError, match="config"):
        RLSPredictor(window=2).load_state_dict(RLSPredictor().state_dict())


@settings(max_examples=25, deadline=None)
@given(
    psis=st.lists(st.floats(-10, 10, allow_nan=False), min_size=0, max_size=30),
    window=st.integers(1, 3),
)
def test_property_sequences_equal_loops(psis: list[float], window: int) -> None:
    arr = np.array(psis, dtype=np.float64)
    for make in (
        lambda: KRRPredictor(window=window, max_samples=8),
        lambda: RLSPredictor(window=window),
    ):
        a, b = make(), make()
        fa = a.predict_sequence(arr)
        np.testing.assert_array_equal(fa, loop(b, arr))
        assert np.all(np.isfinite(fa))
