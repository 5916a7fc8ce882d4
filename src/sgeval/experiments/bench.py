"""The noisy-TV benchmark: SGE against ICM, RND and a count bonus on one Q-learning agent.

Two benchmarks, each a grid of (method, seed) units run by the same tabular Q-learning
agent; only the intrinsic reward differs (:mod:`sgeval.experiments.bench_loop`):

* ``noisy_tv`` (:class:`NoisyTVConfig`): :class:`~sgeval.envs.NoisyTVGrid`, a grid with
  a noisy TV (unpredictable sensor input and observation features) off the route to
  the goal. Metrics per unit: actions to the first goal, total actions, fraction of
  actions ending on the TV, cells visited, and the goal rate.
* ``vibration_grid`` (:class:`VibrationGridBenchConfig`): the paper's Table 9 grid
  (:class:`~sgeval.envs.VibrationGrid`, layout a then b), metric total actions.

Each metric is reported per method as the mean over seeds with a 95% Student t
confidence interval (:func:`~sgeval.experiments.bench_stats.mean_ci`).

Run folder (the reproduction runner's conventions, :mod:`sgeval.experiments.runner`)::

    out_dir/
      config.json     the config, the units and their derived seeds, and provenance: the
                      code, package versions, one entry per session
      units/*.npz     one file per finished unit, written atomically, with its unit id,
                      seeds, the config's hash and checksums (resume checks them all)
      rejected/       unit files that failed those checks, moved aside and run again
      trials.csv      one row per episode (trial) of every unit
      summary.json    {"noisy_tv" | "vibration_grid": {method: {metric: {"mean", "ci95",
                      "std", "n", "per_seed"}}}, "built_from": [{"unit_id",
                      "arrays_sha256"}]}
      report.md, bench_metrics.png, bench_actions.png

Results do not depend on ``jobs``: every unit is a pure function of (config, method,
seed), and the summary is assembled in the canonical unit order.

Command line: ``sgeval bench noisy-tv ...`` and ``sgeval bench vibration-grid ...``
(:mod:`sgeval.cli.bench`).
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from tqdm.auto import tqdm

from sgeval._config import Boolean, Constraints, Interval, MappingOf, Options, TupleOf, setting
from sgeval._validation import check_choice, check_int
from sgeval.agents import QLearningConfig
from sgeval.errors import ConfigError, describe
from sgeval.experiments.bench_loop import ALL_METHODS, UnitParams, run_unit, unit_seeds
from sgeval.experiments.bench_stats import summarize_metrics
from sgeval.experiments.runner import (
    built_from,
    concat_tables,
    csv_bytes,
    load_checked_units,
    run_resumable,
)
from sgeval.experiments.store import (
    atomic_write,
    finish_session,
    json_bytes,
    map_units,
    package_versions,
    prepare_folder,
    read_config_json,
    run_folder,
)
from sgeval.experiments.units import UnitResult
from sgeval.predictors import ENGINES as PREDICTOR_ENGINES

__all__ = [
    "ALL_METHODS",
    "BENCH_CONFIGS",
    "ENGINES",
    "BenchResult",
    "BenchUnit",
    "NoisyTVConfig",
    "VibrationGridBenchConfig",
    "load_benchmark",
    "make_bench_units",
    "run_bench_unit",
    "run_benchmark",
    "summarize_bench",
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


# -- configs -----------------------------------------------------------------------------
@dataclass(frozen=True)
class _BenchConfig(QLearningConfig):
    """Fields shared by both benchmarks (not used on its own); the Q-learning settings
    are those of :class:`~sgeval.agents.QLearningConfig`."""

    benchmark: ClassVar[str] = ""

    _parameter_constraints: ClassVar[Constraints] = {
        "methods": [TupleOf(ALL_METHODS)],
        "seed0": [Interval(int, 0, None)],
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
    seed0: int = setting(
        0,
        "First seed (>= 0); the seeds are ``seed0, ..., seed0 + seeds - 1``.",
        flag="seed",
        aliases=("seed0",),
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

    @property
    def seed_list(self) -> tuple[int, ...]:
        """``(seed0, ..., seed0 + seeds - 1)``."""
        return tuple(range(self.seed0, self.seed0 + self.seeds))

    @property
    def episodes_per_unit(self) -> int:
        """Episodes (trials) each unit runs."""
        raise NotImplementedError

    def weight_for(self, method: str) -> float:
        """The intrinsic weight of ``method`` (0 for ``none``)."""
        check_choice("method", method, ALL_METHODS)
        if method == "none":
            return 0.0
        return float(self.weight_overrides.get(method, self.weight))

    def unit_params(self, method: str, seed: int) -> UnitParams:
        """The :class:`~sgeval.experiments.bench_loop.UnitParams` of one unit."""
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

    _parameter_constraints: ClassVar[Constraints] = {"episodes": [Interval(int, 1, None)]}

    seeds: int = setting(10, "Number of seeds, >= 2 (default 10).")
    episodes: int = setting(100, "Episodes per unit, >= 1.")

    @property
    def episodes_per_unit(self) -> int:
        """``episodes``."""
        return self.episodes

    @classmethod
    def quick(cls, **changes: Any) -> NoisyTVConfig:
        """The quick variant: 3 seeds, 20 episodes; ``changes`` override its fields."""
        base: dict[str, Any] = {"seeds": 3, "episodes": 20}
        base.update(changes)
        return cls(**base)


@dataclass(frozen=True)
class VibrationGridBenchConfig(_BenchConfig):
    """The same methods on the paper's Table 9 grid (:class:`~sgeval.envs.VibrationGrid`,
    layout a for ``switch_after`` trials, then b). ICM and RND see the one-hot cell (the
    grid has no observation features); SGE sees the sensor inputs, as in Table 9."""

    benchmark: ClassVar[str] = "vibration_grid"

    _parameter_constraints: ClassVar[Constraints] = {
        "trials": [Interval(int, 1, None)],
        "switch_after": [Interval(int, 1, None)],
    }

    seeds: int = setting(5, "Number of seeds, >= 2 (default 5, the paper's repetitions).")
    trials: int = setting(800, "Trials per unit (the paper: 800), >= 1.")
    switch_after: int = setting(400, "Trials on layout a before layout b (the paper: 400), >= 1.")

    @property
    def episodes_per_unit(self) -> int:
        """``trials``."""
        return self.trials

    @classmethod
    def quick(cls, **changes: Any) -> VibrationGridBenchConfig:
        """The quick variant: 2 seeds, 100 trials, layout b from trial 51; ``changes``
        override its fields."""
        base: dict[str, Any] = {"seeds": 2, "trials": 100, "switch_after": 50}
        base.update(changes)
        return cls(**base)


BenchConfig = NoisyTVConfig | VibrationGridBenchConfig

#: Benchmark name -> config class.
BENCH_CONFIGS: dict[str, type[NoisyTVConfig] | type[VibrationGridBenchConfig]] = {
    "noisy_tv": NoisyTVConfig,
    "vibration_grid": VibrationGridBenchConfig,
}


# -- units -------------------------------------------------------------------------------
@dataclass(frozen=True)
class BenchUnit:
    """One (benchmark config, method, seed) unit of work."""

    config: NoisyTVConfig | VibrationGridBenchConfig
    """The benchmark config."""
    method: str
    """One of the config's methods."""
    seed: int
    """The benchmark seed."""

    @property
    def benchmark(self) -> str:
        """``"noisy_tv"`` or ``"vibration_grid"``."""
        return self.config.benchmark

    @property
    def unit_id(self) -> str:
        """A file-name-safe id, unique within a run."""
        return f"{self.benchmark}_{self.method}_seed{self.seed}"


def make_bench_units(config: BenchConfig) -> list[BenchUnit]:
    """Every unit of ``config`` in the canonical order (method, then seed)."""
    if not isinstance(config, NoisyTVConfig | VibrationGridBenchConfig):
        raise ConfigError(
            f"config must be a NoisyTVConfig or VibrationGridBenchConfig, got {describe(config)}"
        )
    return [BenchUnit(config, m, s) for m in config.methods for s in config.seed_list]


def _make_env(config: BenchConfig) -> Any:
    if isinstance(config, NoisyTVConfig):
        from sgeval.envs import NoisyTVGrid

        return NoisyTVGrid(max_steps=config.max_steps)
    from sgeval.envs import VibrationGrid

    return VibrationGrid(switch_after=config.switch_after, max_steps=config.max_steps)


def _features(obs: Any) -> Any:
    return obs["features"]


def run_bench_unit(unit: BenchUnit, *, progress: bool = False) -> UnitResult:
    """Run one unit; a pure function of ``unit`` (``progress`` only shows a bar).

    Returns:
        A :class:`~sgeval.experiments.units.UnitResult` with one table ``"trials"``
        (``trial``, ``actions``, ``reached_goal``, ``tv_steps``, ``intrinsic``: the
        episode's summed weighted intrinsic reward) and ``meta`` with the unit's
        metrics, the derived seeds and its wall time.
    """
    if not isinstance(unit, BenchUnit):
        raise ConfigError(f"unit must be a BenchUnit, got {describe(unit)}")
    start = time.perf_counter()
    cfg = unit.config
    params = cfg.unit_params(unit.method, unit.seed)
    features = _features if isinstance(cfg, NoisyTVConfig) else None
    n = cfg.episodes_per_unit
    with tqdm(total=n, desc=unit.unit_id, disable=not progress, leave=False) as bar:
        raw = run_unit(_make_env(cfg), params, features=features, progress=lambda _k: bar.update(1))
    actions = np.asarray(raw["episode_actions"], dtype=np.int64)
    goals = np.asarray(raw["episode_goal"], dtype=bool)
    tables = {
        "trials": {
            "trial": np.arange(1, n + 1, dtype=np.int64),
            "actions": actions,
            "reached_goal": goals,
            "tv_steps": np.asarray(raw["episode_tv_steps"], dtype=np.int64),
            "intrinsic": np.asarray(raw["episode_intrinsic"], dtype=np.float64),
        }
    }
    metrics = _unit_metrics(cfg, raw, actions, goals)
    meta = {
        "metrics": metrics,
        "first_goal_action": raw["first_goal_action"],
        "seeds": raw["seeds"],
        "wall_s": time.perf_counter() - start,
    }
    return UnitResult(unit.unit_id, unit.benchmark, unit.method, unit.seed, (), tables, meta)


def _unit_metrics(
    cfg: BenchConfig, raw: Mapping[str, Any], actions: Any, goals: Any
) -> dict[str, float]:
    total = int(actions.sum())
    out: dict[str, float] = {"total_actions": float(total), "goal_rate": float(goals.mean())}
    if isinstance(cfg, NoisyTVConfig):
        first = raw["first_goal_action"]
        out["actions_to_first_goal"] = float(total if first is None else first)
        out["reached_goal"] = float(first is not None)
        out["tv_fraction"] = float(raw["tv_steps"]) / total
        out["cells_visited"] = float(raw["cells_visited"])
    else:
        k = min(cfg.switch_after, cfg.trials)
        out["actions_before_switch"] = float(actions[:k].sum())
        out["actions_after_switch"] = float(actions[k:].sum())
    return out


# -- summary -----------------------------------------------------------------------------
def summarize_bench(config: BenchConfig, results: Sequence[UnitResult]) -> dict[str, Any]:
    """The ``summary.json`` of a run: ``{benchmark: {method: {metric: {"mean", "ci95",
    "std", "n", "per_seed"}}}}``, methods in config order, seeds in seed order."""
    names = METRICS[config.benchmark]
    out: dict[str, Any] = {}
    for method in config.methods:
        by_seed = {r.seed: r for r in results if r.method == method}
        missing = [s for s in config.seed_list if s not in by_seed]
        if missing:
            raise ConfigError(f"results lack method {method!r} seed(s) {missing}")
        rows = [by_seed[s].meta["metrics"] for s in config.seed_list]
        stats = summarize_metrics(rows, names)
        for name in names:
            stats[name]["per_seed"] = [row[name] for row in rows]
        out[method] = stats
    return {config.benchmark: out}


# -- execution ---------------------------------------------------------------------------
@dataclass
class BenchResult:
    """What :func:`run_benchmark` returns.

    Attributes:
        config: the config that was run.
        out_dir: the run folder.
        units: every unit, in canonical order.
        results: their results, in the same order.
        summary: the content of ``summary.json``.
        files: name -> path of each file written.
        n_run: units run by this call.
        n_skipped: units found finished in ``out_dir`` and not run again.
        wall_time_s: this call's wall time.
    """

    config: NoisyTVConfig | VibrationGridBenchConfig
    out_dir: Path
    units: tuple[BenchUnit, ...]
    results: tuple[UnitResult, ...]
    summary: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)
    n_run: int = 0
    n_skipped: int = 0
    wall_time_s: float = 0.0


def _map_units(
    pending: list[BenchUnit], jobs: int, progress: bool, on_done: Callable[[UnitResult], None]
) -> None:
    inline = functools.partial(run_bench_unit, progress=progress)
    map_units(run_bench_unit, pending, jobs, on_done, inline=inline)


def _check_available(config: BenchConfig) -> None:
    """Fail before any worker starts when a method's dependency is missing."""
    if any(m in ("icm", "rnd") for m in config.methods):
        try:
            import torch  # noqa: F401 (only whether it imports)
        except ImportError as exc:
            raise ConfigError(
                "methods icm and rnd are not available: they need PyTorch; install it with "
                f"`pip install sgeval[torch]` ({exc})"
            ) from exc
    if any(m.startswith("sge-") for m in config.methods):
        from sgeval.experiments.bench_loop import make_sge_predictor

        try:
            make_sge_predictor(config.engine)
        except ImportError as exc:
            raise ConfigError(f"the SGE methods' SVR predictor is not available: {exc}") from exc


def run_benchmark(
    config: BenchConfig,
    out_dir: str | os.PathLike[str],
    *,
    jobs: int = 1,
    progress: bool = True,
    report: bool = True,
    allow_code_change: bool = False,
) -> BenchResult:
    """Run (or resume) a benchmark and write its folder.

    Args:
        config: a :class:`NoisyTVConfig` or :class:`VibrationGridBenchConfig`.
        out_dir: the run folder (created if missing). A folder holding a run of the same
            config is resumed (finished units are not run again); one holding a
            different config is refused.
        jobs: parallel worker processes, >= 1 (1: in this process).
        progress: show tqdm bars (over units; over episodes too when ``jobs == 1``).
        report: also write ``report.md`` and the plots.
        allow_code_change: resume a folder last run with another commit or other
            uncommitted changes (refused by default); the session records it.

    The folder gets the reproduction runner's checks (:mod:`sgeval.experiments.store`):
    every unit file found on resume is checked against this run and moved into
    ``rejected/`` (and run again) when it fails, ``config.json`` records the code,
    versions and sessions, and ``summary.json`` lists the units it was built from.

    Returns:
        The :class:`BenchResult`; the same results for any ``jobs`` and any number of
        interruptions.

    Raises:
        ConfigError: a bad argument, a folder holding another config or an unreadable
            ``config.json``, or a folder last run with other code (see
            ``allow_code_change``).
        OSError: a file cannot be written, naming the path and the cause.
    """
    if not isinstance(config, NoisyTVConfig | VibrationGridBenchConfig):
        raise ConfigError(
            f"config must be a NoisyTVConfig or VibrationGridBenchConfig, got {describe(config)}"
        )
    jobs = check_int("jobs", jobs, minimum=1)
    for name, flag in (
        ("progress", progress),
        ("report", report),
        ("allow_code_change", allow_code_change),
    ):
        Boolean().check(name, flag)
    start = time.perf_counter()
    units = make_bench_units(config)
    _check_available(config)
    out = run_folder(out_dir)
    units_dir = out / "units"
    header = {"experiment": config.benchmark, "config": config.to_dict()}
    record = {
        "units": [
            {
                "unit_id": u.unit_id,
                "method": u.method,
                "seed": u.seed,
                "weight": config.weight_for(u.method),
                **{f"{k}_seed": v for k, v in vars(unit_seeds(u.seed)).items()},
            }
            for u in units
        ],
        "seed_derivation": (
            "numpy.random.SeedSequence(seed).spawn(3) -> [environment, agent, module]; each "
            "child's generate_state(1)[0]; independent of the method"
        ),
        "ci": "95% Student t-interval over seeds: mean +- t(0.975, n-1) * s / sqrt(n), ddof=1",
        "versions": package_versions(),
    }
    content = prepare_folder(out, header, record, allow_code_change=allow_code_change)
    done, n_skipped = run_resumable(
        units,
        units_dir,
        lambda pending, on_done: _map_units(pending, jobs, progress, on_done),
        progress=progress,
    )
    results = tuple(done[u.unit_id] for u in units)
    summary = {**summarize_bench(config, results), "built_from": built_from(units, results)}
    files = {"config": out / "config.json", "units": units_dir}
    atomic_write(out / "trials.csv", csv_bytes(concat_tables(results, "trials"), gz=False))
    files["trials"] = out / "trials.csv"
    atomic_write(out / "summary.json", json_bytes(summary))
    files["summary"] = out / "summary.json"
    finish_session(out, content, time.perf_counter() - start, len(units) - n_skipped)
    result = BenchResult(
        config=config,
        out_dir=out,
        units=tuple(units),
        results=results,
        summary=summary,
        files=files,
        n_run=len(units) - n_skipped,
        n_skipped=n_skipped,
        wall_time_s=time.perf_counter() - start,
    )
    if report:
        from sgeval.experiments.bench_report import write_bench_report

        files.update(write_bench_report(result))
    return result


def load_benchmark(out_dir: str | os.PathLike[str]) -> BenchResult:
    """Read a finished benchmark folder back (no unit is run, nothing is written); every
    unit file is checked as a resume checks it.

    Raises:
        ConfigError: no readable ``config.json`` of a benchmark, unfinished units, or a
            unit file that fails its checks.
    """
    out = Path(out_dir)
    header = read_config_json(out)
    kind = header["experiment"]
    if kind not in BENCH_CONFIGS:
        raise ConfigError(f"out_dir {str(out)!r} holds a {kind!r} run, not a benchmark")
    config = BENCH_CONFIGS[kind].from_dict(header["config"])
    units = make_bench_units(config)
    results = load_checked_units(out, header, units, what="benchmark")
    summary = {**summarize_bench(config, results), "built_from": built_from(units, results)}
    return BenchResult(config, out, tuple(units), results, summary)
