"""Helpers every run's report uses: figures, Markdown tables, moving averages and the
provenance lines of a run folder.

Figures are matplotlib ``Figure`` objects (no pyplot state), imported only when drawn;
:func:`~sgeval.runs.store.save_figure` writes them atomically.
"""

from __future__ import annotations

import json
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_int
from sgeval.runs.result import UnitResult

__all__ = [
    "actions_matrix",
    "command_line",
    "command_markdown",
    "markdown_table",
    "moving_average",
    "new_figure",
    "provenance_lines",
]


def new_figure(rows: int, cols: int, size: tuple[float, float]) -> tuple[Any, Any]:
    """A constrained-layout ``Figure`` of ``size`` inches and its ``rows x cols`` axes
    (always a 2-D array)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(rows, cols, squeeze=False)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured Markdown table; numbers right-aligned.

    Example:
        >>> print(markdown_table(["a", "b"], [["x", 1]]))
        | a | b |
        |---|--:|
        | x | 1 |
    """
    align = [
        "--:" if rows and isinstance(rows[0][i], int | float) else "---" for i in range(len(header))
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def moving_average(x: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    """Trailing moving average, same length as ``x`` (the first points average fewer).

    Example:
        >>> moving_average(np.array([1.0, 3.0, 5.0]), 2).tolist()
        [1.0, 2.0, 4.0]
    """
    window = check_int("window", window, minimum=1)
    x = np.asarray(x, dtype=np.float64)
    c = np.concatenate(([0.0], np.cumsum(x)))
    idx = np.arange(1, x.shape[0] + 1)
    lo = np.maximum(idx - window, 0)
    return np.asarray((c[idx] - c[lo]) / (idx - lo), dtype=np.float64)


def actions_matrix(
    results: Sequence[UnitResult], method: str, seeds: Sequence[int]
) -> NDArray[np.float64]:
    """Actions per trial (episode) of ``method``: one row per seed of ``seeds``, read from
    each unit's ``trials`` table (the units outside sweeps: one per method and seed)."""
    by_seed = {r.seed: r for r in results if r.method == method}
    return np.asarray([by_seed[s].tables["trials"]["actions"] for s in seeds], dtype=np.float64)


def _recorded_header(out_dir: Path) -> dict[str, Any] | None:
    """The folder's ``config.json`` as a dict, or None when it is missing, unreadable or
    not an object (reports then say what is not recorded; the run itself reads it with
    the strict :func:`~sgeval.runs.store.read_config_json`)."""
    try:
        data = json.loads((Path(out_dir) / "config.json").read_text())
    except (OSError, ValueError):  # ValueError: bad JSON or bad UTF-8
        return None
    return data if isinstance(data, dict) else None


def provenance_lines(out_dir: Path) -> list[str]:
    """The package versions, the commit and the sessions a run folder's ``config.json``
    records, as Markdown lines (none when the folder has no readable ``config.json``): one
    bullet per session with its start, commit (``+dirty``), the CPU where recorded, units
    run and wall time where it finished, and whether it was allowed to resume under
    changed code.  Entries of the wrong type are left out rather than raised on: a report
    describes what is recorded."""
    data = _recorded_header(out_dir)
    if data is None:
        return []
    versions = data.get("versions")
    versions = versions if isinstance(versions, dict) else {}
    vers = ", ".join(f"{k} {v}" for k, v in versions.items())
    lines = [f"Versions: {vers}.", "", f"Git commit: {data.get('git_commit')}."]
    sessions = data.get("sessions")
    sessions = [s for s in sessions if isinstance(s, dict)] if isinstance(sessions, list) else []
    if sessions:
        lines += ["", "Sessions:", ""]
    for s in sessions:
        code = s.get("code")
        code = code if isinstance(code, dict) else {}
        commit = str(code.get("commit") or "unknown")[:7] + ("+dirty" if code.get("dirty") else "")
        if isinstance(s.get("wall_time_s"), int | float):
            end = f"{s.get('n_run', '?')} unit(s) run in {float(s['wall_time_s']):,.1f} s"
        else:
            end = "did not finish (stopped or killed)"
        flag = (
            "; resumed under changed code (--allow-code-change)"
            if s.get("allow_code_change")
            else ""
        )
        cpu = f" on {s['cpu']}" if isinstance(s.get("cpu"), str) and s["cpu"] else ""
        lines.append(f"- {s.get('started_at', '?')}, commit {commit}{cpu}: {end}{flag}")
    return lines


def command_line(out_dir: Path) -> str | None:
    """The command line that started a run folder, from the first session's ``argv`` in
    its ``config.json`` (None when it is not recorded or unreadable).

    The program is written as ``sgeval`` when it was the command-line interface (the
    ``sgeval`` script or ``python -m sgeval.cli``), as ``python SCRIPT`` when it was a
    Python script (``benchmarks/bench_table9.py``), and as recorded otherwise."""
    data = _recorded_header(out_dir)
    if data is None:
        return None
    argv = data.get("argv")
    if argv is None and isinstance(data.get("sessions"), list) and data["sessions"]:
        first = data["sessions"][0]
        argv = first.get("argv") if isinstance(first, dict) else None
    if not isinstance(argv, list) or not argv:
        return None
    program = str(argv[0]).replace("\\", "/")
    if program.rsplit("/", 1)[-1] == "sgeval" or program.endswith("sgeval/cli/__main__.py"):
        head = ["sgeval"]
    elif program.endswith(".py"):
        head = ["python", shlex.quote(program)]
    else:
        head = [shlex.quote(program)]
    return " ".join([*head, *(shlex.quote(str(a)) for a in argv[1:])])


def command_markdown(out_dir: Path) -> str:
    """``Command: `...` `` for a report, or ``Command: not recorded in config.json.``

    Example:
        >>> command_markdown(Path("no-such-folder"))
        'Command: not recorded in config.json.'
    """
    command = command_line(out_dir)
    return f"Command: `{command}`" if command else "Command: not recorded in config.json."
