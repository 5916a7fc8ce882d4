"""Fuzz: the evaluators and predictors reject hostile input without changing state,
never give NaN for finite input within the bound, and load only valid state dicts."""

from __future__ import annotations

import copy
import functools
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from _support.fuzz import (
    FUZZ,
    FUZZ_SLOW,
    in_bound,
    junk,
    junk_scalar,
    no_nan,
    rejected_changes_nothing,
    run_clean,
    same,
    tampered,
)
from sgeval.errors import ConfigError, InputError
from sgeval.evaluators import METHODS, MultiSensorEvaluator, SensorEvaluator
from sgeval.predictors import make_predictor, predict_sequence

#: Every method x predictor configuration (the SVR with each engine): 21 combinations.
PREDICTOR_SPECS: list[tuple[str, dict[str, Any]]] = [
    ("svr", {"engine": "exact"}),
    ("svr", {"engine": "fast"}),
    ("svr", {"engine": "sklearn"}),
    ("krr", {}),
    ("rls", {}),
    ("last", {}),
    ("mean", {}),
]
COMBOS = [(m, p, o) for m in METHODS for p, o in PREDICTOR_SPECS]
FAST = ["last", "mean", "rls"]

signal = st.lists(st.floats(-10, 10, allow_nan=False), min_size=1, max_size=12)


def _evaluator(method: str, name: str, options: dict[str, Any] | None = None) -> SensorEvaluator:
    return SensorEvaluator(method, predictor=make_predictor(name, **(options or {})))


def _warm(ev: SensorEvaluator) -> SensorEvaluator:
    ev.evaluate_action(0.5 * np.sin(np.arange(15)))
    ev.evaluate_action(np.linspace(-2, 2, 7))
    return ev


@pytest.mark.parametrize(("method", "name", "options"), COMBOS)
def test_reproducer_ring_buffer_index_1e9_is_rejected(
    method: str, name: str, options: dict[str, Any]
) -> None:
    ev = _warm(_evaluator(method, name, options))
    state = ev.state_dict()
    state["state"][7] = 1e9  # the ring-buffer head (S_HEAD): the segfault of issue 11
    before = copy.deepcopy(ev.state_dict())
    with pytest.raises(ConfigError, match=r"state_dict\['state'\]\[7\]"):
        ev.load_state_dict(state)
    assert same(ev.state_dict(), before)
    R, rec = ev.evaluate_action(np.sin(np.arange(10)))
    assert np.isfinite(R) and no_nan(rec.E)


def test_predictor_none_is_rejected() -> None:
    with pytest.raises(ConfigError, match="predictor"):
        SensorEvaluator("proposed", predictor=None)
    ev = _warm(_evaluator("proposed", "last"))
    state = ev.state_dict()
    state["predictor"] = None
    before = copy.deepcopy(ev.state_dict())
    with pytest.raises(ConfigError, match="predictor"):
        ev.load_state_dict(state)
    assert same(ev.state_dict(), before)


@pytest.mark.parametrize("method", METHODS)
def test_reproducer_huge_finite_inputs(method: str) -> None:
    ev = _evaluator(method, "last")
    before = copy.deepcopy(ev.state_dict())
    with pytest.raises(InputError, match="1e\\+100"):
        ev.evaluate_action([1e308, -1e308, 0.5])
    assert same(ev.state_dict(), before)
    for psis in ([1e100, -1e100, 0.5], [0.1, 0.2, 0.3]):  # at the bound, then normal
        R, rec = ev.evaluate_action(psis)
        assert np.isfinite(R) and no_nan(rec.E) and no_nan(rec.EP)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", FAST)
@FUZZ
@given(psis=st.one_of(junk, st.lists(in_bound, min_size=1, max_size=10)))
@example(psis=[1e308, -1e308, 0.5])
@example(psis=[np.nan])
@example(psis=[])
@example(psis=[[1.0]])
def test_evaluate_action_contract(method: str, name: str, psis: Any) -> None:
    ev = _warm(_evaluator(method, name))
    ok, out = rejected_changes_nothing(ev, lambda: ev.evaluate_action(psis))
    if ok:
        R, rec = out
        assert no_nan(R) and no_nan(rec.E) and no_nan(rec.ES) and no_nan(rec.ET)
        assert -1.0 <= R <= 1.0


@pytest.mark.parametrize("method", METHODS)
@FUZZ
@given(values=st.lists(st.one_of(junk, in_bound), min_size=1, max_size=6))
def test_observe_contract(method: str, values: list[Any]) -> None:
    ev = _warm(_evaluator(method, "mean"))
    ev.begin_action()
    observed = 0
    for v in values:
        ok, rec = rejected_changes_nothing(ev, functools.partial(ev.observe, v))
        if ok:
            observed += 1
            assert no_nan(rec.E)
    if observed:
        assert no_nan(ev.end_action())


@pytest.mark.parametrize(("method", "name", "options"), COMBOS)
@settings(FUZZ_SLOW, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_load_state_dict_on_tampered_dicts(
    method: str, name: str, options: dict[str, Any], data: st.DataObject
) -> None:
    ev = _warm(_evaluator(method, name, options))
    state = data.draw(tampered(ev.state_dict()))
    ok, _ = rejected_changes_nothing(ev, lambda: ev.load_state_dict(state))
    # loaded or not, the evaluator keeps working: no crash, no unclean exception
    ok, out = run_clean(lambda: ev.evaluate_action(np.sin(np.arange(8))))
    if ok:
        assert no_nan(out[0])


@FUZZ
@given(data=st.data())
def test_multi_sensor_contract(data: st.DataObject) -> None:
    ev = MultiSensorEvaluator(2, method="proposed", predictor="last")
    ev.evaluate_action(np.array([[0.1] * 5, [0.2] * 5]))
    psis = data.draw(st.one_of(junk, st.lists(signal, min_size=2, max_size=2)))
    rejected_changes_nothing(ev, lambda: ev.evaluate_action(psis))
    state = data.draw(tampered(ev.state_dict()))
    rejected_changes_nothing(ev, lambda: ev.load_state_dict(state))
    ok, out = run_clean(lambda: ev.evaluate_action(np.ones((2, 4))))
    assert ok and no_nan(out[0])


@pytest.mark.parametrize(("name", "options"), PREDICTOR_SPECS)
@settings(FUZZ_SLOW, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_predictor_contract(name: str, options: dict[str, Any], data: st.DataObject) -> None:
    pred = make_predictor(name, **options)
    for v in (0.1, 0.5, -0.3, 0.2):
        pred.update(v)
    value = data.draw(st.one_of(junk, in_bound))
    rejected_changes_nothing(pred, lambda: pred.update(value))
    psis = data.draw(junk)
    rejected_changes_nothing(pred, lambda: predict_sequence(pred, psis))
    state = data.draw(tampered(pred.state_dict()))
    rejected_changes_nothing(pred, lambda: pred.load_state_dict(state))
    ok, f = run_clean(pred.predict_next)
    assert ok and np.isfinite(f)


@pytest.mark.parametrize("method", METHODS)
@FUZZ
@given(data=st.data())
def test_constants_and_constructor_contract(method: str, data: st.DataObject) -> None:
    import dataclasses

    from sgeval.evaluators import constants_for

    cls = constants_for(method)
    field = data.draw(st.sampled_from([f.name for f in dataclasses.fields(cls)]))
    ok, consts = run_clean(lambda: cls(**{field: data.draw(junk)}))
    if ok:
        ok, ev = run_clean(lambda: SensorEvaluator(method, predictor="last", constants=consts))
        if ok:
            R, rec = ev.evaluate_action(np.sin(np.arange(6)))
            assert no_nan(R) and no_nan(rec.E)
    run_clean(lambda: SensorEvaluator(data.draw(junk_scalar), predictor=data.draw(junk_scalar)))
