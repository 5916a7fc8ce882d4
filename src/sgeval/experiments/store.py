"""Run-folder storage: atomic writes, checked unit files, provenance, pool shutdown.

Shared by the reproduction runner (:mod:`sgeval.experiments.runner`) and the benchmark
(:mod:`sgeval.experiments.bench`), so both kinds of run folder get the same checks.

A unit file (``units/<unit_id>.npz``, format :data:`UNIT_FORMAT`) holds the unit's
tables and a JSON header with its unit id, seeds, the hash of the run's config
(:func:`config_hash`) and checksums of its arrays and metadata. :func:`check_unit`
reads one back and raises :class:`UnitMismatchError` when the file is unreadable
(truncated, empty), holds another unit, belongs to another config, or does not
match its checksums (tampered or damaged). The runner moves such a file into
``rejected/`` and runs the unit again.

Files are written through a temporary ``.tmp-<name>-<pid>`` that is renamed over the
target, and removed in any case on failure; :func:`sweep_temporaries` removes the
ones a killed run left behind. An :class:`OSError` (a full disk, say) is re-raised
naming the path and the cause.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import functools
import hashlib
import io
import json
import logging
import multiprocessing
import os
import platform
import signal
import subprocess
import sys
import threading
import time
import zipfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from sgeval.errors import ConfigError, describe
from sgeval.experiments.units import UnitResult

__all__ = [
    "UNIT_FORMAT",
    "UnitMismatchError",
    "atomic_write",
    "check_unit",
    "code_state",
    "config_hash",
    "finish_session",
    "json_bytes",
    "log",
    "map_units",
    "move_aside",
    "package_versions",
    "prepare_folder",
    "read_config_json",
    "read_unit",
    "run_folder",
    "save_figure",
    "sigint_ignored",
    "stop_pool",
    "sweep_temporaries",
    "unit_checksum",
    "utc_now",
    "worker_init",
    "write_unit",
]

#: Version of the unit-file layout; files without one predate the integrity fields.
UNIT_FORMAT = 2
#: Where warnings go (one line each; Python prints them to stderr when logging is not
#: configured).
log = logging.getLogger("sgeval")

_PACKAGES = (
    "numpy",
    "scipy",
    "scikit-learn",
    "numba",
    "gymnasium",
    "torch",
    "tqdm",
    "matplotlib",
    "sgeval",
)


class UnitMismatchError(Exception):
    """A unit file that cannot be trusted; the message says why (one line)."""


# -- files ----------------------------------------------------------------------------------
def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    Raises:
        OSError: naming ``path`` and the cause; no temporary file is left behind.
    """
    tmp = path.with_name(f".tmp-{path.name}-{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)


def save_figure(fig: Any, path: Path, **savefig: Any) -> None:
    """Save a matplotlib figure atomically: render it to bytes (the format from the
    suffix of ``path``), then :func:`atomic_write`, so a full disk leaves no truncated
    image and no temporary file. ``savefig`` goes to ``fig.savefig`` (``dpi``, ...).

    Raises:
        OSError: naming ``path`` and the cause.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".") or "png", **savefig)
    atomic_write(path, buf.getvalue())


def sweep_temporaries(*folders: Path) -> None:
    """Remove the ``.tmp-*`` files of writes a killed run left in ``folders``."""
    for folder in folders:
        if folder.is_dir():
            for stale in folder.glob(".tmp-*"):
                with contextlib.suppress(OSError):
                    stale.unlink()


def json_bytes(obj: Any) -> bytes:
    """Indented JSON (no NaN) with a final newline."""
    return (json.dumps(obj, indent=2, allow_nan=False) + "\n").encode()


def read_config_json(out: Path) -> dict[str, Any]:
    """The ``config.json`` of a run folder, which must be an object with the keys
    ``experiment`` (a str) and ``config`` (an object).

    Raises:
        ConfigError: one line naming the folder and what is wrong.
    """
    path = out / "config.json"
    try:
        header = json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise ConfigError(f"out_dir {str(out)!r} has no config.json: not a run folder") from exc
    except (OSError, ValueError) as exc:  # ValueError: bad JSON or bad UTF-8
        raise ConfigError(
            f"out_dir {str(out)!r} has an unreadable config.json "
            f"({type(exc).__name__}: {str(exc)[:100]}); use another out_dir or remove it"
        ) from exc
    if (
        not isinstance(header, dict)
        or not isinstance(header.get("experiment"), str)
        or not isinstance(header.get("config"), dict)
    ):
        raise ConfigError(
            f"out_dir {str(out)!r} has a config.json that is not a run's config (got "
            f"{describe(header)}); use another out_dir or remove it"
        )
    return header


# -- unit files -----------------------------------------------------------------------------
def config_hash(header: Mapping[str, Any]) -> str:
    """SHA-256 of the canonical JSON of ``{"experiment", "config"}`` of a run."""
    canon = json.dumps(
        {"experiment": header["experiment"], "config": header["config"]},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(canon.encode()).hexdigest()


def unit_checksum(result: UnitResult) -> str:
    """SHA-256 of a unit's arrays (names, dtypes, shapes and bytes), as its file records."""
    return _arrays_checksum(
        {f"{t}.{c}": np.asarray(a) for t, cols in result.tables.items() for c, a in cols.items()}
    )


def _arrays_checksum(arrays: Mapping[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        arr = np.ascontiguousarray(arrays[key])
        h.update(f"{key}|{arr.dtype.str}|{arr.shape}|".encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def _meta_checksum(meta: Any) -> str:
    return hashlib.sha256(json.dumps(meta, sort_keys=True).encode()).hexdigest()


def write_unit(
    units_dir: Path, result: UnitResult, *, config_sha: str | None, seeds: Mapping[str, int]
) -> str:
    """Save one unit atomically with its integrity header; returns its checksum."""
    arrays: dict[str, np.ndarray] = {}
    for tname, cols in result.tables.items():
        for col, arr in cols.items():
            arrays[f"{tname}.{col}"] = np.asarray(arr)
    checksum = _arrays_checksum(arrays)
    header = {
        "format": UNIT_FORMAT,
        "unit_id": result.unit_id,
        "experiment": result.experiment,
        "method": result.method,
        "seed": result.seed,
        "seeds": dict(seeds),
        "options": [list(kv) for kv in result.options],
        "config_sha256": config_sha,
        "arrays_sha256": checksum,
        "meta_sha256": _meta_checksum(result.meta),
        "columns": {t: list(c) for t, c in result.tables.items()},
        "meta": result.meta,
    }
    buf = io.BytesIO()
    arrays["__meta__"] = np.array(json.dumps(header))
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]
    atomic_write(units_dir / f"{result.unit_id}.npz", buf.getvalue())
    return checksum


def read_unit(path: Path) -> tuple[UnitResult, dict[str, Any]]:
    """Read a unit file: its result and its header (unchecked).

    Raises:
        UnitMismatchError: the file cannot be read or its header is malformed.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["__meta__"]))
            if not isinstance(header, dict):
                raise UnitMismatchError("its header is not a JSON object")
            columns = header["columns"]
            tables = {t: {c: data[f"{t}.{c}"] for c in cols} for t, cols in columns.items()}
            extra = (
                set(data.files)
                - {"__meta__"}
                - {f"{t}.{c}" for t, cs in columns.items() for c in cs}
            )
            if extra:
                raise UnitMismatchError(
                    f"it holds arrays its header does not list ({sorted(extra)[:3]})"
                )
        result = UnitResult(
            str(header["unit_id"]),
            str(header["experiment"]),
            str(header["method"]),
            int(header["seed"]),
            tuple((str(k), str(v)) for k, v in header["options"]),
            tables,
            header["meta"],
        )
    except UnitMismatchError:
        raise
    except (
        OSError,
        EOFError,
        zipfile.BadZipFile,
        ValueError,
        KeyError,
        TypeError,
        AttributeError,
    ) as exc:
        cause = f"{type(exc).__name__}: {str(exc)[:80]}"
        raise UnitMismatchError(f"it is unreadable ({cause})") from exc
    return result, header


def check_unit(
    path: Path,
    *,
    unit_id: str,
    method: str,
    options: tuple[tuple[str, str], ...],
    seeds: Mapping[str, int],
    config_sha: str | None,
    accept_legacy: bool = False,
) -> tuple[UnitResult, str | None]:
    """Read a unit file and check it belongs to this unit of this run.

    Args:
        config_sha: the run's :func:`config_hash`.
        accept_legacy: accept a file without the integrity header (in a folder written
            before the header existed; such a file is checked for its id only).

    Returns:
        The result and its checksum (None for such an old file).

    Raises:
        UnitMismatchError: saying what does not match.
    """
    result, header = read_unit(path)
    if result.unit_id != unit_id:
        raise UnitMismatchError(f"it holds unit {result.unit_id!r}")
    if result.method != method or result.options != tuple(options):
        raise UnitMismatchError(f"it holds method {result.method!r} / options {result.options}")
    if int(seeds.get("seed", result.seed)) != result.seed:
        raise UnitMismatchError(f"it holds seed {result.seed}, not {seeds.get('seed')}")
    if header.get("format") is None:
        if accept_legacy:
            return result, None
        raise UnitMismatchError("it has no integrity header (it was not written by this run)")
    if header.get("config_sha256") != config_sha:
        raise UnitMismatchError("it was written for another config")
    if header.get("seeds") != dict(seeds):
        raise UnitMismatchError(f"its seeds {header.get('seeds')} are not {dict(seeds)}")
    checksum = unit_checksum(result)
    if header.get("arrays_sha256") != checksum:
        raise UnitMismatchError("its arrays do not match their checksum (tampered or damaged)")
    if header.get("meta_sha256") != _meta_checksum(result.meta):
        raise UnitMismatchError("its metadata does not match its checksum (tampered or damaged)")
    return result, checksum


def move_aside(path: Path, reason: str) -> Path:
    """Move a rejected unit file into ``<run folder>/rejected/`` and warn in one line."""
    rejected = path.parent.parent / "rejected"
    rejected.mkdir(exist_ok=True)
    target = rejected / path.name
    n = 1
    while target.exists():
        target = rejected / f"{path.stem}.{n}{path.suffix}"
        n += 1
    os.replace(path, target)
    log.warning(
        "sgeval: warning: unit file %s rejected (%s); moved to %s, running it again",
        path,
        reason,
        target,
    )
    return target


# -- provenance -----------------------------------------------------------------------------
def package_versions(extra: Iterable[str] = ()) -> dict[str, str | None]:
    """Installed versions of the packages a run depends on (None when not installed)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in (*_PACKAGES, *extra):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _git(*args: str) -> subprocess.CompletedProcess[bytes] | None:
    try:
        proc = subprocess.run(
            ["git", *args],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            timeout=20,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return proc if proc.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def code_state() -> dict[str, Any]:
    """The code a run uses: ``commit`` (None outside a git checkout), ``dirty`` (tracked
    files differ from the commit) and ``diff_sha256`` (SHA-256 of ``git diff HEAD``,
    None when clean). Computed once per process, so every run of a process agrees."""
    head = _git("rev-parse", "HEAD")
    commit = head.stdout.decode().strip() if head is not None else None
    if not commit:
        return {"commit": None, "dirty": None, "diff_sha256": None}
    diff = _git("diff", "HEAD", "--binary")
    if diff is None:
        return {"commit": commit, "dirty": None, "diff_sha256": None}
    dirty = bool(diff.stdout)
    return {
        "commit": commit,
        "dirty": dirty,
        "diff_sha256": hashlib.sha256(diff.stdout).hexdigest() if dirty else None,
    }


def utc_now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _code_label(code: Mapping[str, Any]) -> str:
    commit = code.get("commit")
    if commit is None:
        return "an unknown commit"
    label = f"commit {str(commit)[:12]}"
    if code.get("dirty"):
        label += f" with uncommitted changes (diff {str(code.get('diff_sha256'))[:12]})"
    return label


def _check_code(out: Path, old: Mapping[str, Any], now: Mapping[str, Any], allow: bool) -> None:
    sessions = old.get("sessions")
    last = old.get("code")
    if isinstance(sessions, list) and sessions and isinstance(sessions[-1], dict):
        last = sessions[-1].get("code", last)
    if not isinstance(last, dict):  # a folder from before provenance: its commit only
        last = {"commit": old.get("git_commit"), "dirty": None, "diff_sha256": None}
    keys = ("commit", "dirty", "diff_sha256")
    if allow or all(last.get(k) == now.get(k) for k in keys):
        return
    raise ConfigError(
        f"out_dir {str(out)!r} was last run with {_code_label(last)}, but this is "
        f"{_code_label(now)}; resuming would mix results of two code versions. Pass "
        "--allow-code-change (allow_code_change=True) to resume anyway (it is recorded), "
        "or use another out_dir"
    )


def _session(allow_code_change: bool) -> dict[str, Any]:
    return {
        "started_at": utc_now(),
        "argv": list(sys.argv),
        "code": code_state(),
        "cpu_count": os.cpu_count(),
        "usable_cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "allow_code_change": allow_code_change,
    }


def prepare_folder(
    out: Path,
    header: Mapping[str, Any],
    record: Mapping[str, Any],
    *,
    allow_code_change: bool,
) -> dict[str, Any]:
    """Create or check a run folder's ``config.json`` and record this session in it.

    A new folder gets ``header`` (``experiment`` and ``config``), ``record`` (units,
    versions, ...), the unit format, the code (:func:`code_state`, also as
    ``git_commit``) and the first session. An existing one must hold the same
    experiment and config, and its last session must have run the same code unless
    ``allow_code_change``; this session is appended (the flag is recorded).

    Returns:
        The content written (pass it to :func:`finish_session`).

    Raises:
        ConfigError: an unreadable ``config.json``, another config, or other code.
        OSError: ``config.json`` cannot be written.
    """
    path = out / "config.json"
    session = _session(allow_code_change)
    if path.exists():
        old = read_config_json(out)
        if old.get("experiment") != header["experiment"] or old.get("config") != header["config"]:
            old_cfg = old["config"]
            diff = sorted(
                k
                for k in set(old_cfg) | set(header["config"])
                if old_cfg.get(k) != header["config"].get(k)
            )
            if old.get("experiment") != header["experiment"]:
                diff.insert(0, "experiment")
            raise ConfigError(
                f"out_dir {str(out)!r} holds a run of a different configuration "
                f"(differs in {diff}); use another out_dir or remove it"
            )
        _check_code(out, old, session["code"], allow_code_change)
        content = dict(old)
        sessions = content.get("sessions")
        content["sessions"] = [*(sessions if isinstance(sessions, list) else []), session]
    else:
        content = {
            **header,
            **record,
            "git_commit": session["code"]["commit"],
            "unit_format": UNIT_FORMAT,
            "code": session["code"],
            "argv": session["argv"],
            "started_at": session["started_at"],
            "cpu_count": session["cpu_count"],
            "sessions": [session],
        }
    atomic_write(path, json_bytes(content))
    return content


def finish_session(out: Path, content: dict[str, Any], wall_time_s: float, n_run: int) -> None:
    """Record the end of this session (time, wall time, units run) in ``config.json``."""
    session = content["sessions"][-1]
    session.update(ended_at=utc_now(), wall_time_s=round(wall_time_s, 3), n_run=n_run)
    content.update(ended_at=session["ended_at"], wall_time_s=session["wall_time_s"])
    atomic_write(out / "config.json", json_bytes(content))


def run_folder(out_dir: Any) -> Path:
    """``out_dir`` as a run folder with its ``units/`` created.

    Raises:
        ConfigError: ``out_dir`` (or a folder on its path) is a file.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"out_dir {str(out)!r} is a file, not a folder")
    try:
        (out / "units").mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as exc:
        raise ConfigError(f"out_dir {str(out)!r} cannot be a folder: {exc.strerror}") from exc
    return out


# -- process pools --------------------------------------------------------------------------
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
