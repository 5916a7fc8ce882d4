"""Python hands the compiled predictors their state as plain tuples.

numba's dispatcher types a plain tuple in C and a NamedTuple in Python, which is slower
(docs/performance.md), so the compiled entry points take either form
(``window.as_state``) and the predictors pass plain tuples.  These tests check both:
that the two forms reach the same arrays, and that the predictors' own calls compile
no NamedTuple signature.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from numba.core import types

from sgeval.predictors import KRRPredictor, RLSPredictor, SVRPredictor, krr, rls
from sgeval.predictors._numba import engine, window


def _named_arguments(dispatcher: Any) -> list[Any]:
    return [t for sig in dispatcher.signatures for t in sig if isinstance(t, types.BaseNamedTuple)]


def test_both_forms_reach_the_same_arrays() -> None:
    p = SVRPredictor(engine="sklearn")
    window.push_history(p._st, 1.5)
    window.push_history(tuple(p._st), 2.5)
    assert p._history().tolist() == [1.5, 2.5]  # one history, written through both forms
    assert int(p._st.ints[window.I_N]) == 2
    window.clear(tuple(p._st))
    assert p.n_inputs == 0


@pytest.mark.parametrize(
    "make",
    [
        lambda: SVRPredictor(engine="fast"),
        lambda: SVRPredictor(engine="exact"),
        lambda: SVRPredictor(engine="fast", features="time", max_samples=20),
    ],
    ids=["fast", "exact", "fast-time-window-20"],
)
def test_svr_calls_compile_plain_tuple_signatures_only(make: Any) -> None:
    p = make()
    x = np.random.default_rng(0).uniform(-1.0, 1.0, 40)
    p.reset()
    p.predict_sequence(x)
    for value in x[:30]:  # the step path, through a full window
        p.predict_next()
        p.update(float(value))
    q = make()
    q.load_state_dict(p.state_dict())
    assert q.predict_next() == p.predict_next()
    for fn in (engine.run, engine.forecast, engine.learn, window.clear):
        assert fn.signatures, fn
        assert _named_arguments(fn) == [], fn


@pytest.mark.parametrize("make", [KRRPredictor, RLSPredictor])
def test_krr_rls_calls_compile_plain_tuple_signatures_only(make: Any) -> None:
    p = make()
    x = np.random.default_rng(1).uniform(-1.0, 1.0, 40)
    p.reset()
    p.predict_sequence(x)
    for value in x[:10]:
        p.predict_next()
        p.update(float(value))
    module = krr if make is KRRPredictor else rls
    for fn in (module._run, module._forecast, module._push):
        assert fn.signatures, fn
        assert _named_arguments(fn) == [], fn
