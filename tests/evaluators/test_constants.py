"""Every constant matters: changing any field of any constants dataclass changes the
evaluator's output. Also the register (REGISTER, apply_reading) and the dataclass helpers."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from sgeval.errors import ConfigError
from sgeval.evaluators import (
    METHODS,
    REGISTER,
    CommonConstants,
    PreviousConstants,
    ProposedConstants,
    PrototypeConstants,
    SensorEvaluator,
    apply_reading,
    constants_for,
)

CLASSES: dict[str, type[CommonConstants]] = {
    "previous": PreviousConstants,
    "prototype": PrototypeConstants,
    "proposed": ProposedConstants,
}

# field -> (base overrides that make the field matter, the changed value)
COMMON_CASES: dict[str, tuple[dict[str, Any], Any]] = {
    "max_value": ({}, 20.0),
    "N": ({}, 0.3),
    "delta0": ({}, 2.0),
    "beta": ({}, 0.05),
    "k": ({}, 25.0),
    "gamma_t": ({}, 0.5),
    "d0": ({}, 10.0),
    "gamma_e": ({}, 0.1),  # changes R only
    "magnitude_input": ({}, "signed"),
    "magnitude_form": ({}, "multiply"),
    "no_change_tolerance": ({}, 1e-3),
}
METHOD_CASES: dict[str, dict[str, tuple[dict[str, Any], Any]]] = {
    "previous": {"S": ({}, 2.0)},
    "prototype": {
        "pC": ({}, 2.0),
        "mC": ({}, 0.5),
        "pF": ({}, 1.0),
        "mF": ({}, 1.0),
        "curiosity_denominator": ({}, "mC"),
    },
    "proposed": {
        "b": ({}, 5),
        "pC1": ({}, 2.0),
        "mC1": ({}, 0.5),
        "pC2": ({}, 0.5),
        "mC2": ({}, 0.5),
        "pF": ({}, 0.8),
        "mF1": ({}, 2.0),
        "mF2": ({}, 2.0),
        "fear_form": ({}, "literal"),
        "error_weights": ({}, "exponential"),
        # the decay only matters under exponential weights
        "error_decay": ({"error_weights": "exponential"}, 0.5),
        "reset_error_window": ({}, True),
    },
}


def _case(method: str, name: str) -> tuple[dict[str, Any], Any]:
    if name in METHOD_CASES[method]:
        return METHOD_CASES[method][name]
    return COMMON_CASES[name]


def _stream() -> list[np.ndarray]:
    """Large inputs near the magnitude sigmoid's centre, repeated inputs (Eq. 8), changes of
    5e-4 (A13), inputs beyond max_value, and several actions (stream state, A4, b)."""
    rng = np.random.default_rng(2024)
    actions = []
    for _ in range(3):
        base = rng.choice([-1.0, 1.0], size=14) * rng.uniform(6.0, 9.0, size=14)
        seq = np.stack([base, base, base + 5e-4], axis=1).ravel()
        actions.append(np.concatenate([seq, [12.0, -15.0]]))
    return actions


def _fingerprint(method: str, c: CommonConstants) -> np.ndarray:
    ev = SensorEvaluator(method, predictor="last", constants=c)
    parts = []
    for psis in _stream():
        R, rec = ev.evaluate_action(psis)
        parts.append(np.array([R]))
        parts.extend(np.nan_to_num(np.asarray(v, dtype=float), nan=-7.0) for v in rec)
    return np.concatenate(parts)


ALL_FIELDS = [(m, f.name) for m, cls in CLASSES.items() for f in dataclasses.fields(cls)]


@pytest.mark.parametrize(("method", "name"), ALL_FIELDS)
def test_changing_a_constant_changes_the_output(method: str, name: str) -> None:
    base_changes, new_value = _case(method, name)
    cls = CLASSES[method]
    base = cls(**base_changes)
    assert getattr(base, name) != new_value
    changed = base.replace(**{name: new_value})
    a = _fingerprint(method, base)
    b = _fingerprint(method, changed)
    assert a.shape == b.shape
    assert np.max(np.abs(a - b)) > 1e-9, f"{method}.{name} had no effect"


def test_every_field_has_a_case() -> None:
    # A new constant without a case above fails here.
    for method, cls in CLASSES.items():
        names = {f.name for f in dataclasses.fields(cls)}
        covered = set(COMMON_CASES) | set(METHOD_CASES[method])
        assert names <= covered, f"{cls.__name__}: no test for {sorted(names - covered)}"
        assert set(METHOD_CASES[method]) <= names
    assert set(COMMON_CASES) == {f.name for f in dataclasses.fields(CommonConstants)}


@pytest.mark.parametrize("predictor", ["last", "mean"])
def test_method_and_predictor_arguments_change_the_output(predictor: str) -> None:
    psis = _stream()[0]
    out = {m: SensorEvaluator(m, predictor=predictor).evaluate_action(psis) for m in METHODS}
    for m1 in METHODS:
        for m2 in METHODS:
            if m1 < m2:
                assert not np.array_equal(out[m1][1].EP, out[m2][1].EP)
    other = "mean" if predictor == "last" else "last"
    _, r1 = SensorEvaluator("proposed", predictor=predictor).evaluate_action(psis)
    _, r2 = SensorEvaluator("proposed", predictor=other).evaluate_action(psis)
    assert not np.array_equal(r1.f, r2.f)
    assert not np.array_equal(r1.E, r2.E)


# -- defaults and the register -----------------------------------------------------------------
def test_paper_defaults() -> None:
    c = ProposedConstants()
    assert (c.max_value, c.N, c.delta0, c.beta) == (10.0, 0.08, 5.0, 0.001)
    assert (c.k, c.gamma_t, c.d0, c.gamma_e) == (250.0, 0.99, 0.0, None)
    assert (c.b, c.pC1, c.mC1, c.pC2, c.mC2) == (50, 1.0, 1.0, 0.05, 0.05)
    assert (c.pF, c.mF1, c.mF2) == (0.35, 20.0, 25.0)
    assert PreviousConstants().S == 20.0
    p = PrototypeConstants()
    assert (p.pC, p.mC, p.pF, p.mF) == (1.0, 1.0, 2.0, 3.0)


@pytest.mark.parametrize("rid", sorted(REGISTER))
def test_register_default_reading_is_the_dataclass_default(rid: str) -> None:
    entry = REGISTER[rid]
    assert entry.default in entry.readings
    for method in entry.methods:
        c = constants_for(method)()
        for fld, value in entry.readings[entry.default].items():
            assert getattr(c, fld) == value, (rid, method, fld)
        assert apply_reading(c, rid, entry.default) == c


@pytest.mark.parametrize(
    ("rid", "reading"), [(r, n) for r, e in REGISTER.items() for n in e.readings]
)
def test_apply_reading_sets_its_fields(rid: str, reading: str) -> None:
    entry = REGISTER[rid]
    for method in METHODS:
        c = constants_for(method)()
        out = apply_reading(c, rid, reading)
        assert type(out) is type(c)
        if method in entry.methods:
            for fld, value in entry.readings[reading].items():
                assert getattr(out, fld) == value
        else:
            assert out == c


@pytest.mark.parametrize(
    ("rid", "reading"),
    [(r, n) for r, e in REGISTER.items() for n in e.readings if n != e.default],
)
def test_every_non_default_reading_changes_the_output(rid: str, reading: str) -> None:
    method = REGISTER[rid].methods[-1]
    base = constants_for(method)()
    changed = apply_reading(base, rid, reading)
    assert np.max(np.abs(_fingerprint(method, base) - _fingerprint(method, changed))) > 1e-9


@pytest.mark.parametrize(
    ("rid", "name"),
    [
        ("A1", "fear_form"),
        ("A3", "error_weights"),
        ("A5", "magnitude_input"),
        ("A6", "magnitude_form"),
        ("A16", "curiosity_denominator"),
    ],
)
def test_choice_entries_are_the_values_the_field_accepts(rid: str, name: str) -> None:
    entry = REGISTER[rid]
    assert entry.readings == {v: {name: v} for v in entry.readings}
    c = constants_for(entry.methods[-1])()
    for value in entry.readings:
        assert getattr(c.replace(**{name: value}), name) == value
    with pytest.raises(ConfigError, match=name) as exc:
        c.replace(**{name: "bogus"})
    assert all(repr(v) in str(exc.value) for v in entry.readings)


def test_apply_reading_rejects_unknown_ids_and_readings() -> None:
    with pytest.raises(ConfigError, match="register_id") as exc:
        apply_reading(ProposedConstants(), "A99", "x")
    assert "'A99'" in str(exc.value)
    with pytest.raises(ConfigError, match="reading of A1") as exc:
        apply_reading(ProposedConstants(), "A1", "bogus")
    assert "'bogus'" in str(exc.value)


# -- dataclass helpers ---------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
def test_to_dict_from_dict_round_trip(method: str) -> None:
    cls = constants_for(method)
    c = cls(beta=0.01, gamma_e=0.2)
    d = c.to_dict()
    assert set(d) == {f.name for f in dataclasses.fields(cls)}
    assert cls.from_dict(d) == c
    assert cls.from_dict({}) == cls()


def test_constants_are_frozen_and_replace_validates() -> None:
    c = ProposedConstants()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.b = 3  # type: ignore[misc]
    assert c.replace(b=3).b == 3
    with pytest.raises(ConfigError, match="b"):
        c.replace(b=0)
    with pytest.raises(ConfigError, match="bogus"):
        c.replace(bogus=1.0)
    with pytest.raises(ConfigError, match="bogus"):
        ProposedConstants.from_dict({"bogus": 1})
    with pytest.raises(ConfigError, match="dict"):
        ProposedConstants.from_dict([("b", 3)])  # type: ignore[arg-type]


def test_constants_for() -> None:
    assert constants_for("previous") is PreviousConstants
    assert constants_for("prototype") is PrototypeConstants
    assert constants_for("proposed") is ProposedConstants
    with pytest.raises(ConfigError, match="method") as exc:
        constants_for("newest")
    assert "'newest'" in str(exc.value)
