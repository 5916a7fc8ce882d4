"""The ``sgeval`` command line.

::

    sgeval reproduce table5 --out DIR [--quick] [--reading NAME] ...
    sgeval reproduce table9 --out DIR [--seeds 5] [--methods ...] [--trials 800] [--jobs N]
                            [--quick] [--engine exact|fast|sklearn] [--backend local|ray]
                            [--address ADDR] [--reading NAME] ...
    sgeval reproduce quick  --out DIR      (both quick variants: what ``make reproduce`` runs)
    sgeval sweep --out DIR --experiment table5|table9 --grid A7=ar-1,ar-3,time
                 --grid A1=multiplicative,additive [--methods ...] [--seeds N] [--jobs N]
    sgeval readings                        (list the ambiguity register and the presets)
    sgeval audit table5 [--json]           (is Table 5 consistent with any error distribution?)
    sgeval report DIR                      (redraw the plots and report.md of a run folder)

Every run folder resumes: the same command on the same ``--out`` skips finished units.
Bad option values end with an argparse message naming the option (exit status 2);
every expected failure (a configuration error, a bad run folder, a file that cannot be
written) is one line on stderr without a traceback (exit status 2; ``--debug`` shows the
traceback); Ctrl-C stops the workers and exits with status 130 and the resume hint.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sgeval.cli.argtypes import nonnegative_int, number, positive_int
from sgeval.errors import ConfigError, SGEvalError
from sgeval.evaluators import METHODS

__all__ = ["build_parser", "main", "usable_cores"]


def _grid_item(text: str) -> tuple[str, tuple[str, ...]]:
    rid, sep, rest = text.partition("=")
    names = tuple(n.strip() for n in rest.split(",") if n.strip())
    if not sep or not rid.strip() or not names:
        raise argparse.ArgumentTypeError(
            f"must look like ID=reading,reading (e.g. A7=ar-1,time), got {text!r}"
        )
    return rid.strip(), names


def _add_run_options(p: argparse.ArgumentParser, *, experiment: str | None) -> None:
    """Options shared by the reproduce and sweep commands (``experiment`` None: both)."""
    from sgeval.experiments import READINGS
    from sgeval.experiments.config import ENGINES
    from sgeval.predictors import PREDICTORS

    p.add_argument("--out", required=True, type=Path, help="run folder (resumed if it exists)")
    p.add_argument(
        "--quick", action="store_true", help="the quick variant (a few minutes on 2 cores)"
    )
    p.add_argument(
        "--methods", nargs="+", choices=METHODS, help="methods to run (default: all three)"
    )
    p.add_argument(
        "--seeds", type=positive_int, help="number of seeds (Table 9 default 5, Table 5 default 1)"
    )
    p.add_argument("--seed", type=nonnegative_int, help="first seed (default 0)")
    p.add_argument(
        "--reading", choices=tuple(READINGS), default="literal", help="named reading preset"
    )
    p.add_argument(
        "--predictor", choices=tuple(PREDICTORS), help="predictor of Eq. 6 (default svr)"
    )
    p.add_argument("--engine", choices=ENGINES, help="SVR engine (default exact)")
    p.add_argument(
        "--jobs",
        type=positive_int,
        default=None,
        help="parallel worker processes (default: every usable core; 1 runs in this process)",
    )
    p.add_argument("--backend", choices=("local", "ray"), default="local", help="where units run")
    p.add_argument("--address", help="Ray cluster address (with --backend ray)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    p.add_argument(
        "--allow-code-change",
        action="store_true",
        help="resume a folder last run with another commit or other uncommitted changes "
        "(recorded in config.json)",
    )
    if experiment in (None, "table9"):
        g = p.add_argument_group("Table 9 options")
        g.add_argument(
            "--trials", type=positive_int, help="trials per run (default 800; quick 100)"
        )
        g.add_argument(
            "--switch-after",
            type=nonnegative_int,
            help="trials on layout a (default 400; quick 50); 0 never switches",
        )
        g.add_argument("--no-switch", action="store_true", help="stay on layout a for every trial")
        g.add_argument(
            "--max-steps",
            type=positive_int,
            help="actions per trial before truncation (default 100)",
        )
        g.add_argument("--sge-weight", type=number, help="A12: r = r_task + weight * R (default 1)")
        g.add_argument("--record-actions", action="store_true", help="also write actions.csv.gz")
        g.add_argument(
            "--layout-seed",
            type=nonnegative_int,
            help="run on the generated layout pair generate_dynamic_pair(K) (layout seed-K)",
        )
        g.add_argument(
            "--epsilon-after-switch",
            type=number,
            help="counterfactual: exploration probability from the first trial on layout b",
        )
        g.add_argument(
            "--reset-changed-q",
            action="store_true",
            help="counterfactual: at the switch, reset the Q of the moves into changed cells",
        )
        g.add_argument(
            "--moving-average", type=positive_int, default=10, help="Fig. 12 window in trials"
        )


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
        rsub.add_parser("table5", help="the 1D corridor (Table 5, Figs. 9-10)"), experiment="table5"
    )
    _add_run_options(
        rsub.add_parser("table9", help="the 2D dynamic grid (Table 9, Fig. 12)"),
        experiment="table9",
    )
    _add_run_options(
        rsub.add_parser("quick", help="both quick variants (make reproduce)"), experiment=None
    )

    sw = sub.add_parser("sweep", help="a grid of register readings x methods x seeds")
    sw.add_argument("--experiment", choices=("table5", "table9"), required=True)
    sw.add_argument(
        "--grid",
        type=_grid_item,
        action="append",
        default=[],
        metavar="ID=R1,R2",
        help="register id and readings to sweep (repeatable; see `sgeval readings`)",
    )
    _add_run_options(sw, experiment=None)

    from sgeval.experiments.bench import add_bench_parser

    add_bench_parser(sub)
    sub.add_parser("readings", help="list the ambiguity register's named readings and presets")
    au = sub.add_parser("audit", help="audits of the paper's published numbers")
    ausub = au.add_subparsers(dest="target", required=True)
    t5 = ausub.add_parser(
        "table5", help="is Table 5 consistent with any error distribution? (LP, HiGHS)"
    )
    t5.add_argument("--json", action="store_true", help="print a JSON list instead of tables")
    rp = sub.add_parser("report", help="redraw the plots and report.md of a finished run folder")
    rp.add_argument("folder", type=Path)
    rp.add_argument(
        "--moving-average", type=positive_int, default=10, help="Fig. 12 window in trials"
    )
    return parser


def _config(experiment: str, args: argparse.Namespace) -> Any:
    from sgeval.experiments import Table5Config, Table9Config, resolve_preset, with_readings

    cls = Table5Config if experiment == "table5" else Table9Config
    cfg = cls.quick() if args.quick else cls()
    changes: dict[str, Any] = {}
    if args.methods:
        changes["methods"] = tuple(args.methods)
    if args.seeds is not None:
        changes["seeds"] = args.seeds
    if args.seed is not None:
        changes["seed" if experiment == "table5" else "seed0"] = args.seed
    if args.predictor is not None:
        changes["predictor"] = args.predictor
    if args.engine is not None:
        changes["engine"] = args.engine
    if experiment == "table9":
        for opt in ("trials", "switch_after", "max_steps", "sge_weight"):
            if getattr(args, opt, None) is not None:
                changes[opt] = getattr(args, opt)
        if getattr(args, "no_switch", False) or changes.get("switch_after") == 0:
            # never switch: one layout for every trial (switch_after >= trials)
            changes["switch_after"] = changes.get("trials") or getattr(cfg, "trials", 1)
        if getattr(args, "record_actions", False):
            changes["record_actions"] = True
        if getattr(args, "layout_seed", None) is not None:
            changes.update(layout=f"seed-{args.layout_seed}", layouts=None)
        if getattr(args, "epsilon_after_switch", None) is not None:
            changes["epsilon_after_switch"] = args.epsilon_after_switch
        if getattr(args, "reset_changed_q", False):
            changes["reset_changed_q"] = True
    return with_readings(cfg.replace(**changes), resolve_preset(args.reading))


def usable_cores() -> int:
    """CPU cores this process may run on (the default of ``--jobs``)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not on Linux
        return max(os.cpu_count() or 1, 1)


def _run(cfg: Any, out: Path, args: argparse.Namespace) -> Any:
    from sgeval.experiments import run_experiment

    return run_experiment(
        cfg,
        out,
        jobs=args.jobs if args.jobs is not None else usable_cores(),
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
    from sgeval.experiments.tables import (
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
    from sgeval.experiments.report import write_report

    targets = ["table5", "table9"] if args.target == "quick" else [args.target]
    if args.target == "quick":
        args.quick = True
    for target in targets:
        cfg = _config(target, args)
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


def _sweep(args: argparse.Namespace) -> int:
    from sgeval.experiments import SweepConfig
    from sgeval.experiments.report import write_report

    base = _config(args.experiment, args)
    _check_switch(base, args)
    cfg = SweepConfig(experiment=args.experiment, base=base, grid=tuple(args.grid))
    result = _run(cfg, args.out, args)
    files = {**result.files, **write_report(result)}
    _print_result(result, files, args)
    return 0


def _report(args: argparse.Namespace) -> int:
    from sgeval.experiments import load_experiment
    from sgeval.experiments.report import write_report

    result = load_experiment(args.folder)
    files = write_report(result, moving_average_window=args.moving_average)
    for name in sorted(files):
        print(f"{name}: {files[name]}")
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

            return run_audit_command(json_output=args.json)
        if args.command == "bench":
            from sgeval.experiments.bench import run_bench_command

            return run_bench_command(args)
        from sgeval.experiments import describe_register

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
