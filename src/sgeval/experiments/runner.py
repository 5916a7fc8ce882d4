"""The experiment runner: parallel, resumable, identical results for any number of jobs.

:func:`run_experiment` expands a config into units (:func:`~sgeval.experiments.units.make_units`),
skips the units already finished in ``out_dir``, runs the others (in this process,
in a process pool, or as Ray tasks), writes each finished unit atomically to
``out_dir/units/<unit_id>.npz`` and finally the run's tables and ``summary.json``.
It never parses arguments, prints or plots; :mod:`sgeval.experiments.report` and the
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

import contextlib
import csv
import functools
import gzip
import io
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm.auto import tqdm

from sgeval._validation import check_choice, check_int
from sgeval.errors import ConfigError, describe
from sgeval.experiments.claims import claims_by_option_set, claims_markdown
from sgeval.experiments.config import SweepConfig, Table5Config, Table9Config
from sgeval.experiments.paper import VIBRATIONS
from sgeval.experiments.progress import ProgressFile, trial_bar
from sgeval.experiments.store import (
    UNIT_FORMAT,
    UnitMismatchError,
    atomic_write,
    check_unit,
    config_hash,
    finish_session,
    json_bytes,
    map_units,
    move_aside,
    package_versions,
    prepare_folder,
    read_config_json,
    run_folder,
    sigint_ignored,
    sweep_temporaries,
    unit_checksum,
    write_unit,
)
from sgeval.experiments.tables import sweep_markdown, sweep_paper_rows, sweep_rows
from sgeval.experiments.units import (
    Unit,
    UnitResult,
    make_evaluator,
    make_units,
    run_unit,
    unit_seeds,
)

__all__ = [
    "BACKENDS",
    "ExperimentResult",
    "load_experiment",
    "package_versions",
    "run_experiment",
    "summarize",
]

BACKENDS = ("local", "ray")
AnyConfig = Table5Config | Table9Config | SweepConfig
Table = dict[str, NDArray[Any]]

SEED_DERIVATION = (
    "numpy.random.SeedSequence(seed).spawn(2) -> [environment, agent]; each child's "
    "generate_state(1)[0] is the 32-bit seed; independent of the method and option set"
)
STD_DDOF = {"table5": "0 (over inputs)", "table9": "1 (over seeds)"}


@dataclass
class ExperimentResult:
    """What :func:`run_experiment` returns.

    Attributes:
        config: the config that was run.
        out_dir: the run folder.
        units: every unit, in canonical order.
        results: their results, in the same order.
        summary: the content of ``summary.json``.
        files: name -> path of each file written (``config``, ``trials``, ...).
        n_run: units run by this call.
        n_skipped: units found finished in ``out_dir`` and not run again.
        wall_time_s: this call's wall time.
    """

    config: AnyConfig
    out_dir: Path
    units: tuple[Unit, ...]
    results: tuple[UnitResult, ...]
    summary: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)
    n_run: int = 0
    n_skipped: int = 0
    wall_time_s: float = 0.0

    @property
    def experiment(self) -> str:
        """``"table5"``, ``"table9"`` or ``"sweep"``."""
        return _kind(self.config)

    def table(self, name: str) -> Table:
        """One table over all units, with ``option_set``, ``method`` and ``seed`` columns first.

        Args:
            name: ``"trials"``, ``"inputs"`` or ``"actions"``.
        """
        return concat_tables(self.results, name)

    def result(self, method: str, seed: int, option_set: str = "base") -> UnitResult:
        """The result of one unit."""
        for unit, res in zip(self.units, self.results, strict=True):
            if unit.method == method and unit.seed == seed and unit.option_label == option_set:
                return res
        raise ConfigError(
            f"no unit with method={method!r}, seed={seed!r}, option_set={option_set!r}"
        )


def _kind(config: Any) -> str:
    if isinstance(config, SweepConfig):
        return "sweep"
    if isinstance(config, Table5Config | Table9Config):
        return config.experiment
    raise ConfigError(
        f"config must be a Table5Config, Table9Config or SweepConfig, got {describe(config)}"
    )


# -- files ----------------------------------------------------------------------------------
def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)  # shortest round-trip form: the files are bit-exact
    if isinstance(v, bool):
        return "1" if v else "0"
    return str(v)


def csv_bytes(table: Table, *, gz: bool) -> bytes:
    """A table (column -> array) as CSV bytes, floats in shortest round-trip form;
    gzip-compressed with mtime 0 when ``gz``, so the same table gives the same bytes."""
    cols = list(table)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(cols)
    lists = [table[c].tolist() for c in cols]
    writer.writerows([_cell(v) for v in row] for row in zip(*lists, strict=True))
    raw = text.getvalue().encode()
    if not gz:
        return raw
    out = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=out, mtime=0) as fh:  # mtime 0: same bytes
        fh.write(raw)
    return out.getvalue()


def concat_tables(results: Sequence[UnitResult], name: str) -> Table:
    """Table ``name`` of every result that has it, concatenated in order, with
    ``option_set``, ``method`` and ``seed`` columns first (empty if none has it)."""
    parts = [r for r in results if name in r.tables]
    if not parts:
        return {}
    out: Table = {}
    lengths = [len(next(iter(r.tables[name].values()))) for r in parts]
    label = [",".join(f"{k}={v}" for k, v in r.options) or "base" for r in parts]
    out["option_set"] = np.repeat(np.asarray(label), lengths)
    out["method"] = np.repeat(np.asarray([r.method for r in parts]), lengths)
    out["seed"] = np.repeat(np.asarray([r.seed for r in parts], dtype=np.int64), lengths)
    for col in parts[0].tables[name]:
        out[col] = np.concatenate([r.tables[name][col] for r in parts])
    return out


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
    columns, :func:`~sgeval.experiments.tables.sweep_paper_rows`), then for Table 9 the
    pre-registered claim tests (:mod:`sgeval.experiments.claims`)."""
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


def _run_local(
    pending: list[Unit],
    jobs: int,
    progress: bool,
    on_done: Callable[[UnitResult], None],
    report: ProgressFile | None = None,
) -> None:
    inline = functools.partial(run_unit, progress=progress)
    map_units(functools.partial(run_unit, report=report), pending, jobs, on_done, inline=inline)


def _run_ray(
    pending: list[Unit],
    jobs: int,
    address: str | None,
    on_done: Callable[[UnitResult], None],
    report: ProgressFile | None = None,
) -> None:
    try:
        import ray
    except ImportError as exc:  # pragma: no cover - ray is installed in the dev environment
        raise ConfigError(
            "backend 'ray' needs the optional dependency ray (pip install 'sgeval[ray]')"
        ) from exc
    started = not ray.is_initialized()
    refs: list[Any] = []
    try:
        if started:
            if address is None:
                ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=address, include_dashboard=False, log_to_driver=False)
        with contextlib.suppress(ImportError):  # what ray.shutdown imports: not on Ctrl-C
            import ray.dag.compiled_dag_node
        task = ray.remote(num_cpus=1)(run_unit)  # workers show as ray::run_unit
        refs = [task.remote(unit, report=report) for unit in pending]  # type: ignore[call-arg]
        while refs:
            # a short timeout: a blocked ray.wait notices Ctrl-C only about once a second
            ready, refs = ray.wait(refs, num_returns=1, timeout=0.1)
            for ref in ready:
                on_done(ray.get(ref))
    except BaseException:
        # Interrupted (or a unit failed): kill the workers of the running units now
        # (force=True) rather than letting them finish; finished units are on disk.
        with sigint_ignored():
            for ref in refs:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            if started:
                _kill_ray_helpers(ray)
                ray.shutdown()
        raise
    if started:
        ray.shutdown()


def _kill_ray_helpers(ray: Any) -> None:
    """Kill the helper processes of the local Ray instance this process started (the
    autoscaler monitor, dashboard, log monitor): ``ray.shutdown`` gives each a second
    to exit after SIGTERM, and the monitor takes all of it, which alone would break the
    2 s Ctrl-C limit. The raylet and GCS are left to ``ray.shutdown``, which needs them
    to disconnect. Best effort: this reads Ray's node object, and does nothing if a Ray
    version lays it out otherwise."""
    node = getattr(getattr(getattr(ray, "_private", None), "worker", None), "_global_node", None)
    processes = getattr(node, "all_processes", None)
    if not isinstance(processes, dict):
        return
    for kind, infos in list(processes.items()):
        if kind in ("raylet", "gcs_server"):
            continue
        for info in infos:
            with contextlib.suppress(Exception):
                info.process.kill()


def _unit_seeds(unit: Any) -> dict[str, int]:
    return {"seed": int(unit.seed)}


def _check_unit_of(
    path: Path, unit: Any, seeds: dict[str, int], config_sha: str | None, legacy: bool
) -> UnitResult:
    return check_unit(
        path,
        unit_id=unit.unit_id,
        method=unit.method,
        options=tuple(getattr(unit, "options", ())),
        seeds=seeds,
        config_sha=config_sha,
        accept_legacy=legacy,
    )[0]


def run_resumable(
    units: Sequence[Any],
    units_dir: Path,
    run_pending: Callable[[list[Any], Callable[[UnitResult], None]], None],
    *,
    progress: bool,
    seeds_of: Callable[[Any], dict[str, int]] = _unit_seeds,
) -> tuple[dict[str, UnitResult], int]:
    """Resume a run folder: load the units already finished in ``units_dir``, run the
    others through ``run_pending(pending, on_done)`` and save each atomically as it ends.

    Every unit file found is checked (:func:`sgeval.experiments.store.check_unit`)
    against the folder's ``config.json``: one that is unreadable, holds another unit,
    was written for another config or does not match its checksums is moved into
    ``rejected/`` (with a one-line warning) and its unit is run again. Temporary
    files left by a killed run are removed first.

    Args:
        units: objects with a ``unit_id``, ``method`` and ``seed`` (and optionally
            ``options``), in run order.
        units_dir: the folder of finished units (``<unit_id>.npz``) inside the run folder.
        run_pending: runs the pending units, calling ``on_done(result)`` for each.
        progress: show a progress bar over units.
        seeds_of: the seeds a unit's file must record (default ``{"seed": unit.seed}``).

    Returns:
        ``(done, n_skipped)``: unit id -> result for every unit, and how many were found
        finished.
    """
    out = units_dir.parent
    sweep_temporaries(units_dir, out)
    header = read_config_json(out) if (out / "config.json").exists() else None
    config_sha = config_hash(header) if header is not None else None
    legacy = header is None or header.get("unit_format") != UNIT_FORMAT
    by_id = {u.unit_id: u for u in units}
    done: dict[str, UnitResult] = {}
    for unit in units:
        path = units_dir / f"{unit.unit_id}.npz"
        if not path.exists():
            continue
        try:
            result = _check_unit_of(path, unit, seeds_of(unit), config_sha, legacy)
        except UnitMismatchError as exc:
            move_aside(path, str(exc))
            continue
        done[unit.unit_id] = result
    pending = [u for u in units if u.unit_id not in done]
    n_skipped = len(units) - len(pending)
    bar = tqdm(total=len(units), initial=n_skipped, desc="units", disable=not progress)

    def on_done(result: UnitResult) -> None:
        unit = by_id[result.unit_id]
        write_unit(units_dir, result, config_sha=config_sha, seeds=seeds_of(unit))
        done[result.unit_id] = result
        bar.update(1)

    try:
        if pending:
            run_pending(pending, on_done)
    finally:
        bar.close()
    return done, n_skipped


def built_from(units: Sequence[Any], results: Sequence[UnitResult]) -> list[dict[str, str]]:
    """The ``summary.json`` record of the units a summary was built from."""
    return [
        {"unit_id": u.unit_id, "arrays_sha256": unit_checksum(r)}
        for u, r in zip(units, results, strict=True)
    ]


def load_checked_units(
    out: Path,
    header: dict[str, Any],
    units: Sequence[Any],
    *,
    seeds_of: Callable[[Any], dict[str, int]] = _unit_seeds,
    what: str = "experiment",
) -> tuple[UnitResult, ...]:
    """Read every unit of a finished run folder, checked as a resume checks them
    (:func:`sgeval.experiments.store.check_unit`); nothing is moved or written.

    Args:
        header: the folder's ``config.json`` (:func:`~sgeval.experiments.store.read_config_json`).
        units: the run's units, in order.
        seeds_of: the seeds each unit's file must record.
        what: ``"experiment"`` or ``"benchmark"``, for the messages.

    Raises:
        ConfigError: a unit is not finished, or its file fails a check (running the
            same command on the folder replaces it).
    """
    units_dir = out / "units"
    missing = [u.unit_id for u in units if not (units_dir / f"{u.unit_id}.npz").exists()]
    if missing:
        raise ConfigError(
            f"out_dir {str(out)!r} has {len(missing)} unfinished unit(s) (e.g. {missing[0]!r}); "
            f"run the {what} again on this folder to finish them"
        )
    config_sha = config_hash(header)
    legacy = header.get("unit_format") != UNIT_FORMAT
    loaded = []
    for u in units:
        path = units_dir / f"{u.unit_id}.npz"
        try:
            result = _check_unit_of(path, u, seeds_of(u), config_sha, legacy)
        except UnitMismatchError as exc:
            raise ConfigError(
                f"unit file {str(path)!r} cannot be used: {exc}; run the {what} again "
                "on this folder to replace it"
            ) from exc
        loaded.append(result)
    return tuple(loaded)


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
) -> ExperimentResult:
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
        The :class:`ExperimentResult`; the same results for any ``jobs``, backend, order
        of completion and number of interruptions.

    Raises:
        ConfigError: a bad argument, a folder holding a different config or an
            unreadable ``config.json``, a folder last run with other code (see
            ``allow_code_change``), or a predictor that cannot be built.
        OSError: a file cannot be written (a full disk, say), naming the path and the
            cause; no temporary file is left and the run resumes once the cause is gone.
    """
    kind = _kind(config)
    jobs = check_int("jobs", jobs, minimum=1)
    check_choice("backend", backend, BACKENDS)
    if address is not None and (backend != "ray" or not isinstance(address, str)):
        raise ConfigError(
            f"address is only used with backend='ray' and must be a str, got {address!r}"
        )
    if not isinstance(progress, bool):
        raise ConfigError(f"progress must be a bool, got {describe(progress)}")
    if not isinstance(allow_code_change, bool):
        raise ConfigError(f"allow_code_change must be a bool, got {describe(allow_code_change)}")
    start = time.perf_counter()
    units = make_units(config)
    for unit in {u.config: u for u in units}.values():  # fail fast, before any worker starts
        make_evaluator(unit.config, unit.method)

    out = run_folder(out_dir)
    units_dir = out / "units"
    header = {"experiment": kind, "config": config.to_dict()}
    record = {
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
        "versions": package_versions(("ray",) if backend == "ray" else ()),
    }
    content = prepare_folder(out, header, record, allow_code_change=allow_code_change)

    def run_pending(pending: list[Any], on_done: Callable[[UnitResult], None]) -> None:
        # one bar over the trials of all pending units, reported by the workers through
        # progress files; in-process units (jobs == 1, local) draw their own bars
        work = {u.unit_id: u.config.trials for u in pending if u.experiment == "table9"}
        remote = backend == "ray" or jobs > 1
        with trial_bar(units_dir, work, enabled=progress and remote) as (reporter, finished):

            def saved(result: UnitResult) -> None:
                on_done(result)
                finished(result.unit_id)

            report = reporter if remote and progress else None
            if backend == "ray":
                _run_ray(pending, jobs, address, saved, report)
            else:
                _run_local(pending, jobs, progress, saved, report)

    done, n_skipped = run_resumable(
        units, units_dir, run_pending, progress=progress, seeds_of=_runner_seeds
    )
    results = tuple(done[u.unit_id] for u in units)
    summary = summarize(config, results)
    files = {"config": out / "config.json", "units": units_dir}
    writes: list[tuple[str, str, bool]] = [("trials", "trials.csv", False)]
    if any("inputs" in r.tables for r in results):
        writes.append(("inputs", "inputs.csv.gz", True))
    if any("actions" in r.tables for r in results):
        writes.append(("actions", "actions.csv.gz", True))
    for name, fname, gz in writes:
        atomic_write(out / fname, csv_bytes(concat_tables(results, name), gz=gz))
        files[name] = out / fname
    atomic_write(
        out / "summary.json", json_bytes({**summary, "built_from": built_from(units, results)})
    )
    files["summary"] = out / "summary.json"
    if isinstance(config, SweepConfig):
        rows = sweep_rows(summary["sweep"])
        sweep_table = {k: np.asarray([r[k] for r in rows]) for k in rows[0]} if rows else {}
        atomic_write(out / "sweep.csv", csv_bytes(sweep_table, gz=False))
        atomic_write(out / "sweep.md", sweep_file_markdown(config, summary, results).encode())
        files["sweep_csv"] = out / "sweep.csv"
        files["sweep_md"] = out / "sweep.md"
    finish_session(out, content, time.perf_counter() - start, len(units) - n_skipped)
    return ExperimentResult(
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


def load_experiment(out_dir: str | os.PathLike[str]) -> ExperimentResult:
    """Read a finished run folder back (no unit is run, nothing is written).

    Raises:
        ConfigError: no readable ``config.json``, or some units are not finished or fail
            their checks (resume the run with :func:`run_experiment` first: it replaces
            them).
    """
    out = Path(out_dir)
    from sgeval.experiments.config import config_from_dict

    header = read_config_json(out)
    config = config_from_dict(header["experiment"], header["config"])
    units = make_units(config)
    results = load_checked_units(out, header, units, seeds_of=_runner_seeds, what="experiment")
    names = {
        "config": "config.json",
        "units": "units",
        "trials": "trials.csv",
        "inputs": "inputs.csv.gz",
        "actions": "actions.csv.gz",
        "summary": "summary.json",
        "sweep_csv": "sweep.csv",
        "sweep_md": "sweep.md",
    }
    files = {k: out / v for k, v in names.items() if (out / v).exists()}
    return ExperimentResult(config, out, tuple(units), results, summarize(config, results), files)
