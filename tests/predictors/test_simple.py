"""LastValuePredictor and MeanPredictor: protocol, known forecasts, sequences, state."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from sgeval.errors import ConfigError, InputError
from sgeval.predictors import (
    LastValuePredictor,
    MeanPredictor,
    Predictor,
    make_predictor,
    predict_sequence,
)

CLASSES = [LastValuePredictor, MeanPredictor]
PSIS = np.array([0.5, -1.25, 3.0, 3.0, -7.5, 0.0, 2.25])


def _loop(pred: Any, psis: np.ndarray) -> np.ndarray:
    out = []
    for p in psis:
        out.append(pred.predict_next())
        pred.update(float(p))
    return np.array(out)


@pytest.mark.parametrize("cls", CLASSES)
def test_protocol(cls: type) -> None:
    p = cls()
    assert isinstance(p, Predictor)
    for name in ("reset", "predict_next", "update", "state_dict", "load_state_dict"):
        assert callable(getattr(p, name))
    assert isinstance(p.predict_next(), float)


def test_last_value_known_forecasts() -> None:
    p = LastValuePredictor()
    np.testing.assert_array_equal(_loop(p, PSIS), [0.0, 0.5, -1.25, 3.0, 3.0, -7.5, 0.0])
    assert p.predict_next() == 2.25
    p.reset()
    assert p.predict_next() == 0.0


def test_mean_known_forecasts() -> None:
    p = MeanPredictor()
    expected = [0.0] + [float(np.mean(PSIS[:j])) for j in range(1, len(PSIS))]
    np.testing.assert_allclose(_loop(p, PSIS), expected, rtol=1e-15, atol=1e-15)
    assert p.predict_next() == pytest.approx(float(np.mean(PSIS)), rel=1e-15)
    p.reset()
    assert p.predict_next() == 0.0


@pytest.mark.parametrize("cls", CLASSES)
def test_initial_is_the_forecast_before_any_input(cls: type) -> None:
    p = cls(initial=1.5)
    assert p.initial == 1.5
    assert p.predict_next() == 1.5
    p.update(4.0)
    assert p.predict_next() == 4.0
    p.reset()
    assert p.predict_next() == 1.5
    # changing initial changes the behaviour
    assert cls(initial=-2.0).predict_next() != cls().predict_next()


@pytest.mark.parametrize("cls", CLASSES)
def test_predict_sequence_equals_the_loop(cls: type) -> None:
    a, b = cls(), cls()
    a.update(9.0)
    b.update(9.0)
    seq = predict_sequence(a, PSIS)
    loop = _loop(b, PSIS)
    np.testing.assert_allclose(seq, loop, rtol=0, atol=1e-15)
    assert seq.shape == PSIS.shape
    # both end in the same state
    assert a.predict_next() == pytest.approx(b.predict_next(), abs=1e-15)
    assert a.state_dict() == b.state_dict()


def test_last_value_predict_sequence_method() -> None:
    a, b = LastValuePredictor(initial=0.25), LastValuePredictor(initial=0.25)
    np.testing.assert_array_equal(a.predict_sequence(PSIS), _loop(b, PSIS))
    assert a.state_dict() == b.state_dict()
    assert a.predict_sequence(np.array([])).shape == (0,)
    assert a.predict_next() == PSIS[-1]  # an empty sequence changes nothing


@pytest.mark.parametrize("cls", CLASSES)
def test_state_round_trip(cls: type) -> None:
    a = cls()
    for p in PSIS[:4]:
        a.update(float(p))
    sd = a.state_dict()
    rest = _loop(a, PSIS[4:])
    b = cls()
    b.load_state_dict(sd)
    np.testing.assert_array_equal(_loop(b, PSIS[4:]), rest)
    # the dict is a snapshot
    before = dict(sd)
    a.update(100.0)
    assert sd == before


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), "1.0", None, [1.0]])
def test_bad_psi_raises_and_changes_nothing(cls: type, bad: Any) -> None:
    p = cls()
    p.update(2.0)
    before = p.state_dict()
    with pytest.raises(InputError, match="psi"):
        p.update(bad)
    assert p.state_dict() == before
    assert isinstance(InputError("x"), ValueError)


def test_bad_psi_message_names_the_value() -> None:
    with pytest.raises(InputError) as exc:
        MeanPredictor().update(float("inf"))
    assert "psi" in str(exc.value)
    assert "inf" in str(exc.value)


def test_last_value_predict_sequence_rejects_bad_input() -> None:
    p = LastValuePredictor()
    p.update(1.0)
    for bad in (np.array([1.0, np.nan]), np.zeros((2, 2)), ["a"]):
        with pytest.raises(InputError, match="psis"):
            p.predict_sequence(bad)  # type: ignore[arg-type]
        assert p.state_dict() == {"config": {"initial": 0.0}, "last": 1.0}


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "0", True, None])
def test_bad_initial(cls: type, bad: Any) -> None:
    with pytest.raises(ConfigError, match="initial"):
        cls(initial=bad)


def test_make_predictor() -> None:
    p = make_predictor("last", initial=3.0)
    assert isinstance(p, LastValuePredictor)
    assert p.predict_next() == 3.0
    assert isinstance(make_predictor("mean"), MeanPredictor)
    assert make_predictor("mean") is not make_predictor("mean")
    with pytest.raises(ConfigError, match="predictor") as exc:
        make_predictor("oracle")
    assert "'oracle'" in str(exc.value)


@pytest.mark.parametrize("cls", CLASSES)
def test_repr(cls: type) -> None:
    assert repr(cls(initial=0.5)) == f"{cls.__name__}(initial=0.5)"
