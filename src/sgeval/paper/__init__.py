"""The paper's two experiments (Tables 5 and 9) and sweeps over its ambiguity register.

* configs: :class:`Table5Config` (1D corridor), :class:`Table9Config` (2D dynamic grid),
  :class:`SweepConfig` (register readings x methods x seeds);
* :func:`run_unit`, the pure function behind every unit of work, and :func:`make_units`;
* :func:`run_experiment` and :func:`load_experiment`: the run folder, through the runs
  layer (:mod:`sgeval.runs`: local processes or Ray, resumable);
* named readings of the ambiguity register: :data:`READINGS`, :data:`OPTION_REGISTER`,
  :func:`with_readings`;
* :data:`PAPER_RESULTS`, the paper's Tables 5 and 9;
* :mod:`sgeval.paper.report` (plots and ``report.md``; imports matplotlib).
"""

from sgeval.paper.config import (
    ExperimentConfig,
    FrozenMap,
    SweepConfig,
    Table5Config,
    Table9Config,
    config_from_dict,
)
from sgeval.paper.published import PAPER_RESULTS, TABLE9_BOUNDS, VIBRATIONS
from sgeval.paper.readings import (
    OPTION_REGISTER,
    READINGS,
    OptionEntry,
    check_readings,
    describe_register,
    resolve_preset,
    with_readings,
)
from sgeval.paper.run import load_experiment, run_experiment, summarize
from sgeval.paper.units import (
    Unit,
    greedy_route,
    make_constants,
    make_evaluator,
    make_predictor_for,
    make_units,
    run_unit,
    unit_seeds,
)

__all__ = [
    "OPTION_REGISTER",
    "PAPER_RESULTS",
    "READINGS",
    "TABLE9_BOUNDS",
    "VIBRATIONS",
    "ExperimentConfig",
    "FrozenMap",
    "OptionEntry",
    "SweepConfig",
    "Table5Config",
    "Table9Config",
    "Unit",
    "check_readings",
    "config_from_dict",
    "describe_register",
    "greedy_route",
    "load_experiment",
    "make_constants",
    "make_evaluator",
    "make_predictor_for",
    "make_units",
    "resolve_preset",
    "run_experiment",
    "run_unit",
    "summarize",
    "unit_seeds",
    "with_readings",
]
