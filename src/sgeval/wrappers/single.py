"""Add an intrinsic reward to a single Gymnasium environment."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from sgeval._validation import check_finite_scalar, check_int
from sgeval.errors import ConfigError, LifecycleError, describe
from sgeval.rewards.base import IntrinsicReward, TransitionBatch
from sgeval.wrappers._obs import flatten_single

__all__ = ["IntrinsicRewardWrapper", "check_wrapper_args"]


def check_wrapper_args(
    module: Any, weight: Any, update_every: Any, sensor_key: Any, reseed_module: Any
) -> tuple[float, int]:
    """Validate the arguments shared by both wrappers; return ``(weight, update_every)``."""
    if not isinstance(module, IntrinsicReward):
        raise ConfigError(f"module must be an IntrinsicReward, got {describe(module)}")
    if not isinstance(sensor_key, str):
        raise ConfigError(f"sensor_key must be a str, got {describe(sensor_key)}")
    if not isinstance(reseed_module, bool):
        raise ConfigError(f"reseed_module must be a bool, got {describe(reseed_module)}")
    return check_finite_scalar("weight", weight), check_int("update_every", update_every, minimum=1)


class IntrinsicRewardWrapper(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Adds ``weight * module.compute(transition)`` to every reward of a ``gymnasium.Env``.

    Each step builds a one-transition batch (``obs``, ``action``, ``next_obs``, the
    step's ``info``, and ``sensors = info[sensor_key]`` when present and 1-D), computes the
    intrinsic reward, and every ``update_every`` steps calls ``module.update`` on the
    transitions gathered since the last update. The returned reward is
    ``extrinsic + weight * intrinsic``, where ``intrinsic`` already carries the
    module's own (decaying) weight: the two weights multiply.

    ``info`` gains ``"intrinsic"`` (the value added to the reward), ``"extrinsic"``
    (the env's reward) and ``info[module.name]``: a dict of the module's component
    values for this step (e.g. ``info["sge"]["curiosity"]``). The spaces are the
    wrapped env's. The constructor arguments are recorded (Gymnasium's
    ``RecordConstructorArgs``), so ``env.spec.make()`` rebuilds the wrapper with a
    deep copy of ``module``.

    Module resets: a seeded ``reset(seed=s)`` (re)starts the module with
    ``module.reset(s)``, so a seeded reset reproduces the whole run, the intrinsic
    reward included (Gymnasium's convention is to seed only the first reset; the
    episode resets that follow leave the module as it is). An unseeded reset resets
    the module only if it was never reset. With ``reseed_module=False`` the module is
    reset only if it was never reset (e.g. to keep a loaded ``state_dict``).

    Observations of array spaces (Box, Discrete, MultiDiscrete, MultiBinary) reach the
    module as they are; others (Dict, Tuple, ...) flattened with
    ``gymnasium.spaces.flatten``: build ICM / RND on
    :func:`~sgeval.wrappers.module_observation_space` of the env's space.

    Args:
        env: the environment.
        module: the intrinsic reward.
        weight: multiplies the module's output (finite).
        update_every: steps between calls to ``module.update`` (>= 1).
        sensor_key: info key of the sensor inputs, shape ``(n_inputs,)``.
        reseed_module: see above.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        module: IntrinsicReward,
        weight: float = 1.0,
        *,
        update_every: int = 1,
        sensor_key: str = "sensor",
        reseed_module: bool = True,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self,
            module=module,
            weight=weight,
            update_every=update_every,
            sensor_key=sensor_key,
            reseed_module=reseed_module,
        )
        gym.Wrapper.__init__(self, env)
        self.weight, self.update_every = check_wrapper_args(
            module, weight, update_every, sensor_key, reseed_module
        )
        self.module = module
        self.sensor_key = sensor_key
        self.reseed_module = reseed_module
        self._obs: Any = None
        self._pending: list[TransitionBatch] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the env (and the module: see the class docstring)."""
        obs, info = self.env.reset(seed=seed, options=options)
        if not self.module.ready or (seed is not None and self.reseed_module):
            self.module.reset(seed, n_envs=1)
            self._pending = []
        self._obs = flatten_single(self.env.observation_space, obs)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the env and add the weighted intrinsic reward."""
        if self._obs is None:
            raise LifecycleError("step() called before reset(); call reset() first")
        next_obs, reward, terminated, truncated, info = self.env.step(action)
        sensors = info.get(self.sensor_key)
        if sensors is not None and np.ndim(sensors) != 1:
            sensors = None  # not one sensor's inputs; modules may still read the info
        batch = TransitionBatch.from_single(
            self._obs,
            np.array(action, copy=True),
            flatten_single(self.env.observation_space, next_obs),
            info,
            sensors,
        )
        intrinsic = self.weight * float(self.module.compute(batch)[0, 0])
        components = {key: float(val[0, 0]) for key, val in self.module.components.items()}
        self._pending.append(batch)
        if len(self._pending) >= self.update_every:
            self.module.update(TransitionBatch.concatenate(self._pending))
            self._pending = []
        self._obs = batch.next_obs[0, 0]
        info = dict(info)
        info["intrinsic"] = intrinsic
        info["extrinsic"] = float(reward)
        info[self.module.name] = components
        return next_obs, float(reward) + intrinsic, terminated, truncated, info
