"""Stable-Baselines3 at the rollout level: intrinsic rewards recomputed over the buffer.

:class:`IntrinsicRewardCallback` records each rollout's transitions as PPO (or A2C)
collects them, and at the end of the rollout (SB3's ``on_rollout_end``, called
right after the buffer's returns were computed and before the update) it

1. computes the module's intrinsic rewards over the whole rollout as one
   ``(n_steps, n_envs)`` batch, in time order;
2. trains the module on that batch (``module.update``);
3. adds ``weight * intrinsic`` to ``rollout_buffer.rewards``;
4. recomputes the returns and advantages with
   ``rollout_buffer.compute_returns_and_advantage(last_values, dones)``, from the
   values and dones of the last step (SB3's own locals).

This is the scheme RLeXplore uses. Compared with the per-step
:class:`~sgeval.wrappers.IntrinsicRewardWrapper`, ICM and RND score a rollout with
the networks of its start and train once per rollout, and the environments are
left untouched (no wrapper in the sub-processes).

Needs ``pip install sgeval[sb3]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

from sgeval._validation import check_finite_scalar
from sgeval.errors import ConfigError, describe
from sgeval.rewards.base import IntrinsicReward, TransitionBatch
from sgeval.wrappers import build_module, check_encodable

__all__ = ["IntrinsicRewardCallback"]


def _to_numpy(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {k: _to_numpy(v) for k, v in x.items()}
    if hasattr(x, "detach"):  # a torch tensor
        return x.detach().cpu().numpy()
    return np.asarray(x)


class IntrinsicRewardCallback(BaseCallback):
    """Adds an intrinsic reward to every rollout of an SB3 on-policy algorithm.

    Use with an env that has no :class:`~sgeval.wrappers.IntrinsicRewardWrapper`::

        model = PPO("MlpPolicy", make_vec_env("sgeval/VibrationGrid-v0", n_envs=4))
        model.learn(20_000, callback=IntrinsicRewardCallback(SGEReward))

    Observations reach the module as the wrappers give them (Dict and Tuple spaces
    flattened; Text, Graph and the like rejected for modules that read them);
    ``next_obs`` of an env's last step is SB3's ``infos[i]["terminal_observation"]``.
    Sensor inputs come from each step's ``info[sensor_key]`` (as ``batch.sensors``
    when every env has a 1-D array of one length there).

    The module is reset once, when learning starts, with the model's seed (0 when
    the model has none) and ``n_envs`` of the training env. After each rollout the
    logger records ``intrinsic/mean`` and ``intrinsic/<component>`` means.

    Args:
        module: an :class:`~sgeval.rewards.IntrinsicReward`, a class (ICM / RND get
            the model's spaces) or a zero-argument factory.
        weight: multiplies the intrinsic rewards added to the buffer (finite).
        sensor_key: info key of the sensor inputs.
        verbose: SB3's verbosity.
    """

    def __init__(
        self, module: Any, weight: float = 1.0, *, sensor_key: str = "sensor", verbose: int = 0
    ) -> None:
        super().__init__(verbose)
        if not isinstance(module, IntrinsicReward) and not callable(module):
            raise ConfigError(
                f"module must be an IntrinsicReward, a class or a factory, got {describe(module)}"
            )
        if not isinstance(sensor_key, str):
            raise ConfigError(f"sensor_key must be a str, got {describe(sensor_key)}")
        self.module_spec = module
        self.weight = check_finite_scalar("weight", weight)
        self.sensor_key = sensor_key
        self.module: IntrinsicReward | None = None
        self.last_intrinsic: NDArray[np.float64] | None = None
        self._steps: list[dict[str, Any]] = []

    # ------------------------------------------------------------ SB3 hooks

    def _init_callback(self) -> None:
        if not isinstance(self.model, OnPolicyAlgorithm):
            raise ConfigError(
                "IntrinsicRewardCallback needs an on-policy algorithm with a rollout buffer "
                f"(PPO, A2C), got {type(self.model).__name__}"
            )
        space = self.model.observation_space
        module = build_module(self.module_spec, space, self.model.action_space)
        if module.reads_observations:
            check_encodable(space, type(module).__name__)
        seed = self.model.seed if self.model.seed is not None else 0
        module.reset(int(seed), n_envs=self.training_env.num_envs)
        self.module = module

    def _on_rollout_start(self) -> None:
        self._steps = []

    def _on_step(self) -> bool:
        loc = self.locals
        infos = [dict(i) for i in loc["infos"]]
        dones = np.asarray(loc["dones"], dtype=np.bool_)
        new_obs = loc["new_obs"]
        next_obs = [self._env_obs(new_obs, i) for i in range(len(infos))]
        for i in np.flatnonzero(dones):
            terminal = infos[i].get("terminal_observation")
            if terminal is not None:
                next_obs[i] = terminal
        self._steps.append(
            {
                "obs": [self._env_obs(_to_numpy(loc["obs_tensor"]), i) for i in range(len(infos))],
                "actions": np.array(loc["actions"], copy=True),
                "next_obs": next_obs,
                "infos": infos,
            }
        )
        return True

    def _on_rollout_end(self) -> None:
        if self.module is None or not self._steps:
            return
        assert isinstance(self.model, OnPolicyAlgorithm)  # checked in _init_callback
        buffer = self.model.rollout_buffer
        n_steps = len(self._steps)
        if n_steps != buffer.buffer_size:
            raise ConfigError(
                f"IntrinsicRewardCallback saw {n_steps} steps in a rollout of "
                f"{buffer.buffer_size}; add it as the model's callback for the whole rollout"
            )
        batch = self._batch()
        intrinsic = self.module.compute(batch)
        components = dict(self.module.components)
        self.module.update(batch)
        buffer.rewards += (self.weight * intrinsic).astype(buffer.rewards.dtype)
        buffer.compute_returns_and_advantage(
            last_values=self.locals["values"], dones=self.locals["dones"]
        )
        self.last_intrinsic = intrinsic
        self.logger.record("intrinsic/mean", float(np.mean(intrinsic)))
        for key, val in components.items():
            if np.any(np.isfinite(val)):
                self.logger.record(f"intrinsic/{key}", float(np.nanmean(val)))
        self._steps = []

    # ------------------------------------------------------------ helpers

    def _env_obs(self, obs: Any, i: int) -> Any:
        """Env ``i``'s observation from SB3's batched form (a dict of arrays for Dict)."""
        if isinstance(obs, Mapping):
            return {k: np.asarray(v)[i] for k, v in obs.items()}
        return np.asarray(obs)[i]

    def _module_obs(self, obs: Any) -> Any:
        assert self.module is not None
        space = self.model.observation_space
        if not self.module.reads_observations:
            if isinstance(space, spaces.Dict | spaces.Tuple):
                return np.float64(0.0)
            return np.asarray(obs)
        if isinstance(space, spaces.Dict | spaces.Tuple):
            return np.asarray(spaces.flatten(space, obs))
        arr = np.asarray(obs)
        if isinstance(space, spaces.Discrete):
            arr = arr.reshape(())  # SB3 may give Discrete obs a trailing axis
        return arr

    def _batch(self) -> TransitionBatch:
        steps = self._steps
        obs = np.stack([[self._module_obs(o) for o in s["obs"]] for s in steps])
        next_obs = np.stack([[self._module_obs(o) for o in s["next_obs"]] for s in steps])
        actions = np.stack([s["actions"] for s in steps])
        if isinstance(self.model.action_space, spaces.Discrete) and actions.ndim == 3:
            actions = actions[..., 0]
        infos = [s["infos"] for s in steps]
        sensors = None
        rows = [[info.get(self.sensor_key) for info in row] for row in infos]
        flat = [r for row in rows for r in row]
        if (
            all(r is not None and np.ndim(r) == 1 for r in flat)
            and len({np.shape(r) for r in flat}) == 1
        ):
            sensors = np.asarray(rows, dtype=np.float64)
        return TransitionBatch(
            obs=obs,
            actions=actions,
            next_obs=next_obs,
            sensors=sensors,
            infos=infos,
            env_next_obs=[s["next_obs"] for s in steps],
        )
