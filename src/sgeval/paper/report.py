"""Plots and ``report.md`` for a finished run (matplotlib, Agg, no pyplot state).

:func:`write_report` writes, into the run folder:

* Table 5 runs: ``fig09_prediction_error.png`` (the prediction error ``D`` per input,
  vibration zones shaded), ``fig10_evaluation.png`` (the averaged evaluation per input,
  one panel per method);
* Table 9 runs: ``fig12_actions_per_trial.png`` (actions per trial, mean over seeds,
  the layout switch marked, optional moving average), ``routes.png`` (each method's
  greedy route before and after the switch, drawn on the layouts);
* ``report.md``: the side-by-side tables versus the paper, the settings, the figures.

Figures are drawn with :class:`matplotlib.figure.Figure` directly, so importing this
module never changes the user's pyplot backend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_int
from sgeval.errors import ConfigError
from sgeval.paper.config import SweepConfig, Table5Config, Table9Config
from sgeval.paper.published import PAPER_RESULTS
from sgeval.paper.tables import (
    sweep_markdown,
    sweep_paper_rows,
    sweep_rows,
    table5_markdown,
    table9_markdown,
)
from sgeval.paper.units import make_grid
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
    "departures",
    "plot_actions_per_trial",
    "plot_evaluations",
    "plot_prediction_error",
    "plot_routes",
    "write_report",
]

ZONE_COLOURS = {"s": "#d9f0d3", "m": "#fee08b", "l": "#f4a582", "#": "#404040"}
ZONE_LABELS = {"s": "small vibration", "m": "medium vibration", "l": "large vibration"}


_C = TypeVar("_C", Table5Config, Table9Config)


def _need(result: RunResult, cls: type[_C]) -> _C:
    """The run's config if it is a ``cls``, else a ConfigError (wrong kind of run)."""
    cfg = result.config
    if not isinstance(cfg, cls):
        raise ConfigError(
            f"result must be a {cls.experiment} run for this plot, got a {result.experiment} run"
        )
    return cfg


def _shade_zones(ax: Any, zones: NDArray[np.str_], labelled: set[str]) -> None:
    """Shade runs of equal zone letters along the x axis (one unit per input)."""
    if zones.size == 0:
        return
    change = np.flatnonzero(zones[1:] != zones[:-1]) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [zones.size]))
    for a, b in zip(starts, ends, strict=True):
        z = str(zones[a])
        label = ZONE_LABELS.get(z) if z not in labelled else None
        labelled.add(z)
        ax.axvspan(a, b, color=ZONE_COLOURS.get(z, "#eeeeee"), alpha=0.6, lw=0, label=label)


def _first_seed_inputs(result: RunResult, method: str) -> dict[str, Any]:
    seed = min(r.seed for r in result.results if r.method == method)
    return result.result(method, seed).tables["inputs"]


def plot_prediction_error(result: RunResult, path: Path) -> Path:
    """Fig. 9: the signed prediction error ``D`` per input along the corridor (first seed).

    ``D`` does not depend on the method (same inputs, same predictor), so one panel.
    """
    cfg = _need(result, Table5Config)
    tab = _first_seed_inputs(result, cfg.methods[0])
    fig, axes = new_figure(1, 1, (10, 3.2))
    ax = axes[0, 0]
    _shade_zones(ax, tab["vibration"], set())
    ax.plot(
        np.arange(tab["D"].shape[0]) + 0.5, tab["D"], lw=0.5, color="#1f3b73", label="D = psi - f"
    )
    ax.set_xlim(0, tab["D"].shape[0])
    ax.set_xlabel("input number")
    ax.set_ylabel("prediction error D")
    ax.set_title(f"Prediction error per input (predictor {cfg.predictor!r}, seed {cfg.seed})")
    ax.legend(loc="upper left", fontsize=8, ncols=4)
    save_figure(fig, path, dpi=120)
    return path


def plot_evaluations(result: RunResult, path: Path) -> Path:
    """Fig. 10: the evaluation Table 5 averages (``E`` or ``EP``) per input, one panel each."""
    cfg = _need(result, Table5Config)
    fig, axes = new_figure(len(cfg.methods), 1, (10, 2.4 * len(cfg.methods)))
    for ax, method in zip(axes[:, 0], cfg.methods, strict=True):
        tab = _first_seed_inputs(result, method)
        values = tab[cfg.average]
        _shade_zones(ax, tab["vibration"], set() if ax is axes[0, 0] else set(ZONE_LABELS))
        ax.plot(
            np.arange(values.shape[0]) + 0.5, values, lw=0.5, color="#222222", label=cfg.average
        )
        ax.set_xlim(0, values.shape[0])
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel(cfg.average)
        ax.set_title(f"{method}: evaluation {cfg.average} per input", fontsize=10)
    axes[0, 0].legend(loc="lower left", fontsize=8, ncols=4)
    axes[-1, 0].set_xlabel("input number")
    save_figure(fig, path, dpi=120)
    return path


def _actions_matrix(result: RunResult, method: str) -> NDArray[np.float64]:
    cfg = _need(result, Table9Config)
    return actions_matrix(result.results, method, cfg.seed_list)


def plot_actions_per_trial(result: RunResult, path: Path, *, window: int = 10) -> Path:
    """Fig. 12: actions per trial, mean over seeds, per method; the switch marked.

    Args:
        result: a Table 9 run.
        path: the PNG to write.
        window: trailing moving-average window in trials (1 draws the raw means only).
    """
    cfg = _need(result, Table9Config)
    window = check_int("window", window, minimum=1)
    fig, axes = new_figure(1, 1, (10, 4))
    ax = axes[0, 0]
    trials = np.arange(1, cfg.trials + 1)
    colours = {"previous": "#d62728", "prototype": "#1f77b4", "proposed": "#2ca02c"}
    for method in cfg.methods:
        mean = _actions_matrix(result, method).mean(axis=0)
        c = colours.get(method)
        if window > 1:
            ax.plot(trials, mean, lw=0.5, alpha=0.3, color=c)
            ax.plot(
                trials,
                moving_average(mean, window),
                lw=1.5,
                color=c,
                label=f"{method} ({window}-trial mean)",
            )
        else:
            ax.plot(trials, mean, lw=1.0, color=c, label=method)
    if cfg.switch_after < cfg.trials:
        ax.axvline(
            cfg.switch_after + 0.5,
            color="k",
            ls="--",
            lw=1,
            label=f"layout switch after trial {cfg.switch_after}",
        )
    shortest = {lay.shortest_path_length for lay in make_grid(cfg).layouts}
    for n in sorted(shortest):
        ax.axhline(n, color="grey", ls=":", lw=1)
    ax.set_xlim(1, cfg.trials)
    ax.set_ylim(0, cfg.max_steps * 1.05)
    ax.set_xlabel("trial")
    ax.set_ylabel(f"actions (mean over {cfg.seeds} seed(s))")
    ax.set_title(f"Actions per trial (dotted: shortest route {sorted(shortest)})")
    ax.legend(fontsize=8, loc="upper right")
    save_figure(fig, path, dpi=120)
    return path


def plot_routes(result: RunResult, path: Path) -> Path:
    """Each method's greedy route (first seed) at the switch and at the end, on the layouts,
    with a legend of the zone colours, the route, S and G."""
    cfg = _need(result, Table9Config)
    layouts = make_grid(cfg).layouts
    seed = cfg.seed_list[0]
    keys = ["switch", "end"]
    fig, axes = new_figure(len(cfg.methods), 2, (8, 3.6 * len(cfg.methods)))
    codes = {"#": 0, "s": 1, "m": 2, "l": 3}
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap([ZONE_COLOURS[k] for k in ("#", "s", "m", "l")])
    for row, method in enumerate(cfg.methods):
        routes = result.result(method, seed).meta["routes"]
        for col, key in enumerate(keys):
            ax = axes[row, col]
            route = routes.get(key)
            if route is None:
                ax.set_axis_off()
                ax.set_title(f"{method}: no layout switch", fontsize=9)
                continue
            lay = layouts[route["layout_index"]]
            img = np.vectorize(codes.get)(lay.vibration)
            ax.imshow(img, cmap=cmap, vmin=0, vmax=3, interpolation="nearest")
            cells = np.asarray(route["cells"], dtype=np.float64)
            ax.plot(cells[:, 1], cells[:, 0], color="#1f3b73", lw=2)
            ax.plot(*lay.start[::-1], marker="o", color="k")
            ax.plot(*lay.goal[::-1], marker="*", color="k", ms=12)
            status = "reaches G" if route["reached_goal"] else "does not reach G"
            ax.set_title(
                f"{method}, after trial {route['trial']} (layout {lay.name}):\n"
                f"{len(cells) - 1} greedy actions, {status}",
                fontsize=9,
            )
            ax.set_xticks([])
            ax.set_yticks([])
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    zone_names = {
        "#": "wall",
        "s": "small vibration",
        "m": "medium vibration",
        "l": "large vibration",
    }
    handles: list[Any] = [Patch(color=ZONE_COLOURS[k], label=v) for k, v in zone_names.items()]
    handles += [
        Line2D([], [], color="#1f3b73", lw=2, label="greedy route"),
        Line2D([], [], color="k", marker="o", ls="", label="start S"),
        Line2D([], [], color="k", marker="*", ms=10, ls="", label="goal G"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    save_figure(fig, path, dpi=120)
    return path


REPRODUCTION_DOC = "docs/reproduction.md"
"""Where the verdicts on the paper's claims are argued (in the sgeval repository)."""

#: Fields that choose what is run, not how: never flagged as departures from the paper.
_NOT_SETTINGS = {"methods", "seed", "seeds", "seed0", "record_actions"}
_QUICK_NOTE = (
    "This run has {trials} trials (the quick preset has 100): too few to show the "
    "paper's convergence (the paper: 800 trials, the switch after 400). Use it to check "
    "that things run, not to judge the claims."
)


def departures(cfg: Table5Config | Table9Config) -> list[str]:
    """The settings of ``cfg`` that differ from the paper's (its config class's defaults).

    Example:
        >>> departures(Table9Config(trials=100, predictor="last"))
        ['predictor = last (the paper: svr)', 'trials = 100 (the paper: 800)']
    """
    paper = type(cfg)().to_dict()
    mine = cfg.to_dict()
    out = []
    for key in sorted(mine):
        if key in _NOT_SETTINGS or mine[key] == paper[key]:
            continue
        if key in ("layouts", "layout"):
            out.append(f"{key}: not the default layout(s)")
        elif key == "readings":
            readings = ", ".join(f"{k}={v}" for k, v in mine[key].items())
            out.append(f"register readings {readings} (the paper as we read it: the defaults)")
        else:
            out.append(f"{key} = {mine[key]} (the paper: {paper[key]})")
    return out


def _verdict(result: RunResult) -> str:
    cfg = result.config
    if isinstance(cfg, Table5Config):
        paper = PAPER_RESULTS["table5"]
        ours = result.summary["table5"]
        gaps = [
            abs(ours[m][v][k] - paper[m][v][k])
            for m in cfg.methods
            for v in paper[m]
            if v in ours.get(m, {})
            for k in ("mean", "std")
        ]
        worst = max(gaps) if gaps else float("nan")
        word = "matches" if gaps and worst <= 0.01 else "does not reproduce"
        return f"this run {word} the paper's Table 5 (largest gap of a mean or std: {worst:.4f})."
    if isinstance(cfg, Table9Config):
        from sgeval.paper.claims import claims_by_option_set

        c = claims_by_option_set(
            result.table("trials"),
            trials=cfg.trials,
            switch_after=cfg.switch_after,
            methods=cfg.methods,
        )["base"]
        held = [k for k in ("C1", "C2", "C3") if c[k] is True]
        failed = [k for k in ("C1", "C2", "C3") if c[k] is False]
        tail = " (too few trials to judge)" if cfg.trials < 800 else ""
        return (
            f"of the paper's Table 9 claims, {', '.join(held) or 'none'} held and "
            f"{', '.join(failed) or 'none'} failed in this run{tail}."
        )
    return "a sweep: each grid point is compared with the paper below."


def _header_lines(result: RunResult) -> list[str]:
    """Preset, command, one-line verdict and the departures from the paper."""
    cfg = result.config
    base = cfg.base if isinstance(cfg, SweepConfig) else cfg
    assert isinstance(base, Table5Config | Table9Config)
    preset = (
        "literal (every register entry at its default)"
        if not base.readings
        else ("literal plus " + ", ".join(f"{k}={v}" for k, v in base.readings.items()))
    )
    lines = [
        f"- Readings: {preset}.",
        f"- {command_markdown(result.out_dir)}",
        f"- **Verdict:** {_verdict(result)} The verdict on each of the paper's claims, "
        f"with its evidence, is in `{REPRODUCTION_DOC}` of the sgeval repository.",
    ]
    if isinstance(base, Table9Config) and base.trials < 800:
        lines += ["", _QUICK_NOTE.format(trials=base.trials)]
    flagged = departures(base)
    if flagged:
        lines += ["", "> **Departs from the paper:** " + "; ".join(flagged) + "."]
    return lines


def _settings_lines(cfg: Table5Config | Table9Config) -> list[str]:
    d = cfg.to_dict()
    skip = {"layouts", "layout"} if d.get("layouts") or d.get("layout") else set()
    return [f"- `{k}` = `{v}`" for k, v in d.items() if k not in skip]


def write_report(result: RunResult, *, moving_average_window: int = 10) -> dict[str, Path]:
    """Write the plots and ``report.md`` of a run into its folder.

    Args:
        result: what :func:`~sgeval.paper.run_experiment` or
            :func:`~sgeval.paper.load_experiment` returned.
        moving_average_window: the Fig. 12 moving-average window in trials.

    Returns:
        name -> path of every file written.
    """
    out = result.out_dir
    cfg = result.config
    files: dict[str, Path] = {}
    lines: list[str] = []
    heading = _header_lines(result)
    if isinstance(cfg, Table5Config):
        files["fig09"] = plot_prediction_error(result, out / "fig09_prediction_error.png")
        files["fig10"] = plot_evaluations(result, out / "fig10_evaluation.png")
        lines += [
            "# Table 5 reproduction: evaluation per vibration type (1D corridor)",
            "",
            f"Mean ± standard deviation of `{cfg.average}` over every input of the actions "
            f"ending in each vibration zone (std over inputs, ddof = 0), seeds "
            f"{list(cfg.seed_list)}; the paper's Table 5 beside it.",
            "",
            table5_markdown(result.summary["table5"], PAPER_RESULTS["table5"]),
            "",
            "![Fig. 9 equivalent](fig09_prediction_error.png)",
            "",
            "![Fig. 10 equivalent](fig10_evaluation.png)",
        ]
    elif isinstance(cfg, Table9Config):
        files["fig12"] = plot_actions_per_trial(
            result, out / "fig12_actions_per_trial.png", window=moving_average_window
        )
        files["routes"] = plot_routes(result, out / "routes.png")
        files.update(_diagnostic_figures(result, cfg))
        lines += [
            "# Table 9 reproduction: total actions over the trials (2D dynamic grid)",
            "",
            f"Total actions over {cfg.trials} trials (layout switch after trial "
            f"{cfg.switch_after}), mean ± standard deviation over seeds {list(cfg.seed_list)} "
            f"(ddof = 1). The paper: 800 trials, switch after 400, 5 repetitions; floor "
            f"800 x 19 = 15,200, ceiling 80,000. This run's ceiling is {cfg.ceiling:,}.",
            "",
            table9_markdown(result.summary["table9"], PAPER_RESULTS["table9"], trials=cfg.trials),
            "",
            _phase_table(result),
            "",
            "![Fig. 12 equivalent](fig12_actions_per_trial.png)",
            "",
            "![Greedy routes](routes.png)",
        ]
        lines += ["", "## Claim tests (pre-registered)", "", _claims_section(result, cfg)]
        if "q_heatmaps" in files:
            lines += [
                "",
                "## Around the switch",
                "",
                "max Q and visits per cell at the snapshot trials (visits since the previous "
                "snapshot), first seed; and the Q-values of the moves into the cells the "
                "switch changes, mean over seeds (`sgeval.paper.diagnostics`).",
                "",
                "![Q heatmaps](q_heatmaps.png)",
                "",
                "![Q of the changed moves](q_traces.png)",
            ]
    else:
        lines += [
            f"# Sweep over {cfg.experiment}",
            "",
            sweep_markdown(sweep_rows(result.summary["sweep"])),
            "",
            "## Against the paper",
            "",
            "Gaps and the paper's claims per grid point (`sgeval.paper.tables."
            "sweep_paper_rows`; for Table 5 the gap is the mean absolute difference over "
            "the 9 means and over the 9 stds).",
            "",
            sweep_markdown(sweep_paper_rows(result.summary["sweep"])),
        ]
        base = cfg.base
        if isinstance(base, Table9Config):
            lines += ["", "## Claim tests (pre-registered)", "", _claims_section(result, base)]
    lines[1:1] = ["", *heading]
    if not isinstance(cfg, SweepConfig):
        lines += ["", "## Settings", "", *_settings_lines(cfg)]
    lines += ["", "## Provenance", "", *provenance_lines(result.out_dir)]
    lines += [
        f"Units: {len(result.units)} ({result.n_skipped} found finished, {result.n_run} run)."
    ]
    path = out / "report.md"
    atomic_write(path, ("\n".join(lines) + "\n").encode())
    files["report"] = path
    return files


def _claims_section(result: RunResult, cfg: Table9Config) -> str:
    """The claim tests of :mod:`sgeval.paper.claims`, one row per option set."""
    from sgeval.paper.claims import claims_by_option_set, claims_markdown

    claims = claims_by_option_set(
        result.table("trials"),
        trials=cfg.trials,
        switch_after=cfg.switch_after,
        methods=cfg.methods,
    )
    return (
        "W1 and W2 are the last quarter of the trials on each layout (the paper's protocol: "
        "trials 301-400 and 701-800); C1: previous >= 90 in both; C2a/C2b: prototype and "
        "proposed <= 30 in W1/W2; C3: proposed total lower in mean and std than "
        "prototype's. See `docs/reproduction.md` for the pre-registration.\n\n"
        + claims_markdown(claims)
    )


def _diagnostic_figures(result: RunResult, cfg: Table9Config) -> dict[str, Path]:
    """The figures of :mod:`sgeval.paper.diagnostics`, when the units recorded them."""
    from sgeval.paper import diagnostics

    if not all("snapshots" in r.tables for r in result.results):
        return {}  # a run folder written before the diagnostics existed
    layouts = make_grid(cfg).layouts
    pair = (layouts[0], layouts[-1])
    out = result.out_dir
    return {
        "q_heatmaps": diagnostics.plot_q_heatmaps(
            result.table("snapshots"),
            pair,
            methods=cfg.methods,
            seed=cfg.seed_list[0],
            path=out / "q_heatmaps.png",
            switch_after=cfg.switch_after,
        ),
        "q_traces": diagnostics.plot_q_traces(
            result.table("q_trace"),
            methods=cfg.methods,
            path=out / "q_traces.png",
            switch_after=cfg.switch_after,
        ),
    }


def _phase_table(result: RunResult) -> str:
    """Mean actions per trial and goal rate in the last 10% of each layout phase."""

    cfg = _need(result, Table9Config)
    phases = [(1, min(cfg.switch_after, cfg.trials))]
    if cfg.switch_after < cfg.trials:
        phases.append((cfg.switch_after + 1, cfg.trials))
    header = ["method"]
    for a, b in phases:
        n = max((b - a + 1) // 10, 1)
        header += [f"actions/trial, trials {b - n + 1}-{b}", f"goal rate, trials {b - n + 1}-{b}"]
    rows = []
    for method in cfg.methods:
        acts = _actions_matrix(result, method)
        goals = np.asarray(
            [result.result(method, s).tables["trials"]["reached_goal"] for s in cfg.seed_list],
            dtype=np.float64,
        )
        row: list[Any] = [method]
        for a, b in phases:
            n = max((b - a + 1) // 10, 1)
            row += [f"{acts[:, b - n : b].mean():.1f}", f"{goals[:, b - n : b].mean():.2f}"]
        rows.append(row)
    return markdown_table(header, rows)
