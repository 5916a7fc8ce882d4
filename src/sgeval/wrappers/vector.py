"""Add an intrinsic reward to a Gymnasium 1.x vector environment."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Unpack

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper
from gymnasium.vector.utils import iterate
from numpy.typing import NDArray

from sgeval.errors import ConfigError, LifecycleError, describe
from sgeval.rewards.base import TransitionBatch
from sgeval.wrappers._obs import flatten_vector, module_obs, needs_flatten
from sgeval.wrappers.single import ModuleHost, ModuleSpec, WrapperOptions, release_module

__all__ = ["VectorIntrinsicRewardWrapper", "unbatch_info"]


def unbatch_info(infos: Mapping[str, Any], index: int, n_envs: int) -> dict[str, Any]:
    """The info dict of env ``index`` from Gymnasium's vector info format.

    A key ``k`` whose mask ``infos["_" + k]`` is False at ``index`` is left out; nested
    dicts are unbatched recursively; arrays of length ``n_envs`` are indexed; any other
    value is shared by every env and kept as is.
    """
    out: dict[str, Any] = {}
    for key, value in infos.items():
        if key.startswith("_") and key[1:] in infos:
            continue  # the mask of another key
        mask = infos.get("_" + key)
        if mask is not None and not bool(np.asarray(mask)[index]):
            continue
        if isinstance(value, Mapping):
            out[key] = unbatch_info(value, index, n_envs)
        elif isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == n_envs:
            out[key] = value[index]
        else:
            out[key] = value
    return out


class VectorIntrinsicRewardWrapper(VectorWrapper, ModuleHost):
    """Adds ``weight * module.compute(transitions)`` to the rewards of a ``VectorEnv``.

    Each step builds a ``(1, n_envs)`` batch of the transitions of all envs, computes
    the intrinsic rewards and every ``update_every`` steps calls ``module.update`` on
    the steps gathered since the last update. The rewards returned are
    ``rewards + weight * intrinsic`` (the module's own weight is already in
    ``intrinsic``: the two multiply).

    ``infos`` (Gymnasium's vector format, each key with its ``"_key"`` mask) gain
    ``"intrinsic"`` (shape ``(n_envs,)``, the values added), ``"extrinsic"`` (the
    env's rewards) and ``infos[module.name]``: a dict of component arrays, masked
    where an env had no real transition.

    Autoreset (read from ``env.metadata["autoreset_mode"]``):

    * ``NEXT_STEP`` (Gymnasium's default): the step *after* an env finishes only resets
      it (its action is ignored, its reward is 0, its obs is the new episode's first
      obs). That step is no transition, so it is marked ``valid=False``: intrinsic 0,
      components masked out, nothing counted or learned. The step on which the env
      finished is a real transition with the true final obs.
    * ``SAME_STEP``: a finished env returns the next episode's first obs; the
      transition is evaluated with the true final obs and final info
      (``infos["final_obs"]``, ``infos["final_info"]``).
    * ``DISABLED``: every step is a real transition; reset finished envs with
      ``reset(options={"reset_mask": mask})``, which refreshes only those envs' obs.

    Sensor inputs come from each env's ``info[sensor_key]``; when every real
    transition has them with one length they are passed as ``batch.sensors``
    (otherwise modules read the per-env infos). All envs of a step reach the module in
    one batch, so :class:`~sgeval.rewards.SGEReward` evaluates their actions side by
    side in threads (:class:`~sgeval.evaluators.BatchedSensorEvaluator`, equal to the
    env-by-env loop) rather than one after another.

    Module resets: as in :class:`~sgeval.wrappers.IntrinsicRewardWrapper`; a seeded
    reset calls ``module.reset(seed, n_envs=num_envs)`` (with a list of seeds, the
    first one).

    ``module`` is an :class:`~sgeval.rewards.IntrinsicReward` instance, or a class or
    zero-argument factory (:func:`~sgeval.wrappers.build_module`, on the sub-envs'
    ``single_observation_space`` and ``single_action_space``). The one module keeps one
    evaluator per sub-env. An instance already used by another live wrapper (vector or
    single) raises a :class:`~sgeval.errors.ConfigError` showing the factory form;
    :meth:`close` frees it.

    Observations, as in :class:`~sgeval.wrappers.IntrinsicRewardWrapper`, per sub-env:
    a module that reads them (``module.reads_observations``) gets array spaces as they
    are and Dict / Tuple ones flattened, and a space with no array form (Text, Graph,
    Sequence, MiniGrid's mission) raises a one-line ``ConfigError`` at construction
    (:func:`~sgeval.wrappers.check_encodable`). A module that does not read them (SGE)
    gets no flattening (``next_obs`` holds a placeholder ``0.0`` for structured spaces).
    Either way ``batch.env_next_obs[0][i]`` is sub-env ``i``'s own next observation
    (its true final obs where it finished, in ``SAME_STEP`` mode): what
    ``SGEReward(sensor_fn=...)`` reads.

    Args:
        env: the vector environment.
        module: the intrinsic reward: an instance, a class or a zero-argument factory.
        weight: multiplies the module's output (finite).
        update_every: vector steps between calls to ``module.update`` (>= 1).
        sensor_key: info key of the sensor inputs.
        reseed_module: reset the module on every seeded reset (else only if never reset).
    """

    def __init__(
        self,
        env: VectorEnv[Any, Any, Any],
        module: ModuleSpec,
        weight: float = 1.0,
        **options: Unpack[WrapperOptions],
    ) -> None:
        if not isinstance(env, VectorEnv):
            raise ConfigError(f"env must be a gymnasium.vector.VectorEnv, got {describe(env)}")
        self._attach(
            module, env.single_observation_space, env.single_action_space, weight, **options
        )
        super().__init__(env)
        mode = env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        self.autoreset_mode = mode if isinstance(mode, AutoresetMode) else AutoresetMode(mode)
        self._obs: NDArray[Any] | None = None
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the envs (and the module: see the class docstring)."""
        obs, infos = self.env.reset(seed=seed, options=options)  # type: ignore[arg-type]
        first_seed = seed[0] if isinstance(seed, list | tuple) and seed else seed
        self._reset_module(first_seed, self.num_envs)  # type: ignore[arg-type]
        arr = self._module_obs(obs)
        mask = None if options is None else options.get("reset_mask")
        if mask is not None and self._obs is not None:
            mask = np.asarray(mask, dtype=np.bool_)
            self._obs[mask] = arr[mask]
            self._autoreset[mask] = False
        else:
            self._obs = arr
            self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        return obs, infos

    def step(self, actions: Any) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Step the envs and add the weighted intrinsic rewards."""
        if self._obs is None:
            raise LifecycleError("step() called before reset(); call reset() first")
        next_obs, rewards, terminations, truncations, infos = self.env.step(actions)
        n = self.num_envs
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            valid = ~self._autoreset
        else:
            valid = np.ones(n, dtype=np.bool_)
        module_next = self._module_obs(next_obs)
        real_next = module_next.copy()
        env_next = list(iterate(self.observation_space, next_obs))
        env_infos = [unbatch_info(infos, i, n) for i in range(n)]
        if self.autoreset_mode == AutoresetMode.SAME_STEP and "final_obs" in infos:
            finished = np.asarray(infos.get("_final_obs", np.zeros(n, dtype=np.bool_)))
            for i in np.flatnonzero(finished):
                env_next[i] = infos["final_obs"][i]
                real_next[i] = self._module_obs_single(env_next[i])
                env_infos[i] = dict(env_infos[i].get("final_info", {}))
        batch = TransitionBatch(
            obs=self._obs[None],
            actions=np.array(actions, copy=True)[None],
            next_obs=real_next[None],
            sensors=self._sensors(env_infos, valid),
            infos=[env_infos],
            valid=valid[None],
            env_next_obs=[env_next],
        )
        rewards_in, comps = self._feed(batch)
        intrinsic = self.weight * rewards_in[0]
        components = {key: val[0] for key, val in comps.items()}
        self._obs = module_next
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._autoreset = np.logical_or(terminations, truncations)
        infos = dict(infos)
        all_true = np.ones(n, dtype=np.bool_)
        infos["intrinsic"], infos["_intrinsic"] = intrinsic, all_true
        infos["extrinsic"], infos["_extrinsic"] = np.array(rewards, copy=True), all_true.copy()
        comp_info: dict[str, Any] = {}
        for key, val in components.items():
            comp_info[key], comp_info["_" + key] = val, valid.copy()
        infos[self.module.name], infos["_" + self.module.name] = comp_info, valid.copy()
        return next_obs, rewards + intrinsic, terminations, truncations, infos

    def _module_obs(self, obs: Any) -> NDArray[Any]:
        """A batch of observations as the module sees it, shape ``(n_envs, ...)`` (a copy)."""
        space = self.single_observation_space
        if self.module.reads_observations:
            return np.asarray(flatten_vector(self.observation_space, space, obs))
        if needs_flatten(space):
            return np.zeros(self.num_envs, dtype=np.float64)
        return np.array(obs, copy=True)

    def _module_obs_single(self, obs: Any) -> Any:
        """One sub-env's observation as the module sees it."""
        return module_obs(self.single_observation_space, obs, self.module.reads_observations)

    def close(self, **kwargs: Any) -> None:
        """Close the envs and free the module for another wrapper."""
        release_module(self.module, self)
        super().close(**kwargs)

    def _sensors(
        self, env_infos: list[dict[str, Any]], valid: NDArray[np.bool_]
    ) -> NDArray[np.float64] | None:
        """``(1, n_envs, n_inputs)`` sensors when every valid env has them with one length."""
        rows: dict[int, NDArray[np.float64]] = {}
        for i, info in enumerate(env_infos):
            if not valid[i]:
                continue
            if self.sensor_key not in info:
                return None
            rows[i] = np.asarray(info[self.sensor_key], dtype=np.float64)
        shapes = {r.shape for r in rows.values()}
        if len(shapes) != 1 or len(next(iter(shapes))) != 1:
            return None
        out = np.zeros((1, len(env_infos), next(iter(shapes))[0]), dtype=np.float64)
        for i, row in rows.items():
            out[0, i] = row
        return out
