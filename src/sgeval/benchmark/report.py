"""``report.md`` and plots of a benchmark run (matplotlib Figure objects, no pyplot state).

* ``bench_metrics.png``: one panel per metric, a bar per method at the mean over seeds
  with the 95% interval as an error bar, and the per-seed values as dots;
* ``bench_actions.png``: actions per episode (trial), mean over seeds, per method, with a
  trailing moving average (the layout switch marked on the vibration grid);
* ``report.md``: the table of every metric (mean and 95% CI), the settings, the
  per-method wall time and the provenance.

A MiniGrid folder gets a ``report.md`` only (:func:`write_minigrid_report`): its table,
the per-seed values, the pre-registered criterion, the cost and the provenance.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from sgeval.benchmark.config import METRIC_TEXT, METRICS, NoisyTVConfig, VibrationGridBenchConfig
from sgeval.benchmark.stats import BOOTSTRAP_RESAMPLES, METRIC_BOUNDS
from sgeval.runs import RunResult
from sgeval.runs.report import (
    actions_matrix,
    command_markdown,
    markdown_table,
    moving_average,
    new_figure,
    provenance_lines,
)
from sgeval.runs.store import atomic_write, save_figure

__all__ = [
    "METHOD_COLOURS",
    "CriterionPart",
    "criterion_verdict",
    "minigrid_criterion",
    "minigrid_markdown",
    "plot_actions_per_episode",
    "plot_metrics",
    "summary_markdown",
    "write_bench_report",
    "write_minigrid_report",
]

METHOD_COLOURS: dict[str, str] = {
    "none": "#7f7f7f",
    "count": "#8c564b",
    "icm": "#d62728",
    "rnd": "#ff7f0e",
    "sge-previous": "#9467bd",
    "sge-prototype": "#1f77b4",
    "sge-proposed": "#2ca02c",
}


def _fmt(x: float) -> str:
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    if abs(x) >= 10:
        return f"{x:.1f}"
    return f"{x:.3f}"


def _cell(s: Mapping[str, Any]) -> str:
    """``mean [lo, hi]`` of a summary cell (the mean alone when it has no interval)."""
    if "ci95" not in s:
        return _fmt(s["mean"])
    lo, hi = s["ci95"]
    return f"{_fmt(s['mean'])} [{_fmt(lo)}, {_fmt(hi)}]"


def summary_markdown(kind: str, table: Mapping[str, Any]) -> str:
    """One row per method, one column per metric: ``mean [lo, hi]`` (95% interval: the
    t-interval, or the bootstrap interval for the bounded metrics, as each cell's
    ``interval`` records; :mod:`sgeval.benchmark.stats`).

    Args:
        kind: ``"noisy_tv"`` or ``"vibration_grid"``.
        table: ``summary.json[kind]``.
    """
    names = [m for m in METRICS[kind] if all(m in per for per in table.values())]
    rows = []
    for method, per in table.items():
        row = [method]
        for name in names:
            row.append(_cell(per[name]))
        rows.append(row)
    return markdown_table(["method", *names], rows)


def plot_metrics(result: RunResult, path: Path) -> Path:
    """Bars (mean over seeds) with 95% interval error bars and the per-seed dots; each
    panel's y-axis is labelled with its metric and interval."""
    cfg = result.config
    table = result.summary[cfg.benchmark]
    names = METRICS[cfg.benchmark]
    methods = list(cfg.methods)
    fig, axes = new_figure(1, len(names), (3.0 * len(names), 3.6))
    x = np.arange(len(methods))
    for ax, name in zip(axes[0], names, strict=True):
        means = np.array([table[m][name]["mean"] for m in methods])
        ci = np.array([table[m][name]["ci95"] for m in methods])
        err = np.abs(np.vstack([means - ci[:, 0], ci[:, 1] - means]))
        colours = [METHOD_COLOURS.get(m, "#333333") for m in methods]
        ax.bar(x, means, color=colours, alpha=0.75)
        ax.errorbar(x, means, yerr=err, fmt="none", ecolor="k", capsize=3, lw=1)
        for i, m in enumerate(methods):
            vals = np.asarray(table[m][name]["per_seed"], dtype=np.float64)
            jitter = np.linspace(-0.2, 0.2, vals.shape[0]) if vals.shape[0] > 1 else [0.0]
            ax.plot(i + np.asarray(jitter), vals, ".", color="k", ms=3, alpha=0.6)
        ax.set_xticks(x, methods, rotation=60, ha="right", fontsize=8)
        ax.set_title(name, fontsize=9)
        kinds = {table[m][name].get("interval", "t") for m in methods}
        ax.set_ylabel(f"{name} (95% {'/'.join(sorted(kinds))} CI)", fontsize=8)
    fig.suptitle(
        f"{cfg.benchmark}: mean over {cfg.seeds} seeds, 95% interval "
        "(t; bootstrap for rates), dots = seeds",
        fontsize=10,
    )
    save_figure(fig, path, dpi=120)
    return path


def plot_actions_per_episode(result: RunResult, path: Path, *, window: int = 10) -> Path:
    """Actions per episode (trial), mean over seeds, raw (faint) and moving average."""
    cfg = result.config
    n = cfg.episodes_per_unit
    window = max(1, min(window, n))
    fig, axes = new_figure(1, 1, (10, 4))
    ax = axes[0, 0]
    episodes = np.arange(1, n + 1)
    for method in cfg.methods:
        mean = actions_matrix(result.results, method, cfg.seed_list).mean(axis=0)
        c = METHOD_COLOURS.get(method)
        ax.plot(episodes, mean, lw=0.5, alpha=0.3, color=c)
        ax.plot(episodes, moving_average(mean, window), lw=1.5, color=c, label=method)
    if isinstance(cfg, VibrationGridBenchConfig) and cfg.switch_after < cfg.trials:
        ax.axvline(cfg.switch_after + 0.5, color="k", ls="--", lw=1, label="layout switch")
    ax.set_xlim(1, max(n, 2))
    ax.set_ylim(0, cfg.max_steps * 1.05)
    ax.set_xlabel("episode" if cfg.benchmark == "noisy_tv" else "trial")
    ax.set_ylabel(f"actions (mean over {cfg.seeds} seeds)")
    ax.set_title(f"Actions per episode ({window}-episode moving average; faint: raw mean)")
    ax.legend(fontsize=8, loc="upper right", ncols=2)
    save_figure(fig, path, dpi=120)
    return path


def _wall_table(result: RunResult) -> str:
    rows = []
    for method in result.config.methods:
        mine = [r for r in result.results if r.method == method]
        total = float(np.sum([float(r.meta.get("wall_s", np.nan)) for r in mine]))
        acts = sum(int(r.tables["trials"]["actions"].sum()) for r in mine)
        rate = f"{acts / total:,.0f}" if total > 0 else "n/a"
        rows.append([method, f"{total:.1f}", f"{acts:,}", rate])
    return markdown_table(["method", "unit wall time, sum (s)", "actions", "actions/s"], rows)


def write_bench_report(result: RunResult, *, window: int = 10) -> dict[str, Path]:
    """Write ``report.md``, ``bench_metrics.png`` and ``bench_actions.png`` into the run folder.

    Returns:
        name -> path of every file written.
    """
    out = result.out_dir
    cfg = result.config
    files = {
        "metrics_png": plot_metrics(result, out / "bench_metrics.png"),
        "actions_png": plot_actions_per_episode(result, out / "bench_actions.png", window=window),
    }
    title = (
        "Noisy-TV benchmark (NoisyTVGrid)"
        if isinstance(cfg, NoisyTVConfig)
        else "Vibration-grid benchmark (Table 9's grid)"
    )
    weights = {m: cfg.weight_for(m) for m in cfg.methods}
    lines = [
        f"# {title}",
        "",
        command_markdown(out),
        "",
        f"Mean over seeds {list(cfg.seed_list)} with a 95% interval: the Student t-interval "
        "(`mean ± t(0.975, n-1) · s / √n`, `s` with ddof = 1) for counts, and for the rates "
        f"({', '.join(f'`{m}`' for m in METRIC_BOUNDS)}) a percentile bootstrap over seeds "
        f"({BOOTSTRAP_RESAMPLES:,} resamples), which stays inside [0, 1] but is narrower than "
        "95% with few seeds. Every method drives the same "
        "tabular Q-learning agent; reward = task + weight × intrinsic (see docs/benchmark.md).",
        "",
        summary_markdown(cfg.benchmark, result.summary[cfg.benchmark]),
        "",
        "Metrics:",
        "",
        *[f"- `{m}`: {METRIC_TEXT[m]}" for m in METRICS[cfg.benchmark]],
        "",
        "![metrics](bench_metrics.png)",
        "",
        "![actions per episode](bench_actions.png)",
        "",
    ]
    cost = [
        _wall_table(result),
        "",
        f"This call: {result.n_run} unit(s) run, {result.n_skipped} found finished, "
        f"{result.wall_time_s:.1f} s wall time.",
    ]
    files["report"] = _write_report(
        result, lines, cost, extra_settings=[f"- weight per method: {weights}"]
    )
    return files


def _write_report(
    result: RunResult, body: list[str], cost: list[str], *, extra_settings: Sequence[str] = ()
) -> Path:
    """``report.md`` of a run folder: ``body``, then the settings (the config's fields and
    ``extra_settings``), the cost and the provenance, written atomically."""
    out = result.out_dir
    lines = [
        *body,
        "## Settings",
        "",
        *[f"- `{k}` = `{v}`" for k, v in result.config.to_dict().items()],
        *extra_settings,
        "",
        "## Cost",
        "",
        *cost,
        "",
        "## Provenance",
        "",
        *provenance_lines(out),
    ]
    report = out / "report.md"
    atomic_write(report, ("\n".join(lines) + "\n").encode())
    return report


# --------------------------------------------------------------------------- MiniGrid


def minigrid_markdown(table: Mapping[str, Any], frames: int) -> str:
    """One row per (env, arm): ``success_rate`` and ``frames_to_threshold`` as
    ``mean [lo, hi]`` (95% Student t over seeds), and how many seeds reached the
    threshold within the budget ``frames`` (the others are censored at ``frames``).

    Args:
        table: ``summary.json["minigrid"]``.
        frames: the budget per unit.
    """
    rows = []
    for env_name, arms in table.items():
        for arm, cells in arms.items():
            per_seed = cells["frames_to_threshold"]["per_seed"]
            reached = sum(1 for v in per_seed if v < frames)
            rows.append(
                [
                    env_name,
                    arm,
                    _cell(cells["success_rate"]),
                    _cell(cells["frames_to_threshold"]),
                    f"{reached} / {len(per_seed)}",
                ]
            )
    return markdown_table(
        ["env", "arm", "success_rate", "frames_to_threshold", "seeds reaching it"], rows
    )


def _per_seed_markdown(table: Mapping[str, Any]) -> str:
    rows = []
    for env_name, arms in table.items():
        for arm, cells in arms.items():
            rows.append(
                [
                    env_name,
                    arm,
                    ", ".join(f"{v:.2f}" for v in cells["success_rate"]["per_seed"]),
                    ", ".join(f"{v:,.0f}" for v in cells["frames_to_threshold"]["per_seed"]),
                ]
            )
    return markdown_table(
        ["env", "arm", "success_rate per seed", "frames_to_threshold per seed"], rows
    )


class CriterionPart(NamedTuple):
    """One part of the pre-registered MiniGrid criterion."""

    text: str
    """What the part compares, with the intervals compared."""
    met: bool | None
    """Whether it holds; ``None`` when it cannot be decided (an arm or env missing, or
    one seed, so no interval)."""

    def markdown(self) -> str:
        """The part as one Markdown list item ending in its status."""
        status = "cannot be decided" if self.met is None else ("met" if self.met else "not met")
        return f"- {self.text}: {status}"


def minigrid_criterion(table: Mapping[str, Any]) -> list[CriterionPart]:
    """The pre-registered criterion of ``docs/benchmark.md`` ("What would count as SGE
    winning"), part by part.

    On ``doorkey-tv``, ``sge-proposed`` reaches the threshold in fewer frames than
    ``icm`` and ``rnd`` with non-overlapping 95% intervals; on ``doorkey`` it is not
    worse than ``none`` (intervals overlap, or it is better).  The criterion is met
    only when every part is (:func:`criterion_verdict`)."""

    def interval(env_name: str, arm: str) -> tuple[float, float] | None:
        cell = table.get(env_name, {}).get(arm, {}).get("frames_to_threshold", {})
        return (float(cell["ci95"][0]), float(cell["ci95"][1])) if "ci95" in cell else None

    def against(a: tuple[float, float], b: tuple[float, float]) -> str:
        return f"[{_fmt(a[0])}, {_fmt(a[1])}] against [{_fmt(b[0])}, {_fmt(b[1])}]"

    parts = []
    sge = interval("doorkey-tv", "sge-proposed")
    for rival in ("icm", "rnd"):
        other = interval("doorkey-tv", rival)
        if sge is None or other is None:
            parts.append(CriterionPart(f"doorkey-tv, sge-proposed faster than {rival}", None))
            continue
        parts.append(
            CriterionPart(
                f"doorkey-tv, sge-proposed faster than {rival} with non-overlapping "
                f"intervals ({against(sge, other)})",
                sge[1] < other[0],
            )
        )
    mine, base = interval("doorkey", "sge-proposed"), interval("doorkey", "none")
    if mine is None or base is None:
        parts.append(CriterionPart("doorkey, sge-proposed not worse than none", None))
    else:
        parts.append(
            CriterionPart(
                "doorkey, sge-proposed not worse than none (intervals overlap or it is "
                f"faster: {against(mine, base)})",
                mine[0] <= base[1],  # overlapping, or entirely below (fewer frames)
            )
        )
    return parts


def criterion_verdict(parts: Sequence[CriterionPart]) -> str:
    """``"met"`` when every part is met, else ``"not met"`` (an undecided part included)."""
    return "met" if parts and all(p.met is True for p in parts) else "not met"


def write_minigrid_report(result: RunResult) -> dict[str, Path]:
    """Write ``report.md`` into a MiniGrid run folder (the summary is the one
    :func:`~sgeval.benchmark.minigrid.summarize_minigrid` builds from the unit files).

    Returns:
        ``{"report": path}``.
    """
    out = result.out_dir
    cfg = result.config
    table = result.summary["minigrid"]
    seconds: dict[str, float] = {}
    for r in result.results:
        seconds[r.method] = seconds.get(r.method, 0.0) + float(r.meta.get("seconds", np.nan))
    cost = markdown_table(
        ["arm", "unit wall time, sum (s)"], [[arm, f"{secs:,.0f}"] for arm, secs in seconds.items()]
    )
    criterion = minigrid_criterion(table)
    lines = [
        "# MiniGrid benchmark: PPO with none, count, ICM, RND and SGE",
        "",
        command_markdown(out),
        "",
        f"Mean over seeds {list(cfg.seed_list)} with the 95% Student t-interval "
        "(`mean ± t(0.975, n-1) · s / √n`, `s` with ddof = 1; it can leave [0, 1] for the "
        f"success rate). `frames_to_threshold` is censored at the budget ({cfg.frames:,} "
        "frames) for a seed that never reaches the threshold, so its mean then understates "
        "the time. Metrics are computed from the episode ends stored in the unit files.",
        "",
        minigrid_markdown(table, cfg.frames),
        "",
        "Per seed:",
        "",
        _per_seed_markdown(table),
        "",
        f"## The pre-registered criterion: {criterion_verdict(criterion)}",
        "",
        *(part.markdown() for part in criterion),
        "",
    ]
    return {"report": _write_report(result, lines, [cost])}
