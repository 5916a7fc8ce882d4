"""Executing units: the one place where a run's units are mapped, stored, resumed and
interrupted, for every kind of run.

A kind of run (the paper's experiments, the benchmarks) gives :func:`execute` its units,
the function that runs one, what ``config.json`` records, and how to summarize the
results (a :class:`RunSpec`). :func:`execute` then

1. creates or checks the run folder (:func:`~sgeval.runs.provenance.prepare_folder`);
2. loads the units already finished there, each checked against the folder's config
   (:func:`run_resumable`), and runs the others: in this process, in a ``spawn``
   process pool (:func:`map_units`) or as Ray tasks (:func:`run_ray`), saving each
   unit atomically as it ends;
3. writes the run's tables and ``summary.json`` and records the session's end.

:func:`load_run` reads a finished folder back with the same checks. Interrupted (Ctrl-C,
a failed unit), the workers are stopped at once; the finished units are on disk and the
next call resumes.
"""

from __future__ import annotations

import contextlib
import functools
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from sgeval._config import Boolean
from sgeval._validation import check_choice, check_int
from sgeval.errors import ConfigError
from sgeval.runs.progress import ProgressFile, trial_bar
from sgeval.runs.provenance import finish_session, prepare_folder
from sgeval.runs.result import RunResult, UnitResult, concat_tables
from sgeval.runs.store import (
    UNIT_FORMAT,
    UnitMismatchError,
    atomic_write,
    check_unit,
    config_hash,
    csv_bytes,
    json_bytes,
    move_aside,
    read_config_json,
    run_folder,
    sweep_temporaries,
    unit_checksum,
    write_unit,
)

__all__ = [
    "BACKENDS",
    "RunOptions",
    "RunSpec",
    "TableFile",
    "built_from",
    "check_run_options",
    "execute",
    "load_checked_units",
    "load_run",
    "map_units",
    "run_ray",
    "run_resumable",
    "sigint_ignored",
    "stop_pool",
    "worker_init",
]

#: Where units can run: ``"local"`` (this process or a process pool) or ``"ray"``.
BACKENDS = ("local", "ray")


def map_units(
    run: Callable[[Any], UnitResult],
    pending: Sequence[Any],
    jobs: int,
    on_done: Callable[[UnitResult], None],
    *,
    inline: Callable[[Any], UnitResult] | None = None,
) -> None:
    """Run ``pending`` units and hand each result to ``on_done`` as it comes.

    With ``jobs == 1`` every unit runs in this process (through ``inline`` when given,
    e.g. ``run`` with progress bars); otherwise in a ``spawn`` process pool of at most
    ``jobs`` workers (:func:`worker_init`: they ignore Ctrl-C and exit with the parent).
    Interrupted, or on a failed unit, the workers are stopped at once
    (:func:`stop_pool`); the units already handed to ``on_done`` are kept by the caller.

    Args:
        run: a picklable function of one unit (module level).
        pending: the units, in order.
        jobs: worker processes, >= 1.
        on_done: called in this process with each result, in completion order.
        inline: the function used instead of ``run`` when ``jobs == 1``.
    """
    if jobs == 1:
        one = run if inline is None else inline
        for unit in pending:
            on_done(one(unit))
        return
    # spawn, not fork: the parent may hold threads (tqdm, numba) that fork would copy
    # in a locked state.
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(jobs, len(pending)),
        mp_context=ctx,
        initializer=worker_init,
        initargs=(os.getpid(),),
    )
    try:
        futures = [pool.submit(run, unit) for unit in pending]
        for fut in as_completed(futures):
            on_done(fut.result())
    except BaseException:
        stop_pool(pool)  # its units would be thrown away; finished ones are on disk
        raise
    pool.shutdown()


def worker_init(parent: int) -> None:
    """Pool worker initializer: ignore Ctrl-C (the parent stops the workers) and exit
    when the parent process dies.

    A parent killed with SIGKILL cannot stop its workers, and a worker blocked on the
    pool's queue would wait for ever; a daemon thread notices the re-parenting instead.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="sgeval-parent-watch", daemon=True).start()


@contextlib.contextmanager
def sigint_ignored() -> Iterator[None]:
    """Ignore Ctrl-C while stopping workers, so a second press cannot interrupt the
    cleanup (only in the main thread, the one signals reach); the handler is restored
    after."""
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if in_main else None
    if in_main:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        if in_main:
            signal.signal(signal.SIGINT, previous)


def stop_pool(pool: Any) -> None:
    """Stop a ``ProcessPoolExecutor`` now: terminate its workers (taken before
    ``shutdown``, which forgets them), cancel what is queued, and wait briefly for the
    workers to go. Further Ctrl-C is ignored meanwhile."""
    with sigint_ignored():
        workers = list((getattr(pool, "_processes", None) or {}).values())
        for proc in workers:
            with contextlib.suppress(Exception):
                proc.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        deadline = time.monotonic() + 1.0
        for proc in workers:
            with contextlib.suppress(Exception):
                proc.join(max(0.0, deadline - time.monotonic()))
                if proc.is_alive():
                    proc.kill()
                    proc.join(0.2)


def run_ray(
    run: Callable[..., UnitResult],
    pending: Sequence[Any],
    jobs: int,
    address: str | None,
    on_done: Callable[[UnitResult], None],
    **kwargs: Any,
) -> None:
    """Run ``pending`` units as Ray tasks (``run(unit, **kwargs)`` each) and hand each
    result to ``on_done`` as it comes; ``import ray`` happens only here.

    Args:
        address: a Ray cluster address (``"auto"``, ``"ray://host:10001"``); None starts
            a local Ray instance with ``num_cpus=jobs`` (and stops it at the end).

    Interrupted, or on a failed unit, the running tasks are cancelled (their workers
    killed) and a Ray instance started here is shut down.

    Raises:
        ConfigError: Ray is not installed.
    """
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
        task = ray.remote(num_cpus=1)(run)  # workers show as ray::<name of run>
        refs = [task.remote(unit, **kwargs) for unit in pending]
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

    Every unit file found is checked (:func:`~sgeval.runs.store.check_unit`)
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
    (:func:`~sgeval.runs.store.check_unit`); nothing is moved or written.

    Args:
        header: the folder's ``config.json`` (:func:`~sgeval.runs.store.read_config_json`).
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


@dataclass(frozen=True)
class TableFile:
    """One table of the units, written over all units into a file of the run folder."""

    table: str
    """The table's name in the units' results."""
    file: str
    """The file name (``trials.csv``, ``inputs.csv.gz``)."""
    gz: bool = False
    """Gzip it (with mtime 0, so the same table gives the same bytes)."""


@dataclass(frozen=True)
class RunSpec:
    """What one kind of run tells :func:`execute` and :func:`load_run`."""

    kind: str
    """The kind, recorded as ``config.json``'s ``"experiment"`` (``"table9"``, ``"noisy_tv"``)."""
    what: str
    """``"experiment"`` or ``"benchmark"``, for the messages."""
    config: Any
    """The run's config (a :class:`~sgeval._config.ConfigBase`: it has ``to_dict()``)."""
    units: tuple[Any, ...]
    """Every unit, in canonical order (:class:`~sgeval.runs.result.RunUnit`)."""
    run: Callable[..., UnitResult]
    """``run(unit, *, progress=False, report=None)``: a picklable module-level function of
    one unit, pure in ``unit``; ``progress`` draws a bar in this process and
    ``report(unit_id, steps_done, final=...)`` tells a parent how far it is."""
    summarize: Callable[[Sequence[UnitResult]], dict[str, Any]]
    """The ``summary.json`` content from the results, in unit order."""
    record: Mapping[str, Any] = field(default_factory=dict)
    """What a new ``config.json`` records beside the config (units, seeds, versions)."""
    seeds_of: Callable[[Any], dict[str, int]] = _unit_seeds
    """The seeds a unit's file must record."""
    tables: tuple[TableFile, ...] = ()
    """The tables written over all units (a table no unit has is skipped)."""
    steps_of: Callable[[Any], int] | None = None
    """A unit's number of steps, for the bar over steps when units run in other
    processes (0: the unit counts only on the bar over units); None: no bar over steps."""
    step_name: str = "trial"
    """What a step is called on that bar."""
    extra_files: (
        Callable[[Path, Mapping[str, Any], tuple[UnitResult, ...]], dict[str, Path]] | None
    ) = None
    """Writes further files from ``(out, summary, results)`` and names them."""


@dataclass(frozen=True)
class RunOptions:
    """How to run a run's units (checked by :func:`check_run_options`); no option
    changes a result."""

    jobs: int = 1
    """Parallel workers, >= 1 (1: in this process, with the local backend)."""
    backend: str = "local"
    """One of :data:`BACKENDS`."""
    address: str | None = None
    """A Ray cluster address; None starts a local Ray instance (``backend="ray"``)."""
    progress: bool = True
    """Draw progress bars."""
    allow_code_change: bool = False
    """Resume a folder last run with other code (recorded)."""


def check_run_options(
    jobs: Any, backend: Any, address: Any, progress: Any, allow_code_change: Any, **flags: Any
) -> RunOptions:
    """Check the options every ``run_*`` function takes, before anything is written.

    Args:
        jobs: parallel workers, an int >= 1.
        backend: one of :data:`BACKENDS`.
        address: a Ray address (a str) or None; only with ``backend="ray"``.
        progress, allow_code_change: bools.
        flags: further options of the caller that must be bools (``report``).

    Returns:
        The checked :class:`RunOptions`.

    Raises:
        ConfigError: naming the first bad option and its value.
    """
    jobs = check_int("jobs", jobs, minimum=1)
    check_choice("backend", backend, BACKENDS)
    if address is not None and (backend != "ray" or not isinstance(address, str)):
        raise ConfigError(
            f"address is only used with backend='ray' and must be a str, got {address!r}"
        )
    for name, flag in {
        "progress": progress,
        "allow_code_change": allow_code_change,
        **flags,
    }.items():
        Boolean().check(name, flag)
    return RunOptions(jobs, backend, address, progress, allow_code_change)


def _dispatch(
    spec: RunSpec,
    pending: list[Any],
    on_done: Callable[[UnitResult], None],
    options: RunOptions,
    units_dir: Path,
) -> None:
    jobs, backend, progress = options.jobs, options.backend, options.progress
    remote = backend == "ray" or jobs > 1
    steps_of = spec.steps_of
    # units without steps (a Table 5 corridor walk) only count on the bar over units
    counts = {u.unit_id: steps_of(u) for u in pending} if steps_of is not None else {}
    work = {uid: n for uid, n in counts.items() if n > 0}
    enabled = progress and remote and bool(work)
    with trial_bar(units_dir, work, enabled=enabled, name=spec.step_name) as (reporter, finished):

        def saved(result: UnitResult) -> None:
            on_done(result)
            finished(result.unit_id)

        report: ProgressFile | None = reporter if enabled else None
        if backend == "ray":
            run_ray(spec.run, pending, jobs, options.address, saved, report=report)
            return
        # in this process (jobs == 1) each unit draws its own bars
        inline = functools.partial(spec.run, progress=progress)
        map_units(functools.partial(spec.run, report=report), pending, jobs, saved, inline=inline)


def execute(spec: RunSpec, out_dir: str | os.PathLike[str], options: RunOptions) -> RunResult:
    """Run (or resume) the units of ``spec`` and write the run folder, as ``options``
    (from :func:`check_run_options`) say.

    Returns:
        The :class:`~sgeval.runs.result.RunResult`; the same results for any ``jobs``,
        backend, order of completion and number of interruptions.

    Raises:
        ConfigError: a folder holding another run or other code, or an unreadable
            ``config.json``.
        OSError: a file cannot be written, naming the path and the cause.
    """
    start = time.perf_counter()
    out = run_folder(out_dir)
    units_dir = out / "units"
    header = {"experiment": spec.kind, "config": spec.config.to_dict()}
    content = prepare_folder(out, header, spec.record, allow_code_change=options.allow_code_change)

    def run_pending(pending: list[Any], on_done: Callable[[UnitResult], None]) -> None:
        _dispatch(spec, pending, on_done, options, units_dir)

    done, n_skipped = run_resumable(
        spec.units, units_dir, run_pending, progress=options.progress, seeds_of=spec.seeds_of
    )
    results = tuple(done[u.unit_id] for u in spec.units)
    summary = _summary(spec, results)
    files = {"config": out / "config.json", "units": units_dir}
    for tf in spec.tables:
        if any(tf.table in r.tables for r in results):
            atomic_write(out / tf.file, csv_bytes(concat_tables(results, tf.table), gz=tf.gz))
            files[tf.table] = out / tf.file
    atomic_write(out / "summary.json", json_bytes(summary))
    files["summary"] = out / "summary.json"
    if spec.extra_files is not None:
        files.update(spec.extra_files(out, summary, results))
    n_run = len(spec.units) - n_skipped
    finish_session(out, content, time.perf_counter() - start, n_run)
    wall = time.perf_counter() - start
    return _result(spec, out, results, summary, files, n_run, n_skipped, wall)


def load_run(
    out_dir: str | os.PathLike[str],
    spec_for: Callable[[Path, Mapping[str, Any]], RunSpec],
    *,
    extra_files: Mapping[str, str] | None = None,
) -> RunResult:
    """Read a finished run folder back: no unit is run, nothing is written, and every
    unit file is checked as a resume checks it.

    Args:
        spec_for: builds the run's :class:`RunSpec` from the folder and its
            ``config.json`` (it raises :class:`~sgeval.errors.ConfigError` for a kind
            it does not know).
        extra_files: further files to list in ``files`` when present (name -> file name).

    Raises:
        ConfigError: no readable ``config.json``, a kind ``spec_for`` refuses, unfinished
            units, or a unit file that fails its checks.
    """
    out = Path(out_dir)
    header = read_config_json(out)
    spec = spec_for(out, header)
    results = load_checked_units(out, header, spec.units, seeds_of=spec.seeds_of, what=spec.what)
    names = ["config.json", "units", *(tf.file for tf in spec.tables), "summary.json"]
    keys = ["config", "units", *(tf.table for tf in spec.tables), "summary"]
    files = {k: out / v for k, v in zip(keys, names, strict=True) if (out / v).exists()}
    for key, name in (extra_files or {}).items():
        if (out / name).exists():
            files[key] = out / name
    summary = _summary(spec, results)
    return _result(spec, out, results, summary, files, n_skipped=len(results))


def _summary(spec: RunSpec, results: tuple[UnitResult, ...]) -> dict[str, Any]:
    return {**spec.summarize(results), "built_from": built_from(spec.units, results)}


def _result(
    spec: RunSpec,
    out: Path,
    results: tuple[UnitResult, ...],
    summary: dict[str, Any],
    files: dict[str, Path],
    n_run: int = 0,
    n_skipped: int = 0,
    wall_time_s: float = 0.0,
) -> RunResult:
    return RunResult(
        spec.kind,
        spec.config,
        out,
        spec.units,
        results,
        summary,
        files,
        n_run,
        n_skipped,
        wall_time_s,
    )
