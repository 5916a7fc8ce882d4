"""``sgeval bench noisy-tv | vibration-grid | minigrid``: the benchmarks' command line.

Every config field is a flag (:func:`sgeval.cli.options.add_config_options`); the
run flags (``--out``, ``--jobs``, ...) are shared with ``reproduce``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from typing import Any

from sgeval.cli.options import (
    add_config_options,
    add_run_flags,
    config_changes,
    resolve_jobs,
)
from sgeval.errors import ConfigError

__all__ = [
    "BENCH_COMMANDS",
    "add_bench_parser",
    "bench_config_from_args",
    "minigrid_config_from_args",
    "print_bench_result",
    "print_minigrid_summary",
    "run_bench_command",
]

#: ``sgeval bench`` subcommand -> benchmark name (the key of ``BENCH_CONFIGS``).
BENCH_COMMANDS = {"noisy-tv": "noisy_tv", "vibration-grid": "vibration_grid"}


def add_bench_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``bench noisy-tv``, ``bench vibration-grid`` and ``bench minigrid`` to an
    argparse subparsers object.

    Returns:
        The ``bench`` parser (its namespace has ``command == "bench"`` and
        ``benchmark`` in ``("noisy-tv", "vibration-grid", "minigrid")``).
    """
    from sgeval.benchmark.config import BENCH_CONFIGS
    from sgeval.benchmark.minigrid import MiniGridBenchConfig

    bench = subparsers.add_parser(
        "bench", help="the noisy-TV benchmark: SGE against ICM, RND and counts"
    )
    bsub = bench.add_subparsers(dest="benchmark", required=True)
    helps = {
        "noisy-tv": "NoisyTVGrid: is each method drawn to the noisy TV?",
        "vibration-grid": "the same methods on Table 9's grid",
    }
    for command, kind in BENCH_COMMANDS.items():
        p = bsub.add_parser(command, help=helps[command])
        add_run_flags(p, quick="the quick variant (minutes on 2 cores)")
        cls = BENCH_CONFIGS[kind]
        add_config_options(p.add_argument_group(f"settings ({cls.__name__})"), cls)
    mg = bsub.add_parser(
        "minigrid", help="MiniGrid DoorKey-5x5 (+ noisy TV): PPO with none/count/icm/rnd/sge"
    )
    add_run_flags(mg, quick=None)
    mg.add_argument("--smoke", action="store_true", help="tiny budget: checks the pipeline only")
    add_config_options(mg.add_argument_group("settings (MiniGridBenchConfig)"), MiniGridBenchConfig)
    return bench


def bench_config_from_args(args: argparse.Namespace) -> Any:
    """The config an ``sgeval bench noisy-tv|vibration-grid ...`` command line describes
    (the quick variant first when ``--quick``, then every option given)."""
    from sgeval.benchmark.config import BENCH_CONFIGS

    cls = BENCH_CONFIGS[BENCH_COMMANDS[args.benchmark]]
    changes = config_changes(cls, args)
    return cls.quick(**changes) if args.quick else cls(**changes)


def minigrid_config_from_args(args: argparse.Namespace) -> Any:
    """The config an ``sgeval bench minigrid ...`` command line describes (the smoke
    budget first when ``--smoke``, then every option given)."""
    from sgeval.benchmark.minigrid import MiniGridBenchConfig

    changes = config_changes(MiniGridBenchConfig, args)
    return MiniGridBenchConfig.smoke(**changes) if args.smoke else MiniGridBenchConfig(**changes)


def _format_summary(summary: Mapping[str, Any]) -> str:
    from sgeval.benchmark.report import summary_markdown

    ((kind, table),) = ((k, v) for k, v in summary.items() if k != "built_from")
    return summary_markdown(kind, table)


def print_bench_result(result: Any) -> None:
    """The summary table, the unit counts and the files of a benchmark run."""
    if result.kind == "minigrid":
        print_minigrid_summary(result.summary["minigrid"])
    else:
        print(_format_summary(result.summary))
    print(
        f"{len(result.units)} units ({result.n_skipped} already finished, {result.n_run} run) "
        f"in {result.wall_time_s:.1f} s"
    )
    print(f"folder: {result.out_dir}")
    for name in sorted(result.files):
        print(f"  {name}: {result.files[name]}")


def print_minigrid_summary(summary: Mapping[str, Any]) -> None:
    """One line per (env, arm) of a MiniGrid ``summary.json`` table."""
    for env_name, arms in summary.items():
        for arm, metrics in arms.items():
            cells = ", ".join(f"{k} {v['mean']:.3g}" for k, v in metrics.items())
            print(f"{env_name:11s} {arm:13s} {cells}")


def run_bench_command(args: argparse.Namespace) -> int:
    """Run what :func:`add_bench_parser` parsed; returns the exit status (2 on a
    configuration error, printed as one line)."""
    from sgeval.benchmark.run import make_bench_units, run_benchmark

    try:
        if args.benchmark == "minigrid":
            cfg: Any = minigrid_config_from_args(args)
        else:
            cfg = bench_config_from_args(args)
        result = run_benchmark(
            cfg,
            args.out,
            jobs=resolve_jobs(args.jobs, len(make_bench_units(cfg))),
            backend=args.backend,
            address=args.address,
            progress=not args.no_progress,
            allow_code_change=args.allow_code_change,
        )
    except ConfigError as exc:
        print(f"sgeval: error: {exc}", file=sys.stderr)
        return 2
    print_bench_result(result)
    return 0
