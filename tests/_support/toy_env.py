"""A tiny corridor that puts sensor inputs in info["sensor"], for the wrapper tests."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

LENGTH = 6
N_INPUTS = 30


class ToySensorEnv(gym.Env[Any, np.int64]):
    """Move left (0) or right (1) along cells 0..5; cell 5 ends the episode (+1).

    Each step costs -0.1 and returns ``info["sensor"]``: ``N_INPUTS`` inputs of noise
    whose amplitude grows with the cell. ``box_obs`` gives the cell as a (1,) float Box.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(self, max_steps: int = 20, box_obs: bool = False) -> None:
        self.max_steps = max_steps
        self.box_obs = box_obs
        self.observation_space: spaces.Space[Any] = (
            spaces.Box(0.0, float(LENGTH - 1), shape=(1,), dtype=np.float32)
            if box_obs
            else spaces.Discrete(LENGTH)
        )
        self.action_space = spaces.Discrete(2)
        self._pos = 0
        self._t = 0

    def _obs(self) -> Any:
        if self.box_obs:
            return np.array([self._pos], dtype=np.float32)
        return np.int64(self._pos)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        self._pos, self._t = 0, 0
        return self._obs(), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        self._t += 1
        self._pos = int(np.clip(self._pos + (1 if int(action) == 1 else -1), 0, LENGTH - 1))
        terminated = self._pos == LENGTH - 1
        reward = 1.0 if terminated else -0.1
        amp = 0.5 + 1.5 * self._pos
        info = {"sensor": amp * self.np_random.uniform(-1.0, 1.0, size=N_INPUTS)}
        return self._obs(), reward, terminated, self._t >= self.max_steps and not terminated, info


class TextObsEnv(ToySensorEnv):
    """The toy corridor with a Dict observation holding a Text subspace."""

    def __init__(self) -> None:
        super().__init__()
        self.observation_space = spaces.Dict(
            {"cell": spaces.Discrete(6), "mission": spaces.Text(max_length=20)}
        )

    def _obs(self) -> Any:
        return {"cell": np.int64(self._pos), "mission": "go right"}
