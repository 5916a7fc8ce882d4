"""Benchmarks of SGE against ICM, RND and a count bonus.

* :mod:`~sgeval.benchmark.config`: the Q-learning benchmarks' configs
  (:class:`NoisyTVConfig`, :class:`VibrationGridBenchConfig`), their methods and metrics;
* :mod:`~sgeval.benchmark.loop`: one Q-learning unit, from reset to the last episode;
* :mod:`~sgeval.benchmark.run`: :func:`run_benchmark` and :func:`load_benchmark`,
  through the runs layer (:mod:`sgeval.runs`);
* :mod:`~sgeval.benchmark.stats`: confidence intervals over seeds;
* :mod:`~sgeval.benchmark.report`: ``report.md`` and plots (imports matplotlib);
* :mod:`~sgeval.benchmark.minigrid`: PPO on MiniGrid (needs ``sgeval[sb3,minigrid]``).
"""

from sgeval.benchmark.config import NoisyTVConfig, VibrationGridBenchConfig
from sgeval.benchmark.run import (
    BenchUnit,
    load_benchmark,
    make_bench_units,
    run_bench_unit,
    run_benchmark,
    summarize_bench,
)

__all__ = [
    "BenchUnit",
    "NoisyTVConfig",
    "VibrationGridBenchConfig",
    "load_benchmark",
    "make_bench_units",
    "run_bench_unit",
    "run_benchmark",
    "summarize_bench",
]
