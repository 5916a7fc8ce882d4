"""Named readings of the ambiguity register, for the experiment configs.

The register (``docs/equations.md``, "The ambiguity register") has two kinds of entries:

* those that live on the evaluators' constants (A1-A6, A10, A13): they are
  :data:`sgeval.evaluators.REGISTER` and a config carries them in its ``readings``
  field, applied with :func:`sgeval.apply_reading` when a unit builds its evaluator;
* those that live on the experiment configs (A7, A8, A9, A12, A14, A15):
  :data:`OPTION_REGISTER` here, each reading a set of config field changes.

:func:`with_readings` applies a mapping ``register id -> reading name`` of either kind
to a config, and :data:`READINGS` holds named presets of such mappings, selected on the
command line with ``--reading NAME``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from sgeval.envs.generate import NAMED_PAIRS, canonical_pair_name
from sgeval.errors import ConfigError, describe
from sgeval.evaluators import REGISTER

__all__ = [
    "AXES",
    "OPTION_REGISTER",
    "READINGS",
    "OptionEntry",
    "all_register_ids",
    "canonical_reading",
    "check_readings",
    "describe_register",
    "resolve_preset",
    "with_readings",
]


@dataclass(frozen=True)
class OptionEntry:
    """One entry of the ambiguity register that lives on the experiment configs."""

    id: str
    """Register id, e.g. ``"A7"``."""
    question: str
    """What the paper leaves open."""
    default: str
    """Name of the default reading (the config defaults)."""
    readings: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Reading name -> the config field values it sets."""
    experiments: tuple[str, ...] = ("table5", "table9")
    """Experiments whose configs carry these fields (others are left unchanged)."""
    canonical: Callable[[str], str] | None = None
    """For an open-ended axis (:data:`AXES`): maps any accepted reading name to its
    canonical name, raising :class:`ConfigError` otherwise; None: only ``readings``."""
    field_name: str = ""
    """For an open-ended axis: the config field that receives the canonical name."""


OPTION_REGISTER: dict[str, OptionEntry] = {
    e.id: e
    for e in (
        OptionEntry(
            "A7",
            "SVR inputs: the last k inputs (autoregressive) or the time index",
            "ar-1",
            {
                "ar-1": {"features": "ar", "window": 1},
                "ar-2": {"features": "ar", "window": 2},
                "ar-3": {"features": "ar", "window": 3},
                "ar-5": {"features": "ar", "window": 5},
                "time": {"features": "time", "window": 1},
            },
        ),
        OptionEntry(
            "A8",
            "SVR hyper-parameters",
            "sklearn",
            {
                "sklearn": {"svr_C": 1.0, "svr_epsilon": 0.1, "svr_gamma": "scale"},
                "C-10": {"svr_C": 10.0},
                "C-100": {"svr_C": 100.0},
                "eps-0.01": {"svr_epsilon": 0.01},
                "eps-0.5": {"svr_epsilon": 0.5},
                "gamma-1": {"svr_gamma": 1.0},
            },
        ),
        OptionEntry(
            "A9",
            "the first inputs of an action, before the SVR has data (samples needed to fit)",
            "min-1",
            {
                "min-1": {"min_samples": 1},
                "min-2": {"min_samples": 2},
                "min-5": {"min_samples": 5},
                "min-10": {"min_samples": 10},
            },
        ),
        OptionEntry(
            "A12",
            "combining R with the task reward: r = r_task + weight * R",
            "add",
            {
                "add": {"sge_weight": 1.0},
                "weight-0.5": {"sge_weight": 0.5},
                "weight-2": {"sge_weight": 2.0},
                "task-only": {"sge_weight": 0.0},
            },
            ("table9",),
        ),
        OptionEntry(
            "A14",
            "Eq. 19 signal: a new U per input or one U per action",
            "iid",
            {"iid": {"signal": "iid"}, "per-action": {"signal": "per_action"}},
        ),
        OptionEntry(
            "A15",
            "what Table 5 averages: E (Eq. 9) or EP",
            "E",
            {"E": {"average": "E"}, "EP": {"average": "EP"}},
            ("table5",),
        ),
    )
}

#: Sweep axes that are not ambiguities of the paper (``sgeval sweep --grid layout=...``).
#: ``layout``: the Table 9 layout pair, ``default``, a hand-made variant, or ``seed-K`` /
#: ``K`` (``generate_dynamic_pair(K)``); it sets ``Table9Config.layout`` (and refills
#: ``layouts`` with the pair's rows).
AXES: dict[str, OptionEntry] = {
    "layout": OptionEntry(
        "layout",
        "the dynamic grid pair (not an ambiguity): default, a variant, or seed-K",
        "default",
        {name: {"layout": name, "layouts": None} for name in NAMED_PAIRS},
        ("table9",),
        canonical=canonical_pair_name,
        field_name="layout",
    )
}

#: Named reading presets: name -> {register id: reading name}. ``"literal"`` is the
#: reading of ``docs/equations.md`` (every default), and the default of every command.
READINGS: dict[str, dict[str, str]] = {"literal": {}}


def all_register_ids() -> tuple[str, ...]:
    """Every register id with named readings, in numeric order (``A1`` ... ``A15``)."""
    ids = set(REGISTER) | set(OPTION_REGISTER)
    return tuple(sorted(ids, key=lambda s: int(s[1:])))


def _readings_of(register_id: str) -> dict[str, dict[str, Any]]:
    if register_id in REGISTER:
        return REGISTER[register_id].readings
    if register_id in AXES:
        return AXES[register_id].readings
    return OPTION_REGISTER[register_id].readings


def canonical_reading(register_id: str, reading: Any) -> str:
    """The canonical name of a reading (an axis such as ``layout`` maps ``"3"`` to
    ``"seed-3"``; a register reading is returned as is).

    Raises:
        ConfigError: an unknown id, or a reading the id does not accept.
    """
    return check_readings("grid", {register_id: reading})[register_id]


def check_readings(name: str, readings: Any, *, constants_only: bool = False) -> dict[str, str]:
    """Validate a mapping ``register id -> reading name``; returns it as a plain dict.

    Args:
        name: the field name used in error messages.
        readings: the mapping to check.
        constants_only: accept only the constants entries (:data:`sgeval.REGISTER`).

    Raises:
        ConfigError: not a mapping, an unknown id, or an unknown reading of an id.
    """
    if not isinstance(readings, Mapping):
        raise ConfigError(
            f"{name} must be a mapping of register id -> reading, got {describe(readings)}"
        )
    known = tuple(REGISTER) if constants_only else (*all_register_ids(), *AXES)
    out: dict[str, str] = {}
    for rid, reading in readings.items():
        axis = AXES.get(rid)
        if axis is not None and axis.canonical is not None and not constants_only:
            try:
                out[str(rid)] = axis.canonical(reading)
            except ConfigError as exc:
                raise ConfigError(f"{name}[{rid!r}]: {exc}") from exc
            continue
        if rid not in known:
            hint = ""
            if constants_only and rid in OPTION_REGISTER:
                fields = sorted({k for v in OPTION_REGISTER[rid].readings.values() for k in v})
                hint = f" ({rid} lives on the config fields {fields}; use with_readings)"
            raise ConfigError(f"{name} has an unknown register id {rid!r}; known: {known}{hint}")
        options = tuple(_readings_of(rid))
        if not isinstance(reading, str) or reading not in options:
            raise ConfigError(f"{name}[{rid!r}] must be one of {options}, got {describe(reading)}")
        out[str(rid)] = reading
    return out


def resolve_preset(name: Any) -> dict[str, str]:
    """The mapping of a named preset of :data:`READINGS` (a copy).

    Raises:
        ConfigError: ``name`` is not a preset (the message names ``reading``).
    """
    if not isinstance(name, str) or name not in READINGS:
        raise ConfigError(f"reading must be one of {tuple(READINGS)}, got {describe(name)}")
    return dict(READINGS[name])


_Cfg = TypeVar("_Cfg")


def with_readings(config: _Cfg, readings: Mapping[str, str]) -> _Cfg:
    """A copy of an experiment config with register readings applied.

    Constants entries (A1-A6, A10, A13) are merged into the config's ``readings``
    field; config entries (A7, A8, A9, A12, A14, A15) change the config's fields.
    Entries that do not concern the config's experiment (A12 on Table 5, A15 on
    Table 9) leave it unchanged.

    Args:
        config: a :class:`~sgeval.paper.Table5Config` or
            :class:`~sgeval.paper.Table9Config`.
        readings: register id -> reading name.

    Example:
        >>> from sgeval.paper import Table9Config
        >>> cfg = with_readings(Table9Config(), {"A7": "ar-3", "A1": "additive"})
        >>> cfg.window, dict(cfg.readings)
        (3, {'A1': 'additive'})
    """
    checked = check_readings("readings", readings)
    experiment = config.experiment  # type: ignore[attr-defined]
    constants = dict(config.readings)  # type: ignore[attr-defined]
    changes: dict[str, Any] = {}
    for rid, reading in checked.items():
        if rid in REGISTER:
            constants[rid] = reading
        elif rid in AXES:
            if experiment in AXES[rid].experiments:
                # ``layouts`` None: the config refills it with the named pair's rows.
                changes.update({AXES[rid].field_name: reading, "layouts": None})
        elif experiment in OPTION_REGISTER[rid].experiments:
            changes.update(OPTION_REGISTER[rid].readings[reading])
    return config.replace(readings=constants, **changes)  # type: ignore[attr-defined]


def describe_register() -> str:
    """A plain-text listing of every register id, its question, default and readings."""
    lines = []
    for rid in all_register_ids():
        if rid in REGISTER:
            c = REGISTER[rid]
            where = "constants of " + "/".join(c.methods)
            question, default, names = c.question, c.default, list(c.readings)
        else:
            o = OPTION_REGISTER[rid]
            where = "config of " + "/".join(o.experiments)
            question, default, names = o.question, o.default, list(o.readings)
        lines.append(f"{rid:<4} {question} [{where}]")
        lines.append(f"     default {default!r}; readings: {', '.join(names)}")
    for axis in AXES.values():
        lines.append(f"{axis.id} {axis.question} [config of {'/'.join(axis.experiments)}]")
        lines.append(f"     default {axis.default!r}; values: {', '.join(axis.readings)}, seed-K")
    lines.append("presets (--reading): " + ", ".join(READINGS))
    return "\n".join(lines)
