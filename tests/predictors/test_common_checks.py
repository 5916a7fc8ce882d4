"""Common checks (in the spirit of scikit-learn's estimator checks) over every built-in
predictor and every SVR engine: the state round trip, reject-without-mutation for bad
states and bad inputs, ``predict_sequence`` equal to the input-by-input loop, and reset."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from sgeval.errors import ConfigError, InputError, SGEvalError
from sgeval.predictors import (
    ENGINES,
    PREDICTORS,
    BasePredictor,
    make_predictor,
    predict_sequence,
)
from sgeval.predictors.base import StatefulPredictor

# every registered predictor, the SVR once per engine and once with time features
SPECS: list[tuple[str, dict[str, Any]]] = [
    *[("svr", {"engine": e, "window": 2, "max_samples": 12}) for e in ENGINES],
    *[("svr", {"engine": e, "features": "time", "max_samples": 12}) for e in ("exact", "fast")],
    ("krr", {"window": 2, "max_samples": 12}),
    ("krr", {"features": "time", "max_samples": 12}),
    ("rls", {"window": 2}),
    ("last", {}),
    ("mean", {}),
]
IDS = [f"{name}-" + "-".join(f"{v}" for v in opts.values()) for name, opts in SPECS]

PSIS = 2.5 * np.random.default_rng(2024).uniform(-1.0, 1.0, 40)


def make(spec: tuple[str, dict[str, Any]]) -> Any:
    name, options = spec
    return make_predictor(name, **options)


def fed(spec: tuple[str, dict[str, Any]], n: int = 25) -> Any:
    """A predictor that has seen ``n`` inputs and made its forecast for the next one."""
    p = make(spec)
    p.predict_sequence(PSIS[:n])
    p.predict_next()
    return p


def loop(p: Any, psis: np.ndarray) -> np.ndarray:
    out = np.empty(len(psis))
    for j, psi in enumerate(psis):
        out[j] = p.predict_next()
        p.update(float(psi))
    return out


def same(a: Any, b: Any) -> bool:
    """Equality of state dicts: arrays bit for bit, floats with NaN equal to NaN."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def test_specs_cover_every_predictor_and_engine() -> None:
    assert {name for name, _ in SPECS} == set(PREDICTORS)
    assert {o["engine"] for name, o in SPECS if name == "svr"} == set(ENGINES)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_follows_the_template_and_the_protocol(spec: tuple[str, dict[str, Any]]) -> None:
    p = make(spec)
    assert isinstance(p, BasePredictor)
    assert isinstance(p, StatefulPredictor)
    # repr shows the configuration, and a state holds it
    assert repr(p).startswith(type(p).__name__ + "(")
    assert set(p.state_dict()["config"].items()) >= set(spec[1].items())


# --------------------------------------------------------------------------- round trip


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
@pytest.mark.parametrize("split", [0, 1, 7, 25])
def test_state_round_trip_continues_identically(
    spec: tuple[str, dict[str, Any]], split: int
) -> None:
    a = make(spec)
    a.predict_sequence(PSIS[:split])
    state = a.state_dict()
    b = fed(spec, 5)  # a state to be overwritten
    b.load_state_dict(state)
    assert same(b.state_dict(), state)
    np.testing.assert_array_equal(
        b.predict_sequence(PSIS[split:]), a.predict_sequence(PSIS[split:])
    )
    assert same(a.state_dict(), b.state_dict())


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_state_dict_is_a_snapshot(spec: tuple[str, dict[str, Any]]) -> None:
    p = fed(spec)
    state = p.state_dict()
    copy = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in state.items()}
    p.predict_sequence(PSIS[25:])
    assert same(state, copy)
    # and a loaded dict is not aliased either: changing it afterwards changes nothing
    q = make(spec)
    q.load_state_dict(copy)
    before = q.state_dict()
    for v in copy.values():
        if isinstance(v, np.ndarray) and v.size:
            v[...] = 7.0
    assert same(q.state_dict(), before)


# --------------------------------------------------------------------------- bad states


def tamperings(state: dict[str, Any]) -> list[tuple[str, str, Callable[[dict[str, Any]], Any]]]:
    """(label, key named by the error, mutation) for a valid state dict."""
    out: list[tuple[str, str, Callable[[dict[str, Any]], Any]]] = [
        ("unknown key", "bogus", lambda s: s.update(bogus=1)),
        ("other config", "config", lambda s: s.update(config={**s["config"], "zzz": 1})),
        ("config not a dict", "config", lambda s: s.update(config=[1])),
    ]
    for key, value in state.items():
        if key == "config":
            continue
        out.append((f"missing {key}", key, lambda s, k=key: s.pop(k)))
        out.append((f"{key} a string", key, lambda s, k=key: s.update({k: "x"})))
        if isinstance(value, np.ndarray):
            bigger = np.zeros(tuple(d + 1 for d in value.shape))
            out.append((f"{key} wrong shape", key, lambda s, k=key, v=bigger: s.update({k: v})))
            if value.size:
                nan = value.copy()
                nan.flat[0] = np.nan
                out.append((f"{key} NaN", key, lambda s, k=key, v=nan: s.update({k: v})))
        elif isinstance(value, bool):
            pass
        elif isinstance(value, int):
            # a huge count / ring-buffer position, and one beyond int64
            for huge in (2**53 + 1, 2**63, 10**30):
                out.append((f"{key}={huge}", key, lambda s, k=key, h=huge: s.update({k: h})))
            out.append((f"{key} negative", key, lambda s, k=key: s.update({k: -1})))
        elif isinstance(value, float):
            out.append((f"{key} inf", key, lambda s, k=key: s.update({k: math.inf})))
    return out


def _tampering_cases() -> list[Any]:
    cases = []
    for spec, sid in zip(SPECS, IDS, strict=True):
        for label, key, mutate in tamperings(fed(spec).state_dict()):
            cases.append(pytest.param(spec, key, mutate, id=f"{sid}-{label}"))
    return cases


@pytest.mark.parametrize(("spec", "key", "mutate"), _tampering_cases())
def test_bad_state_raises_config_error_and_changes_nothing(
    spec: tuple[str, dict[str, Any]], key: str, mutate: Callable[[dict[str, Any]], Any]
) -> None:
    p = fed(spec)
    state = p.state_dict()
    before = p.state_dict()
    mutate(state)
    with pytest.raises(ConfigError, match=re.escape(key)):
        p.load_state_dict(state)
    assert same(p.state_dict(), before)
    # and it goes on exactly as an untouched copy
    ref = fed(spec)
    np.testing.assert_array_equal(p.predict_sequence(PSIS[25:]), ref.predict_sequence(PSIS[25:]))


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
@pytest.mark.parametrize("bad", [None, [1, 2], "state", 3.0])
def test_non_dict_state_raises_config_error(spec: tuple[str, dict[str, Any]], bad: Any) -> None:
    p = fed(spec)
    before = p.state_dict()
    with pytest.raises(ConfigError, match="state"):
        p.load_state_dict(bad)
    assert same(p.state_dict(), before)


# --------------------------------------------------------------------------- bad inputs

BAD_PSI = [math.nan, math.inf, -math.inf, 1e101, "1.0", None, True, [1.0], np.array([1.0])]
BAD_PSIS = [
    np.array([0.1, np.nan]),
    np.array([0.1, -np.inf]),
    np.array([0.0, 2e100]),
    np.zeros((2, 2)),
    np.array(1.0),
    ["a", "b"],
    [0.1, None],
    "0.1",
    np.array([1 + 1j]),
]


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
@pytest.mark.parametrize("bad", BAD_PSI, ids=repr)
def test_bad_update_raises_and_changes_nothing(spec: tuple[str, dict[str, Any]], bad: Any) -> None:
    p = fed(spec)
    before = p.state_dict()
    with pytest.raises(InputError, match="psi"):
        p.update(bad)
    assert same(p.state_dict(), before)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
@pytest.mark.parametrize("bad", BAD_PSIS, ids=repr)
def test_bad_sequence_raises_and_changes_nothing(
    spec: tuple[str, dict[str, Any]], bad: Any
) -> None:
    p = fed(spec)
    before = p.state_dict()
    for call in (p.predict_sequence, lambda x: predict_sequence(p, x)):
        with pytest.raises(SGEvalError, match="psis"):
            call(bad)
        assert same(p.state_dict(), before)


# --------------------------------------------------------------------------- sequences, reset


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
@pytest.mark.parametrize("start", [0, 3, 25])
def test_predict_sequence_equals_the_loop(spec: tuple[str, dict[str, Any]], start: int) -> None:
    a, b = fed(spec, start), fed(spec, start)
    seq = a.predict_sequence(PSIS[start:])
    np.testing.assert_array_equal(seq, loop(b, PSIS[start:]))
    assert np.all(np.isfinite(seq))
    assert same(a.state_dict(), b.state_dict())
    # the module-level helper takes the same path
    c = fed(spec, start)
    np.testing.assert_array_equal(predict_sequence(c, PSIS[start:]), seq)
    # an empty sequence changes nothing
    before = a.state_dict()
    assert a.predict_sequence(np.array([])).shape == (0,)
    assert same(a.state_dict(), before)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_reset_then_same_inputs_gives_same_forecasts(spec: tuple[str, dict[str, Any]]) -> None:
    p = fed(spec, 30)
    p.reset()
    fresh = make(spec)
    assert same(p.state_dict(), fresh.state_dict())
    np.testing.assert_array_equal(p.predict_sequence(PSIS[:20]), fresh.predict_sequence(PSIS[:20]))
    p.reset()
    np.testing.assert_array_equal(loop(p, PSIS[:20]), make(spec).predict_sequence(PSIS[:20]))


def test_importing_the_package_compiles_nothing() -> None:
    import subprocess
    import sys

    code = (
        "import sys; import sgeval.predictors as p; "
        "from sgeval.predictors import ENGINES, PREDICTORS, make_predictor, check_predictor; "
        "assert not any(m.startswith('sgeval.predictors._numba') for m in sys.modules); "
        "p.make_predictor('last'); "
        "assert not any(m.startswith('sgeval.predictors._numba') for m in sys.modules); "
        "assert p.SVRPredictor.__name__ == 'SVRPredictor'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
