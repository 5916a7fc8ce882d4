"""Experiment configurations: frozen dataclasses, one field per setting, each documented.

* :class:`Table5Config`: the one-dimensional corridor (paper Section 4.1, Table 5).
* :class:`Table9Config`: the two-dimensional dynamic grid (Section 4.2, Table 9).
* :class:`SweepConfig`: a grid of register readings over either of them.

Every config validates its fields in ``__post_init__`` (a :class:`~sgeval.errors.ConfigError`
naming the field and the value), has ``replace(**changes)``, ``to_dict()`` (JSON-ready,
what ``config.json`` holds) and ``from_dict()``, and a ``quick()`` variant sized to finish
in a few minutes on two cores.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, cast

from sgeval._config import (
    Boolean,
    ConfigBase,
    Constraints,
    FrozenMap,
    Interval,
    MappingOf,
    Options,
    Satisfies,
    SeedRange,
    TupleOf,
    setting,
)
from sgeval._validation import check_choice
from sgeval.agents import QLearningConfig
from sgeval.errors import ConfigError, describe
from sgeval.evaluators import METHODS
from sgeval.paper.readings import (
    AXES,
    OPTION_REGISTER,
    canonical_reading,
    check_readings,
)
from sgeval.predictors import ENGINES, PREDICTORS

__all__ = [
    "CONFIG_CLASSES",
    "ExperimentConfig",
    "FrozenMap",
    "SweepConfig",
    "Table5Config",
    "Table9Config",
    "config_from_dict",
]

FEATURES = ("ar", "time")
SIGNALS = ("iid", "per_action")
AVERAGES = ("E", "EP")


def _readings(name: str, value: Any) -> FrozenMap:
    return FrozenMap(check_readings(name, value, constants_only=True))


def _corridor(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ConfigError(f"{name} must be a row string or None, got {describe(value)}")
    from sgeval.envs.corridor import VibrationCorridor

    VibrationCorridor(value)  # validates the layout (names row and column)
    return value


def _layout_rows(name: str, value: Any) -> tuple[tuple[str, ...], ...]:
    if isinstance(value, str) or not isinstance(value, Sequence) or not value:
        raise ConfigError(
            f"{name} must be a non-empty list of layouts (lists of row strings) or "
            f"None, got {describe(value)}"
        )
    norm = []
    for i, lay in enumerate(value):
        if isinstance(lay, str) or not isinstance(lay, Sequence):
            raise ConfigError(f"{name}[{i}] must be a list of row strings, got {describe(lay)}")
        norm.append(tuple(lay))
    from sgeval.envs.grid import parse_layout_list

    parse_layout_list([list(lay) for lay in norm])  # names the bad layout, row, column
    return tuple(norm)


def _pair_name(name: str, value: Any) -> str:
    from sgeval.envs.generate import canonical_pair_name

    return canonical_pair_name(value)


def _unchecked(name: str, value: Any) -> Any:
    return value  # checked in _check_fields, where the other fields are known


@dataclass(frozen=True)
class ExperimentConfig(ConfigBase):
    """Fields shared by the Table 5 and Table 9 configs (not used on its own)."""

    experiment: ClassVar[str] = ""

    _parameter_constraints: ClassVar[Constraints] = {
        "methods": [TupleOf(METHODS)],
        "n_inputs": [Interval(int, 1, None)],
        "signal": [Options(SIGNALS)],
        "amplitudes": [MappingOf(("s", "m", "l"), Interval(float, 0, None)), None],
        "predictor": [Options(tuple(PREDICTORS))],
        "engine": [Options(ENGINES)],
        "features": [Options(FEATURES)],
        "window": [Interval(int, 1, None)],
        "svr_C": [Interval(float, 0, None, closed="neither")],
        "svr_epsilon": [Interval(float, 0, None)],
        "svr_gamma": [Options(("scale",)), Interval(float, 0, None, closed="neither")],
        "svr_tol": [Interval(float, 0, None, closed="neither")],
        "max_samples": [Interval(int, 1, None)],
        "min_samples": [Interval(int, 1, None)],
        "readings": [Satisfies(_readings, "a mapping register id -> reading name")],
    }

    methods: tuple[str, ...] = setting(
        METHODS,
        "Evaluation methods to run, any of ``previous``, ``prototype``, ``proposed``.",
    )
    n_inputs: int = setting(100, "Sensor inputs per action (the paper: 100).")
    signal: str = setting(
        "iid", "A14, Eq. 19: ``iid`` (a new U per input) or ``per_action`` (one U per action)."
    )
    amplitudes: Mapping[str, float] | None = setting(
        None,
        "Overrides of the Eq. 19 amplitudes ``s=0.5 m=2.5 l=9.5``, each >= 0; None keeps them.",
    )
    predictor: str = setting(
        "svr",
        "Predictor of Eq. 6 by name (:data:`sgeval.predictors.PREDICTORS`); the paper's is "
        "``svr``. The ``svr_*``, ``engine``, ``features``, ``window``, ``max_samples`` and "
        "``min_samples`` settings apply to ``svr`` only.",
    )
    engine: str = setting(
        "exact", "SVR engine: ``exact`` (compiled, matches scikit-learn), ``fast`` or ``sklearn``."
    )
    features: str = setting(
        "ar", "A7: SVR inputs, ``ar`` (the last ``window`` inputs) or ``time`` (the time index)."
    )
    window: int = setting(1, "A7: number of past inputs fed to the SVR with ``features=ar``, >= 1.")
    svr_C: float = setting(1.0, "A8: SVR regularisation ``C``, > 0 (scikit-learn's default 1).")
    svr_epsilon: float = setting(
        0.1, "A8: SVR epsilon-tube half width, >= 0 (scikit-learn's default 0.1)."
    )
    svr_gamma: str | float = setting(
        "scale", "A8: RBF kernel width, ``scale`` or a float > 0 (default ``scale``)."
    )
    svr_tol: float = setting(1e-3, "SVR solver tolerance, > 0 (scikit-learn's default 1e-3).")
    max_samples: int = setting(
        100, "Most past samples the SVR trains on within an action, >= 1 (the paper: 100)."
    )
    min_samples: int = setting(
        1,
        "A9: samples needed before the SVR is fitted; before that it predicts the mean of "
        "the inputs so far (0 for the first), >= 1 and <= ``max_samples``.",
    )
    readings: Mapping[str, str] = setting(
        doc="Constants readings, register id -> reading name (:data:`sgeval.REGISTER`, e.g. "
        "``{'A1': 'additive'}``), applied with :func:`sgeval.apply_reading`; empty = "
        "defaults. On the command line: ``--reading ID=NAME`` (or a preset name).",
        factory=dict,
        cli=False,
    )

    def _check_fields(self) -> None:
        super()._check_fields()
        if self.min_samples > self.max_samples:
            raise ConfigError(
                f"min_samples must be <= max_samples, got min_samples={self.min_samples!r} "
                f"and max_samples={self.max_samples!r}"
            )

    @property
    def seed_list(self) -> tuple[int, ...]:
        """The seeds the experiment runs, in order."""
        raise NotImplementedError

    def predictor_options(self) -> dict[str, Any]:
        """Keyword options of :func:`sgeval.predictors.make_predictor` for :attr:`predictor`."""
        if self.predictor != "svr":
            return {}
        return {
            "engine": self.engine,
            "features": self.features,
            "window": self.window,
            "C": self.svr_C,
            "epsilon": self.svr_epsilon,
            "gamma": self.svr_gamma,
            "tol": self.svr_tol,
            "max_samples": self.max_samples,
            "min_samples": self.min_samples,
        }


@dataclass(frozen=True)
class Table5Config(ExperimentConfig):
    """The one-dimensional corridor (paper Section 4.1, Tables 3-5).

    The agent walks right from ``S`` to ``G``; every action's ``n_inputs`` inputs are
    evaluated by each method and Table 5 reports, per vibration type, the mean and the
    standard deviation (over inputs, ddof = 0) of the evaluation named by ``average``.

    :meth:`quick` is the same as the default: one walk of 45 actions per method is
    already small.
    """

    experiment: ClassVar[str] = "table5"

    _parameter_constraints: ClassVar[Constraints] = {
        "seed": [Interval(int, 0, None)],
        "seeds": [Interval(int, 1, None)],
        "layout": [Satisfies(_corridor, "a corridor row string"), None],
        "average": [Options(AVERAGES)],
    }

    seed: int = setting(
        0, "First seed (>= 0); the sensor stream of seed ``s`` is the same for every method."
    )
    seeds: int = setting(
        1, "Number of seeds, ``seed, seed + 1, ...`` (the paper: 1 run, Table 3); >= 1."
    )
    layout: str | None = setting(
        None,
        "The corridor as one row string such as ``SsssmmmlllG``; None is the environment's "
        "default (S, 14 small, 15 medium, 15 large, G).",
        flag="corridor",
    )
    average: str = setting(
        "E", "A15: the quantity Table 5 averages, ``E`` (Eq. 9) or ``EP`` (predictability)."
    )

    @property
    def seed_list(self) -> tuple[int, ...]:
        """``(seed, ..., seed + seeds - 1)``."""
        return tuple(range(self.seed, self.seed + self.seeds))

    @classmethod
    def quick(cls, **changes: Any) -> Table5Config:
        """The quick variant (identical to the default: the experiment is already small)."""
        return cls(**changes)


@dataclass(frozen=True)
class Table9Config(SeedRange, QLearningConfig, ExperimentConfig):
    """The two-dimensional dynamic grid (paper Section 4.2, Tables 6-9).

    Per seed and method: tabular Q-learning over ``trials`` trials, layout ``a`` for
    the first ``switch_after`` trials and ``b`` after; each action's reward is
    ``r_task + sge_weight * R`` with ``R`` the method's reward of the action's inputs.
    Table 9 reports the total number of actions over the trials, mean and standard
    deviation over seeds (ddof = 1). The Q-learning settings (``alpha``, ``gamma``,
    ``epsilon``, ``q_init``) are those of :class:`~sgeval.agents.QLearningConfig`.
    """

    experiment: ClassVar[str] = "table9"

    _parameter_constraints: ClassVar[Constraints] = {
        "seeds": [Interval(int, 1, None)],
        "trials": [Interval(int, 1, None)],
        "switch_after": [Interval(int, 1, None)],
        "layouts": [Satisfies(_layout_rows, "a list of layouts (lists of row strings)"), None],
        "layout": [Satisfies(_pair_name, "a layout pair name"), None],
        "max_steps": [Interval(int, 1, None)],
        "sge_weight": [Interval(float, None, None)],
        "record_actions": [Boolean()],
        "epsilon_after_switch": [Interval(float, 0, 1), None],
        "reset_changed_q": [Boolean()],
    }

    seeds: int = setting(5, "Number of seeds (repetitions; the paper: 5), >= 1.")
    trials: int = setting(800, "Trials per run (the paper: 800), >= 1.")
    switch_after: int = setting(
        400, "Trials on each layout before the next one (the paper: 400), >= 1."
    )
    layouts: tuple[tuple[str, ...], ...] | None = setting(
        None,
        "The layouts as lists of row strings, all of one shape; None is the environment's "
        "default ``[a, b]``. On the command line: ``--layout NAME``.",
        cli=False,
    )
    layout: str | None = setting(
        None,
        "The layout pair by name: ``default``, ``seed-K`` (the pair of "
        ":func:`sgeval.envs.layouts.generate_dynamic_pair` for seed K; a bare ``K`` or int "
        "means the same), ``variant-never-wall`` or ``variant-corridor-start`` "
        "(``docs/environments.md``). When set, ``layouts`` holds that pair's rows: filled in "
        "when None, else it must equal them, so ``config.json`` records both the name and "
        "the rows. None (the default): ``layouts`` is used as given.",
        aliases=("layout-seed",),
    )
    max_steps: int = setting(100, "Actions per trial before truncation (the paper: 100), >= 1.")
    sge_weight: float = setting(
        1.0,
        "A12: weight of the SGE reward, ``r = r_task + sge_weight * R`` each action (finite).",
        flag="weight",
        aliases=("sge-weight",),
    )
    record_actions: bool = setting(
        False,
        "Also keep a per-action table (``actions.csv.gz``: trial, step, cell, action, "
        "r_task, R); off by default (Table 9 runs have about a million actions).",
    )
    epsilon_after_switch: float | None = setting(
        None,
        "Counterfactual: the exploration probability from the first trial on the second "
        "layout on, in [0, 1]; None keeps ``epsilon`` (the paper).",
    )
    reset_changed_q: bool = setting(
        False,
        "Counterfactual: at the switch, set the Q-values of the moves into the cells the "
        "switch changes back to ``q_init`` (see :mod:`sgeval.paper.diagnostics`); off "
        "in the paper.",
    )

    def _check_fields(self) -> None:
        super()._check_fields()
        if self.layout is not None:
            from sgeval.envs.generate import dynamic_pair

            rows = tuple(lay.rows for lay in dynamic_pair(self.layout))
            if self.layouts is None:
                object.__setattr__(self, "layouts", rows)
            elif self.layouts != rows:
                raise ConfigError(
                    f"layouts do not match layout {self.layout!r}: give one of them, or "
                    f"layouts=None to take the rows of {self.layout!r} (a config written "
                    f"by another version of the generator keeps its rows with layout=None)"
                )

    @property
    def ceiling(self) -> int:
        """The most actions a run can take, ``trials * max_steps``."""
        return self.trials * self.max_steps

    @classmethod
    def quick(cls, **changes: Any) -> Table9Config:
        """The quick variant: 2 seeds, 100 trials, layout b from trial 51.

        Sized so that ``sgeval reproduce quick`` (both experiments) ends in a few minutes
        on two cores with the exact SVR. ``changes`` override its fields.
        """
        base: dict[str, Any] = {"seeds": 2, "trials": 100, "switch_after": 50}
        base.update(changes)
        return cls(**base)


@dataclass(frozen=True)
class SweepConfig(ConfigBase):
    """A grid of register readings x methods x seeds over Table 5 or Table 9.

    Every combination of the ``grid`` readings (one reading per listed register id) is
    applied to ``base`` with :func:`~sgeval.paper.readings.with_readings`, and each
    resulting config runs all of ``base``'s methods and seeds. All grid points share the
    seeds, so they see the same sensor streams.
    """

    _parameter_constraints: ClassVar[Constraints] = {
        "experiment": [Options(("table5", "table9"))],
        "base": [Satisfies(_unchecked, "a Table5Config or Table9Config"), None],
        "grid": [Satisfies(_unchecked, "a mapping register id -> readings")],
    }

    experiment: str = setting("table9", "``table5`` or ``table9``.")
    base: Table5Config | Table9Config | None = setting(
        None,
        "The config the readings are applied to; None is the experiment's default config. "
        "Must match ``experiment``. On the command line: the experiment's own flags.",
        cli=False,
    )
    grid: tuple[tuple[str, tuple[str, ...]], ...] = setting(
        (),
        "``((register id, (reading, ...)), ...)`` (a mapping is accepted); an empty grid "
        "runs ``base`` alone. On the command line: ``--grid ID=R1,R2`` (repeatable).",
    )

    def _check_fields(self) -> None:
        super()._check_fields()
        cls = CONFIG_CLASSES[self.experiment]
        if self.base is None:
            object.__setattr__(self, "base", cls())
        elif isinstance(self.base, Mapping):
            object.__setattr__(self, "base", cls.from_dict(self.base))
        elif type(self.base) is not cls:
            raise ConfigError(
                f"base must be a {cls.__name__} for experiment {self.experiment!r}, got "
                f"{describe(self.base)}"
            )
        object.__setattr__(self, "grid", self._normal_grid())
        for point in self.points():
            self.config_at(point)  # every grid point must give a valid config

    def _normal_grid(self) -> tuple[tuple[str, tuple[str, ...]], ...]:
        grid = self.grid.items() if isinstance(self.grid, Mapping) else self.grid
        if isinstance(grid, str) or not isinstance(grid, Iterable):
            raise ConfigError(
                f"grid must be a mapping of register id -> readings, got {describe(self.grid)}"
            )
        norm: list[tuple[str, tuple[str, ...]]] = []
        for item in grid:
            if isinstance(item, str) or not isinstance(item, Sequence) or len(item) != 2:
                raise ConfigError(
                    f"grid entries must be (register id, readings) pairs, got {describe(item)}"
                )
            rid, names = item
            if isinstance(names, str) or not isinstance(names, Sequence) or not names:
                raise ConfigError(
                    f"grid[{rid!r}] must be a non-empty list of readings, got {describe(names)}"
                )
            names = tuple(names)
            if len(set(names)) != len(names):
                raise ConfigError(f"grid[{rid!r}] repeats a reading: {names!r}")
            names = tuple(canonical_reading(rid, name) for name in names)  # "3" -> "seed-3"
            if len(set(names)) != len(names):
                raise ConfigError(f"grid[{rid!r}] repeats a reading: {names!r}")
            if any(rid == r for r, _ in norm):
                raise ConfigError(f"grid names register id {rid!r} twice")
            entry = OPTION_REGISTER.get(rid) or AXES.get(rid)
            if entry is not None and self.experiment not in entry.experiments:
                raise ConfigError(
                    f"grid[{rid!r}] does not apply to experiment {self.experiment!r} "
                    f"(it applies to {entry.experiments})"
                )
            norm.append((str(rid), names))
        return tuple(norm)

    def points(self) -> list[dict[str, str]]:
        """Every combination of the grid's readings, in order (the last id varies fastest)."""
        out: list[dict[str, str]] = [{}]
        for rid, names in self.grid:
            out = [{**p, rid: name} for p in out for name in names]
        return out

    def config_at(self, point: Mapping[str, str]) -> Table5Config | Table9Config:
        """``base`` with the readings of one grid point applied."""
        from sgeval.paper.readings import with_readings

        return with_readings(cast(Table5Config | Table9Config, self.base), point)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{"experiment", "base": {...}, "grid": {id: [readings]}}``."""
        return {
            "experiment": self.experiment,
            "base": cast(Table5Config | Table9Config, self.base).to_dict(),
            "grid": {rid: list(names) for rid, names in self.grid},
        }

    @classmethod
    def quick(cls, experiment: str = "table9", **changes: Any) -> SweepConfig:
        """A sweep over the quick variant of the experiment's config."""
        if "base" not in changes:
            changes["base"] = CONFIG_CLASSES[
                check_choice("experiment", experiment, ("table5", "table9"))
            ].quick()
        return cls(experiment=experiment, **changes)


CONFIG_CLASSES: dict[str, type[Table5Config] | type[Table9Config]] = {
    "table5": Table5Config,
    "table9": Table9Config,
}


def config_from_dict(kind: str, data: Any) -> Table5Config | Table9Config | SweepConfig:
    """Rebuild a config from the ``experiment`` name and the dict of ``config.json``."""
    check_choice("experiment", kind, ("table5", "table9", "sweep"))
    if kind == "sweep":
        return SweepConfig.from_dict(data)
    return CONFIG_CLASSES[kind].from_dict(data)
