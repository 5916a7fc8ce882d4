"""Provenance of a run folder: the code, the package versions and one record per session.

:func:`prepare_folder` creates a run folder's ``config.json`` (or checks that an existing
one holds the same run and was last run with the same code) and records the session;
:func:`finish_session` records its end. The code is :func:`code_state` (commit, dirty
flag, hash of the diff), so a folder never silently mixes two code versions.
"""

from __future__ import annotations

import datetime as dt
import functools
import hashlib
import os
import platform
import subprocess
import sys
from collections.abc import Iterable, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

from sgeval.errors import ConfigError
from sgeval.predictors.blas import ddot_form
from sgeval.runs.store import UNIT_FORMAT, atomic_write, json_bytes, read_config_json

__all__ = [
    "code_state",
    "cpu_model",
    "finish_session",
    "package_versions",
    "prepare_folder",
    "utc_now",
]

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


def package_versions(extra: Iterable[str] = ()) -> dict[str, str | None]:
    """Installed versions of the packages a run depends on (None when not installed), and
    ``blas_ddot``: how SciPy's BLAS forms short dot products on this machine
    (:func:`sgeval.predictors.blas.ddot_form`), which the exact SVR engine copies, so
    that its AR windows of 2 or more depend on it."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in (*_PACKAGES, *extra):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    out["blas_ddot"] = ddot_form()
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


@functools.lru_cache(maxsize=4)
def cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str | None:
    """The processor's name: the first ``model name`` of ``cpuinfo`` (Linux's
    ``/proc/cpuinfo``), else :func:`platform.processor`, None when neither names one.
    Recorded per session because the last bits of some results depend on the CPU
    (``docs/performance.md``, "A new machine"), so a folder whose units ran on two
    machines says which sessions ran where."""
    try:
        with open(cpuinfo, encoding="utf-8", errors="replace") as f:
            for line in f:
                key, sep, value = line.partition(":")
                if sep and key.strip() == "model name" and value.strip():
                    return value.strip()
    except OSError:
        pass
    return platform.processor() or None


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
        "cpu": cpu_model(),
        "platform": platform.platform(),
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
