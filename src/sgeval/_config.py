"""One frozen-config base with declarative constraints, shared by every config.

A config is a frozen dataclass deriving from :class:`ConfigBase`:

* each field is declared with :func:`setting`, which holds its default and its
  documentation (field metadata), and optionally the name of its command-line flag;
* the class-level mapping ``_parameter_constraints`` (in the manner of scikit-learn's)
  gives each field a list of constraint objects (:class:`Interval`, :class:`Options`,
  :class:`Boolean`, :class:`TupleOf`, :class:`MappingOf`, :class:`Satisfies`; ``None``
  in the list admits ``None``). The mappings of the bases are merged, a subclass
  winning;
* ``__post_init__`` validates every field once, in field order, stores the normalised
  value (floats as ``float``, sequences as tuples, mappings as :class:`FrozenMap`), then
  runs :meth:`ConfigBase._check_fields` for the checks that involve several fields.

A bad value raises :class:`~sgeval.errors.ConfigError` naming the field and the value.

Why field metadata rather than attribute docstrings read from the source with ``ast``:
metadata lives in the class object, so it is there in every installed form of the
package (a wheel, a zip or a frozen application without ``.py`` files) and costs no
source parsing when the command line starts.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, ClassVar, TypeVar

import numpy as np

from sgeval._validation import (
    check_choice,
    check_finite_scalar,
    check_int,
    check_interval,
    check_positive,
)
from sgeval.errors import ConfigError, describe

__all__ = [
    "Boolean",
    "ConfigBase",
    "Constraint",
    "Constraints",
    "FrozenMap",
    "Interval",
    "MappingOf",
    "Options",
    "Satisfies",
    "SeedRange",
    "TupleOf",
    "check_constraints",
    "field_doc",
    "field_flag",
    "plain_doc",
    "setting",
]

_T = TypeVar("_T", bound="ConfigBase")


class FrozenMap(Mapping[str, Any]):
    """A read-only, hashable and picklable mapping (config fields that hold mappings).

    Compares equal to any mapping with the same items, and prints like a dict.
    """

    __slots__ = ("_data",)
    _data: dict[str, Any]

    def __init__(self, data: Mapping[str, Any] | None = None) -> None:
        object.__setattr__(self, "_data", dict(data or {}))

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(frozenset(self._data.items()))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Mapping):
            return NotImplemented
        return self._data == dict(other.items())

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("FrozenMap is read-only")

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenMap, (self._data,))

    def __repr__(self) -> str:
        return repr(self._data)


# -- constraints -----------------------------------------------------------------------------
class Constraint:
    """A rule a field value must satisfy.

    Subclasses define :meth:`check` (the normalised value, or a ConfigError naming
    ``name``), :meth:`claims` (whether the value is of the kind the rule is about, which
    picks the message when none of a field's constraints holds), :meth:`text` (what the
    rule asks for, in words) and :meth:`parse` (one command-line token to a value, not
    yet checked). ``nargs`` and ``choices`` describe the command-line form: ``nargs``
    ``"+"`` takes one or more tokens, ``choices`` lists the only tokens allowed.
    """

    nargs: str | None = None
    choices: tuple[str, ...] | None = None
    #: How the command line collects the parsed tokens: ``"dict"`` (KEY=VALUE pairs) or None.
    collect: str | None = None

    def check(self, name: str, value: Any) -> Any:
        raise NotImplementedError

    def claims(self, value: Any) -> bool:
        return True

    def text(self) -> str:
        raise NotImplementedError

    def parse(self, name: str, token: str) -> Any:
        return token


def _is_real(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float | np.integer | np.floating)


def _bound(value: float) -> str:
    return str(int(value)) if float(value).is_integer() and abs(value) < 1e15 else str(value)


class Interval(Constraint):
    """A number of ``type`` (``int`` or ``float``) between ``low`` and ``high``.

    ``None`` leaves a side unbounded; ``closed`` is ``"both"`` (the default), ``"left"``,
    ``"right"`` or ``"neither"`` and says which bounds are allowed. A float must be
    finite; ``bool`` is refused for both types.

    Example:
        >>> Interval(float, 0, 1, closed="right").check("alpha", 1)
        1.0
    """

    def __init__(
        self,
        type: type,
        low: float | None,
        high: float | None,
        *,
        closed: str = "both",
    ) -> None:
        if type not in (int, float):
            raise ConfigError(f"Interval type must be int or float, got {describe(type)}")
        check_choice("closed", closed, ("both", "left", "right", "neither"))
        self.type = type
        self.low = low
        self.high = high
        self.low_open = closed in ("right", "neither")
        self.high_open = closed in ("left", "neither")

    def check(self, name: str, value: Any) -> Any:
        lo, hi = self.low, self.high
        if self.type is int:
            minimum = None if lo is None else math.floor(lo) + 1 if self.low_open else math.ceil(lo)
            maximum = (
                None if hi is None else math.ceil(hi) - 1 if self.high_open else math.floor(hi)
            )
            return check_int(name, value, minimum=minimum, maximum=maximum)
        if lo is not None and hi is not None:
            return check_interval(
                name, value, float(lo), float(hi), low_open=self.low_open, high_open=self.high_open
            )
        if lo == 0 and hi is None:
            return check_positive(name, value, allow_zero=not self.low_open)
        out = check_finite_scalar(name, value)
        if lo is not None and (out <= lo if self.low_open else out < lo):
            raise ConfigError(
                f"{name} must be {'>' if self.low_open else '>='} {lo}, got {value!r}"
            )
        if hi is not None and (out >= hi if self.high_open else out > hi):
            raise ConfigError(
                f"{name} must be {'<' if self.high_open else '<='} {hi}, got {value!r}"
            )
        return out

    def claims(self, value: Any) -> bool:
        return _is_real(value)

    def text(self) -> str:
        kind = "an integer" if self.type is int else "a real number"
        lo, hi = self.low, self.high
        if lo is None and hi is None:
            return kind if self.type is int else "a finite real number"
        if hi is None:
            return f"{kind} {'>' if self.low_open else '>='} {_bound(lo)}"  # type: ignore[arg-type]
        if lo is None:
            return f"{kind} {'<' if self.high_open else '<='} {_bound(hi)}"
        lb, rb = "(" if self.low_open else "[", ")" if self.high_open else "]"
        return f"{kind} in {lb}{_bound(lo)}, {_bound(hi)}{rb}"

    def parse(self, name: str, token: str) -> Any:
        try:
            return self.type(token)
        except ValueError:
            kind = "an integer" if self.type is int else "a number"
            raise ConfigError(f"{name} must be {kind}, got {token!r}") from None


class Options(Constraint):
    """One of the given strings.

    Example:
        >>> Options(("iid", "per_action")).check("signal", "iid")
        'iid'
    """

    def __init__(self, options: Sequence[str]) -> None:
        self.options = tuple(options)
        self.choices = self.options

    def check(self, name: str, value: Any) -> Any:
        return check_choice(name, value, self.options)

    def claims(self, value: Any) -> bool:
        return isinstance(value, str)

    def text(self) -> str:
        return f"one of {self.options}"


class Boolean(Constraint):
    """``True`` or ``False`` (not 0, 1 or a string).

    Example:
        >>> Boolean().check("record_actions", False)
        False
    """

    def check(self, name: str, value: Any) -> Any:
        if not isinstance(value, bool):
            raise ConfigError(f"{name} must be a bool, got {describe(value)}")
        return value

    def claims(self, value: Any) -> bool:
        return isinstance(value, bool)

    def text(self) -> str:
        return "a bool"


class TupleOf(Constraint):
    """A non-empty sequence of distinct values out of ``options``, kept as a tuple in
    the order given (a bare string is refused: it is not a list of names).

    Example:
        >>> TupleOf(("a", "b", "c")).check("methods", ["c", "a"])
        ('c', 'a')
    """

    nargs = "+"

    def __init__(self, options: Sequence[str]) -> None:
        self.options = tuple(options)
        self.choices = self.options

    def check(self, name: str, value: Any) -> Any:
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise ConfigError(
                f"{name} must be a sequence of names from {self.options}, got {describe(value)}"
            )
        out = tuple(value)
        if not out:
            raise ConfigError(
                f"{name} must name at least one of {self.options}, got an empty sequence"
            )
        for item in out:
            check_choice(name, item, self.options)
        if len(set(out)) != len(out):
            raise ConfigError(f"{name} must not repeat a name, got {out!r}")
        return out

    def text(self) -> str:
        return f"a non-empty list of distinct names from {self.options}"


class MappingOf(Constraint):
    """A mapping from keys in ``keys`` (any string when None) to values satisfying
    ``value``; stored as a :class:`FrozenMap` with the keys sorted. On the command line:
    ``KEY=VALUE`` tokens.

    Example:
        >>> MappingOf(("s", "m"), Interval(float, 0, None)).check("amplitudes", {"s": 1})
        {'s': 1.0}
    """

    nargs = "+"
    collect = "dict"

    def __init__(self, keys: Sequence[str] | None, value: Constraint) -> None:
        self.keys = None if keys is None else tuple(keys)
        self.value = value

    def check(self, name: str, value: Any) -> Any:
        if not isinstance(value, Mapping):
            raise ConfigError(
                f"{name} must be a mapping key -> {self.value.text()}, got {describe(value)}"
            )
        out: dict[str, Any] = {}
        for key in sorted(value, key=str):
            if self.keys is not None:
                check_choice(f"{name} key", key, self.keys)
            elif not isinstance(key, str):
                raise ConfigError(f"{name} keys must be strings, got {describe(key)}")
            out[key] = self.value.check(f"{name}[{key!r}]", value[key])
        return FrozenMap(out)

    def claims(self, value: Any) -> bool:
        return isinstance(value, Mapping)

    def text(self) -> str:
        keys = "a key" if self.keys is None else f"a key from {self.keys}"
        return f"a mapping of {keys} -> {self.value.text()}"

    def parse(self, name: str, token: str) -> Any:
        key, sep, raw = token.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"{name} items must look like KEY=VALUE, got {token!r}")
        if self.keys is not None:
            check_choice(f"{name} key", key, self.keys)
        return key, self.value.check(f"{name}[{key!r}]", self.value.parse(name, raw.strip()))


class Satisfies(Constraint):
    """A rule given as a function ``check(name, value) -> normalised value`` that raises
    :class:`~sgeval.errors.ConfigError` (for rules that need more than the kinds above,
    e.g. a layout); ``text`` says what it asks for. ``parse`` turns one command-line
    token into a value (default: the token itself).

    Example:
        >>> def odd(name, value):
        ...     if value % 2 == 0:
        ...         raise ConfigError(f"{name} must be odd, got {value!r}")
        ...     return value
        >>> Satisfies(odd, "an odd integer").check("n", 3)
        3
    """

    def __init__(
        self,
        check: Callable[[str, Any], Any],
        text: str,
        *,
        parse: Callable[[str, str], Any] | None = None,
        claims: Callable[[Any], bool] | None = None,
    ) -> None:
        self._check = check
        self._text = text
        self._parse = parse
        self._claims = claims

    def check(self, name: str, value: Any) -> Any:
        return self._check(name, value)

    def claims(self, value: Any) -> bool:
        return True if self._claims is None else self._claims(value)

    def text(self) -> str:
        return self._text

    def parse(self, name: str, token: str) -> Any:
        return token if self._parse is None else self._parse(name, token)


#: Field name -> its constraints (the type of ``_parameter_constraints``).
Constraints = dict[str, list[Constraint | None]]


def check_constraints(name: str, value: Any, constraints: Sequence[Constraint | None]) -> Any:
    """``value`` normalised by the first of ``constraints`` it satisfies (``None`` in the
    list admits ``None``).

    Raises:
        ConfigError: none holds. The message is that of the first constraint that
            claims the value (an out-of-range number gets the range), else one listing
            every allowed kind; it names ``name`` and the value.
    """
    if value is None and None in constraints:
        return None
    rules = [c for c in constraints if c is not None]
    errors: list[tuple[Constraint, ConfigError]] = []
    for rule in rules:
        try:
            return rule.check(name, value)
        except ConfigError as exc:
            errors.append((rule, exc))
    for rule, error in errors:
        if rule.claims(value):
            raise error
    if len(rules) == 1 and None not in constraints:
        raise errors[0][1]
    kinds = [r.text() for r in rules] + (["None"] if None in constraints else [])
    raise ConfigError(f"{name} must be {' or '.join(kinds)}, got {describe(value)}")


# -- fields ----------------------------------------------------------------------------------
def setting(
    default: Any = dataclasses.MISSING,
    doc: str = "",
    *,
    factory: Callable[[], Any] | None = None,
    flag: str | None = None,
    aliases: Sequence[str] = (),
    cli: bool = True,
) -> Any:
    """A config field: its default (or ``factory``) and its documentation.

    Args:
        default: the default value.
        doc: what the field means (reST roles allowed): the field's documentation and
            the help of its command-line flag.
        factory: a zero-argument callable giving the default (for mutable defaults).
        flag: the command-line flag without ``--`` (default: the name in kebab case).
        aliases: other flags accepted for it, hidden from the help (old names).
        cli: False when the command line sets the field another way (the doc says how).
    """
    meta = {"doc": " ".join(doc.split()), "flag": flag, "aliases": tuple(aliases), "cli": cli}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def field_doc(f: dataclasses.Field[Any]) -> str:
    """The documentation of a config field (``""`` when it has none)."""
    return str(f.metadata.get("doc", ""))


def field_flag(f: dataclasses.Field[Any]) -> str:
    """The command-line flag of a config field, without ``--``."""
    return f.metadata.get("flag") or f.name.lower().replace("_", "-")


def _plain(value: Any) -> Any:
    if isinstance(value, ConfigBase):
        return value.to_dict()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


class ConfigBase:
    """Validation, ``replace``, ``to_dict`` and ``from_dict`` shared by every config.

    Subclasses are frozen dataclasses; see the module docstring.
    """

    _parameter_constraints: ClassVar[Constraints] = {}

    def __post_init__(self) -> None:
        constraints = self.parameter_constraints()
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if f.name not in constraints:
                raise ConfigError(f"{type(self).__name__}.{f.name} has no constraint")
            value = check_constraints(f.name, getattr(self, f.name), constraints[f.name])
            object.__setattr__(self, f.name, value)  # normalising a field of a frozen dataclass
        self._check_fields()

    def _check_fields(self) -> None:
        """Checks that involve several fields (run after every field's own check)."""

    @classmethod
    def parameter_constraints(cls) -> Constraints:
        """Field name -> constraints, merged over the bases (a subclass wins)."""
        out: Constraints = {}
        for klass in reversed(cls.__mro__):
            out.update(klass.__dict__.get("_parameter_constraints", {}))
        return out

    @classmethod
    def field_docs(cls) -> dict[str, str]:
        """Field name -> its documentation."""
        return {f.name: field_doc(f) for f in dataclasses.fields(cls)}  # type: ignore[arg-type]

    def replace(self: _T, **changes: Any) -> _T:
        """A copy with some fields changed (validated again).

        Raises:
            ConfigError: an unknown field name, or a bad value.
        """
        self._refuse_unknown(changes)
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain JSON-ready values (tuples become lists, mappings dicts)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    @classmethod
    def from_dict(cls: type[_T], data: Any) -> _T:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{cls.__name__}.from_dict needs a mapping, got {describe(data)}")
        cls._refuse_unknown(data)
        return cls(**dict(data))

    @classmethod
    def _refuse_unknown(cls, names: Mapping[str, Any]) -> None:
        known = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(names) - known, key=str)
        if unknown:
            raise ConfigError(
                f"{cls.__name__} has no field(s) {unknown}; fields are {sorted(known)}"
            )


def plain_doc(text: str) -> str:
    """``text`` without reST markup (roles and double backquotes), for plain-text help."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", lambda m: m.group(1).rsplit(".", 1)[-1], text)
    return text.replace("``", "")


@dataclasses.dataclass(frozen=True)
class SeedRange(ConfigBase):
    """Fields of a run over the consecutive seeds ``seed0, ..., seed0 + seeds - 1``
    (a base: subclasses redeclare ``seeds`` with their own default and bound)."""

    _parameter_constraints: ClassVar[Constraints] = {
        "seed0": [Interval(int, 0, None)],
        "seeds": [Interval(int, 1, None)],
    }

    seed0: int = setting(
        0,
        "First seed (>= 0); the seeds are ``seed0, ..., seed0 + seeds - 1``.",
        flag="seed",
        aliases=("seed0",),
    )
    seeds: int = setting(1, "Number of seeds, >= 1.")

    @property
    def seed_list(self) -> tuple[int, ...]:
        """``(seed0, ..., seed0 + seeds - 1)``."""
        return tuple(range(self.seed0, self.seed0 + self.seeds))
