"""The fast engine's Newton step (``_numba/newton.py``): feasibility and the KKT equations."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sgeval.predictors._numba import newton, warm, window
from sgeval.predictors.svr import SVRPredictor


def prepared(psis: np.ndarray, **kw: object) -> tuple[SVRPredictor, int]:
    """A fast predictor fed ``psis`` (solved at every input), with one more input pushed
    and the kernel brought up to date: the state ``warm.fit`` hands to ``newton.step``."""
    p = SVRPredictor(engine="fast", **kw)  # type: ignore[arg-type]
    p.predict_sequence(psis[:-1])
    p.predict_next()
    p.update(float(psis[-1]))
    st, sc, pr = p._st, p._sc, p._pr
    n = int(st.ints[window.I_NP])
    g = pr.gamma if pr.gamma > 0 else window.scale_gamma(st.PX, n, sc.v0, sc.v1)
    sc.beta[:n] = st.ap[:n] - st.an[:n]
    warm.kernel(st, sc, n, g, pr.time_features)
    return p, n


def kernel(p: SVRPredictor, n: int) -> np.ndarray:
    return np.array(p._st.K[:n, :n])


def test_step_solves_the_kkt_equations_of_the_free_set() -> None:
    # C = 100 keeps every multiplier off its upper bound: the first solve is the last
    psis = np.array([0.0, 1.0, 0.2, -0.9, 0.7, 0.1, -0.5, 1.2, 0.3, -1.1, 0.9])
    p, n = prepared(psis, C=100.0, gamma=0.5, features="time")
    st, pr = p._st, p._pr
    newton.step(st, p._sc, pr, n)
    ap, an, y = st.ap[:n], st.an[:n], st.Py[:n]
    beta = ap - an
    f = kernel(p, n) @ beta
    np.testing.assert_allclose(st.fv[:n], f, rtol=0, atol=1e-10)
    free_p = (ap > 0) & (ap < pr.C)
    free_n = (an > 0) & (an < pr.C)
    assert free_p.sum() + free_n.sum() >= 3
    # (K beta)_c - rho = y_c - s_c epsilon on the free set, for one rho
    rho = np.concatenate(
        [f[free_p] - (y[free_p] - pr.epsilon), f[free_n] - (y[free_n] + pr.epsilon)]
    )
    assert np.ptp(rho) <= 1e-9
    assert abs(beta.sum()) <= 1e-12


def test_step_stays_feasible_with_duplicate_pairs() -> None:
    # AR features on an alternating stream: duplicate pairs (K singular; K_FF may be)
    psis = np.array([1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    p, n = prepared(psis, C=100.0, gamma=0.5, features="ar")
    st = p._st
    newton.step(st, p._sc, p._pr, n)
    K = kernel(p, n)
    assert np.linalg.matrix_rank(K) < n  # the premise: duplicate pairs
    beta = st.ap[:n] - st.an[:n]
    np.testing.assert_allclose(st.fv[:n], K @ beta, rtol=0, atol=1e-10)
    # feasible whether or not a step was taken
    assert abs(beta.sum()) <= 1e-12
    assert np.all((st.ap[:n] >= 0) & (st.ap[:n] <= p.C) & (st.an[:n] >= 0) & (st.an[:n] <= p.C))


@settings(max_examples=40, deadline=None)
@given(
    psis=st.lists(st.floats(min_value=-10, max_value=10), min_size=3, max_size=40),
    features=st.sampled_from(["ar", "time"]),
    gamma=st.sampled_from(["scale", 0.5]),
    C=st.sampled_from([0.1, 1.0, 10.0]),
)
def test_property_step_keeps_the_box_and_the_equality_constraint(
    psis: list[float], features: str, gamma: object, C: float
) -> None:
    p, n = prepared(np.array(psis), C=C, gamma=gamma, features=features)
    st = p._st
    if n < p.min_samples:
        return
    newton.step(st, p._sc, p._pr, n)
    ap, an = st.ap[:n], st.an[:n]
    assert np.all((ap >= 0) & (ap <= C) & (an >= 0) & (an <= C))
    assert not np.any((ap > 0) & (an > 0))
    beta = ap - an
    assert abs(beta.sum()) <= 1e-9 * max(1.0, C * n)
    K = kernel(p, n)
    np.testing.assert_allclose(st.fv[:n], K @ beta, rtol=0, atol=1e-9 * max(1.0, C * n))
