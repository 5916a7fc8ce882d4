"""Command-line flags generated from the config dataclasses, and the ``--jobs`` rule.

:func:`add_config_options` adds one flag per field of a config class (see
:mod:`sgeval._config`): ``--kebab-name`` (or the field's ``flag``), its type, range and
choices from the field's constraints, its help from the field's documentation, and
default None, meaning "the config's default". :func:`config_changes` reads the fields
that were given back from the parsed namespace.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, Protocol

from sgeval._config import (
    Boolean,
    ConfigBase,
    Constraint,
    check_constraints,
    field_doc,
    field_flag,
    plain_doc,
)
from sgeval.errors import ConfigError
from sgeval.runs import BACKENDS

__all__ = [
    "MIN_UNITS_PER_WORKER",
    "ArgumentAdder",
    "add_config_options",
    "add_jobs_option",
    "add_run_flags",
    "auto_jobs",
    "cli_fields",
    "config_changes",
    "resolve_jobs",
    "usable_cores",
]

#: The fewest units a worker process must run to pay back its start (imports and the
#: compilation of the numerical kernels, which every new process repeats).
MIN_UNITS_PER_WORKER = 2


class ArgumentAdder(Protocol):
    """An argparse parser or argument group."""

    def add_argument(self, *args: Any, **kwargs: Any) -> Any: ...


def usable_cores() -> int:
    """CPU cores this process may run on."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not on Linux
        return max(os.cpu_count() or 1, 1)


def auto_jobs(n_units: int, cores: int | None = None) -> int:
    """The worker processes ``--jobs auto`` uses for a run of ``n_units`` units.

    Every worker pays its start once (a process, the imports, the compilation of the
    numerical kernels) and earns it back only over several units, so each worker gets
    at least :data:`MIN_UNITS_PER_WORKER` units: ``min(cores, n_units //
    MIN_UNITS_PER_WORKER)``, and at least 1 (1 runs in this process, with no pool).
    Table 5 (3 units) therefore runs in this process; the full Table 9 (15 units) uses
    every core up to 7.

    Args:
        n_units: units the run still has to run (or its total).
        cores: cores available (default :func:`usable_cores`).

    Example:
        >>> auto_jobs(3, cores=16), auto_jobs(6, cores=2), auto_jobs(15, cores=16)
        (1, 2, 7)
    """
    cores = usable_cores() if cores is None else cores
    return max(1, min(cores, n_units // MIN_UNITS_PER_WORKER))


def _jobs(text: str) -> int | None:
    if text == "auto":
        return None
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be 'auto' or an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1 or 'auto', got {value}")
    return value


def add_jobs_option(parser: ArgumentAdder) -> None:
    """``--jobs N|auto`` (default auto, :func:`auto_jobs`)."""
    parser.add_argument(
        "--jobs",
        type=_jobs,
        default=None,
        metavar="N|auto",
        help="parallel worker processes; 1 runs in this process (default auto: 1 when "
        f"the run has fewer than {2 * MIN_UNITS_PER_WORKER} units, else one worker per "
        f"{MIN_UNITS_PER_WORKER} units up to every usable core)",
    )


def add_run_flags(parser: argparse.ArgumentParser, *, quick: str | None) -> None:
    """The flags every run command shares: ``--out``, ``--jobs``, ``--backend``,
    ``--address``, ``--no-progress``, ``--allow-code-change`` and, when ``quick`` is its
    help, ``--quick``."""
    parser.add_argument("--out", required=True, type=Path, help="run folder (resumed if it exists)")
    if quick is not None:
        parser.add_argument("--quick", action="store_true", help=quick)
    add_jobs_option(parser)
    parser.add_argument(
        "--backend", choices=BACKENDS, default="local", help="where units run (default local)"
    )
    parser.add_argument("--address", help="Ray cluster address (with --backend ray)")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    parser.add_argument(
        "--allow-code-change",
        action="store_true",
        help="resume a folder last run with another commit or other uncommitted changes "
        "(recorded in config.json)",
    )


def resolve_jobs(jobs: int | None, n_units: int) -> int:
    """``jobs`` as given, or :func:`auto_jobs` of ``n_units`` when it is None (auto)."""
    return auto_jobs(n_units) if jobs is None else jobs


def cli_fields(cls: type[ConfigBase]) -> list[dataclasses.Field[Any]]:
    """The fields of ``cls`` that have a command-line flag (``cli`` not False)."""
    return [f for f in dataclasses.fields(cls) if f.metadata.get("cli", True)]  # type: ignore[arg-type]


def _dest(f: dataclasses.Field[Any]) -> str:
    return field_flag(f).replace("-", "_")


def _token_type(
    name: str, rules: list[Constraint | None], *, element: bool
) -> Callable[[str], Any]:
    """One token -> value, checked against the field's constraints (``element``: the
    token is one item of a list or mapping, so only its own rule is checked)."""

    def convert(text: str) -> Any:
        errors: list[str] = []
        for rule in rules:
            if rule is None:
                continue
            try:
                value = rule.parse(name, text)
                return value if element else check_constraints(name, value, rules)
            except ConfigError as exc:
                errors.append(str(exc))
        raise argparse.ArgumentTypeError(errors[0] if len(errors) == 1 else "; ".join(errors))

    convert.__name__ = name  # argparse names the type in some messages
    return convert


def _help(f: dataclasses.Field[Any]) -> str:
    text = plain_doc(field_doc(f))
    if f.default is not dataclasses.MISSING and isinstance(f.default, int | float | str):
        text += f" [default: {f.default}]"
    return text.replace("%", "%%")  # argparse formats help with %


def add_config_options(
    parser: ArgumentAdder,
    cls: type[ConfigBase],
    *,
    skip: Iterable[str] = (),
    overrides: Mapping[str, Mapping[str, Any]] | None = None,
    added: set[str] | None = None,
) -> list[str]:
    """Add one flag per command-line field of ``cls`` to ``parser``.

    Each flag: ``--`` + the field's flag name (default: the name in kebab case), help
    from the field's documentation, default None (the config's default), type, range
    and choices from the field's constraints; a list field takes one or more values, a
    mapping field ``KEY=VALUE`` items (repeatable), a bool field ``--x`` / ``--no-x``.
    The field's ``aliases`` are added hidden, with the same destination.

    Args:
        parser: a parser or an argument group.
        cls: the config class.
        skip: field names to leave out (the command sets them another way).
        overrides: field name -> ``add_argument`` keywords replacing the generated ones.
        added: flag names already added to this parser (a field whose flag is in it is
            left out; used when two configs share one parser); updated in place.

    Returns:
        The flag names added (without ``--``).
    """
    overrides = overrides or {}
    added = set() if added is None else added
    skipped = set(skip)
    constraints = cls.parameter_constraints()
    out: list[str] = []
    for f in cli_fields(cls):
        flag = field_flag(f)
        if f.name in skipped or flag in added:
            continue
        rules = constraints[f.name]
        real = [r for r in rules if r is not None]
        kwargs: dict[str, Any] = {"dest": _dest(f), "default": None, "help": _help(f)}
        if any(isinstance(r, Boolean) for r in real):
            kwargs["action"] = argparse.BooleanOptionalAction
        else:
            multi = real[0].nargs is not None
            kwargs["type"] = _token_type(f.name, rules, element=multi)
            choices = [c for r in real for c in (r.choices or ())]
            if choices and len(real) == 1:
                kwargs["choices"] = tuple(choices)
            elif choices:
                kwargs["metavar"] = "{" + ",".join(choices) + "}|VALUE"
            if multi:
                kwargs["nargs"] = real[0].nargs
                if real[0].collect == "dict":
                    kwargs["action"] = "extend"
                    kwargs["metavar"] = "KEY=VALUE"
        kwargs.update(overrides.get(f.name, {}))
        parser.add_argument(f"--{flag}", **kwargs)
        for alias in f.metadata.get("aliases", ()):
            parser.add_argument(f"--{alias}", **{**kwargs, "help": argparse.SUPPRESS})
            added.add(alias)
        added.add(flag)
        out.append(flag)
    return out


def config_changes(cls: type[ConfigBase], args: argparse.Namespace) -> dict[str, Any]:
    """The fields of ``cls`` given on the command line (flags left at None are not):
    field name -> value, ready for ``cls(**changes)`` or ``cls.quick(**changes)``."""
    constraints = cls.parameter_constraints()
    changes: dict[str, Any] = {}
    for f in cli_fields(cls):
        value = getattr(args, _dest(f), None)
        if value is None:
            continue
        real = [r for r in constraints[f.name] if r is not None]
        if real and real[0].collect == "dict":
            value = dict(value)
        elif isinstance(value, list):
            value = tuple(value)
        changes[f.name] = value
    return changes
