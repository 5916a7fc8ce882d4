"""Constants of the three evaluation methods, with the paper's defaults (Tables 4, 7, 8).

Each method has a frozen dataclass. Fields that implement an entry of the
ambiguity register (``docs/equations.md``, A1-A16) say so; their defaults are the
readings given there. :data:`REGISTER` lists every register entry
that lives on these constants, with its alternatives, and
:func:`apply_reading` switches one (``apply_reading(c, "A1", "additive")``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar, get_args, get_type_hints

from sgeval._validation import (
    check_choice,
    check_finite_scalar,
    check_int,
    check_interval,
    check_positive,
    check_probability,
)
from sgeval.errors import ConfigError
from sgeval.formulas.base import MagnitudeForm
from sgeval.formulas.proposed import MAX_WINDOW, FearForm, WeightScheme
from sgeval.formulas.prototype import CuriosityDenominator

__all__ = [
    "REGISTER",
    "CommonConstants",
    "PreviousConstants",
    "ProposedConstants",
    "PrototypeConstants",
    "ReadingEntry",
    "RegisterEntry",
    "apply_reading",
    "constants_for",
]

Method = Literal["previous", "prototype", "proposed"]
#: A5: what Eq. 2 averages (the formulas take it as ``absolute: bool``).
MagnitudeInput = Literal["abs", "signed"]


@dataclass(frozen=True)
class CommonConstants:
    """Constants shared by every method (magnitude, time variation, reward; Table 7)."""

    max_value: float = 10.0
    """Eq. 1: the sensor's maximum (the accelerometer's range is +-10 m/s^2). The
    magnitude perspective reads inputs saturated at +-max_value, as a real sensor
    would, so the habituation level stays below the maximum."""
    N: float = 0.08
    """Eq. 1: steepness constant, > 0."""
    delta0: float = 5.0
    """Eq. 3: initial habituation level ``delta(0)``, < ``max_value``."""
    beta: float = 0.001
    """Eq. 3: habituation rate, in [0, 1) (1 would make Eq. 1 a constant)."""
    k: float = 250.0
    """Eq. 7: time constant of the time-variation index, > 0."""
    gamma_t: float = 0.99
    """Eq. 8: decay of the no-change counter when the input changes, in [0, 1]."""
    d0: float = 0.0
    """Eq. 8: initial no-change counter ``d(0)``, >= 0."""
    gamma_e: float | None = None
    """A10, Eq. 10: ``None`` averages the action's evaluations plainly (gamma_e = 1/n);
    a float in (0, 1] is a fixed exponential-average constant."""
    magnitude_input: MagnitudeInput = "abs"
    """A5, Eq. 2: ``"abs"`` averages ``|psi|``; ``"signed"`` averages ``psi`` as written."""
    magnitude_form: MagnitudeForm = "divide"
    """A6, Eq. 1: divide by ``N * (max - delta)`` (steep) or multiply by it (shallow)."""
    no_change_tolerance: float = 0.0
    """A13, Eq. 8: inputs within this distance count as "no change"; 0 is exact equality."""

    def __post_init__(self) -> None:
        max_value = check_finite_scalar("max_value", self.max_value)
        check_positive("N", self.N)
        delta0 = check_finite_scalar("delta0", self.delta0)
        if delta0 >= max_value:
            raise ConfigError(
                f"max_value must exceed delta0, got max_value={self.max_value!r} "
                f"and delta0={self.delta0!r}"
            )
        check_interval("beta", self.beta, 0.0, 1.0, high_open=True)
        check_positive("k", self.k)
        check_probability("gamma_t", self.gamma_t)
        check_positive("d0", self.d0, allow_zero=True)
        if self.gamma_e is not None:
            check_interval("gamma_e", self.gamma_e, 0.0, 1.0, low_open=True)
        check_choice("magnitude_input", self.magnitude_input, get_args(MagnitudeInput))
        check_choice("magnitude_form", self.magnitude_form, get_args(MagnitudeForm))
        check_positive("no_change_tolerance", self.no_change_tolerance, allow_zero=True)

    def replace(self: _C, **changes: Any) -> _C:
        """A copy with some fields changed (validated again)."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ConfigError(
                f"{type(self).__name__} has no field(s) {unknown}; fields are {sorted(names)}"
            )
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (JSON-ready)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls: type[_C], data: dict[str, Any]) -> _C:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        if not isinstance(data, dict):
            raise ConfigError(f"{cls.__name__}.from_dict needs a dict, got {type(data).__name__}")
        return cls().replace(**data)


_C = TypeVar("_C", bound=CommonConstants)


@dataclass(frozen=True)
class PreviousConstants(CommonConstants):
    """The previous method: ``EP`` from Eq. 4."""

    S: float = 20.0
    """Eq. 4: width of the predictability index, > 0 (Table 4)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive("S", self.S)


@dataclass(frozen=True)
class PrototypeConstants(CommonConstants):
    """The proposed prototype: ``EP = (EC + EF) / 2`` from Eqs. 17-18 (Table 4)."""

    pC: float = 1.0
    """Eq. 17: the error magnitude at which curiosity peaks."""
    mC: float = 1.0
    """Eq. 17: width of the curiosity bump, > 0."""
    pF: float = 2.0
    """Eq. 18: the error magnitude at which fear crosses 0.5."""
    mF: float = 3.0
    """Eq. 18: steepness of the fear sigmoid, > 0."""
    curiosity_denominator: CuriosityDenominator = "2mC^2"
    """A16, Eq. 17: divide ``(|D| - pC)^2`` by ``2 mC^2`` (a Gaussian of width ``mC``) or
    by ``mC``; see :func:`sgeval.formulas.curiosity_prototype`."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_finite_scalar("pC", self.pC)
        check_positive("mC", self.mC)
        check_finite_scalar("pF", self.pF)
        check_positive("mF", self.mF)
        check_choice(
            "curiosity_denominator", self.curiosity_denominator, get_args(CuriosityDenominator)
        )


@dataclass(frozen=True)
class ProposedConstants(CommonConstants):
    """The proposed method: curiosity and fear from ``D`` and ``dG``, Eqs. 12-16 (Table 8)."""

    b: int = 50
    """Eq. 12: number of past errors averaged, in [1, ``MAX_WINDOW``] (1_000_000)."""
    pC1: float = 1.0
    """Eq. 14: centre of the curiosity bump on ``|D|`` (A2)."""
    mC1: float = 1.0
    """Eq. 14: width of the bump on ``|D|``, > 0 (A2)."""
    pC2: float = 0.05
    """Eq. 14: centre of the curiosity bump on ``|dG|`` (A2)."""
    mC2: float = 0.05
    """Eq. 14: width of the bump on ``|dG|``, > 0 (A2)."""
    pF: float = 0.35
    """Eq. 15: weight of the opposite-sign term, in [0, 1]."""
    mF1: float = 20.0
    """Eq. 15: width of the ``(D - dG)`` term, > 0."""
    mF2: float = 25.0
    """Eq. 15: width of the ``(D + dG)`` term, > 0."""
    fear_form: FearForm = "multiplicative"
    """A1, Eq. 15: see :func:`sgeval.formulas.fear`."""
    error_weights: WeightScheme = "linear"
    """A3, Eq. 12: ``w_j = j`` or ``w_j = error_decay ** (m - j)``."""
    error_decay: float = 0.9
    """A3, Eq. 12: decay of the exponential weights, in (0, 1]."""
    reset_error_window: bool = False
    """A4, Eq. 12: ``False`` keeps the last ``b`` errors across actions (the sensor's
    stream); ``True`` empties the window at every new action."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_int("b", self.b, minimum=1, maximum=MAX_WINDOW)
        check_finite_scalar("pC1", self.pC1)
        check_positive("mC1", self.mC1)
        check_finite_scalar("pC2", self.pC2)
        check_positive("mC2", self.mC2)
        check_probability("pF", self.pF)
        check_positive("mF1", self.mF1)
        check_positive("mF2", self.mF2)
        check_choice("fear_form", self.fear_form, get_args(FearForm))
        check_choice("error_weights", self.error_weights, get_args(WeightScheme))
        check_interval("error_decay", self.error_decay, 0.0, 1.0, low_open=True)
        if not isinstance(self.reset_error_window, bool):
            raise ConfigError(f"reset_error_window must be a bool, got {self.reset_error_window!r}")


_CLASSES: dict[str, type[CommonConstants]] = {
    "previous": PreviousConstants,
    "prototype": PrototypeConstants,
    "proposed": ProposedConstants,
}


def constants_for(method: str) -> type[CommonConstants]:
    """The constants class of a method name."""
    check_choice("method", method, tuple(_CLASSES))
    return _CLASSES[method]


@dataclass(frozen=True)
class ReadingEntry:
    """One entry of the ambiguity register: named readings, each a set of field values.

    :class:`RegisterEntry` (on the constants) extends it with the methods it concerns.
    """

    id: str
    """Register id, e.g. ``"A1"``."""
    question: str
    """What the paper leaves open."""
    default: str
    """Name of the default reading."""
    readings: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Reading name -> the field values it sets."""


@dataclass(frozen=True)
class RegisterEntry(ReadingEntry):
    """One entry of the ambiguity register that lives on the constants."""

    methods: tuple[str, ...] = ("previous", "prototype", "proposed")
    """Methods whose constants carry these fields."""


def _methods_carrying(names: set[str]) -> tuple[str, ...]:
    """The methods whose constants have every field in ``names``."""
    return tuple(m for m, c in _CLASSES.items() if names <= {f.name for f in dataclasses.fields(c)})


def _entry(
    register_id: str, question: str, default: str, readings: Mapping[str, Any]
) -> RegisterEntry:
    """An entry on the methods whose constants carry all the fields its readings set."""
    names = {name for values in readings.values() for name in values}
    return RegisterEntry(register_id, question, default, dict(readings), _methods_carrying(names))


def _field_entry(
    register_id: str, question: str, name: str, values: Mapping[str, Any] | None = None
) -> RegisterEntry:
    """An entry that sets the one field ``name``: reading -> value from ``values``, or, for
    a ``Literal`` field, every value it allows under its own name. The default reading is
    the one giving the field's default."""
    cls = next(c for c in _CLASSES.values() if name in {f.name for f in dataclasses.fields(c)})
    if values is None:
        values = {v: v for v in get_args(get_type_hints(cls)[name])}
    fld = next(f for f in dataclasses.fields(cls) if f.name == name)
    default = next(r for r, v in values.items() if v == fld.default)
    return _entry(register_id, question, default, {r: {name: v} for r, v in values.items()})


REGISTER: dict[str, RegisterEntry] = {
    e.id: e
    for e in (
        _field_entry("A1", "form of Eq. 15", "fear_form"),
        _entry(
            "A2",
            "curiosity constants 'pC1, pC2, mC = 1.00, 1.00, 0.05, 0.05'",
            "split",
            {
                "split": {"pC1": 1.0, "mC1": 1.0, "pC2": 0.05, "mC2": 0.05},
                "literal": {"pC1": 1.0, "mC1": 0.05, "pC2": 1.0, "mC2": 0.05},
            },
        ),
        _field_entry("A3", "weights w_j of Eq. 12", "error_weights"),
        _field_entry(
            "A4",
            "does the Eq. 12 window reset at a new action",
            "reset_error_window",
            {"stream": False, "per-action": True},
        ),
        _field_entry("A5", "mu in Eq. 2: mean of |psi| or of psi", "magnitude_input"),
        _field_entry("A6", "Eq. 1: divide or multiply by N (max - delta)", "magnitude_form"),
        _field_entry(
            "A10", "gamma_e of Eq. 10", "gamma_e", {"mean": None, "ema-0.1": 0.1, "ema-0.01": 0.01}
        ),
        _field_entry(
            "A13",
            "the 'no change' test of Eq. 8",
            "no_change_tolerance",
            {"exact": 0.0, "tol-1e-3": 1e-3},
        ),
        _field_entry(
            "A16",
            "the denominator of Eq. 17, '2 m C 2': 2 mC^2 or mC",
            "curiosity_denominator",
        ),
    )
}


def apply_reading(constants: _C, register_id: str, reading: str) -> _C:
    """Switch one register entry of ``constants`` to a named reading.

    Entries that do not concern the constants' method leave them unchanged.

    Example:
        >>> apply_reading(ProposedConstants(), "A1", "additive").fear_form
        'additive'
    """
    check_choice("register_id", register_id, tuple(REGISTER))
    entry = REGISTER[register_id]
    check_choice(f"reading of {register_id}", reading, tuple(entry.readings))
    method = next(m for m, c in _CLASSES.items() if isinstance(constants, c))
    if method not in entry.methods:
        return constants
    return constants.replace(**entry.readings[reading])
