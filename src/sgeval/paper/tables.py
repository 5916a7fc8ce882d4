"""Side-by-side tables (Markdown) of a run's summary and the paper's numbers.

Pure string formatting, no plotting: used by the report, the sweep files and the CLI.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sgeval.paper.published import PAPER_RESULTS, VIBRATIONS
from sgeval.runs.report import markdown_table

__all__ = ["markdown_table", "sweep_rows", "table5_markdown", "table9_markdown"]


def _num(x: Any, digits: int) -> str:
    if x is None:
        return "n/a"
    return f"{float(x):,.{digits}f}"


def table5_markdown(summary: Mapping[str, Any], paper: Mapping[str, Any] | None = None) -> str:
    """Table 5 side by side: per method and vibration, this run's mean +- std and the paper's.

    Args:
        summary: ``summary.json["table5"]``: method -> vibration -> {"mean", "std"}.
        paper: the paper's numbers in the same form (default
            :data:`~sgeval.paper.published.PAPER_RESULTS` ``["table5"]``).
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


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def sweep_paper_rows(
    sweep: Mapping[str, Any], paper: Mapping[str, Any] | None = None
) -> list[dict[str, Any]]:
    """Each grid point of a sweep against the paper: the gap and the claim columns.

    Table 5 (one row per grid point): ``gap_means`` and ``gap_stds``, the mean absolute
    difference from the paper over the 9 means and over the 9 stds (3 methods x 3
    vibrations; methods the sweep did not run are left out of the mean);
    ``medium_above_small``: whether the prototype and the proposed method both rate
    medium vibration above small (the paper: yes); ``proposed_std_below_prototype``:
    whether the proposed method's std in large vibration is below the prototype's (the
    paper: yes). Either claim is ``n/a`` when a method it needs was not run.

    Table 9 (one row per grid point and method): this run's and the paper's total-action
    mean and std and ``gap`` (this run's mean minus the paper's); and per grid point
    ``C3``: whether the proposed method's total has both a lower mean and a lower std
    than the prototype's (the paper: yes; :mod:`sgeval.paper.claims` has C1 and C2,
    which need the trials).

    Args:
        sweep: ``summary.json["sweep"]``.
        paper: the paper's numbers (default :data:`~sgeval.paper.published.PAPER_RESULTS`).
    """
    paper = PAPER_RESULTS if paper is None else paper
    ids = list(sweep["grid"])
    experiment = sweep["experiment"]
    ref = paper[experiment]
    rows: list[dict[str, Any]] = []
    for point in sweep["points"]:
        stats = point[experiment]
        head: dict[str, Any] = {"option_set": point["option_set"]}
        head.update({rid: point["readings"].get(rid, "") for rid in ids})
        if experiment == "table5":
            gaps: dict[str, list[float]] = {"mean": [], "std": []}
            for method, per_vib in stats.items():
                for vib in VIBRATIONS.values():
                    ours, theirs = per_vib.get(vib), ref.get(method, {}).get(vib)
                    if ours is None or theirs is None:
                        continue
                    for key in gaps:
                        gaps[key].append(abs(float(ours[key]) - float(theirs[key])))

            both = "prototype" in stats and "proposed" in stats
            medium_above = both and all(
                stats[m]["medium"]["mean"] > stats[m]["small"]["mean"]
                for m in ("prototype", "proposed")
            )
            std_below = both and (
                stats["proposed"]["large"]["std"] < stats["prototype"]["large"]["std"]
            )
            row = {
                **head,
                "gap_means": sum(gaps["mean"]) / len(gaps["mean"]) if gaps["mean"] else None,
                "gap_stds": sum(gaps["std"]) / len(gaps["std"]) if gaps["std"] else None,
                "medium_above_small": _yes(medium_above) if both else "n/a",
                "proposed_std_below_prototype": _yes(std_below) if both else "n/a",
            }
            rows.append(row)
            continue
        c3 = "n/a"
        if "prototype" in stats and "proposed" in stats:
            pro, prop = stats["prototype"], stats["proposed"]
            c3 = _yes(
                prop["total_actions_mean"] < pro["total_actions_mean"]
                and prop["total_actions_std"] < pro["total_actions_std"]
            )
        for method, s in stats.items():
            theirs = ref.get(method)
            rows.append(
                {
                    **head,
                    "method": method,
                    "total_mean": s["total_actions_mean"],
                    "total_std": s["total_actions_std"],
                    "paper_mean": None if theirs is None else theirs["total_actions_mean"],
                    "paper_std": None if theirs is None else theirs["total_actions_std"],
                    "gap": None
                    if theirs is None
                    else s["total_actions_mean"] - theirs["total_actions_mean"],
                    "C3": c3,
                }
            )
    return rows


__all__ += ["sweep_markdown", "sweep_paper_rows"]
