"""MultiSensorEvaluator: combination (A11), per-sensor settings, independence, state."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from sgeval.errors import ConfigError
from sgeval.evaluators import (
    METHODS,
    Evaluation,
    MultiSensorEvaluator,
    PrototypeConstants,
    SensorEvaluator,
)
from sgeval.evaluators.multi import combine_rewards
from sgeval.predictors import LastValuePredictor, MeanPredictor


def _rows(seed: int, n_sensors: int = 3, n: int = 30) -> np.ndarray:
    rng = np.random.default_rng(seed)
    scale = np.array([0.5, 2.5, 9.5, 1.0][:n_sensors])[:, None]
    return scale * rng.uniform(-1.0, 1.0, size=(n_sensors, n))


def _identical(a: Evaluation, b: Evaluation) -> None:
    for k in Evaluation._fields:
        np.testing.assert_array_equal(np.asarray(getattr(a, k)), np.asarray(getattr(b, k)), k)


def test_combine_rewards_known_answers() -> None:
    assert combine_rewards([1.0, -0.5]) == 0.25
    assert combine_rewards([1.0, -0.5], combine="min") == -0.5
    assert combine_rewards([0.2]) == 0.2
    assert combine_rewards(np.array([0.1, 0.3, -0.4]), combine="mean") == pytest.approx(0.0)


@pytest.mark.parametrize("combine", ["mean", "min"])
@pytest.mark.parametrize("method", METHODS)
def test_reward_combines_lone_sensor_rewards(method: str, combine: str) -> None:
    multi = MultiSensorEvaluator(3, method=method, predictor="last", combine=combine)  # type: ignore[arg-type]
    lone = [SensorEvaluator(method, predictor="last") for _ in range(3)]
    for seed in range(3):
        x = _rows(seed)
        R, recs = multi.evaluate_action(x)
        per = [s.evaluate_action(row) for s, row in zip(lone, x, strict=True)]
        rewards = [r for r, _ in per]
        expected = float(np.mean(rewards)) if combine == "mean" else min(rewards)
        assert pytest.approx(expected, abs=1e-15) == R
        assert len(recs) == 3
        for rec, (_, lone_rec) in zip(recs, per, strict=True):
            _identical(rec, lone_rec)


def test_mean_and_min_differ_when_sensors_disagree() -> None:
    x = _rows(4)
    R_mean, _ = MultiSensorEvaluator(3, "proposed", "last", combine="mean").evaluate_action(x)
    R_min, _ = MultiSensorEvaluator(3, "proposed", "last", combine="min").evaluate_action(x)
    assert R_min < R_mean


def test_sensor_zero_is_independent_of_the_others() -> None:
    x = _rows(5)
    y = x.copy()
    y[1:] = 7.0 * np.sign(y[1:])
    a = MultiSensorEvaluator(3, "proposed", "mean")
    b = MultiSensorEvaluator(3, "proposed", "mean")
    lone = SensorEvaluator("proposed", predictor="mean")
    for _ in range(2):
        _, ra = a.evaluate_action(x)
        _, rb = b.evaluate_action(y)
        _, rl = lone.evaluate_action(x[0])
        _identical(ra[0], rl)
        _identical(rb[0], rl)
        assert not np.array_equal(ra[1].E, rb[1].E)


def test_observe_path_equals_evaluate_action() -> None:
    x = _rows(6)
    a = MultiSensorEvaluator(3, "prototype", "last", combine="min")
    b = MultiSensorEvaluator(3, "prototype", "last", combine="min")
    Ra, ra = a.evaluate_action(x)
    b.begin_action()
    steps = [b.observe(x[:, j]) for j in range(x.shape[1])]
    Rb = b.end_action()
    assert abs(Ra - Rb) <= 1e-12
    for i in range(3):
        for k in Evaluation._fields:
            got = np.array([getattr(steps[j][i], k) for j in range(x.shape[1])])
            np.testing.assert_allclose(got, getattr(ra[i], k), rtol=0, atol=1e-12, err_msg=k)


def test_per_sensor_predictors_and_constants() -> None:
    consts = [PrototypeConstants(), PrototypeConstants(pC=2.0, mF=1.0)]
    for predictor in (["last", "mean"], [LastValuePredictor(), MeanPredictor()]):
        multi = MultiSensorEvaluator(2, "prototype", predictor=predictor, constants=consts)
        assert multi.sensors[0].constants == consts[0]
        assert multi.sensors[1].constants == consts[1]
        lone = [
            SensorEvaluator("prototype", predictor="last", constants=consts[0]),
            SensorEvaluator("prototype", predictor="mean", constants=consts[1]),
        ]
        x = _rows(7, n_sensors=2)
        _, recs = multi.evaluate_action(x)
        for s, row, rec in zip(lone, x, recs, strict=True):
            _, lone_rec = s.evaluate_action(row)
            _identical(rec, lone_rec)


def test_one_constants_object_is_shared_by_value() -> None:
    c = PrototypeConstants(pC=2.0)
    multi = MultiSensorEvaluator(3, "prototype", "last", constants=c)
    assert all(s.constants == c for s in multi.sensors)


def test_predictor_objects_are_not_shared() -> None:
    preds = [LastValuePredictor(), LastValuePredictor()]
    multi = MultiSensorEvaluator(2, "previous", predictor=preds)
    assert multi.sensors[0].predictor is preds[0]
    assert multi.sensors[1].predictor is preds[1]
    with pytest.raises(ConfigError, match="predictor"):
        MultiSensorEvaluator(2, "previous", predictor=LastValuePredictor())
    one = MultiSensorEvaluator(1, "previous", predictor=LastValuePredictor(initial=2.0))
    _, recs = one.evaluate_action([[1.0]])
    assert recs[0].f[0] == 2.0


def test_the_same_predictor_object_twice_is_rejected() -> None:
    # The docstring promises an object is never shared between sensors; a shared one would
    # see sensor 0's input before forecasting sensor 1's in the observe() path.
    p = LastValuePredictor()
    with pytest.raises(ConfigError, match="predictor"):
        MultiSensorEvaluator(2, "previous", predictor=[p, p])


def test_names_give_a_fresh_predictor_per_sensor() -> None:
    multi = MultiSensorEvaluator(2, "previous", predictor="last")
    assert multi.sensors[0].predictor is not multi.sensors[1].predictor


@pytest.mark.parametrize("method", METHODS)
def test_state_round_trip(method: str) -> None:
    a = MultiSensorEvaluator(2, method, "last", combine="min")
    a.evaluate_action(_rows(8, n_sensors=2))
    sd = a.state_dict()
    R, recs = a.evaluate_action(_rows(9, n_sensors=2))
    b = MultiSensorEvaluator(2, method, "last", combine="min")
    b.load_state_dict(sd)
    R2, recs2 = b.evaluate_action(_rows(9, n_sensors=2))
    assert R2 == R
    for r1, r2 in zip(recs, recs2, strict=True):
        _identical(r1, r2)
    with pytest.raises(ConfigError, match="3 sensors"):
        MultiSensorEvaluator(3, method, "last").load_state_dict(sd)


def test_reset_and_determinism() -> None:
    a = MultiSensorEvaluator(2, "proposed", "mean")
    b = MultiSensorEvaluator(2, "proposed", "mean")
    out_a = [a.evaluate_action(_rows(s, n_sensors=2)) for s in range(3)]
    out_b = [b.evaluate_action(_rows(s, n_sensors=2)) for s in range(3)]
    a.reset()
    again = [a.evaluate_action(_rows(s, n_sensors=2)) for s in range(3)]
    for (R1, r1), (R2, r2), (R3, r3) in zip(out_a, out_b, again, strict=True):
        assert R1 == R2 == R3
        for x, y, z in zip(r1, r2, r3, strict=True):
            _identical(x, y)
            _identical(x, z)


def test_constructor_arguments_are_stored() -> None:
    c = PrototypeConstants()
    m = MultiSensorEvaluator(2, "prototype", predictor="mean", constants=c, combine="min")
    assert (m.n_sensors, m.method, m.predictor, m.constants, m.combine) == (
        2,
        "prototype",
        "mean",
        c,
        "min",
    )


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"n_sensors": 0}, "n_sensors"),
        ({"n_sensors": 2.0}, "n_sensors"),
        ({"combine": "max"}, "combine"),
        ({"predictor": ["last"]}, "predictor"),
        ({"constants": [PrototypeConstants()]}, "constants"),
        ({"constants": 3.0}, "constants"),
        ({"method": "newest"}, "method"),
    ],
)
def test_bad_constructor_arguments(kwargs: dict[str, Any], field: str) -> None:
    args: dict[str, Any] = {"n_sensors": 2, "method": "prototype", "predictor": "last"}
    args.update(kwargs)
    with pytest.raises(ConfigError) as exc:
        MultiSensorEvaluator(**args)
    assert field in str(exc.value)
