"""What a unit and a run produce: :class:`UnitResult` and :class:`RunResult`.

Every kind of run (the paper's experiments and sweeps, the benchmarks) produces the same
two things: one :class:`UnitResult` per unit of work (its tables and a JSON-ready
``meta``), and a :class:`RunResult` that holds the config, the units, their results and
the run's summary. A unit is anything with a ``unit_id``, a ``method`` and a ``seed``
(:class:`RunUnit`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from sgeval.errors import ConfigError

__all__ = ["RunResult", "RunUnit", "Table", "UnitResult", "concat_tables", "option_label"]

#: One table: column name -> array (all of one length).
Table = dict[str, NDArray[Any]]


class RunUnit(Protocol):
    """A unit of work as the runs layer sees it; ``options`` is optional (default ``()``)."""

    @property
    def unit_id(self) -> str: ...

    @property
    def method(self) -> str: ...

    @property
    def seed(self) -> int: ...


def option_label(options: Sequence[tuple[str, str]]) -> str:
    """``"A1=additive,A7=ar-3"``, or ``"base"`` for an empty option set."""
    return ",".join(f"{k}={v}" for k, v in options) or "base"


@dataclass
class UnitResult:
    """What a unit produced.

    Attributes:
        unit_id: the unit's id.
        experiment: the kind of run (``"table5"``, ``"table9"``, ``"noisy_tv"``, ...).
        method, seed, options: copied from the unit (``options`` is empty outside sweeps).
        tables: table name -> column name -> array of one length per table; each kind
            of run documents its tables (e.g. ``"trials"``, ``"inputs"``, ``"actions"``).
        meta: JSON-ready extras (derived seeds, metrics, routes) and the unit's wall
            time, which is not part of the results compared across runs.
    """

    unit_id: str
    experiment: str
    method: str
    seed: int
    options: tuple[tuple[str, str], ...]
    tables: dict[str, Table] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)


def concat_tables(results: Sequence[UnitResult], name: str) -> Table:
    """Table ``name`` of every result that has it, concatenated in order, with
    ``option_set``, ``method`` and ``seed`` columns first (empty if none has it)."""
    parts = [r for r in results if name in r.tables]
    if not parts:
        return {}
    out: Table = {}
    lengths = [len(next(iter(r.tables[name].values()))) for r in parts]
    label = [option_label(r.options) for r in parts]
    out["option_set"] = np.repeat(np.asarray(label), lengths)
    out["method"] = np.repeat(np.asarray([r.method for r in parts]), lengths)
    out["seed"] = np.repeat(np.asarray([r.seed for r in parts], dtype=np.int64), lengths)
    for col in parts[0].tables[name]:
        out[col] = np.concatenate([r.tables[name][col] for r in parts])
    return out


@dataclass
class RunResult:
    """What running (or loading) a run folder gives, for every kind of run.

    Attributes:
        kind: the run's kind, as its ``config.json`` records it (``"table5"``,
            ``"table9"``, ``"sweep"``, ``"noisy_tv"``, ``"vibration_grid"``, ``"minigrid"``).
        config: the config that was run.
        out_dir: the run folder.
        units: every unit, in canonical order.
        results: their results, in the same order.
        summary: the content of ``summary.json``: the kind's summary and ``built_from``,
            the id and array checksum of every unit it was built from.
        files: name -> path of each file written (``config``, ``trials``, ...).
        n_run: units run by this call (0 when loaded).
        n_skipped: units found finished in ``out_dir`` and not run again (every unit
            when loaded).
        wall_time_s: this call's wall time.
    """

    kind: str
    config: Any
    out_dir: Path
    units: tuple[Any, ...]
    results: tuple[UnitResult, ...]
    summary: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)
    n_run: int = 0
    n_skipped: int = 0
    wall_time_s: float = 0.0

    @property
    def experiment(self) -> str:
        """The run's kind (:attr:`kind`), under the name ``config.json`` gives it."""
        return self.kind

    def table(self, name: str) -> Table:
        """One table over all units, with ``option_set``, ``method`` and ``seed`` columns
        first (:func:`concat_tables`)."""
        return concat_tables(self.results, name)

    def result(self, method: str, seed: int, option_set: str = "base") -> UnitResult:
        """The result of one unit.

        Raises:
            ConfigError: no unit has that method, seed and option set.
        """
        for res in self.results:
            if (
                res.method == method
                and res.seed == seed
                and option_label(res.options) == option_set
            ):
                return res
        raise ConfigError(
            f"no unit with method={method!r}, seed={seed!r}, option_set={option_set!r}"
        )
