"""The ``sgeval`` command line.

::

    sgeval reproduce table5|table9 --out DIR [--quick] [--reading PRESET|ID=NAME ...]
                            [--jobs N|auto] [--backend local|ray] [--address ADDR]
                            [one flag per config field: --seed, --seeds, --methods, ...]
    sgeval reproduce quick  --out DIR      (both quick variants: what ``make reproduce`` runs)
    sgeval sweep --out DIR --experiment table5|table9 --grid A7=ar-1,ar-3,time
                 --grid A1=multiplicative,additive [--methods ...] [--seeds N] [--jobs N]
    sgeval bench noisy-tv|vibration-grid|minigrid --out DIR ...   (sgeval.cli.bench)
    sgeval readings                        (list the ambiguity register and the presets)
    sgeval audit table5 [--json] [--zone Z]  (is Table 5 consistent with any error distribution?)
    sgeval report DIR                      (redraw the plots and report of a run folder)

The config flags are generated from the config dataclasses (:mod:`sgeval.cli.options`):
``--kebab-name`` per field, its help the field's documentation, unset meaning the
config's default. ``--jobs`` defaults to auto (:func:`sgeval.cli.options.auto_jobs`).
Every run folder resumes: the same command on the same ``--out`` skips finished units.
Bad option values end with an argparse message naming the option (exit status 2);
every expected failure (a configuration error, a bad run folder, a file that cannot be
written) is one line on stderr without a traceback (exit status 2; ``--debug`` shows the
traceback); Ctrl-C stops the workers and exits with status 130 and the resume hint.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sgeval.cli.argtypes import nonnegative_int, positive_int
from sgeval.cli.options import (
    add_config_options,
    add_run_flags,
    config_changes,
    resolve_jobs,
    usable_cores,
)
from sgeval.errors import ConfigError, SGEvalError

__all__ = [
    "build_parser",
    "experiment_config_from_args",
    "main",
    "sweep_config_from_args",
    "usable_cores",
]


def _grid_item(text: str) -> tuple[str, tuple[str, ...]]:
    rid, sep, rest = text.partition("=")
    names = tuple(n.strip() for n in rest.split(",") if n.strip())
    if not sep or not rid.strip() or not names:
        raise argparse.ArgumentTypeError(
            f"must look like ID=reading,reading (e.g. A7=ar-1,time), got {text!r}"
        )
    return rid.strip(), names


def _reading_token(text: str) -> dict[str, str]:
    """A preset name (``sgeval readings``) or one ``ID=NAME`` reading."""
    from sgeval.paper import resolve_preset
    from sgeval.paper.readings import canonical_reading

    rid, sep, name = text.partition("=")
    try:
        if not sep:
            return dict(resolve_preset(text))
        return {rid.strip(): canonical_reading(rid.strip(), name.strip())}
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_run_options(p: argparse.ArgumentParser, *, experiment: str | None, quick: bool) -> None:
    """Options of the reproduce and sweep commands (``experiment`` None: both tables)."""
    from sgeval.paper import Table5Config, Table9Config

    add_run_flags(p, quick="the quick variant (a few minutes on 2 cores)" if quick else None)
    p.add_argument(
        "--reading",
        type=_reading_token,
        nargs="+",
        metavar="PRESET|ID=NAME",
        help="register readings: a named preset (default literal) or ID=NAME items, "
        "applied in order (see `sgeval readings`)",
    )
    added: set[str] = set()
    if experiment in (None, "table9"):
        g = p.add_argument_group(
            "Table 9 settings (Table9Config)"
            if experiment
            else "settings (Table9Config; the shared ones also set Table5Config)"
        )
        add_config_options(
            g,
            Table9Config,
            added=added,
            overrides={
                "switch_after": {
                    "type": nonnegative_int,
                    "help": "trials on each layout before the next one (default 400; quick "
                    "50); 0 never switches",
                }
            },
        )
        g.add_argument("--no-switch", action="store_true", help="stay on layout a for every trial")
        g.add_argument(
            "--moving-average", type=positive_int, default=10, help="Fig. 12 window in trials"
        )
    title = "Table 5 settings (Table5Config)" if experiment else "Table 5 only (Table5Config)"
    if experiment in (None, "table5"):
        add_config_options(p.add_argument_group(title), Table5Config, added=added)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``sgeval`` command."""
    parser = argparse.ArgumentParser(
        prog="sgeval",
        description=(
            "Self-Generating Evaluation (Okada & Kurashige 2025): reproduce the paper's "
            "experiments."
        ),
    )
    parser.add_argument(
        "--debug", action="store_true", help="show a traceback for every error, not one line"
    )
    from sgeval import __version__

    parser.add_argument("--version", action="version", version=f"sgeval {__version__}")
    sub = parser.add_subparsers(dest="command")

    rep = sub.add_parser("reproduce", help="reproduce Table 5, Table 9, or both quickly")
    rsub = rep.add_subparsers(dest="target", required=True)
    _add_run_options(
        rsub.add_parser("table5", help="the 1D corridor (Table 5, Figs. 9-10)"),
        experiment="table5",
        quick=True,
    )
    _add_run_options(
        rsub.add_parser("table9", help="the 2D dynamic grid (Table 9, Fig. 12)"),
        experiment="table9",
        quick=True,
    )
    _add_run_options(
        rsub.add_parser("quick", help="both quick variants (make reproduce)"),
        experiment=None,
        quick=False,
    )

    sw = sub.add_parser("sweep", help="a grid of register readings x methods x seeds")
    from sgeval.paper import SweepConfig

    add_config_options(
        sw,
        SweepConfig,
        overrides={
            "experiment": {"required": True},
            "grid": {
                "type": _grid_item,
                "action": "append",
                "metavar": "ID=R1,R2",
            },
        },
    )
    _add_run_options(sw, experiment=None, quick=True)

    from sgeval.cli.bench import add_bench_parser

    add_bench_parser(sub)
    sub.add_parser("readings", help="list the ambiguity register's named readings and presets")
    au = sub.add_parser("audit", help="audits of the paper's published numbers")
    ausub = au.add_subparsers(dest="target", required=True)
    t5 = ausub.add_parser(
        "table5", help="is Table 5 consistent with any error distribution? (LP, HiGHS)"
    )
    t5.add_argument("--json", action="store_true", help="print a JSON list instead of tables")
    t5.add_argument(
        "--zone",
        nargs="+",
        choices=("small", "medium", "large"),
        default=None,
        help="the vibration zones to audit (default: all three)",
    )
    rp = sub.add_parser(
        "report",
        help="redraw the plots and report.md of a finished run or benchmark folder",
    )
    rp.add_argument("folder", type=Path)
    rp.add_argument(
        "--moving-average", type=positive_int, default=10, help="Fig. 12 window in trials"
    )
    return parser


def experiment_config_from_args(experiment: str, args: argparse.Namespace) -> Any:
    """The Table 5 or Table 9 config the command line describes: the quick variant
    first when ``--quick`` (or ``reproduce quick``), then every flag given, then the
    ``--reading`` items."""
    from sgeval.paper import Table5Config, Table9Config, with_readings

    cls: Any = Table5Config if experiment == "table5" else Table9Config
    quick = args.target == "quick" if args.command == "reproduce" else False
    quick = quick or bool(getattr(args, "quick", False))
    changes = config_changes(cls, args)
    if experiment == "table9" and (args.no_switch or changes.get("switch_after") == 0):
        # never switch: one layout for every trial (switch_after >= trials)
        trials = changes.get("trials") or (cls.quick() if quick else cls()).trials
        changes["switch_after"] = trials
    cfg = cls.quick(**changes) if quick else cls(**changes)
    readings: dict[str, str] = {}
    for item in args.reading or ():
        readings.update(item)
    return with_readings(cfg, readings)


def _run(cfg: Any, out: Path, args: argparse.Namespace) -> Any:
    from sgeval.paper import run_experiment
    from sgeval.paper.units import make_units

    return run_experiment(
        cfg,
        out,
        jobs=resolve_jobs(args.jobs, len(make_units(cfg))),
        backend=args.backend,
        address=args.address,
        progress=not args.no_progress,
        allow_code_change=bool(getattr(args, "allow_code_change", False)),
    )


def _check_switch(cfg: Any, args: argparse.Namespace) -> None:
    """Table 9: a switch at or after the last trial never happens, so it must be asked
    for (``--switch-after 0`` or ``--no-switch``), not reached by accident."""
    if getattr(cfg, "experiment", None) != "table9":
        return
    never = getattr(args, "no_switch", False) or getattr(args, "switch_after", None) == 0
    if not never and cfg.switch_after >= cfg.trials:
        raise ConfigError(
            f"switch_after ({cfg.switch_after}) must be below trials ({cfg.trials}), or no "
            "layout switch ever happens; pass --switch-after 0 or --no-switch to run without one"
        )


def _print_result(result: Any, files: dict[str, Path], args: argparse.Namespace) -> None:
    from sgeval.paper.tables import (
        sweep_markdown,
        sweep_rows,
        table5_markdown,
        table9_markdown,
    )

    kind = result.experiment
    if kind == "table5":
        cfg = result.config
        print(
            f"Table 5 ({cfg.average}, mean ± std over inputs, seeds {list(cfg.seed_list)}) "
            "vs the paper:"
        )
        print(table5_markdown(result.summary["table5"]))
    elif kind == "table9":
        cfg = result.config
        print(
            f"Table 9 (total actions over {cfg.trials} trials, switch after {cfg.switch_after}, "
            f"mean ± std over {cfg.seeds} seed(s)"
            + ("" if cfg.layout is None else f", layout {cfg.layout}")
            + ") vs the paper (800 trials, 5 seeds):"
        )
        print(table9_markdown(result.summary["table9"], trials=cfg.trials))
    else:
        print(f"Sweep over {result.config.experiment}:")
        print(sweep_markdown(sweep_rows(result.summary["sweep"])))
    print(
        f"{len(result.units)} units ({result.n_skipped} already finished, {result.n_run} run) "
        f"in {result.wall_time_s:.1f} s"
    )
    print(f"folder: {result.out_dir}")
    for name in sorted(files):
        print(f"  {name}: {files[name]}")


def _reproduce(args: argparse.Namespace) -> int:
    from sgeval.paper.report import write_report

    targets = ["table5", "table9"] if args.target == "quick" else [args.target]
    for target in targets:
        cfg = experiment_config_from_args(target, args)
        _check_switch(cfg, args)
        out = args.out / target if args.target == "quick" else args.out
        result = _run(cfg, out, args)
        files = {
            **result.files,
            **write_report(result, moving_average_window=getattr(args, "moving_average", 10)),
        }
        _print_result(result, files, args)
        print()
    if args.target == "quick":
        print(
            f"reports: {args.out / 'table5' / 'report.md'} and {args.out / 'table9' / 'report.md'}"
        )
    return 0


def sweep_config_from_args(args: argparse.Namespace) -> Any:
    """The sweep config of an ``sgeval sweep`` command line."""
    from sgeval.paper import SweepConfig

    base = experiment_config_from_args(args.experiment, args)
    _check_switch(base, args)
    return SweepConfig(
        **{**config_changes(SweepConfig, args), "base": base, "grid": tuple(args.grid or ())}
    )


def _sweep(args: argparse.Namespace) -> int:
    from sgeval.paper.report import write_report

    cfg = sweep_config_from_args(args)
    result = _run(cfg, args.out, args)
    files = {**result.files, **write_report(result)}
    _print_result(result, files, args)
    return 0


def _report(args: argparse.Namespace) -> int:
    from sgeval.paper import load_experiment
    from sgeval.paper.report import write_report
    from sgeval.runs.store import read_config_json

    kind = read_config_json(args.folder)["experiment"]
    if kind in ("noisy_tv", "vibration_grid"):
        from sgeval.benchmark.report import write_bench_report
        from sgeval.benchmark.run import load_benchmark

        files = write_bench_report(load_benchmark(args.folder))
    elif kind == "minigrid":
        return _report_minigrid(args.folder)
    else:
        files = write_report(
            load_experiment(args.folder), moving_average_window=args.moving_average
        )
    for name in sorted(files):
        print(f"{name}: {files[name]}")
    return 0


def _report_minigrid(folder: Path) -> int:
    """A MiniGrid folder has no plots: print its summary, from its unit files (checked as
    a resume checks them), and write its ``report.md``."""
    from sgeval.benchmark.report import write_minigrid_report
    from sgeval.benchmark.run import load_benchmark
    from sgeval.cli.bench import print_minigrid_summary

    result = load_benchmark(folder)
    print_minigrid_summary(result.summary["minigrid"])
    for name, path in sorted(write_minigrid_report(result).items()):
        print(f"{name}: {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sgeval`` console script; returns the exit status.

    Args:
        argv: the arguments (default ``sys.argv[1:]``).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # a bare `sgeval`: the help, not an error
        parser.print_help()
        return 0
    try:
        if args.command == "reproduce":
            return _reproduce(args)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "report":
            return _report(args)
        if args.command == "audit":
            from sgeval.audit import run_audit_command

            return run_audit_command(json_output=args.json, zones=args.zone)
        if args.command == "bench":
            from sgeval.cli.bench import run_bench_command

            return run_bench_command(args)
        from sgeval.paper import describe_register

        print(describe_register())
        return 0
    except KeyboardInterrupt:
        if argv is None:  # the console script: a second Ctrl-C while exiting changes nothing
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        print("sgeval: interrupted; run the same command again to resume", file=sys.stderr)
        return 130
    except (SGEvalError, OSError) as exc:  # expected failures: one line, no traceback
        if args.debug:
            raise
        print(f"sgeval: error: {_one_line(exc)}", file=sys.stderr)
        return 2


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.filename is not None:
        text = f"cannot use {exc.filename}: {exc.strerror or exc}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
