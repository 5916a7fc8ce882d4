"""The runs layer: one implementation of run folders for every kind of run.

A kind of run (:mod:`sgeval.paper`, :mod:`sgeval.benchmark`) defines its units and
describes itself in a :class:`RunSpec`; :func:`execute` maps, stores, resumes and
interrupts the units, and :func:`load_run` reads a finished folder back, both giving a
:class:`RunResult`.

* :mod:`~sgeval.runs.result`: :class:`UnitResult`, :class:`RunResult`;
* :mod:`~sgeval.runs.store`: atomic writes, CSV/JSON files, checked unit files;
* :mod:`~sgeval.runs.provenance`: ``config.json``, code state, versions, sessions;
* :mod:`~sgeval.runs.execute`: the local pool, Ray, resume, :func:`execute`;
* :mod:`~sgeval.runs.progress`: progress of units running in other processes.
"""

from sgeval.runs.execute import BACKENDS, RunSpec, TableFile, execute, load_run
from sgeval.runs.provenance import code_state, package_versions
from sgeval.runs.result import RunResult, RunUnit, UnitResult, concat_tables, option_label
from sgeval.runs.store import UnitMismatchError, read_config_json

__all__ = [
    "BACKENDS",
    "RunResult",
    "RunSpec",
    "RunUnit",
    "TableFile",
    "UnitMismatchError",
    "UnitResult",
    "code_state",
    "concat_tables",
    "execute",
    "load_run",
    "option_label",
    "package_versions",
    "read_config_json",
]
