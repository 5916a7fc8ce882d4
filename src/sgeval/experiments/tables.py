"""Side-by-side tables (Markdown) of a run's summary and the paper's numbers.

Pure string formatting, no plotting: used by the report, the sweep files and the CLI.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sgeval.experiments.paper import PAPER_RESULTS, VIBRATIONS

__all__ = ["markdown_table", "sweep_rows", "table5_markdown", "table9_markdown"]


def _num(x: Any, digits: int) -> str:
    if x is None:
        return "n/a"
    return f"{float(x):,.{digits}f}"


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


def table5_markdown(summary: Mapping[str, Any], paper: Mapping[str, Any] | None = None) -> str:
    """Table 5 side by side: per method and vibration, this run's mean +- std and the paper's.

    Args:
        summary: ``summary.json["table5"]``: method -> vibration -> {"mean", "std"}.
        paper: the paper's numbers in the same form (default
            :data:`~sgeval.experiments.paper.PAPER_RESULTS` ``["table5"]``).
    """
    paper = PAPER_RESULTS["table5"] if paper is None else paper
    header = ["method"]
    for vib in VIBRATIONS.values():
        header += [f"{vib} (this run)", f"{vib} (paper)"]
    rows = []
    for method, per_vib in summary.items():
        row = [method]
        for vib in VIBRATIONS.values():
            ours = per_vib.get(vib)
            ref = paper.get(method, {}).get(vib)
            row.append(
                "n/a" if ours is None else f"{_num(ours['mean'], 4)} ± {_num(ours['std'], 4)}"
            )
            row.append("n/a" if ref is None else f"{_num(ref['mean'], 4)} ± {_num(ref['std'], 4)}")
        rows.append(row)
    return markdown_table(header, rows)


def table9_markdown(
    summary: Mapping[str, Any],
    paper: Mapping[str, Any] | None = None,
    *,
    trials: int | None = None,
    paper_trials: int = 800,
) -> str:
    """Table 9 side by side: total actions, mean +- std over seeds, this run and the paper.

    Args:
        summary: ``summary.json["table9"]``.
        paper: the paper's numbers in the same form (default ``PAPER_RESULTS["table9"]``).
        trials: this run's trials per seed; when given, two more columns show the mean
            actions per trial of this run and of the paper (``paper_trials`` trials), the
            fair comparison for a run with fewer trials than the paper's 800.
        paper_trials: the paper's trials per run (800).
    """
    paper = PAPER_RESULTS["table9"] if paper is None else paper
    header = ["method", "total actions (this run)", "total actions (paper)", "per seed"]
    if trials is not None:
        header += ["actions/trial (this run)", "actions/trial (paper)"]
    rows = []
    for method, s in summary.items():
        ref = paper.get(method)
        ours = f"{_num(s['total_actions_mean'], 1)} ± {_num(s['total_actions_std'], 1)}"
        theirs = (
            "n/a"
            if ref is None
            else f"{_num(ref['total_actions_mean'], 1)} ± {_num(ref['total_actions_std'], 1)}"
        )
        per_seed = ", ".join(f"{int(v):,}" for v in s["total_actions_per_seed"])
        row = [method, ours, theirs, per_seed]
        if trials is not None:
            row.append(_num(s["total_actions_mean"] / trials, 1))
            row.append("n/a" if ref is None else _num(ref["total_actions_mean"] / paper_trials, 1))
        rows.append(row)
    return markdown_table(header, rows)


def sweep_rows(sweep: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Flat rows of a sweep summary (``summary.json["sweep"]``): one per grid point and method.

    Columns: ``option_set``, one column per grid register id, ``method``, then for Table 9
    ``n_seeds, total_actions_mean, total_actions_std`` and for Table 5
    ``<vibration>_mean, <vibration>_std`` for each vibration.
    """
    ids = list(sweep["grid"])
    rows = []
    for point in sweep["points"]:
        for method, stats in point[sweep["experiment"]].items():
            row: dict[str, Any] = {"option_set": point["option_set"]}
            row.update({rid: point["readings"].get(rid, "") for rid in ids})
            row["method"] = method
            if sweep["experiment"] == "table9":
                row["n_seeds"] = len(stats["total_actions_per_seed"])
                row["total_actions_mean"] = stats["total_actions_mean"]
                row["total_actions_std"] = stats["total_actions_std"]
            else:
                for vib in VIBRATIONS.values():
                    row[f"{vib}_mean"] = stats.get(vib, {}).get("mean")
                    row[f"{vib}_std"] = stats.get(vib, {}).get("std")
            rows.append(row)
    return rows


def sweep_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """:func:`sweep_rows` as a Markdown table (floats to 4 significant places)."""
    if not rows:
        return "(no rows)"
    header = list(rows[0])

    def cell(v: Any) -> Any:
        if isinstance(v, float):
            return f"{v:.4g}" if abs(v) < 1000 else f"{v:,.1f}"
        return "n/a" if v is None else v

    return markdown_table(header, [[cell(r[h]) for h in header] for r in rows])


__all__ += ["sweep_markdown"]
