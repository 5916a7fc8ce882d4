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

import dataclasses
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar, cast

from sgeval._validation import (
    check_choice,
    check_finite_scalar,
    check_int,
    check_interval,
    check_positive,
    check_probability,
)
from sgeval.errors import ConfigError, describe
from sgeval.evaluators import METHODS
from sgeval.experiments.readings import (
    AXES,
    OPTION_REGISTER,
    canonical_reading,
    check_readings,
)
from sgeval.predictors import PREDICTORS

__all__ = [
    "CONFIG_CLASSES",
    "ExperimentConfig",
    "FrozenMap",
    "SweepConfig",
    "Table5Config",
    "Table9Config",
    "config_from_dict",
]

ENGINES = ("exact", "fast", "sklearn")
FEATURES = ("ar", "time")
SIGNALS = ("iid", "per_action")
AVERAGES = ("E", "EP")

_T = TypeVar("_T", bound="_ConfigBase")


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


def _set(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)  # normalising a field of a frozen dataclass


def _check_bool(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{name} must be a bool, got {describe(value)}")
    return value


def _check_methods(value: Any) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence):
        raise ConfigError(f"methods must be a sequence of method names, got {describe(value)}")
    methods = tuple(value)
    if not methods:
        raise ConfigError("methods must name at least one method, got an empty sequence")
    for m in methods:
        check_choice("methods", m, METHODS)
    if len(set(methods)) != len(methods):
        raise ConfigError(f"methods must not repeat a method, got {methods!r}")
    return methods


class _ConfigBase:
    """``replace`` / ``to_dict`` / ``from_dict`` shared by every config."""

    def replace(self: _T, **changes: Any) -> _T:
        """A copy with some fields changed (validated again).

        Raises:
            ConfigError: an unknown field name, or a bad value.
        """
        names = {f.name for f in dataclasses.fields(self)}  # type: ignore[arg-type]
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ConfigError(
                f"{type(self).__name__} has no field(s) {unknown}; fields are {sorted(names)}"
            )
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain JSON-ready values (tuples become lists, mappings dicts)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    @classmethod
    def from_dict(cls: type[_T], data: Any) -> _T:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{cls.__name__}.from_dict needs a mapping, got {describe(data)}")
        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(data) - names)
        if unknown:
            raise ConfigError(
                f"{cls.__name__} has no field(s) {unknown}; fields are {sorted(names)}"
            )
        return cls(**dict(data))


def _plain(value: Any) -> Any:
    if isinstance(value, _ConfigBase):
        return value.to_dict()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


@dataclass(frozen=True)
class ExperimentConfig(_ConfigBase):
    """Fields shared by the Table 5 and Table 9 configs (not used on its own)."""

    experiment: ClassVar[str] = ""

    methods: tuple[str, ...] = METHODS
    """Evaluation methods to run, any of ``"previous"``, ``"prototype"``, ``"proposed"``."""
    n_inputs: int = 100
    """Sensor inputs per action (the paper: 100)."""
    signal: str = "iid"
    """A14, Eq. 19: ``"iid"`` (a new U per input) or ``"per_action"`` (one U per action)."""
    amplitudes: Mapping[str, float] | None = None
    """Overrides of the Eq. 19 amplitudes ``{"s": 0.5, "m": 2.5, "l": 9.5}``; None keeps them."""
    predictor: str = "svr"
    """Predictor of Eq. 6 by name (:data:`sgeval.predictors.PREDICTORS`); the paper's is
    ``"svr"``. The ``svr_*``, ``engine``, ``features``, ``window``, ``max_samples`` and
    ``min_samples`` fields apply to ``"svr"`` only."""
    engine: str = "exact"
    """SVR engine: ``"exact"`` (compiled, matches scikit-learn), ``"fast"`` or ``"sklearn"``."""
    features: str = "ar"
    """A7: SVR inputs, ``"ar"`` (the last ``window`` inputs) or ``"time"`` (the time index)."""
    window: int = 1
    """A7: number of past inputs fed to the SVR with ``features="ar"``, >= 1."""
    svr_C: float = 1.0
    """A8: SVR regularisation ``C``, > 0 (scikit-learn's default 1)."""
    svr_epsilon: float = 0.1
    """A8: SVR epsilon-tube half width, >= 0 (scikit-learn's default 0.1)."""
    svr_gamma: str | float = "scale"
    """A8: RBF kernel width, ``"scale"`` or a float > 0 (default ``"scale"``)."""
    svr_tol: float = 1e-3
    """SVR solver tolerance, > 0 (scikit-learn's default 1e-3)."""
    max_samples: int = 100
    """Most past samples the SVR trains on within an action, >= 1 (the paper: 100)."""
    min_samples: int = 1
    """A9: samples needed before the SVR is fitted; before that it predicts the mean of
    the inputs so far (0 for the first), >= 1."""
    readings: Mapping[str, str] = field(default_factory=dict)
    """Constants readings, register id -> reading name (:data:`sgeval.REGISTER`, e.g.
    ``{"A1": "additive"}``), applied with :func:`sgeval.apply_reading`; empty = defaults."""

    def __post_init__(self) -> None:
        _set(self, "methods", _check_methods(self.methods))
        check_int("n_inputs", self.n_inputs, minimum=1)
        check_choice("signal", self.signal, SIGNALS)
        if self.amplitudes is not None:
            if not isinstance(self.amplitudes, Mapping):
                raise ConfigError(
                    f"amplitudes must be a mapping such as {{'s': 0.5}} or None, got "
                    f"{describe(self.amplitudes)}"
                )
            amps = {}
            for key in sorted(self.amplitudes):
                check_choice("amplitudes key", key, ("s", "m", "l"))
                amps[key] = check_positive(
                    f"amplitudes[{key!r}]", self.amplitudes[key], allow_zero=True
                )
            _set(self, "amplitudes", FrozenMap(amps))
        check_choice("predictor", self.predictor, tuple(PREDICTORS))
        check_choice("engine", self.engine, ENGINES)
        check_choice("features", self.features, FEATURES)
        check_int("window", self.window, minimum=1)
        _set(self, "svr_C", check_positive("svr_C", self.svr_C))
        _set(self, "svr_epsilon", check_positive("svr_epsilon", self.svr_epsilon, allow_zero=True))
        if isinstance(self.svr_gamma, str):
            check_choice("svr_gamma", self.svr_gamma, ("scale",))
        else:
            _set(self, "svr_gamma", check_positive("svr_gamma", self.svr_gamma))
        _set(self, "svr_tol", check_positive("svr_tol", self.svr_tol))
        check_int("max_samples", self.max_samples, minimum=1)
        check_int("min_samples", self.min_samples, minimum=1)
        if self.min_samples > self.max_samples:
            raise ConfigError(
                f"min_samples must be <= max_samples, got min_samples={self.min_samples!r} "
                f"and max_samples={self.max_samples!r}"
            )
        readings = check_readings("readings", self.readings, constants_only=True)
        _set(self, "readings", FrozenMap(readings))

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

    seed: int = 0
    """First seed (>= 0); the sensor stream of seed ``s`` is the same for every method."""
    seeds: int = 1
    """Number of seeds, ``seed, seed + 1, ...`` (the paper: 1 run, Table 3); >= 1."""
    layout: str | None = None
    """The corridor as one row string such as ``"SsssmmmlllG"``; None is the environment's
    default (S, 14 small, 15 medium, 15 large, G)."""
    average: str = "E"
    """A15: the quantity Table 5 averages, ``"E"`` (Eq. 9) or ``"EP"`` (predictability)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_int("seed", self.seed, minimum=0)
        check_int("seeds", self.seeds, minimum=1)
        check_choice("average", self.average, AVERAGES)
        if self.layout is not None:
            if not isinstance(self.layout, str):
                raise ConfigError(
                    f"layout must be a row string or None, got {describe(self.layout)}"
                )
            from sgeval.envs.corridor import VibrationCorridor

            VibrationCorridor(self.layout)  # validates the layout (names row and column)

    @property
    def seed_list(self) -> tuple[int, ...]:
        """``(seed, ..., seed + seeds - 1)``."""
        return tuple(range(self.seed, self.seed + self.seeds))

    @classmethod
    def quick(cls, **changes: Any) -> Table5Config:
        """The quick variant (identical to the default: the experiment is already small)."""
        return cls(**changes)


@dataclass(frozen=True)
class Table9Config(ExperimentConfig):
    """The two-dimensional dynamic grid (paper Section 4.2, Tables 6-9).

    Per seed and method: tabular Q-learning over ``trials`` trials, layout ``a`` for
    the first ``switch_after`` trials and ``b`` after; each action's reward is
    ``r_task + sge_weight * R`` with ``R`` the method's reward of the action's inputs.
    Table 9 reports the total number of actions over the trials, mean and standard
    deviation over seeds (ddof = 1).
    """

    experiment: ClassVar[str] = "table9"

    seed0: int = 0
    """First seed (>= 0); the seeds are ``seed0, ..., seed0 + seeds - 1``."""
    seeds: int = 5
    """Number of seeds (repetitions; the paper: 5), >= 1."""
    trials: int = 800
    """Trials per run (the paper: 800), >= 1."""
    switch_after: int = 400
    """Trials on each layout before the next one (the paper: 400), >= 1."""
    layouts: tuple[tuple[str, ...], ...] | None = None
    """The layouts as lists of row strings, all of one shape; None is the environment's
    default ``[a, b]``."""
    layout: str | None = None
    """The layout pair by name: ``"default"``, ``"seed-K"`` (the pair of
    :func:`sgeval.envs.layouts.generate_dynamic_pair` for seed K; a bare ``"K"`` or int
    means the same), ``"variant-never-wall"`` or ``"variant-corridor-start"``
    (``docs/environments.md``). When set, ``layouts`` holds that pair's rows: filled in
    when None, else it must equal them, so ``config.json`` records both the name and the
    rows. None (the default): ``layouts`` is used as given."""
    max_steps: int = 100
    """Actions per trial before truncation (the paper: 100), >= 1."""
    alpha: float = 0.3
    """Q-learning rate, in (0, 1] (Table 7: 0.3)."""
    gamma: float = 0.9
    """Q-learning discount, in [0, 1] (Table 7: 0.9)."""
    epsilon: float = 0.01
    """Epsilon-greedy exploration probability, in [0, 1] (Table 7: 0.01)."""
    q_init: float = 0.0
    """Initial Q value of every state-action pair (finite; not stated, 0)."""
    sge_weight: float = 1.0
    """A12: weight of the SGE reward, ``r = r_task + sge_weight * R`` each action."""
    record_actions: bool = False
    """Also keep a per-action table (``actions.csv.gz``: trial, step, cell, action,
    r_task, R); off by default (Table 9 runs have about a million actions)."""
    epsilon_after_switch: float | None = None
    """Counterfactual: the exploration probability from the first trial on the second
    layout on, in [0, 1]; None keeps ``epsilon`` (the paper)."""
    reset_changed_q: bool = False
    """Counterfactual: at the switch, set the Q-values of the moves into the cells the
    switch changes back to ``q_init`` (see :mod:`sgeval.experiments.diagnostics`); off
    in the paper."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_int("seed0", self.seed0, minimum=0)
        check_int("seeds", self.seeds, minimum=1)
        check_int("trials", self.trials, minimum=1)
        check_int("switch_after", self.switch_after, minimum=1)
        check_int("max_steps", self.max_steps, minimum=1)
        _set(self, "alpha", check_interval("alpha", self.alpha, 0.0, 1.0, low_open=True))
        _set(self, "gamma", check_probability("gamma", self.gamma))
        _set(self, "epsilon", check_probability("epsilon", self.epsilon))
        _set(self, "q_init", check_finite_scalar("q_init", self.q_init))
        _set(self, "sge_weight", check_finite_scalar("sge_weight", self.sge_weight))
        _check_bool("record_actions", self.record_actions)
        if self.epsilon_after_switch is not None:
            _set(
                self,
                "epsilon_after_switch",
                check_probability("epsilon_after_switch", self.epsilon_after_switch),
            )
        _check_bool("reset_changed_q", self.reset_changed_q)
        if self.layouts is not None:
            lays = self.layouts
            if isinstance(lays, str) or not isinstance(lays, Sequence) or not lays:
                raise ConfigError(
                    f"layouts must be a non-empty list of layouts (lists of row strings) or "
                    f"None, got {describe(lays)}"
                )
            norm = []
            for i, lay in enumerate(lays):
                if isinstance(lay, str) or not isinstance(lay, Sequence):
                    raise ConfigError(
                        f"layouts[{i}] must be a list of row strings, got {describe(lay)}"
                    )
                norm.append(tuple(lay))
            _set(self, "layouts", tuple(norm))
            from sgeval.envs.grid import parse_layout_list

            parse_layout_list([list(lay) for lay in norm])  # names the bad layout, row, column
        if self.layout is not None:
            from sgeval.envs.generate import canonical_pair_name, dynamic_pair

            _set(self, "layout", canonical_pair_name(self.layout))
            rows = tuple(lay.rows for lay in dynamic_pair(self.layout))
            if self.layouts is None:
                _set(self, "layouts", rows)
            elif self.layouts != rows:
                raise ConfigError(
                    f"layouts do not match layout {self.layout!r}: give one of them, or "
                    f"layouts=None to take the rows of {self.layout!r} (a config written "
                    f"by another version of the generator keeps its rows with layout=None)"
                )

    @property
    def seed_list(self) -> tuple[int, ...]:
        """``(seed0, ..., seed0 + seeds - 1)``."""
        return tuple(range(self.seed0, self.seed0 + self.seeds))

    @property
    def ceiling(self) -> int:
        """The most actions a run can take, ``trials * max_steps``."""
        return self.trials * self.max_steps

    @classmethod
    def quick(cls, **changes: Any) -> Table9Config:
        """The quick variant: 2 seeds, 100 trials, layout b from trial 51.

        Sized so that ``sgeval reproduce quick`` (both experiments) ends in a few minutes
        on two cores with the exact SVR: a unit costs at most 100 x 100 actions at about
        5 ms each (measured), so the 6 units are at most about 5 CPU-minutes.
        ``changes`` override its fields.
        """
        base: dict[str, Any] = {"seeds": 2, "trials": 100, "switch_after": 50}
        base.update(changes)
        return cls(**base)


@dataclass(frozen=True)
class SweepConfig(_ConfigBase):
    """A grid of register readings x methods x seeds over Table 5 or Table 9.

    Every combination of the ``grid`` readings (one reading per listed register id) is
    applied to ``base`` with :func:`~sgeval.experiments.readings.with_readings`, and each
    resulting config runs all of ``base``'s methods and seeds. All grid points share the
    seeds, so they see the same sensor streams.
    """

    experiment: str = "table9"
    """``"table5"`` or ``"table9"``."""
    base: Table5Config | Table9Config | None = None
    """The config the readings are applied to; None is the experiment's default config.
    Must match ``experiment``."""
    grid: tuple[tuple[str, tuple[str, ...]], ...] = ()
    """``((register id, (reading, ...)), ...)`` (a mapping is accepted); an empty grid
    runs ``base`` alone."""

    def __post_init__(self) -> None:
        check_choice("experiment", self.experiment, tuple(CONFIG_CLASSES))
        cls = CONFIG_CLASSES[self.experiment]
        if self.base is None:
            _set(self, "base", cls())
        elif isinstance(self.base, Mapping):
            _set(self, "base", cls.from_dict(self.base))
        elif type(self.base) is not cls:
            raise ConfigError(
                f"base must be a {cls.__name__} for experiment {self.experiment!r}, got "
                f"{describe(self.base)}"
            )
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
        _set(self, "grid", tuple(norm))
        for point in self.points():
            self.config_at(point)  # every grid point must give a valid config

    def points(self) -> list[dict[str, str]]:
        """Every combination of the grid's readings, in order (the last id varies fastest)."""
        out: list[dict[str, str]] = [{}]
        for rid, names in self.grid:
            out = [{**p, rid: name} for p in out for name in names]
        return out

    def config_at(self, point: Mapping[str, str]) -> Table5Config | Table9Config:
        """``base`` with the readings of one grid point applied."""
        from sgeval.experiments.readings import with_readings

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
