"""Run-folder storage: atomic writes, CSV and JSON files, checked unit files.

Used by every kind of run (:mod:`sgeval.runs.execute`), so every run folder gets the
same checks.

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
import csv
import gzip
import hashlib
import io
import json
import logging
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from sgeval.errors import ConfigError, describe
from sgeval.runs.result import Table, UnitResult

__all__ = [
    "UNIT_FORMAT",
    "UnitMismatchError",
    "atomic_write",
    "check_unit",
    "config_hash",
    "csv_bytes",
    "json_bytes",
    "log",
    "move_aside",
    "read_config_json",
    "read_unit",
    "run_folder",
    "save_figure",
    "sweep_temporaries",
    "unit_checksum",
    "write_unit",
]

#: Version of the unit-file layout; files without one predate the integrity fields.
UNIT_FORMAT = 2
#: Where warnings go (one line each; Python prints them to stderr when logging is not
#: configured).
log = logging.getLogger("sgeval")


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
