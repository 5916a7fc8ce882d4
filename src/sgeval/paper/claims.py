"""The paper's Table 9 claims as tests on a run's trials (pre-registered in
``docs/reproduction.md``, "Pre-registration: Table 9 over a family of layouts").

For one group of units (one option set of a sweep, or a whole Table 9 run), with
``W1`` the last quarter of the trials on the first layout and ``W2`` the last quarter
of the trials on the second (trials 301-400 and 701-800 in the paper's protocol), and
"the mean over a window" the mean of the actions per trial over the window's trials
and all seeds:

* **C1**, the previous method never converges: its mean is >= :data:`NEVER_CONVERGED`
  over ``W1`` and over ``W2``;
* **C2a / C2b**, the prototype and the proposed method converge before / after the
  switch: each has a mean <= :data:`CONVERGED` over ``W1`` / over ``W2``;
* **C2**: C2a and C2b;
* **C3**, the proposed method does better than the prototype: the mean over seeds of its
  total actions is lower *and* so is the standard deviation (ddof = 1).

A test whose methods are not all in the run is ``None``; so is C3 with a single seed,
and so are C1, C2b and C2 without a switch.
The thresholds assume the paper's 100 actions per trial.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sgeval.errors import ConfigError

__all__ = [
    "CLAIMS",
    "CONVERGED",
    "NEVER_CONVERGED",
    "claim_tests",
    "claim_windows",
    "claims_by_option_set",
]

NEVER_CONVERGED = 90.0
"""C1's threshold: mean actions per trial at or above this means "never converged"."""
CONVERGED = 30.0
"""C2's threshold: mean actions per trial at or below this means "converged"."""
CLAIMS = ("C1", "C2a", "C2b", "C2", "C3")


def claim_windows(trials: int, switch_after: int) -> tuple[tuple[int, int], ...]:
    """The 1-based, inclusive trial windows ``W1`` (and ``W2`` when there is a switch).

    Example:
        >>> claim_windows(800, 400)
        ((301, 400), (701, 800))
        >>> claim_windows(100, 100)
        ((76, 100),)
    """
    phases = [(1, min(switch_after, trials))]
    if switch_after < trials:
        phases.append((switch_after + 1, trials))
    return tuple((b - max((b - a + 1) // 4, 1) + 1, b) for a, b in phases)


def claim_tests(
    actions: Mapping[str, NDArray[Any]], *, trials: int, switch_after: int
) -> dict[str, Any]:
    """Evaluate the claims on one group of units.

    Args:
        actions: method -> array ``(seeds, trials)`` of actions per trial.
        trials: trials per run.
        switch_after: trials on the first layout.

    Returns:
        ``{"windows": {method: [mean over W1, mean over W2]}, "totals": {method:
        {"mean", "std"}}, "C1": bool | None, ..., "C3": bool | None}``.

    Example:
        >>> import numpy as np
        >>> acts = {"previous": np.full((2, 8), 100), "prototype": np.full((2, 8), 20),
        ...         "proposed": np.array([[20] * 8, [19] * 8])}
        >>> out = claim_tests(acts, trials=8, switch_after=4)
        >>> out["C1"], out["C2"], out["C3"]
        (True, True, False)
    """
    windows = claim_windows(trials, switch_after)
    win: dict[str, list[float]] = {}
    totals: dict[str, dict[str, float | None]] = {}
    for method, arr in actions.items():
        a = np.asarray(arr, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != trials or a.shape[0] < 1:
            raise ConfigError(
                f"actions[{method!r}] must have shape (seeds, {trials}), got {a.shape}"
            )
        win[method] = [float(a[:, lo - 1 : hi].mean()) for lo, hi in windows]
        tot = a.sum(axis=1)
        totals[method] = {
            "mean": float(tot.mean()),
            "std": float(tot.std(ddof=1)) if len(tot) > 1 else None,
        }
    two = len(windows) == 2
    out: dict[str, Any] = {"windows": win, "totals": totals}
    out.update(dict.fromkeys(CLAIMS))
    if "previous" in win and two:
        out["C1"] = all(w >= NEVER_CONVERGED for w in win["previous"])
    pair = ("prototype", "proposed")
    if all(m in win for m in pair):
        out["C2a"] = all(win[m][0] <= CONVERGED for m in pair)
        if two:
            out["C2b"] = all(win[m][1] <= CONVERGED for m in pair)
            out["C2"] = out["C2a"] and out["C2b"]
        mp, mq = totals["proposed"]["mean"], totals["prototype"]["mean"]
        sp, sq = totals["proposed"]["std"], totals["prototype"]["std"]
        if mp is not None and mq is not None and sp is not None and sq is not None:
            out["C3"] = bool(mp < mq and sp < sq)
    return out


def claims_by_option_set(
    trials_table: Mapping[str, NDArray[Any]],
    *,
    trials: int,
    switch_after: int,
    methods: Sequence[str],
) -> dict[str, dict[str, Any]]:
    """:func:`claim_tests` for each option set of a run's ``trials`` table.

    Args:
        trials_table: the run's concatenated ``trials`` table (columns ``option_set``,
            ``method``, ``seed``, ``trial``, ``actions``), e.g. ``result.table("trials")``.
        trials, switch_after: the protocol.
        methods: the methods to include.
    """
    out: dict[str, dict[str, Any]] = {}
    labels = trials_table["option_set"]
    for label in dict.fromkeys(labels.tolist()):
        actions: dict[str, NDArray[Any]] = {}
        for method in methods:
            sel = (labels == label) & (trials_table["method"] == method)
            seeds = sorted(set(trials_table["seed"][sel].tolist()))
            if not seeds:
                continue
            rows = []
            for s in seeds:
                one = sel & (trials_table["seed"] == s)
                order = np.argsort(trials_table["trial"][one])
                rows.append(trials_table["actions"][one][order])
            actions[method] = np.vstack(rows)
        out[str(label)] = claim_tests(actions, trials=trials, switch_after=switch_after)
    return out


def _yes(value: bool | None) -> str:
    return "-" if value is None else ("yes" if value else "no")


def claims_markdown(claims: Mapping[str, Mapping[str, Any]]) -> str:
    """A markdown table of :func:`claims_by_option_set`'s output, one row per option set,
    then one line per claim: on how many option sets it holds."""
    from sgeval.runs.report import markdown_table

    methods = [
        m
        for m in ("previous", "prototype", "proposed")
        if any(m in c["windows"] for c in claims.values())
    ]
    header = ["option set"]
    header += [f"{m}: W1 / W2 actions per trial" for m in methods]
    header += [f"{m}: total, mean ± std" for m in methods]
    header += list(CLAIMS)
    rows = []
    for label, c in claims.items():
        row: list[Any] = [label]
        for m in methods:
            w = c["windows"].get(m)
            row.append("-" if w is None else " / ".join(f"{x:.1f}" for x in w))
        for m in methods:
            t = c["totals"].get(m)
            if t is None:
                row.append("-")
            else:
                std = "-" if t["std"] is None else f"{t['std']:,.0f}"
                row.append(f"{t['mean']:,.0f} ± {std}")
        row += [_yes(c[k]) for k in CLAIMS]
        rows.append(row)
    counts = []
    for k in CLAIMS:
        known = [c[k] for c in claims.values() if c[k] is not None]
        counts.append(f"- {k} holds on {sum(known)} of {len(known)} option sets.")
    return markdown_table(header, rows) + "\n\n" + "\n".join(counts)
