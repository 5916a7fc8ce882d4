"""Shared machinery of the sgeval environments (validation, rewards, lifecycle, render)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, Generic, TypedDict, TypeVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from sgeval._validation import check_choice, check_finite_scalar, check_int, check_positive
from sgeval.envs.layouts import Cell, Layout, render
from sgeval.envs.sensors import SIGNALS, resolve_amplitudes, vibration_signal
from sgeval.errors import ConfigError, InputError, LifecycleError, describe

__all__ = [
    "CELL_COLOURS",
    "REWARD_MODES",
    "GridOptions",
    "GridSensorEnv",
    "SensorEnv",
    "render_rgb",
]

REWARD_MODES = ("replace", "add")
RENDER_MODES = ("ansi", "rgb_array")

#: Pixels per grid cell in ``render_mode="rgb_array"`` (16 keeps video encoders happy:
#: most want frame sizes that are multiples of 16).
CELL_PIXELS = 16

#: RGB colour of each layout character in ``render_mode="rgb_array"``: walls dark, the
#: vibration zones light to dark by amplitude, the learnable cells blue, the noisy TV
#: magenta, start and goal green.
CELL_COLOURS: dict[str, tuple[int, int, int]] = {
    "#": (40, 40, 40),
    "S": (150, 220, 150),
    "G": (30, 160, 60),
    "s": (235, 235, 235),
    "m": (190, 190, 160),
    "l": (140, 130, 90),
    "p": (110, 160, 230),
    "T": (220, 60, 200),
}
#: Colour of the agent (a square inset in its cell).
AGENT_COLOUR = (220, 40, 40)

ObsT = TypeVar("ObsT")


class SensorEnv(gym.Env[ObsT, np.int64], Generic[ObsT]):
    """Base class: a layout, a position, sensor inputs per action, an episode lifecycle."""

    metadata: dict[str, Any] = {"render_modes": list(RENDER_MODES), "render_fps": 4}  # noqa: RUF012
    #: The zone letters whose amplitudes the env uses (keys of ``amplitudes``).
    zones: ClassVar[str] = "sml"

    _layout: Layout
    cell: Cell | None
    steps: int
    _done: bool

    def _init_sensor_args(self, n_inputs: Any, signal: Any, period: Any, amplitudes: Any) -> None:
        self.n_inputs = check_int("n_inputs", n_inputs, minimum=1)
        self.signal = check_choice("signal", signal, SIGNALS)
        self.period = check_positive("period", period)
        self.amplitudes = resolve_amplitudes(amplitudes, self.zones)

    def _vibration(self, zone: str) -> NDArray[np.float64]:
        """One action's Eq. 19 inputs in vibration zone ``zone`` (the env's signal)."""
        return vibration_signal(
            self.np_random,
            self.amplitudes[zone],
            self.n_inputs,
            signal=self.signal,
            period=self.period,
        )

    def _vibration_info(self) -> dict[str, Any]:
        """The info of a vibration env at its current cell: ``sensor`` (that cell's
        Eq. 19 inputs), ``vibration`` (its zone), ``cell`` and ``steps``."""
        cell = self._current_cell()
        zone = self._layout.vibration_at(cell)
        return {
            "sensor": self._vibration(zone),
            "vibration": zone,
            "cell": cell,
            "steps": self.steps,
        }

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
        space = self.action_space
        if isinstance(space, spaces.Discrete) and (type(action) is int or type(action) is np.int64):
            # the common case, decided as Discrete.contains decides it, without its dtype
            # machinery, a quarter to a third of a step (docs/performance.md)
            start = int(space.start)
            valid = start <= action < start + int(space.n)
        else:
            valid = not isinstance(action, bool) and space.contains(action)
        if not valid:
            raise InputError(f"action must be an element of {space}, got {describe(action)}")
        return int(action)

    @property
    def layout(self) -> Layout:
        """The layout in use."""
        return self._layout

    def render(self) -> str | NDArray[np.uint8] | None:
        """The current state in the env's ``render_mode``.

        * ``"ansi"``: the layout as text with the agent drawn as ``A``.
        * ``"rgb_array"``: a uint8 image of shape ``(height * 16, width * 16, 3)``
          (:func:`render_rgb`): walls, zones, start, goal and the agent.
        * ``None``: returns None.
        """
        if self.render_mode == "ansi":
            return render(self.layout, agent=self.cell, legend=False)
        if self.render_mode == "rgb_array":
            return render_rgb(self.layout, agent=self.cell)
        return None


class GridOptions(TypedDict, total=False):
    """The keyword arguments every grid environment takes (see :class:`GridSensorEnv`)."""

    goal_reward: float
    step_reward: float
    wall_reward: float
    reward_mode: str
    max_steps: int
    n_inputs: int
    amplitudes: Any
    signal: str
    period: float
    render_mode: str | None


class GridSensorEnv(SensorEnv[ObsT], Generic[ObsT]):
    """Base class of the grid environments: Table 6's rewards, a step limit, four moves.

    Its keyword arguments (:class:`GridOptions`) and their defaults are those of
    :class:`~sgeval.envs.grid.VibrationGrid`; a subclass validates its layout first,
    then calls this, then sets its observation space.
    """

    def __init__(
        self,
        *,
        goal_reward: float = 2.0,
        step_reward: float = -1.0,
        wall_reward: float = -10.0,
        reward_mode: str = "replace",
        max_steps: int = 100,
        n_inputs: int = 100,
        amplitudes: Any = None,
        signal: str = "iid",
        period: float = 25.0,
        render_mode: str | None = None,
    ) -> None:
        (self.goal_reward, self.step_reward, self.wall_reward, self.reward_mode) = check_rewards(
            goal_reward, step_reward, wall_reward, reward_mode
        )
        self.max_steps = check_max_steps(max_steps)
        self._init_sensor_args(n_inputs, signal, period, amplitudes)
        self._init_render_mode(render_mode)
        self.action_space = spaces.Discrete(4)
        self.cell: Cell | None = None
        self.steps = 0
        self._done = False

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


def render_rgb(
    layout: Layout, *, agent: Cell | None = None, cell_pixels: int = CELL_PIXELS
) -> NDArray[np.uint8]:
    """A uint8 RGB picture of ``layout``, shape ``(height * cell_pixels, width * cell_pixels, 3)``.

    Each cell is filled with :data:`CELL_COLOURS` of its character, with a one-pixel
    grid line of the wall colour at its top and left edge; the ``agent`` cell (if any)
    gets an :data:`AGENT_COLOUR` square inset by a quarter of the cell.

    Example:
        >>> from sgeval.envs.layouts import parse_layout
        >>> img = render_rgb(parse_layout(["SsG"]), agent=(0, 1))
        >>> img.shape, img.dtype.name, tuple(int(v) for v in img[8, 24])
        ((16, 48, 3), 'uint8', (220, 40, 40))
    """
    px = check_int("cell_pixels", cell_pixels, minimum=4)
    colours = np.array([CELL_COLOURS[ch] for ch in layout.chars.ravel()], dtype=np.uint8)
    cells = colours.reshape(layout.height, layout.width, 3)
    img = np.repeat(np.repeat(cells, px, axis=0), px, axis=1)
    img[::px, :] = CELL_COLOURS["#"]
    img[:, ::px] = CELL_COLOURS["#"]
    if agent is not None:
        r, c = agent
        inset = px // 4
        img[r * px + inset : (r + 1) * px - inset, c * px + inset : (c + 1) * px - inset] = (
            AGENT_COLOUR
        )
    return img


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


def check_reset_seed(seed: Any) -> int | None:
    """Validate a ``reset(seed=...)`` value: None or an integer >= 0."""
    return None if seed is None else check_int("seed", seed, minimum=0)


def check_max_steps(value: Any) -> int:
    """Validate ``max_steps`` (an integer >= 1)."""
    return check_int("max_steps", value, minimum=1)
