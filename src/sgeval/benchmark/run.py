"""Running the Q-learning benchmarks: SGE against ICM, RND and a count bonus on one agent.

Two benchmarks (:mod:`sgeval.benchmark.config`), each a grid of (method, seed) units
run by the same tabular Q-learning agent; only the intrinsic reward differs
(:mod:`sgeval.benchmark.loop`):

* ``noisy_tv`` (:class:`NoisyTVConfig`): :class:`~sgeval.envs.NoisyTVGrid`, a grid with
  a noisy TV (unpredictable sensor input and observation features) off the route to
  the goal. Metrics per unit: actions to the first goal, total actions, fraction of
  actions ending on the TV, cells visited, and the goal rate.
* ``vibration_grid`` (:class:`VibrationGridBenchConfig`): the paper's Table 9 grid
  (:class:`~sgeval.envs.VibrationGrid`, layout a then b), metric total actions.

Each metric is reported per method as the mean over seeds with a 95% Student t
confidence interval (:func:`~sgeval.benchmark.stats.mean_ci`).

Run folder (the runs layer's conventions, :mod:`sgeval.runs`)::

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from sgeval.benchmark.config import (
    BENCH_CONFIGS,
    METRICS,
    BenchConfig,
    NoisyTVConfig,
    VibrationGridBenchConfig,
)
from sgeval.benchmark.loop import bench_seeds, run_episodes
from sgeval.benchmark.minigrid import MiniGridBenchConfig, make_minigrid_units, minigrid_spec
from sgeval.benchmark.stats import summarize_metrics
from sgeval.errors import ConfigError, describe
from sgeval.runs import RunResult, RunSpec, TableFile, UnitResult, execute, load_run
from sgeval.runs.execute import check_run_options
from sgeval.runs.provenance import package_versions

#: Any benchmark's config.
AnyBenchConfig = NoisyTVConfig | VibrationGridBenchConfig | MiniGridBenchConfig

__all__ = [
    "BenchUnit",
    "load_benchmark",
    "make_bench_units",
    "run_bench_unit",
    "run_benchmark",
    "summarize_bench",
]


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


def make_bench_units(config: AnyBenchConfig) -> list[Any]:
    """Every unit of ``config`` in the canonical order (method, then seed; for MiniGrid
    :func:`~sgeval.benchmark.minigrid.make_minigrid_units`)."""
    _check_config(config)
    if isinstance(config, MiniGridBenchConfig):
        return list(make_minigrid_units(config))
    return [BenchUnit(config, m, s) for m in config.methods for s in config.seed_list]


def _check_config(config: Any) -> None:
    if not isinstance(config, NoisyTVConfig | VibrationGridBenchConfig | MiniGridBenchConfig):
        raise ConfigError(
            "config must be a NoisyTVConfig, VibrationGridBenchConfig or MiniGridBenchConfig, "
            f"got {describe(config)}"
        )


def _make_env(config: BenchConfig) -> Any:
    if isinstance(config, NoisyTVConfig):
        from sgeval.envs import NoisyTVGrid

        return NoisyTVGrid(max_steps=config.max_steps)
    from sgeval.envs import VibrationGrid

    return VibrationGrid(switch_after=config.switch_after, max_steps=config.max_steps)


def _features(obs: Any) -> Any:
    return obs["features"]


def run_bench_unit(
    unit: BenchUnit, *, progress: bool = False, report: Callable[..., None] | None = None
) -> UnitResult:
    """Run one unit; a pure function of ``unit`` (``progress`` shows a bar over episodes,
    ``report(unit_id, episodes_done, final=...)`` tells a parent process how far it is).

    Returns:
        A :class:`~sgeval.paper.units.UnitResult` with one table ``"trials"``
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
        finished = 0

        def step(_actions: int) -> None:  # called once per finished episode
            nonlocal finished
            finished += 1
            bar.update(1)
            if report is not None:
                report(unit.unit_id, finished, final=finished == n)

        raw = run_episodes(_make_env(cfg), params, features=features, progress=step)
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
        from sgeval.benchmark.loop import make_sge_predictor

        try:
            make_sge_predictor(config.engine)
        except ImportError as exc:
            raise ConfigError(f"the SGE methods' SVR predictor is not available: {exc}") from exc


def run_benchmark(
    config: AnyBenchConfig,
    out_dir: str | os.PathLike[str],
    *,
    jobs: int = 1,
    backend: str = "local",
    address: str | None = None,
    progress: bool = True,
    report: bool = True,
    allow_code_change: bool = False,
) -> RunResult:
    """Run (or resume) a benchmark and write its folder.

    Args:
        config: a :class:`NoisyTVConfig`, :class:`VibrationGridBenchConfig` or
            :class:`~sgeval.benchmark.minigrid.MiniGridBenchConfig` (PPO on MiniGrid,
            needs ``sgeval[sb3,minigrid]``).
        out_dir: the run folder (created if missing). A folder holding a run of the same
            config is resumed (finished units are not run again); one holding a
            different config is refused.
        jobs: parallel workers, >= 1 (1: in this process, with the local backend).
        backend: ``"local"`` (a process pool) or ``"ray"`` (Ray tasks).
        address: Ray cluster address; None starts a local Ray instance. Only with
            ``backend="ray"``.
        progress: show tqdm bars (over units; over episodes too when ``jobs == 1``).
        report: also write ``report.md`` and the plots (the Q-learning benchmarks; a
            MiniGrid folder has its ``summary.json`` and ``episodes.csv`` only).
        allow_code_change: resume a folder last run with another commit or other
            uncommitted changes (refused by default); the session records it.

    The folder gets the reproduction runner's checks (:mod:`sgeval.runs.store`):
    every unit file found on resume is checked against this run and moved into
    ``rejected/`` (and run again) when it fails, ``config.json`` records the code,
    versions and sessions, and ``summary.json`` lists the units it was built from.

    Returns:
        The :class:`~sgeval.runs.RunResult`; the same results for any ``jobs`` and any number of
        interruptions.

    Raises:
        ConfigError: a bad argument, a folder holding another config or an unreadable
            ``config.json``, or a folder last run with other code (see
            ``allow_code_change``).
        OSError: a file cannot be written, naming the path and the cause.
    """
    _check_config(config)
    options = check_run_options(jobs, backend, address, progress, allow_code_change, report=report)
    if isinstance(config, MiniGridBenchConfig):
        spec = minigrid_spec(config)
    else:
        _check_available(config)
        spec = _spec(config, make_bench_units(config))
    result = execute(spec, out_dir, options)
    if report and not isinstance(config, MiniGridBenchConfig):
        from sgeval.benchmark.report import write_bench_report  # imports matplotlib

        result.files.update(write_bench_report(result))
    return result


#: The benchmark's one table (one row per episode of every unit).
TABLES = (TableFile("trials", "trials.csv"),)
SEED_DERIVATION = (
    "numpy.random.SeedSequence(seed).spawn(3) -> [environment, agent, module]; each "
    "child's generate_state(1)[0]; independent of the method"
)


def _spec(config: BenchConfig, units: Sequence[BenchUnit]) -> RunSpec:
    record = {
        "units": [
            {
                "unit_id": u.unit_id,
                "method": u.method,
                "seed": u.seed,
                "weight": config.weight_for(u.method),
                **{f"{k}_seed": v for k, v in vars(bench_seeds(u.seed)).items()},
            }
            for u in units
        ],
        "seed_derivation": SEED_DERIVATION,
        "ci": "95% Student t-interval over seeds: mean +- t(0.975, n-1) * s / sqrt(n), ddof=1",
        "versions": package_versions(),
    }
    return RunSpec(
        kind=config.benchmark,
        what="benchmark",
        config=config,
        units=tuple(units),
        run=run_bench_unit,
        summarize=functools.partial(summarize_bench, config),
        record=record,
        tables=TABLES,
        steps_of=lambda u: u.config.episodes_per_unit,
        step_name="episode",
    )


def _spec_from_header(out: Path, header: Mapping[str, Any]) -> RunSpec:
    kind = header["experiment"]
    if kind == "minigrid":
        return minigrid_spec(MiniGridBenchConfig.from_dict(header["config"]))
    if kind not in BENCH_CONFIGS:
        raise ConfigError(f"out_dir {str(out)!r} holds a {kind!r} run, not a benchmark")
    config = BENCH_CONFIGS[kind].from_dict(header["config"])
    return _spec(config, make_bench_units(config))


def load_benchmark(out_dir: str | os.PathLike[str]) -> RunResult:
    """Read a finished benchmark folder back (no unit is run, nothing is written); every
    unit file is checked as a resume checks it.

    Raises:
        ConfigError: no readable ``config.json`` of a benchmark, unfinished units, or a
            unit file that fails its checks.
    """
    return load_run(out_dir, _spec_from_header)
