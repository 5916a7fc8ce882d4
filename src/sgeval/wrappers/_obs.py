"""What observation a module sees: arrays as they are, structured spaces flattened."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import iterate

from sgeval.errors import ConfigError

__all__ = [
    "check_encodable",
    "flatten_single",
    "flatten_vector",
    "module_obs",
    "module_observation_space",
    "needs_flatten",
    "unencodable_subspace",
]

_ARRAY_SPACES = (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary)


def needs_flatten(space: spaces.Space[Any]) -> bool:
    """Whether observations of ``space`` are not plain arrays (Dict, Tuple, ...)."""
    return not isinstance(space, _ARRAY_SPACES)


def unencodable_subspace(space: spaces.Space[Any], path: str = "") -> tuple[str, str] | None:
    """The first subspace of ``space`` that has no fixed-size array form, or None.

    Array spaces (Box, Discrete, MultiDiscrete, MultiBinary) are encodable, and so are
    Dict and Tuple spaces made of them. Anything else (Text, Graph, Sequence, OneOf,
    MiniGrid's MissionSpace, ...) is not: returns ``(path, type name)``, the path
    written like ``"['mission']"`` (``""`` for the space itself).
    """
    if isinstance(space, _ARRAY_SPACES):
        return None
    if isinstance(space, spaces.Dict):
        for key, sub in space.spaces.items():
            found = unencodable_subspace(sub, f"{path}[{key!r}]")
            if found is not None:
                return found
        return None
    if isinstance(space, spaces.Tuple):
        for i, sub in enumerate(space.spaces):
            found = unencodable_subspace(sub, f"{path}[{i}]")
            if found is not None:
                return found
        return None
    return path, type(space).__name__


def check_encodable(space: spaces.Space[Any], reader: str = "this module") -> None:
    """Raise a one-line :class:`~sgeval.errors.ConfigError` if ``space`` cannot be turned
    into the flat array that modules reading observations (Count, ICM, RND) need.

    Args:
        space: the env's observation space.
        reader: who needs the array, for the message (e.g. ``"ICMReward"``).
    """
    found = unencodable_subspace(space)
    if found is None:
        return
    where, kind = found
    at = f"subspace observation_space{where}" if where else "observation_space"
    raise ConfigError(
        f"{at} is a {kind}, which has no fixed-size array form, so {reader} cannot read "
        f"the observation; drop it with a wrapper first (MiniGrid: "
        f"minigrid.wrappers.ImgObsWrapper; any Dict: gymnasium.wrappers.FilterObservation), "
        f"or use a module that does not read observations (SGEReward)"
    )


def module_observation_space(space: spaces.Space[Any]) -> spaces.Space[Any]:
    """The observation space the module sees through the wrappers.

    Array spaces (Box, Discrete, MultiDiscrete, MultiBinary) are unchanged; Dict and
    Tuple spaces are ``gymnasium.spaces.flatten_space(space)``. Build ICM / RND on this
    space, e.g. ``RNDReward(module_observation_space(env.observation_space))``.

    Raises:
        ConfigError: for a space with no array form (see :func:`check_encodable`).
    """
    check_encodable(space)
    return spaces.flatten_space(space) if needs_flatten(space) else space


def flatten_single(space: spaces.Space[Any], obs: Any) -> Any:
    """One observation as the module sees it (a copy)."""
    if needs_flatten(space):
        return np.asarray(spaces.flatten(space, obs))
    return np.array(obs, copy=True)


def module_obs(space: spaces.Space[Any], obs: Any, reads_observations: bool) -> Any:
    """One observation of ``space`` as a module sees it (a copy): flattened
    (:func:`flatten_single`) for a module that reads observations; for one that does
    not (SGE), an array observation as it is, a structured one as the placeholder 0.0."""
    if reads_observations:
        return flatten_single(space, obs)
    return np.float64(0.0) if needs_flatten(space) else np.array(obs, copy=True)


def flatten_vector(
    batch_space: spaces.Space[Any], single_space: spaces.Space[Any], obs: Any
) -> Any:
    """A batch of observations (of the vector env's ``batch_space``) as the module sees
    them, shape ``(n_envs, ...)`` (a copy)."""
    if needs_flatten(single_space):
        rows = [np.asarray(spaces.flatten(single_space, o)) for o in iterate(batch_space, obs)]
        return np.stack(rows)
    return np.array(obs, copy=True)
