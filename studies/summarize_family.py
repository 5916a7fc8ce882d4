"""Summarise the pre-registered Table 9 family study (``studies/table9_family.sh``).

    python studies/summarize_family.py [OUT]        (default OUT=studies/table9_family)

Prints Markdown: per reading, the claim tests on every finished layout, how many
layouts each claim holds on and the verdict of the pre-registered rule; the
counterfactual arms against their baselines with their pre-registered rule; the
start-room share of visits after the switch (M1); the exact-engine check; the wall time
of each step. Folders whose units are not all finished are listed as pending.
"""

from __future__ import annotations

import sys
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from sgeval.envs.layouts import Layout

try:  # the current layout of the package
    from sgeval.paper import load_experiment
    from sgeval.paper.claims import CLAIMS, claims_by_option_set, claims_markdown
    from sgeval.paper.units import make_grid
    from sgeval.runs.report import markdown_table
    from sgeval.runs.store import read_unit
except ImportError:  # the study's pinned commit (2eb4b57), before the runs/paper split
    from sgeval.experiments import load_experiment  # type: ignore[no-redef]
    from sgeval.experiments.claims import (  # type: ignore[no-redef]
        CLAIMS,
        claims_by_option_set,
        claims_markdown,
    )
    from sgeval.experiments.store import read_unit  # type: ignore[no-redef]
    from sgeval.experiments.tables import markdown_table  # type: ignore[no-redef]
    from sgeval.experiments.units import make_grid  # type: ignore[no-redef]

READINGS = ("A14-per-action", "A12-weight-0.5", "literal")
LAYOUTS = (
    "default",
    "variant-never-wall",
    "variant-corridor-start",
    *(f"seed-{k}" for k in range(8)),
)
ARMS = ("baseline", "eps-0.1", "reset-q", "never-wall")
RECONVERGED = 30.0  # mean actions per trial over trials 701-800, pre-registered
VERDICT_CLAIMS = ("C1", "C2", "C3")  # the claims the verdict rule decides (C2a/C2b explain C2)


def verdict(claims: dict[str, Any], pending: list[str]) -> dict[str, str]:
    """The pre-registered verdict rule (docs/reproduction.md, "Verdict rule") per claim:
    *reproduced* if it holds on at least 9 of the 11 layouts and on ``default``; *not
    reproduced* if on at most 2; *layout-dependent* otherwise (the layouts named);
    *pending* while a layout is unfinished, saying so where the pending layouts can no
    longer change the verdict."""
    out = {}
    for k in VERDICT_CLAIMS:
        holds = [lay for lay in LAYOUTS if lay in claims and claims[lay][k] is True]
        # decided once no pending layout can change it (with none pending: the rule itself)
        if len(holds) >= 9 and "default" in holds:
            decided: str | None = "reproduced"
        elif len(holds) + len(pending) <= 2:
            decided = "not reproduced"
        else:
            decided = None
        if pending:
            so_far = f"pending ({len(holds)} of {len(claims)} finished layouts so far"
            tail = f"; {decided} whatever the {len(pending)} pending give)" if decided else ")"
            out[k] = so_far + tail
        elif decided:
            out[k] = f"{decided} ({len(holds)} of {len(LAYOUTS)})"
        else:
            out[k] = f"layout-dependent ({len(holds)} of {len(LAYOUTS)}: {', '.join(holds)})"
    return out


def _windows(actions: Any) -> tuple[float, float]:
    """W1 and W2: mean actions per trial over trials 301-400 and 701-800 (pre-registered)."""
    return float(actions[300:400].mean()), float(actions[700:800].mean())


def _load(folder: Path) -> Any | None:
    if not (folder / "summary.json").exists():
        return None
    return load_experiment(folder)


def _claims(result: Any) -> dict[str, Any]:
    base = result.config.base
    claims = claims_by_option_set(
        result.table("trials"),
        trials=base.trials,
        switch_after=base.switch_after,
        methods=base.methods,
    )
    return next(iter(claims.values()))


def partial_rows(folder: Path) -> list[list[Any]]:
    """One row per finished unit of an unfinished folder: W1 and W2 means and the total
    (read unchecked; the folder's own resume checks every unit again)."""
    rows = []
    for path in sorted((folder / "units").glob("*.npz")):
        result, _header = read_unit(path)
        acts = result.tables["trials"]["actions"]
        w1, w2 = _windows(acts)
        rows.append(
            [folder.name, result.method, result.seed, f"{w1:.1f}", f"{w2:.1f}", int(acts.sum())]
        )
    return rows


def reading_claims(out: Path, reading: str) -> tuple[dict[str, Any], list[str]]:
    """The claim tests of every finished layout of one reading (by layout), and the
    layouts not finished yet."""
    claims: dict[str, Any] = {}
    pending = []
    for layout in LAYOUTS:
        result = _load(out / "family" / reading / layout)
        if result is None:
            pending.append(layout)
        else:
            claims[layout] = _claims(result)
    return claims, pending


def family_section(out: Path) -> list[str]:
    lines = ["## The family: claim tests per layout", ""]
    for reading in READINGS:
        claims, pending = reading_claims(out, reading)
        lines += [f"### Reading `{reading}`", ""]
        if claims:
            lines += [claims_markdown(claims).replace("option sets", "layouts"), ""]
        lines += [f"Pending layouts: {', '.join(pending) or 'none'}.", ""]
        rule = verdict(claims, pending)
        lines += ["Verdicts under the pre-registered rule:", ""]
        lines += [f"- {k}: {v}" for k, v in rule.items()] + [""]
        partial = [r for lay in pending for r in partial_rows(out / "family" / reading / lay)]
        if partial:
            header = ["layout", "method", "seed", "W1 (301-400)", "W2 (701-800)", "total"]
            lines += ["Units finished in pending layouts:", "", markdown_table(header, partial), ""]
    return lines


def _start_room(layout: Layout) -> set[tuple[int, int]]:
    """The connected small-vibration cells around S (the calm start room)."""
    seen = {layout.start}
    todo = deque([layout.start])
    while todo:
        r, c = todo.popleft()
        for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            n = (r + dr, c + dc)
            if n not in seen and not layout.is_wall(n) and layout.vibration_at(n) == "s":
                seen.add(n)
                todo.append(n)
    return seen


def _runs(result: Any) -> dict[tuple[str, int], dict[str, float]]:
    """(method, seed) -> W2 mean actions and the start-room share of visits on layout b."""
    base = result.config.base
    layouts = make_grid(base).layouts
    room = {layouts[-1].index(c) for c in _start_room(layouts[-1])}
    trials = result.table("trials")
    snaps = result.table("snapshots")
    out = {}
    for method in base.methods:
        for seed in base.seed_list:
            sel = (trials["method"] == method) & (trials["seed"] == seed)
            acts = trials["actions"][sel][np.argsort(trials["trial"][sel])]
            _, w2 = _windows(acts)
            s = (snaps["method"] == method) & (snaps["seed"] == seed) & (snaps["trial"] > 401)
            visits = snaps["visits"][s]
            in_room = np.isin(snaps["state"][s], list(room))
            share = float(visits[in_room].sum() / max(visits.sum(), 1))
            out[(method, seed)] = {"w2": w2, "room": share}
    return out


def counterfactual_section(out: Path) -> list[str]:
    lines = ["## Counterfactuals: why agents do not re-converge", ""]
    for reading in ("A14-per-action", "A12-weight-0.5"):
        folders = {
            "baseline": out / "family" / reading / "default",
            "eps-0.1": out / "counterfactual" / reading / "eps-0.1",
            "reset-q": out / "counterfactual" / reading / "reset-q",
            "never-wall": out / "family" / reading / "variant-never-wall",
        }
        runs = {arm: (_load(f), f) for arm, f in folders.items()}
        lines += [f"### Reading `{reading}`", ""]
        if runs["baseline"][0] is None:
            lines += ["Baseline pending.", ""]
            continue
        base_runs = _runs(runs["baseline"][0])
        keys = [k for k in base_runs if k[0] in ("prototype", "proposed")]
        failing = [k for k in keys if base_runs[k]["w2"] > RECONVERGED]
        header = ["arm", *[f"{m} seed {s}" for m, s in keys], "re-converged / failing", "verdict"]
        rows = []
        for arm in ARMS:
            result = runs[arm][0]
            if result is None:
                rows.append([arm, *["pending"] * len(keys), "-", "-"])
                continue
            mine = _runs(result)
            cells = [
                f"{mine[k]['w2']:.1f} (room {mine[k]['room']:.2f})" if k in mine else "-"
                for k in keys
            ]
            fixed = sum(mine[k]["w2"] <= RECONVERGED for k in failing if k in mine)
            if arm == "baseline":
                verdict = "-"
            elif not failing:
                verdict = "no failing baseline run"
            elif 2 * fixed >= len(failing):
                verdict = "supported"
            elif fixed == 0:
                verdict = "refuted"
            else:
                verdict = "weak"
            rows.append([arm, *cells, f"{fixed} / {len(failing)}", verdict])
        lines += [
            "Mean actions per trial over trials 701-800 (<= 30: re-converged) and, in "
            "brackets, the share of visits after trial 401 spent in the calm start room.",
            "",
            markdown_table(header, rows),
            "",
        ]
    return lines


def exact_section(out: Path) -> list[str]:
    lines = ["## Exact-engine check", ""]
    exact = _load(out / "exact-check")
    fast = _load(out / "family" / "A14-per-action" / "default")
    if exact is None or fast is None:
        return [*lines, "Pending.", ""]
    rows = []
    for res_e in exact.results:
        label = ",".join(f"{k}={v}" for k, v in res_e.options)
        res_f = fast.result(res_e.method, res_e.seed, label)
        cells: list[Any] = [res_e.method, res_e.seed]
        for res in (res_f, res_e):
            acts = res.tables["trials"]["actions"]
            w1, w2 = _windows(acts)
            cells += [f"{w1:.1f} / {w2:.1f}", int(acts.sum())]
        rows.append(cells)
    header = ["method", "seed", "fast: W1 / W2", "total, fast", "exact: W1 / W2", "total, exact"]
    claims = {"fast": _claims(fast), "exact": _claims(exact)}
    return [
        *lines,
        markdown_table(header, rows),
        "",
        "Claim tests of layout `default` under `A14-per-action`, by engine:",
        "",
        claims_markdown(claims)
        .replace("option sets", "engines")
        .replace("| option set |", "| engine |"),
        "",
    ]


def _unit_walls(folders: list[Path]) -> list[float]:
    """The wall time each finished unit of ``folders`` recorded (``meta["wall_s"]``)."""
    walls = []
    for folder in folders:
        for path in sorted((folder / "units").glob("*.npz")):
            _result, header = read_unit(path)
            wall = header.get("meta", {}).get("wall_s")
            if isinstance(wall, int | float):
                walls.append(float(wall))
    return walls


def wall_section(out: Path) -> list[str]:
    """Per step of the study: units finished, the sum of their wall times (each unit runs
    on one core, so the sum is core-hours) and the median and longest unit."""
    steps = [
        (f"family, `{reading}`", sorted((out / "family" / reading).glob("*/")))
        for reading in READINGS
    ]
    steps += [
        ("counterfactual arms", sorted((out / "counterfactual").glob("*/*/"))),
        ("exact-engine check", [out / "exact-check"]),
    ]
    rows = []
    for label, folders in steps:
        walls = _unit_walls(folders)
        if walls:
            median = float(np.median(walls))
            rows.append(
                [
                    label,
                    len(walls),
                    f"{sum(walls) / 3600:.1f}",
                    f"{len(walls) * median / 3600:.1f}",
                    f"{median / 60:.1f}",
                    f"{max(walls) / 60:.1f}",
                ]
            )
    header = [
        "step",
        "units finished",
        "core-hours",
        "units x median, core-hours",
        "median unit, min",
        "longest unit, min",
    ]
    return [
        "## Wall time",
        "",
        "Each unit's own wall time (`meta.wall_s` of its unit file: from its start to its",
        "file written, on one core). A unit paused by SIGSTOP counts the pause, so the sum",
        "overstates the work; units x median does not.",
        "",
        markdown_table(header, rows) if rows else "No unit finished.",
        "",
    ]


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else Path("studies/table9_family")
    lines = [f"# Table 9 family study ({out})", ""]
    lines += family_section(out) + counterfactual_section(out) + exact_section(out)
    lines += wall_section(out)
    lines += [f"Claims: {', '.join(CLAIMS)} (see docs/reproduction.md)."]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
