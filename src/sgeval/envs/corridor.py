"""VibrationCorridor: the paper's one-dimensional environment (Section 4.1)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from sgeval._validation import check_finite_scalar
from sgeval.envs._base import SensorEnv, check_max_steps, check_reset_options, check_reset_seed
from sgeval.envs.layouts import CORRIDOR_DEFAULT, GRID_CHARS, Cell, LayoutError, as_layout

__all__ = ["VibrationCorridor"]


class VibrationCorridor(SensorEnv[np.int64]):
    """A one-row corridor the agent walks from ``S`` to ``G``, moving right only.

    Each action moves one cell right and returns the ``n_inputs`` sensor inputs of the
    cell where it ends (paper Eq. 19) in ``info["sensor"]``. The episode terminates on
    reaching ``G`` and is truncated after ``max_steps`` actions.

    Args:
        layout: one row string (e.g. ``"SssmmllG"``), a list holding one string, or a
            one-row :class:`~sgeval.envs.layouts.Layout`. Default
            :data:`~sgeval.envs.layouts.CORRIDOR_DEFAULT` (S, 14 small, 15 medium, 15
            large, G). ``S`` must lie left of ``G``.
        n_inputs: sensor inputs per action (default 100).
        amplitudes: overrides of ``{"s": 0.5, "m": 2.5, "l": 9.5}``.
        signal: ``"iid"`` (default, a new U per input) or ``"per_action"`` (one U per
            action shaping ``sin(2 pi n / period)``); ambiguity A14.
        period: waveform period in inputs for ``signal="per_action"`` (default 25).
        max_steps: truncation limit; default None means the number of actions from
            ``S`` to ``G`` (so a run always reaches the goal).
        step_reward: reward of every action (default 0.0: the 1D experiment only
            records evaluations).
        render_mode: None, ``"ansi"`` (text) or ``"rgb_array"`` (a uint8 image).

    Spaces:
        action: ``Discrete(1)``, action 0 = right.
        observation: ``Discrete(n_cells)``, the cell's column.

    Info (reset and step): ``sensor`` float64 ``(n_inputs,)``, ``vibration``
    (``"s"``/``"m"``/``"l"``), ``cell`` ``(0, col)``, ``steps`` (actions so far).
    """

    def __init__(
        self,
        layout: Any = None,
        *,
        n_inputs: int = 100,
        amplitudes: Any = None,
        signal: str = "iid",
        period: float = 25.0,
        max_steps: int | None = None,
        step_reward: float = 0.0,
        render_mode: str | None = None,
    ) -> None:
        raw = CORRIDOR_DEFAULT if layout is None else layout
        if isinstance(raw, str):
            raw = [raw]
        lay = as_layout(raw, name="corridor", allowed=GRID_CHARS)
        if lay.height != 1:
            raise LayoutError(f"layout must have exactly one row, got {lay.height} rows")
        if lay.start[1] > lay.goal[1]:
            raise LayoutError(
                f"layout {lay.name!r}: the start (column {lay.start[1]}) must lie left of "
                f"the goal (column {lay.goal[1]}): the agent can only move right"
            )
        self._layout = lay
        self._init_sensor_args(n_inputs, signal, period, amplitudes)
        distance = lay.goal[1] - lay.start[1]
        self.max_steps = distance if max_steps is None else check_max_steps(max_steps)
        self.step_reward = check_finite_scalar("step_reward", step_reward)
        self._init_render_mode(render_mode)
        self.action_space = spaces.Discrete(1)
        self.observation_space = spaces.Discrete(lay.width)
        self.cell: Cell | None = None
        self.steps = 0
        self._done = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.int64, dict[str, Any]]:
        """Start a run at ``S``. ``options`` is accepted for the Gymnasium API and must be
        empty or None."""
        check_reset_options(options, ())  # validated before reseeding: a rejection changes nothing
        super().reset(seed=check_reset_seed(seed))
        self.cell = self._layout.start
        self.steps = 0
        self._done = False
        return np.int64(self.cell[1]), self._vibration_info()

    def step(self, action: Any) -> tuple[np.int64, float, bool, bool, dict[str, Any]]:
        """Move one cell right; returns ``(obs, reward, terminated, truncated, info)``."""
        self._check_action(action)
        self.cell = (0, self._current_cell()[1] + 1)
        self.steps += 1
        terminated = self.cell == self._layout.goal
        truncated = not terminated and self.steps >= self.max_steps
        self._done = terminated or truncated
        return (
            np.int64(self.cell[1]),
            self.step_reward,
            terminated,
            truncated,
            self._vibration_info(),
        )
