"""The experiment runner: parallel, resumable, identical results for any number of jobs.

:func:`run_experiment` expands a config into units (:func:`~sgeval.paper.units.make_units`),
skips the units already finished in ``out_dir``, runs the others (in this process,
in a process pool, or as Ray tasks), writes each finished unit atomically to
``out_dir/units/<unit_id>.npz`` and finally the run's tables and ``summary.json``.
It never parses arguments, prints or plots; :mod:`sgeval.paper.report` and the
CLI do that.

Folder layout::

    out_dir/
      config.json        the config, the units and their derived seeds, and provenance: the
                         code (commit, dirty flag, hash of the diff), package versions, and
                         one entry per session (argv, start and end times, wall time, CPUs)
      units/*.npz        one file per finished unit, with its unit id, seeds, the config's
                         hash and a checksum of its arrays (resume checks them all)
      rejected/          unit files that failed those checks, moved aside and run again
      trials.csv         one row per trial (Table 9) or per corridor walk (Table 5)
      inputs.csv.gz      Table 5: one row per sensor input
      actions.csv.gz     Table 5 always; Table 9 with ``record_actions``
      summary.json       {"table5": {method: {vibration: {"mean", "std"}}}} or
                         {"table9": {method: {"total_actions_mean", "total_actions_std",
                         "total_actions_per_seed"}}}; sweeps: {"sweep": {...}}; plus
                         "built_from": [{"unit_id", "arrays_sha256"}] of every unit used
      sweep.csv, sweep.md  sweeps only

Standard deviations: Table 5's are over inputs with ddof = 0 (the spread of the
evaluations themselves); Table 9's are over seeds with ddof = 1 (the sample standard
deviation of repetitions), ``null`` with a single seed.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sgeval.errors import ConfigError, describe
from sgeval.paper.claims import claims_by_option_set, claims_markdown
from sgeval.paper.config import SweepConfig, Table5Config, Table9Config, config_from_dict
from sgeval.paper.published import VIBRATIONS
from sgeval.paper.tables import sweep_markdown, sweep_paper_rows, sweep_rows
from sgeval.paper.units import Unit, make_evaluator, make_units, run_unit, unit_seeds
from sgeval.runs import RunResult, RunSpec, TableFile, UnitResult, execute, load_run
from sgeval.runs.execute import check_run_options
from sgeval.runs.provenance import package_versions
from sgeval.runs.result import concat_tables
from sgeval.runs.store import atomic_write, csv_bytes

__all__ = ["load_experiment", "run_experiment", "summarize"]

AnyConfig = Table5Config | Table9Config | SweepConfig

SEED_DERIVATION = (
    "numpy.random.SeedSequence(seed).spawn(2) -> [environment, agent]; each child's "
    "generate_state(1)[0] is the 32-bit seed; independent of the method and option set"
)
STD_DDOF = {"table5": "0 (over inputs)", "table9": "1 (over seeds)"}
#: The tables a run folder holds (a table no unit has is not written).
TABLES = (
    TableFile("trials", "trials.csv"),
    TableFile("inputs", "inputs.csv.gz", gz=True),
    TableFile("actions", "actions.csv.gz", gz=True),
)
#: The sweep's own files, by the name :attr:`RunResult.files` gives them.
SWEEP_FILES = {"sweep_csv": "sweep.csv", "sweep_md": "sweep.md"}


def _kind(config: Any) -> str:
    if isinstance(config, SweepConfig):
        return "sweep"
    if isinstance(config, Table5Config | Table9Config):
        return config.experiment
    raise ConfigError(
        f"config must be a Table5Config, Table9Config or SweepConfig, got {describe(config)}"
    )


# -- summaries ------------------------------------------------------------------------------
def _summary_table5(results: Sequence[UnitResult], config: Table5Config) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for method in config.methods:
        mine = [r.tables["inputs"] for r in results if r.method == method]
        values = np.concatenate([t[config.average] for t in mine])
        zones = np.concatenate([t["vibration"] for t in mine])
        per: dict[str, Any] = {}
        for letter, name in VIBRATIONS.items():
            sel = values[zones == letter]
            if sel.size:
                per[name] = {"mean": float(np.mean(sel)), "std": float(np.std(sel, ddof=0))}
        out[method] = per
    return out


def _summary_table9(results: Sequence[UnitResult], config: Table9Config) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for method in config.methods:
        by_seed = {r.seed: r for r in results if r.method == method}
        totals = [int(by_seed[s].tables["trials"]["actions"].sum()) for s in config.seed_list]
        arr = np.asarray(totals, dtype=np.float64)
        out[method] = {
            "total_actions_mean": float(arr.mean()),
            "total_actions_std": float(arr.std(ddof=1)) if arr.size > 1 else None,
            "total_actions_per_seed": totals,
        }
    return out


def summarize(config: AnyConfig, results: Sequence[UnitResult]) -> dict[str, Any]:
    """The ``summary.json`` of a run from its unit results (see the module docstring)."""
    if isinstance(config, Table5Config):
        return {"table5": _summary_table5(results, config)}
    if isinstance(config, Table9Config):
        return {"table9": _summary_table9(results, config)}
    points = []
    for point in config.points():
        cfg = config.config_at(point)
        label = ",".join(f"{k}={v}" for k, v in point.items()) or "base"
        mine = [
            r for r in results if (",".join(f"{k}={v}" for k, v in r.options) or "base") == label
        ]
        stats = (
            _summary_table5(mine, cfg)
            if isinstance(cfg, Table5Config)
            else _summary_table9(mine, cfg)
        )
        points.append({"option_set": label, "readings": dict(point), config.experiment: stats})
    grid = {rid: list(names) for rid, names in config.grid}
    return {"sweep": {"experiment": config.experiment, "grid": grid, "points": points}}


# -- execution ------------------------------------------------------------------------------
def sweep_file_markdown(
    config: SweepConfig, summary: Mapping[str, Any], results: Sequence[UnitResult]
) -> str:
    """``sweep.md``: the runs, then each grid point against the paper (gaps and claim
    columns, :func:`~sgeval.paper.tables.sweep_paper_rows`), then for Table 9 the
    pre-registered claim tests (:mod:`sgeval.paper.claims`)."""
    sweep = summary["sweep"]
    lines = [
        f"# Sweep over {config.experiment}",
        "",
        "## Runs",
        "",
        sweep_markdown(sweep_rows(sweep)),
        "",
        "## Against the paper",
        "",
        sweep_markdown(sweep_paper_rows(sweep)),
    ]
    base = config.base
    if isinstance(base, Table9Config):
        claims = claims_by_option_set(
            concat_tables(results, "trials"),
            trials=base.trials,
            switch_after=base.switch_after,
            methods=base.methods,
        )
        lines += ["", "## Claim tests (pre-registered)", "", claims_markdown(claims)]
    return "\n".join(lines) + "\n"


def _runner_seeds(unit: Unit) -> dict[str, int]:
    env_seed, agent_seed = unit_seeds(unit.seed)
    return {"seed": int(unit.seed), "env_seed": env_seed, "agent_seed": agent_seed}


def run_experiment(
    config: AnyConfig,
    out_dir: str | os.PathLike[str],
    *,
    jobs: int = 1,
    backend: str = "local",
    address: str | None = None,
    progress: bool = True,
    allow_code_change: bool = False,
) -> RunResult:
    """Run (or resume) an experiment or a sweep and write its folder.

    Args:
        config: a :class:`Table5Config`, :class:`Table9Config` or :class:`SweepConfig`.
        out_dir: the run folder (created if missing). A folder that already holds a run
            of the same config is resumed: its finished units are not run again. A
            folder holding a different config is refused.
        jobs: parallel workers, >= 1. With 1 (local) the units run in this process.
        backend: ``"local"`` (a process pool) or ``"ray"`` (Ray tasks; ``import ray``
            happens only here).
        address: Ray cluster address (``"auto"``, ``"ray://host:10001"``); None starts a
            local Ray instance with ``num_cpus=jobs``. Only with ``backend="ray"``.
        progress: show tqdm bars (over units, and over trials when ``jobs == 1`` locally).
        allow_code_change: resume a folder last run with another commit or other
            uncommitted changes (refused by default, so one folder never silently mixes
            results of two code versions); the session records it.

    Every unit file found on resume is checked against this run (unit id, seeds, the
    config's hash, the checksum of its arrays); a file that fails is moved into
    ``rejected/`` with a one-line warning and its unit is run again.

    With ``jobs > 1`` the local workers are started with the ``spawn`` method, so a
    script that calls this function must do so under ``if __name__ == "__main__":``.
    Workers exit by themselves if this process is killed. With Ray, every node must
    have this version of sgeval installed; results travel back to this process, which
    alone writes ``out_dir``.

    Returns:
        The :class:`~sgeval.runs.RunResult`; the same results for any ``jobs``, backend, order
        of completion and number of interruptions.

    Raises:
        ConfigError: a bad argument, a folder holding a different config or an
            unreadable ``config.json``, a folder last run with other code (see
            ``allow_code_change``), or a predictor that cannot be built.
        OSError: a file cannot be written (a full disk, say), naming the path and the
            cause; no temporary file is left and the run resumes once the cause is gone.
    """
    _kind(config)  # a ConfigError for anything but an experiment's config, first
    options = check_run_options(jobs, backend, address, progress, allow_code_change)
    units = make_units(config)
    for unit in {u.config: u for u in units}.values():  # fail fast, before any worker starts
        make_evaluator(unit.config, unit.method)
    spec = _spec(config, units, versions=("ray",) if options.backend == "ray" else ())
    return execute(spec, out_dir, options)


def _record(units: Sequence[Unit], versions: Sequence[str]) -> dict[str, Any]:
    return {
        "units": [
            {
                "unit_id": u.unit_id,
                "method": u.method,
                "seed": u.seed,
                "options": dict(u.options),
                "env_seed": unit_seeds(u.seed)[0],
                "agent_seed": unit_seeds(u.seed)[1],
            }
            for u in units
        ],
        "seed_derivation": SEED_DERIVATION,
        "std_ddof": STD_DDOF,
        "versions": package_versions(versions),
    }


def _trials(unit: Unit) -> int:
    # Table 5 units are one corridor walk each: only the bar over units
    return unit.config.trials if isinstance(unit.config, Table9Config) else 0


def _sweep_files(
    config: SweepConfig, out: Path, summary: Mapping[str, Any], results: Sequence[UnitResult]
) -> dict[str, Path]:
    rows = sweep_rows(summary["sweep"])
    sweep_table = {k: np.asarray([r[k] for r in rows]) for k in rows[0]} if rows else {}
    atomic_write(out / "sweep.csv", csv_bytes(sweep_table, gz=False))
    atomic_write(out / "sweep.md", sweep_file_markdown(config, summary, results).encode())
    return {"sweep_csv": out / "sweep.csv", "sweep_md": out / "sweep.md"}


def _spec(config: AnyConfig, units: Sequence[Unit], versions: Sequence[str] = ()) -> RunSpec:
    return RunSpec(
        kind=_kind(config),
        what="experiment",
        config=config,
        units=tuple(units),
        run=run_unit,
        summarize=functools.partial(summarize, config),
        record=_record(units, versions),
        seeds_of=_runner_seeds,
        tables=TABLES,
        steps_of=_trials,
        extra_files=(
            functools.partial(_sweep_files, config) if isinstance(config, SweepConfig) else None
        ),
    )


def _spec_from_header(out: Path, header: Mapping[str, Any]) -> RunSpec:
    kind = header["experiment"]
    if kind not in ("table5", "table9", "sweep"):
        raise ConfigError(f"out_dir {str(out)!r} holds a {kind!r} run, not an experiment")
    config = config_from_dict(kind, header["config"])
    return _spec(config, make_units(config))


def load_experiment(out_dir: str | os.PathLike[str]) -> RunResult:
    """Read a finished run folder back (no unit is run, nothing is written).

    Raises:
        ConfigError: no readable ``config.json``, or some units are not finished or fail
            their checks (resume the run with :func:`run_experiment` first: it replaces
            them).
    """
    return load_run(out_dir, _spec_from_header, extra_files=SWEEP_FILES)
