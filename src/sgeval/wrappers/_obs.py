"""What observation a module sees: arrays as they are, structured spaces flattened."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import iterate

__all__ = ["flatten_single", "flatten_vector", "module_observation_space", "needs_flatten"]

_ARRAY_SPACES = (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary)


def needs_flatten(space: spaces.Space[Any]) -> bool:
    """Whether observations of ``space`` are not plain arrays (Dict, Tuple, ...)."""
    return not isinstance(space, _ARRAY_SPACES)


def module_observation_space(space: spaces.Space[Any]) -> spaces.Space[Any]:
    """The observation space the module sees through the wrappers.

    Array spaces (Box, Discrete, MultiDiscrete, MultiBinary) are unchanged; any other
    (Dict, Tuple, ...) is ``gymnasium.spaces.flatten_space(space)``. Build ICM / RND on
    this space, e.g. ``RNDReward(module_observation_space(env.observation_space))``.
    """
    return spaces.flatten_space(space) if needs_flatten(space) else space


def flatten_single(space: spaces.Space[Any], obs: Any) -> Any:
    """One observation as the module sees it (a copy)."""
    if needs_flatten(space):
        return np.asarray(spaces.flatten(space, obs))
    return np.array(obs, copy=True)


def flatten_vector(
    batch_space: spaces.Space[Any], single_space: spaces.Space[Any], obs: Any
) -> Any:
    """A batch of observations (of the vector env's ``batch_space``) as the module sees
    them, shape ``(n_envs, ...)`` (a copy)."""
    if needs_flatten(single_space):
        rows = [np.asarray(spaces.flatten(single_space, o)) for o in iterate(batch_space, obs)]
        return np.stack(rows)
    return np.array(obs, copy=True)
