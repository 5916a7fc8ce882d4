"""evaluate_action equals begin/observe/end, determinism, and state_dict round trips."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from sgeval.errors import ConfigError
from sgeval.evaluators import (
    METHODS,
    REGISTER,
    Evaluation,
    PreviousConstants,
    ProposedConstants,
    SensorEvaluator,
    apply_reading,
    constants_for,
)
from sgeval.predictors import LastValuePredictor, MeanPredictor


def _actions(seed: int = 3) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [
        rng.uniform(-9.5, 9.5, size=40),
        np.array([2.0, 2.0, 2.0, 2.0004, 12.0, -13.0, 0.0, 0.0]),
        rng.normal(0.0, 0.5, size=60),
        np.array([-0.25]),
    ]


def _stack(recs: list[Evaluation]) -> Evaluation:
    return Evaluation(*(np.array([getattr(r, k) for r in recs]) for k in Evaluation._fields))


def assert_records_close(a: Evaluation, b: Evaluation, atol: float = 1e-12) -> None:
    for k in Evaluation._fields:
        np.testing.assert_allclose(
            np.asarray(getattr(a, k), dtype=float),
            np.asarray(getattr(b, k), dtype=float),
            rtol=0,
            atol=atol,
            equal_nan=True,
            err_msg=k,
        )


def assert_records_identical(a: Evaluation, b: Evaluation) -> None:
    for k in Evaluation._fields:
        x = np.asarray(getattr(a, k), dtype=float)
        y = np.asarray(getattr(b, k), dtype=float)
        assert x.tobytes() == y.tobytes(), k


def assert_state_equal(a: Any, b: Any) -> None:
    """Deep equality of state dicts (arrays compared bit for bit, NaN equal to NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict)
        assert a.keys() == b.keys()
        for k in a:
            assert_state_equal(a[k], b[k])
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    elif isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        pass
    elif hasattr(a, "__dict__") and not isinstance(a, type):
        assert type(a) is type(b)
        assert_state_equal(vars(a), vars(b))
    else:
        assert a == b


def _by_observe(ev: SensorEvaluator, psis: np.ndarray) -> tuple[float, Evaluation]:
    ev.begin_action()
    recs = [ev.observe(float(p)) for p in psis]
    return ev.end_action(), _stack(recs)


READINGS = [(rid, name) for rid, entry in REGISTER.items() for name in entry.readings]


@pytest.mark.parametrize(("rid", "reading"), READINGS)
@pytest.mark.parametrize("method", METHODS)
def test_evaluate_action_equals_observe_for_every_reading(
    method: str, rid: str, reading: str
) -> None:
    c = apply_reading(constants_for(method)(), rid, reading)
    for predictor in ("last", "mean"):
        a = SensorEvaluator(method, predictor=predictor, constants=c)
        b = SensorEvaluator(method, predictor=predictor, constants=c)
        for psis in _actions():
            Ra, ra = a.evaluate_action(psis)
            Rb, rb = _by_observe(b, psis)
            assert abs(Ra - Rb) <= 1e-12
            assert_records_close(ra, rb)
        assert a.n_actions == b.n_actions == len(_actions())


@pytest.mark.parametrize("method", METHODS)
def test_paths_mix_freely(method: str) -> None:
    # Alternating the two paths gives what either path alone gives.
    acts = _actions()
    ref = SensorEvaluator(method, predictor="last")
    mixed = SensorEvaluator(method, predictor="last")
    for j, psis in enumerate(acts):
        R_ref, r_ref = ref.evaluate_action(psis)
        R, r = mixed.evaluate_action(psis) if j % 2 else _by_observe(mixed, psis)
        assert abs(R - R_ref) <= 1e-12
        assert_records_close(r, r_ref)


def test_observe_returns_floats_and_evaluate_action_arrays() -> None:
    ev = SensorEvaluator("proposed", predictor="last")
    ev.begin_action()
    r = ev.observe(0.5)
    ev.end_action()
    assert all(isinstance(getattr(r, k), float) for k in Evaluation._fields)
    R, rec = ev.evaluate_action([0.1, 0.2, 0.3])
    assert isinstance(R, float)
    for k in Evaluation._fields:
        v = getattr(rec, k)
        assert isinstance(v, np.ndarray), k
        assert v.shape == (3,), k
    np.testing.assert_array_equal(rec.psi, [0.1, 0.2, 0.3])


def test_predictor_object_is_used_and_reset_every_action() -> None:
    pred = LastValuePredictor(initial=1.5)
    ev = SensorEvaluator("previous", predictor=pred)
    assert ev.predictor is pred
    _, rec = ev.evaluate_action([2.0, 3.0])
    np.testing.assert_array_equal(rec.f, [1.5, 2.0])
    _, rec = ev.evaluate_action([4.0])
    np.testing.assert_array_equal(rec.f, [1.5])


# -- determinism -----------------------------------------------------------------------------
@pytest.mark.parametrize("predictor", ["last", "mean"])
@pytest.mark.parametrize("method", METHODS)
def test_two_instances_agree_bit_for_bit(method: str, predictor: str) -> None:
    a = SensorEvaluator(method, predictor=predictor)
    b = SensorEvaluator(method, predictor=predictor)
    for psis in _actions(11):
        Ra, ra = a.evaluate_action(psis)
        Rb, rb = b.evaluate_action(psis.copy())
        assert Ra == Rb
        assert_records_identical(ra, rb)
    assert_state_equal(a.state_dict(), b.state_dict())


@pytest.mark.parametrize("method", METHODS)
def test_reset_restores_the_initial_state(method: str) -> None:
    ev = SensorEvaluator(method, predictor="mean")
    first = [ev.evaluate_action(p) for p in _actions()]
    ev.reset()
    assert ev.n_actions == 0
    again = [ev.evaluate_action(p) for p in _actions()]
    for (R1, r1), (R2, r2) in zip(first, again, strict=True):
        assert R1 == R2
        assert_records_identical(r1, r2)


def test_evaluate_action_does_not_modify_its_input() -> None:
    psis = np.array([0.5, -0.5, 2.0])
    keep = psis.copy()
    SensorEvaluator("proposed", predictor="last").evaluate_action(psis)
    np.testing.assert_array_equal(psis, keep)


# -- state_dict --------------------------------------------------------------------------------
@pytest.mark.parametrize("predictor", ["last", "mean", "object"])
@pytest.mark.parametrize("method", METHODS)
def test_state_dict_round_trip_between_actions(method: str, predictor: str) -> None:
    acts = _actions(5)

    def make() -> SensorEvaluator:
        # "object": a predictor without state_dict(), carried by deepcopy
        p: Any = _PlainMean() if predictor == "object" else predictor
        return SensorEvaluator(method, predictor=p)

    ev = make()
    ev.evaluate_action(acts[0])
    ev.evaluate_action(acts[1])
    sd = ev.state_dict()
    rest = [ev.evaluate_action(p) for p in acts[2:]]
    other = make()
    other.load_state_dict(sd)
    assert other.n_actions == 2
    for psis, (R, r) in zip(acts[2:], rest, strict=True):
        R2, r2 = other.evaluate_action(psis)
        assert R2 == R
        assert_records_identical(r2, r)
    # and loading into the same evaluator rewinds it
    ev.load_state_dict(sd)
    R3, r3 = ev.evaluate_action(acts[2])
    assert rest[0][0] == R3
    assert_records_identical(r3, rest[0][1])


@pytest.mark.parametrize("predictor", ["last", "mean", "object"])
@pytest.mark.parametrize("method", METHODS)
def test_state_dict_round_trip_mid_action(method: str, predictor: str) -> None:
    acts = _actions(6)

    def make() -> SensorEvaluator:
        p: Any = _PlainMean() if predictor == "object" else predictor
        return SensorEvaluator(method, predictor=p)

    ev = make()
    ev.evaluate_action(acts[0])
    ev.begin_action()
    for p in acts[1][:5]:
        ev.observe(float(p))
    sd = ev.state_dict()
    tail = [ev.observe(float(p)) for p in acts[1][5:]]
    R = ev.end_action()
    nxt = ev.evaluate_action(acts[2])

    other = make()
    other.load_state_dict(sd)
    assert other.in_action
    tail2 = [other.observe(float(p)) for p in acts[1][5:]]
    assert other.end_action() == R
    assert_records_identical(_stack(tail2), _stack(tail))
    R_n, r_n = other.evaluate_action(acts[2])
    assert R_n == nxt[0]
    assert_records_identical(r_n, nxt[1])


def test_state_dict_is_a_snapshot() -> None:
    ev = SensorEvaluator("proposed", predictor="last")
    ev.evaluate_action([1.0, 2.0])
    sd = ev.state_dict()
    snapshot = copy.deepcopy(sd)
    ev.evaluate_action([3.0, -4.0, 5.0])
    assert_state_equal(sd, snapshot)
    # mutating the dict afterwards does not reach the evaluator
    fresh = SensorEvaluator("proposed", predictor="last")
    fresh.load_state_dict(sd)
    before = fresh.state_dict()
    sd["state"][:] = 123.0
    sd["window"][:] = 123.0
    assert_state_equal(fresh.state_dict(), before)


def test_load_state_dict_rejects_another_method() -> None:
    sd = SensorEvaluator("proposed", predictor="last").state_dict()
    ev = SensorEvaluator("prototype", predictor="last")
    with pytest.raises(ConfigError, match="method"):
        ev.load_state_dict(sd)


def test_load_state_dict_rejects_other_constants() -> None:
    sd = SensorEvaluator("proposed", predictor="last").state_dict()
    ev = SensorEvaluator("proposed", predictor="last", constants=ProposedConstants(b=10))
    before = ev.state_dict()
    with pytest.raises(ConfigError, match="constants"):
        ev.load_state_dict(sd)
    assert_state_equal(ev.state_dict(), before)
    sd2 = SensorEvaluator("previous", "last", PreviousConstants(S=5.0)).state_dict()
    with pytest.raises(ConfigError, match="constants"):
        SensorEvaluator("previous", "last").load_state_dict(sd2)


class _PlainMean:
    """A protocol predictor without state_dict() or predict_sequence()."""

    def __init__(self) -> None:
        self.values: list[float] = []

    def reset(self) -> None:
        self.values = []

    def predict_next(self) -> float:
        return float(np.mean(self.values)) if self.values else 0.0

    def update(self, psi: float) -> None:
        self.values.append(psi)


def test_plain_protocol_object_equals_mean_predictor() -> None:
    a = SensorEvaluator("proposed", predictor=_PlainMean())
    b = SensorEvaluator("proposed", predictor=MeanPredictor())
    for psis in _actions(8):
        Ra, ra = a.evaluate_action(psis)
        Rb, rb = b.evaluate_action(psis)
        assert abs(Ra - Rb) <= 1e-12
        assert_records_close(ra, rb, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_evaluate_action_equals_observe_with_svr(method: str) -> None:
    a = SensorEvaluator(method, predictor="svr")
    b = SensorEvaluator(method, predictor="svr")
    for psis in _actions(12)[1:]:
        Ra, ra = a.evaluate_action(psis)
        Rb, rb = _by_observe(b, psis)
        assert abs(Ra - Rb) <= 1e-12
        assert_records_close(ra, rb)


@pytest.mark.parametrize(
    "constants",
    [
        ProposedConstants(gamma_e=0.1),
        ProposedConstants(reset_error_window=True, b=4),
        ProposedConstants(error_weights="exponential", error_decay=0.7, b=6),
    ],
    ids=["ema", "per-action-window", "exponential"],
)
def test_state_dict_round_trip_mid_action_other_readings(constants: ProposedConstants) -> None:
    acts = _actions(13)
    ev = SensorEvaluator("proposed", predictor="last", constants=constants)
    ev.evaluate_action(acts[0])
    ev.begin_action()
    for p in acts[1][:3]:
        ev.observe(float(p))
    sd = ev.state_dict()
    tail = _stack([ev.observe(float(p)) for p in acts[1][3:]])
    R = ev.end_action()
    R_next, r_next = ev.evaluate_action(acts[2])
    other = SensorEvaluator("proposed", predictor="last", constants=constants)
    other.load_state_dict(sd)
    assert_records_identical(_stack([other.observe(float(p)) for p in acts[1][3:]]), tail)
    assert other.end_action() == R
    R2, r2 = other.evaluate_action(acts[2])
    assert R_next == R2
    assert_records_identical(r2, r_next)
