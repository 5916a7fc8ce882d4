"""VibrationGrid: the paper's two-dimensional dynamic environment (Section 4.2)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Unpack

import numpy as np
from gymnasium import spaces

from sgeval._validation import check_int
from sgeval.envs._base import GridOptions, GridSensorEnv, check_reset_options, check_reset_seed
from sgeval.envs.layouts import (
    GRID_CHARS,
    GRID_LAYOUT_A,
    GRID_LAYOUT_B,
    Layout,
    as_layout,
)
from sgeval.errors import ConfigError, describe

__all__ = ["VibrationGrid", "parse_layout_list"]


def parse_layout_list(layouts: Any, *, allowed: str = GRID_CHARS) -> tuple[Layout, ...]:
    """Validate a ``layouts`` argument: a non-empty sequence of layouts of one shape.

    Each item may be a :class:`Layout`, a list of row strings or a multi-line string;
    items are named ``layouts[i]`` in messages (a Layout keeps its own name too).
    """
    if isinstance(layouts, str | Layout) or not isinstance(layouts, Sequence):
        raise ConfigError(
            f"layouts must be a list of layouts (each a list of row strings), got "
            f"{describe(layouts)}; wrap a single layout in a list"
        )
    if len(layouts) == 0:
        raise ConfigError("layouts must hold at least one layout, got an empty sequence")
    if all(isinstance(item, str) and "\n" not in item for item in layouts):
        raise ConfigError(
            "layouts looks like a single layout (a list of row strings); pass a list of "
            "layouts, e.g. layouts=[rows]"
        )
    out: list[Layout] = []
    for i, item in enumerate(layouts):
        lay = as_layout(item, name=f"layouts[{i}]", allowed=allowed)
        if out and lay.shape != out[0].shape:
            label = f"layouts[{i}]" + ("" if lay.name == f"layouts[{i}]" else f" ({lay.name!r})")
            raise ConfigError(
                f"{label} has shape {lay.shape}, expected {out[0].shape} "
                f"(the shape of layouts[0]): all layouts share one observation space"
            )
        out.append(lay)
    return tuple(out)


class VibrationGrid(GridSensorEnv[np.int64]):
    """A walled grid with small/medium/large vibration zones whose layout changes.

    Trials are counted: every ``reset()`` starts a new trial (1-based). Trial ``k``
    uses ``layouts[min((k - 1) // switch_after, len(layouts) - 1)]``, so with the
    defaults layout "a" serves trials 1-400 and layout "b" trials 401 onwards.

    Each action moves one cell; moving into a wall (or off the grid) leaves the agent
    where it was. The sensor inputs of the cell where the action ends (paper Eq. 19)
    come in ``info["sensor"]``. A trial terminates on reaching ``G`` and is truncated
    after ``max_steps`` actions.

    Args:
        layouts: the layouts, all of one shape (default ``[GRID_LAYOUT_A, GRID_LAYOUT_B]``).
        switch_after: trials per layout before moving to the next (default 400).
        goal_reward: reward of the action that reaches ``G`` (default 2.0, Table 6).
        step_reward: reward of an ordinary action (default -1.0, Table 6).
        wall_reward: reward of a wall hit (default -10.0, Table 6).
        reward_mode: ``"replace"`` (default: an action earns exactly one of the three
            rewards) or ``"add"`` (``step_reward`` plus the goal or wall bonus).
        max_steps: actions per trial before truncation (default 100).
        n_inputs: sensor inputs per action (default 100).
        amplitudes: overrides of ``{"s": 0.5, "m": 2.5, "l": 9.5}``.
        signal: ``"iid"`` (default) or ``"per_action"``; ambiguity A14.
        period: waveform period in inputs for ``signal="per_action"`` (default 25).
        render_mode: None, ``"ansi"`` (text) or ``"rgb_array"`` (a uint8 image).

    Spaces:
        action: ``Discrete(4)``: 0 up, 1 right, 2 down, 3 left.
        observation: ``Discrete(height * width)``, the cell's index ``row * width + col``.

    Info (reset and step): ``sensor`` float64 ``(n_inputs,)``, ``vibration``, ``cell``
    ``(row, col)``, ``trial``, ``layout_index``, ``steps``, ``wall_hit``.

    Trial counter: ``reset()`` starts trial ``trial + 1``; ``reset(seed=s)`` starts a new
    experiment at trial 1 (seed once, at the start, as Gymnasium recommends: seeding
    every trial would keep the counter at 1 and the layout would never change);
    ``reset(options={"trial": k})`` (with or without a seed) starts trial ``k``, to
    resume an experiment; the counter goes on from there. :attr:`trial` is the current
    trial (0 before the first reset).
    """

    def __init__(
        self,
        layouts: Any = None,
        *,
        switch_after: int = 400,
        **options: Unpack[GridOptions],
    ) -> None:
        if layouts is None:
            layouts = [
                as_layout(GRID_LAYOUT_A, name="a"),
                as_layout(GRID_LAYOUT_B, name="b"),
            ]
        self.layouts = parse_layout_list(layouts)
        self.switch_after = check_int("switch_after", switch_after, minimum=1)
        super().__init__(**options)
        height, width = self.layouts[0].shape
        self.observation_space = spaces.Discrete(height * width)
        self.trial = 0
        self.layout_index = 0
        self._layout = self.layouts[0]

    def layout_for_trial(self, trial: int) -> int:
        """Index into :attr:`layouts` of the layout used in (1-based) trial ``trial``."""
        trial = check_int("trial", trial, minimum=1)
        return min((trial - 1) // self.switch_after, len(self.layouts) - 1)

    def _info(self, wall_hit: bool) -> dict[str, Any]:
        return {
            **self._vibration_info(),
            "trial": self.trial,
            "layout_index": self.layout_index,
            "wall_hit": wall_hit,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        """Start the next trial at the layout's ``S``.

        Args:
            seed: reseeds the sensor RNG and restarts the count at trial 1.
            options: ``{"trial": k}`` starts trial ``k`` instead (``k >= 1``).
        """
        # validated before reseeding: a rejection changes nothing
        opts = check_reset_options(options, ("trial",))
        trial = check_int("options['trial']", opts["trial"], minimum=1) if "trial" in opts else None
        super().reset(seed=check_reset_seed(seed))
        if trial is not None:
            self.trial = trial
        elif seed is not None:
            # A seeded reset re-initialises the environment (the Gymnasium convention:
            # seed once, at the start): same seed, same trials, same layouts.
            self.trial = 1
        else:
            self.trial += 1
        self.layout_index = self.layout_for_trial(self.trial)
        self._layout = self.layouts[self.layout_index]
        self.cell = self._layout.start
        self.steps = 0
        self._done = False
        return np.int64(self._layout.index(self.cell)), self._info(False)

    def step(self, action: Any) -> tuple[np.int64, float, bool, bool, dict[str, Any]]:
        """One move; returns ``(obs, reward, terminated, truncated, info)``."""
        cell, wall_hit, reward, terminated, truncated = self._grid_move(action)
        return (
            np.int64(self._layout.index(cell)),
            reward,
            terminated,
            truncated,
            self._info(wall_hit),
        )
