"""Table 9 diagnostics: what the Q-table does around the layout switch.

Three things are recorded by every Table 9 unit (:func:`sgeval.paper.units.run_unit`)
and drawn by :func:`plot_q_heatmaps` and :func:`plot_q_traces`:

* **Changed moves.** The switch from layout ``a`` to layout ``b`` closes some cells
  (free in ``a``, a wall in ``b``) and opens others (a wall in ``a``, free in ``b``).
  A *move into* a changed cell is a ``(state, action)`` pair whose state is free in
  both layouts and whose action leads into the cell in the layout where it is free.
  :func:`changed_moves` lists them; the unit traces their Q-values after every trial
  (table ``q_trace``). A move into an opened cell was a wall hit (task reward -10) all
  the time the agent was on ``a``; a move into a closed cell is one from then on.
* **Snapshots.** At the end of each snapshot trial (:func:`snapshot_trials`: by default
  the switch trial, the one after it, 50 after it and the last) the unit stores
  ``max_a Q`` of every cell and the number of visits to every cell *since the previous
  snapshot* (table ``snapshots``), so that the visits of trial 401 are those of that
  one trial and the visits of trial 800 those of trials 451-800.
* **Counterfactuals.** :class:`~sgeval.paper.config.Table9Config` fields change one
  thing at the switch: ``epsilon_after_switch`` (the exploration rate from the first
  trial on ``b``) and ``reset_changed_q`` (the Q-values of the changed moves set back to
  ``q_init``). :func:`apply_switch_counterfactuals` applies them.

Nothing here reads a random stream, so the diagnostics never change a unit's results.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from sgeval.envs.layouts import ACTION_DELTAS, Cell, Layout

if TYPE_CHECKING:
    from sgeval.agents import QLearningAgent

__all__ = [
    "ChangedMove",
    "apply_switch_counterfactuals",
    "changed_moves",
    "plot_q_heatmaps",
    "plot_q_traces",
    "snapshot_trials",
]

ACTION_NAMES = ("up", "right", "down", "left")  # the order of ACTION_DELTAS


@dataclass(frozen=True)
class ChangedMove:
    """One move into a cell that the switch changes.

    Attributes:
        kind: ``"closed"`` (the target is free in ``a``, a wall in ``b``) or ``"opened"``.
        target: the changed cell ``(row, col)``.
        source: the cell the move starts from; free in both layouts.
        action: the action index (see :data:`sgeval.envs.layouts.ACTION_DELTAS`).
        state: the flat state index of ``source``.
    """

    kind: str
    target: Cell
    source: Cell
    action: int
    state: int

    @property
    def label(self) -> str:
        """E.g. ``"opened r4c7 <- r4c6 right"``."""
        t, s = self.target, self.source
        return f"{self.kind} r{t[0]}c{t[1]} <- r{s[0]}c{s[1]} {ACTION_NAMES[self.action]}"


def changed_moves(a: Layout, b: Layout) -> list[ChangedMove]:
    """Every move into a cell that differs between ``a`` and ``b`` (closed first).

    Only moves from cells that are free in both layouts are listed: a move from a cell
    that is itself changed cannot be taken in one of the two layouts.

    Example:
        >>> from sgeval.envs.layouts import parse_layout
        >>> a = parse_layout(["#####", "#SsG#", "#sss#", "#####"])
        >>> b = parse_layout(["#####", "#S#G#", "#sss#", "#####"])
        >>> [m.label for m in changed_moves(a, b)]
        ['closed r1c2 <- r2c2 up', 'closed r1c2 <- r1c1 right', 'closed r1c2 <- r1c3 left']
    """
    if a.shape != b.shape:
        from sgeval.errors import ConfigError

        raise ConfigError(f"layouts a and b must have one shape, got {a.shape} and {b.shape}")
    moves: list[ChangedMove] = []
    for kind, free_in, wall_in in (("closed", a, b), ("opened", b, a)):
        rr, cc = np.nonzero(free_in.free_mask() & ~wall_in.free_mask())
        for target in sorted(zip(rr.tolist(), cc.tolist(), strict=True)):
            for action, (dr, dc) in enumerate(ACTION_DELTAS):
                source = (target[0] - dr, target[1] - dc)
                if a.is_wall(source) or b.is_wall(source):
                    continue
                moves.append(ChangedMove(kind, target, source, action, a.index(source)))
    return moves


def snapshot_trials(trials: int, switch_after: int | None) -> tuple[int, ...]:
    """The trials (1-based) at whose end a unit stores a Q / visit snapshot.

    With a switch after trial ``k``: ``k``, ``k + 1``, ``k + 50`` and ``trials`` (the
    paper's 400, 401, 450 and 800), those beyond ``trials`` dropped. Without a switch
    (``switch_after`` None or >= ``trials``): the last trial only.

    Example:
        >>> snapshot_trials(800, 400)
        (400, 401, 450, 800)
        >>> snapshot_trials(100, 50)
        (50, 51, 100)
    """
    if switch_after is None or switch_after >= trials:
        return (trials,)
    wanted = {switch_after, switch_after + 1, switch_after + 50, trials}
    return tuple(sorted(t for t in wanted if 1 <= t <= trials))


def apply_switch_counterfactuals(
    agent: QLearningAgent,
    moves: list[ChangedMove],
    *,
    epsilon_after_switch: float | None,
    reset_changed_q: bool,
) -> None:
    """Apply the counterfactual changes of a config at the switch (see the module doc)."""
    if epsilon_after_switch is not None:
        agent.epsilon = float(epsilon_after_switch)
    if reset_changed_q:
        for m in moves:
            agent.q[m.state, m.action] = agent.q_init


# -- figures ----------------------------------------------------------------------------
def _grid_values(values: NDArray[Any], layout: Layout) -> NDArray[np.float64]:
    grid = np.asarray(values, dtype=np.float64).reshape(layout.shape).copy()
    grid[~layout.free_mask()] = np.nan
    return grid


def plot_q_heatmaps(
    snapshots: dict[str, NDArray[Any]],
    layouts: tuple[Layout, Layout],
    *,
    methods: tuple[str, ...],
    seed: int,
    path: Path,
    switch_after: int,
) -> Path:
    """``max_a Q`` (top row of each method) and visits (bottom row) at each snapshot trial.

    Args:
        snapshots: the run's ``snapshots`` table (columns ``method``, ``seed``, ``trial``,
            ``state``, ``max_q``, ``visits``).
        layouts: ``(a, b)``; a snapshot at trial ``<= switch_after`` is drawn on ``a``.
        methods: the methods to draw, one pair of rows each.
        seed: which seed to draw.
        path: the PNG to write.
        switch_after: the switch trial.
    """
    from matplotlib.figure import Figure

    trials = sorted(set(snapshots["trial"].tolist()))
    fig = Figure(figsize=(2.6 * len(trials), 2.5 * 2 * len(methods)), layout="constrained")
    axes = fig.subplots(2 * len(methods), len(trials), squeeze=False)
    for mi, method in enumerate(methods):
        for ti, trial in enumerate(trials):
            sel = (
                (snapshots["method"] == method)
                & (snapshots["seed"] == seed)
                & (snapshots["trial"] == trial)
            )
            order = np.argsort(snapshots["state"][sel])
            layout = layouts[0] if trial <= switch_after else layouts[1]
            for row, (col, cmap, title) in enumerate(
                (("max_q", "viridis", "max Q"), ("visits", "magma", "visits"))
            ):
                ax = axes[2 * mi + row, ti]
                values = snapshots[col][sel][order]
                if col == "visits":
                    values = np.log10(1.0 + values)
                    title = "log10(1 + visits)"
                image = ax.imshow(_grid_values(values, layout), cmap=cmap)
                ax.plot(layout.start[1], layout.start[0], "ws", markersize=5)
                ax.plot(layout.goal[1], layout.goal[0], "w*", markersize=8)
                ax.set_xticks([])
                ax.set_yticks([])
                ax.set_title(f"{method}, trial {trial}: {title}", fontsize=8)
                fig.colorbar(image, ax=ax, shrink=0.8)
    fig.suptitle(f"Q-table around the switch (seed {seed}; S square, G star)", fontsize=10)
    from sgeval.runs.store import save_figure  # not at the top: store imports units

    save_figure(fig, path, dpi=100)
    return path


def plot_q_traces(
    q_trace: dict[str, NDArray[Any]],
    *,
    methods: tuple[str, ...],
    path: Path,
    switch_after: int,
) -> Path:
    """Q-value of each changed move per trial, mean over seeds, one panel per method."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0 * len(methods), 3.8), layout="constrained")
    axes = fig.subplots(1, len(methods), squeeze=False, sharey=True)
    for mi, method in enumerate(methods):
        ax = axes[0, mi]
        mine = q_trace["method"] == method
        for label in dict.fromkeys(q_trace["move"][mine].tolist()):
            sel = mine & (q_trace["move"] == label)
            trials = q_trace["trial"][sel]
            uniq = np.unique(trials)
            mean = np.array([q_trace["q"][sel][trials == t].mean() for t in uniq])
            style = "-" if label.startswith("opened") else "--"
            ax.plot(uniq, mean, style, linewidth=1, label=label)
        ax.axvline(switch_after + 0.5, color="k", linewidth=0.8)
        ax.set_title(method)
        ax.set_xlabel("trial")
        if mi == 0:
            ax.set_ylabel("Q(s, a), mean over seeds")
        ax.legend(fontsize=6, loc="lower right")
    fig.suptitle("Moves into the cells the switch changes (solid: opened, dashed: closed)")
    from sgeval.runs.store import save_figure  # not at the top: store imports units

    save_figure(fig, path, dpi=110)
    return path
