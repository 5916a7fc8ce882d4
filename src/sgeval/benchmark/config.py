"""Configs of the two Q-learning benchmarks, their metrics and what each metric means.

* :class:`NoisyTVConfig`: the noisy-TV grid (:class:`~sgeval.envs.NoisyTVGrid`);
* :class:`VibrationGridBenchConfig`: the paper's Table 9 grid
  (:class:`~sgeval.envs.VibrationGrid`).

Both share the Q-learning settings of :class:`~sgeval.agents.QLearningConfig` and the
intrinsic-reward settings below; :mod:`sgeval.benchmark.run` runs them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from sgeval._config import (
    Boolean,
    Constraints,
    Interval,
    MappingOf,
    Options,
    SeedRange,
    TupleOf,
    setting,
)
from sgeval._validation import check_choice
from sgeval.agents import QLearningConfig
from sgeval.benchmark.loop import ALL_METHODS, UnitParams
from sgeval.predictors import ENGINES as PREDICTOR_ENGINES

__all__ = [
    "ALL_METHODS",
    "BENCH_CONFIGS",
    "ENGINES",
    "METRICS",
    "METRIC_TEXT",
    "BenchConfig",
    "NoisyTVConfig",
    "VibrationGridBenchConfig",
]

#: SVR engines the SGE methods may use (the compiled ones of
#: :data:`sgeval.predictors.ENGINES`: the sklearn engine is for checks, too slow here).
ENGINES = tuple(e for e in PREDICTOR_ENGINES if e != "sklearn")

#: Metrics of each benchmark, in table order.
METRICS: dict[str, tuple[str, ...]] = {
    "noisy_tv": (
        "actions_to_first_goal",
        "total_actions",
        "tv_fraction",
        "cells_visited",
        "goal_rate",
    ),
    "vibration_grid": (
        "total_actions",
        "actions_before_switch",
        "actions_after_switch",
        "goal_rate",
    ),
}

#: What each metric means (report and docs).
METRIC_TEXT: dict[str, str] = {
    "actions_to_first_goal": "actions from the first reset to the first arrival at G "
    "(the run's total when G is never reached)",
    "total_actions": "actions over all episodes",
    "tv_fraction": "fraction of actions that end on a TV cell",
    "cells_visited": "distinct cells visited over the run (start included)",
    "goal_rate": "fraction of episodes that end at G",
    "actions_before_switch": "actions over the trials on layout a",
    "actions_after_switch": "actions over the trials after the switch",
}


@dataclass(frozen=True)
class _BenchConfig(SeedRange, QLearningConfig):
    """Fields shared by both benchmarks (not used on its own); the Q-learning settings
    are those of :class:`~sgeval.agents.QLearningConfig`."""

    benchmark: ClassVar[str] = ""

    _parameter_constraints: ClassVar[Constraints] = {
        "methods": [TupleOf(ALL_METHODS)],
        "seeds": [Interval(int, 2, None)],
        "max_steps": [Interval(int, 1, None)],
        "weight": [Interval(float, None, None)],
        "weight_overrides": [MappingOf(ALL_METHODS[1:], Interval(float, None, None))],
        "engine": [Options(ENGINES)],
        "update_every": [Interval(int, 1, None)],
        "normalize_prediction_error": [Boolean()],
    }

    methods: tuple[str, ...] = setting(
        ALL_METHODS,
        "Methods to run, any of ``none count icm rnd sge-previous sge-prototype "
        "sge-proposed`` (``none``: Q-learning on the task reward alone).",
    )
    seeds: int = setting(10, "Number of seeds, >= 2 (a confidence interval needs two).")
    max_steps: int = setting(100, "Actions per episode before truncation (the paper: 100), >= 1.")
    weight: float = setting(
        1.0,
        "Weight of the intrinsic reward shared by every method: ``r = r_task + weight * "
        "r_intrinsic``. 1 is the paper's reading of SGE (A12: ``r_task + R``); it is not "
        "tuned per method.",
    )
    weight_overrides: Mapping[str, float] = setting(
        doc="Per-method weights replacing ``weight`` (method -> finite float); empty by "
        "default. ``none`` cannot be given one (it has no intrinsic reward).",
        factory=dict,
        flag="weight-override",
    )
    engine: str = setting(
        "exact",
        "SVR engine of the SGE predictor: ``exact`` (matches scikit-learn) or ``fast`` "
        "(warm-started solver; same stopping rule).",
    )
    update_every: int = setting(
        1,
        "Actions between two ``update`` calls of every intrinsic module (ICM and RND train "
        "on the transitions gathered since the last update; counts are incremented), >= 1. "
        "One setting for all methods; 1 = online, every action.",
    )
    normalize_prediction_error: bool = setting(
        True,
        "Divide ICM's and RND's raw rewards by the running std of their raw rewards, so "
        "their bonus is of order one like SGE's ``R`` in [-1, 1] and the count bonus in "
        "(0, 1] (RND's paper normalises; for ICM it puts the same weight on a comparable "
        "scale).",
    )

    #: The field that holds the number of episodes (trials) per unit.
    episodes_field: ClassVar[str] = ""
    #: The quick variant's fields (:meth:`quick`).
    quick_fields: ClassVar[Mapping[str, Any]] = {}

    @property
    def episodes_per_unit(self) -> int:
        """Episodes (trials) each unit runs."""
        return int(getattr(self, self.episodes_field))

    @classmethod
    def quick(cls, **changes: Any) -> Self:
        """The quick variant (:attr:`quick_fields`); ``changes`` override its fields."""
        return cls(**{**cls.quick_fields, **changes})

    def weight_for(self, method: str) -> float:
        """The intrinsic weight of ``method`` (0 for ``none``)."""
        check_choice("method", method, ALL_METHODS)
        if method == "none":
            return 0.0
        return float(self.weight_overrides.get(method, self.weight))

    def unit_params(self, method: str, seed: int) -> UnitParams:
        """The :class:`~sgeval.benchmark.loop.UnitParams` of one unit."""
        return UnitParams(
            method=method,
            seed=seed,
            episodes=self.episodes_per_unit,
            weight=self.weight_for(method),
            qlearning=self.qlearning,
            engine=self.engine,
            update_every=self.update_every,
            normalize_prediction_error=self.normalize_prediction_error,
        )


@dataclass(frozen=True)
class NoisyTVConfig(_BenchConfig):
    """The noisy-TV benchmark on :class:`~sgeval.envs.NoisyTVGrid` (default layout,
    default environment settings; see ``docs/environments.md`` and ``docs/benchmark.md``).

    Each unit is one Q-learning run of ``episodes`` episodes from a fresh agent and a
    fresh intrinsic module; the metrics are taken over the whole run.
    """

    benchmark: ClassVar[str] = "noisy_tv"
    episodes_field: ClassVar[str] = "episodes"
    #: The quick variant: 3 seeds, 20 episodes.
    quick_fields: ClassVar[Mapping[str, Any]] = {"seeds": 3, "episodes": 20}

    _parameter_constraints: ClassVar[Constraints] = {"episodes": [Interval(int, 1, None)]}

    seeds: int = setting(10, "Number of seeds, >= 2 (default 10).")
    episodes: int = setting(100, "Episodes per unit, >= 1.")


@dataclass(frozen=True)
class VibrationGridBenchConfig(_BenchConfig):
    """The same methods on the paper's Table 9 grid (:class:`~sgeval.envs.VibrationGrid`,
    layout a for ``switch_after`` trials, then b). ICM and RND see the one-hot cell (the
    grid has no observation features); SGE sees the sensor inputs, as in Table 9."""

    benchmark: ClassVar[str] = "vibration_grid"
    episodes_field: ClassVar[str] = "trials"
    #: The quick variant: 2 seeds, 100 trials, layout b from trial 51.
    quick_fields: ClassVar[Mapping[str, Any]] = {"seeds": 2, "trials": 100, "switch_after": 50}

    _parameter_constraints: ClassVar[Constraints] = {
        "trials": [Interval(int, 1, None)],
        "switch_after": [Interval(int, 1, None)],
    }

    seeds: int = setting(5, "Number of seeds, >= 2 (default 5, the paper's repetitions).")
    trials: int = setting(800, "Trials per unit (the paper: 800), >= 1.")
    switch_after: int = setting(400, "Trials on layout a before layout b (the paper: 400), >= 1.")


BenchConfig = NoisyTVConfig | VibrationGridBenchConfig

#: Benchmark name -> config class.
BENCH_CONFIGS: dict[str, type[NoisyTVConfig] | type[VibrationGridBenchConfig]] = {
    "noisy_tv": NoisyTVConfig,
    "vibration_grid": VibrationGridBenchConfig,
}
