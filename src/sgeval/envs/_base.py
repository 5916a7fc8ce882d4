"""Shared machinery of the sgeval environments (validation, rewards, lifecycle, render)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Generic, TypeVar

import gymnasium as gym
import numpy as np

from sgeval._validation import check_choice, check_finite_scalar, check_int, check_positive
from sgeval.envs.layouts import Cell, Layout, render
from sgeval.envs.sensors import SIGNALS
from sgeval.errors import ConfigError, InputError, LifecycleError, describe

__all__ = ["REWARD_MODES", "GridSensorEnv", "SensorEnv"]

REWARD_MODES = ("replace", "add")
RENDER_MODES = ("ansi",)

ObsT = TypeVar("ObsT")


class SensorEnv(gym.Env[ObsT, np.int64], Generic[ObsT]):
    """Base class: a layout, a position, sensor inputs per action, an episode lifecycle."""

    metadata: dict[str, Any] = {"render_modes": list(RENDER_MODES), "render_fps": 4}  # noqa: RUF012

    _layout: Layout
    cell: Cell | None
    steps: int
    _done: bool

    def _init_sensor_args(self, n_inputs: Any, signal: Any, period: Any) -> None:
        self.n_inputs = check_int("n_inputs", n_inputs, minimum=1)
        self.signal = check_choice("signal", signal, SIGNALS)
        self.period = check_positive("period", period)

    def _init_render_mode(self, render_mode: Any) -> None:
        if render_mode is not None:
            check_choice("render_mode", render_mode, RENDER_MODES)
        self.render_mode = render_mode

    def _current_cell(self) -> Cell:
        if self.cell is None:
            raise LifecycleError("the environment has no position before reset()")
        return self.cell

    def _check_action(self, action: Any) -> int:
        if self.cell is None:
            raise LifecycleError("step() called before reset()")
        if self._done:
            raise LifecycleError("step() called after the episode ended; call reset() first")
        if isinstance(action, bool) or not self.action_space.contains(action):
            raise InputError(
                f"action must be an element of {self.action_space}, got {describe(action)}"
            )
        return int(action)

    @property
    def layout(self) -> Layout:
        """The layout in use."""
        return self._layout

    def render(self) -> str | None:
        """``render_mode="ansi"``: the layout with the agent drawn as ``A``; else None."""
        if self.render_mode != "ansi":
            return None
        return render(self.layout, agent=self.cell, legend=False)


class GridSensorEnv(SensorEnv[ObsT], Generic[ObsT]):
    """Base class of the grid environments: Table 6's rewards and a step limit."""

    goal_reward: float
    step_reward: float
    wall_reward: float
    reward_mode: str
    max_steps: int

    def _grid_move(self, action: Any) -> tuple[Cell, bool, float, bool, bool]:
        """One move of a grid environment (one with the Table 6 rewards and ``max_steps``).

        Returns:
            ``(cell, wall_hit, reward, terminated, truncated)``; the position, step count
            and episode end are updated.
        """
        act = self._check_action(action)
        cell, wall_hit = self._layout.step(self._current_cell(), act)
        self.cell = cell
        self.steps += 1
        terminated = cell == self._layout.goal
        truncated = not terminated and self.steps >= self.max_steps
        self._done = terminated or truncated
        reward = grid_reward(
            wall_hit=wall_hit,
            reached_goal=terminated,
            goal_reward=self.goal_reward,
            step_reward=self.step_reward,
            wall_reward=self.wall_reward,
            reward_mode=self.reward_mode,
        )
        return cell, wall_hit, reward, terminated, truncated


def check_rewards(
    goal_reward: Any, step_reward: Any, wall_reward: Any, reward_mode: Any
) -> tuple[float, float, float, str]:
    """Validate the grid rewards; returns them as floats plus the mode."""
    return (
        check_finite_scalar("goal_reward", goal_reward),
        check_finite_scalar("step_reward", step_reward),
        check_finite_scalar("wall_reward", wall_reward),
        check_choice("reward_mode", reward_mode, REWARD_MODES),
    )


def grid_reward(
    *,
    wall_hit: bool,
    reached_goal: bool,
    goal_reward: float,
    step_reward: float,
    wall_reward: float,
    reward_mode: str,
) -> float:
    """Task reward of one grid action.

    ``"replace"``: ``wall_reward`` for a wall hit, ``goal_reward`` for reaching the goal,
    ``step_reward`` otherwise. ``"add"``: ``step_reward`` plus the wall or goal bonus.
    """
    bonus = wall_reward if wall_hit else goal_reward if reached_goal else None
    if reward_mode == "replace":
        return step_reward if bonus is None else bonus
    return step_reward + (0.0 if bonus is None else bonus)


def check_reset_options(options: Any, known: tuple[str, ...]) -> Mapping[str, Any]:
    """Validate a ``reset(options=...)`` mapping (None means no options)."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ConfigError(f"options must be a mapping or None, got {describe(options)}")
    for key in options:
        if key not in known:
            raise ConfigError(f"options has an unknown key {key!r}; known keys: {known}")
    return options


def check_max_steps(value: Any) -> int:
    """Validate ``max_steps`` (an integer >= 1)."""
    return check_int("max_steps", value, minimum=1)
