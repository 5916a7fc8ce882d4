"""Add an intrinsic reward to a single Gymnasium environment."""

from __future__ import annotations

import inspect
import weakref
from collections.abc import Callable
from typing import Any, SupportsFloat, TypedDict, Unpack

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from sgeval._validation import check_finite_scalar, check_int
from sgeval.errors import ConfigError, LifecycleError, describe
from sgeval.rewards.base import IntrinsicReward, TransitionBatch
from sgeval.wrappers._obs import check_encodable, module_obs, module_observation_space

__all__ = [
    "IntrinsicRewardWrapper",
    "ModuleHost",
    "WrapperOptions",
    "bind_module",
    "build_module",
    "check_wrapper_args",
]

ModuleSpec = IntrinsicReward | type[IntrinsicReward] | Callable[[], IntrinsicReward]

#: module -> the wrapper that uses it (weak both ways: a module is free again once its
#: wrapper is closed or collected).
_OWNERS: weakref.WeakKeyDictionary[IntrinsicReward, weakref.ref[Any]] = weakref.WeakKeyDictionary()

_FACTORY_HINT = (
    "pass a factory instead, so that each env builds its own module: "
    "IntrinsicRewardWrapper(env, module=SGEReward) or module=lambda: SGEReward(predictor='last'); "
    "with SB3: make_vec_env(env_id, n_envs, wrapper_class=IntrinsicRewardWrapper, "
    "wrapper_kwargs={'module': SGEReward})"
)


def build_module(module: Any, observation_space: Any, action_space: Any) -> IntrinsicReward:
    """The module a wrapper uses, from an instance, a class or a zero-argument factory.

    * an :class:`~sgeval.rewards.IntrinsicReward` instance is used as it is;
    * a subclass is instantiated; the constructor arguments named ``observation_space``
      and ``action_space`` (ICM, RND) get the spaces the module sees
      (:func:`~sgeval.wrappers.module_observation_space` of the env's, and the env's);
    * any other callable is called with no arguments and must return a module
      (e.g. ``functools.partial(SGEReward, predictor="last")``).

    Raises:
        ConfigError: for anything else, or a factory that returns no module.
    """
    if isinstance(module, IntrinsicReward):
        return module
    if isinstance(module, type) and issubclass(module, IntrinsicReward):
        params = inspect.signature(module).parameters
        kwargs: dict[str, Any] = {}
        if "observation_space" in params:
            kwargs["observation_space"] = module_observation_space(observation_space)
        if "action_space" in params:
            kwargs["action_space"] = action_space
        return module(**kwargs)
    if callable(module) and not isinstance(module, type):
        built = module()
        if not isinstance(built, IntrinsicReward):
            raise ConfigError(
                f"module factory {describe(module)} must return an IntrinsicReward, "
                f"got {describe(built)}"
            )
        return built
    raise ConfigError(
        "module must be an IntrinsicReward, an IntrinsicReward class or a zero-argument "
        f"callable returning one, got {describe(module)}"
    )


def bind_module(module: IntrinsicReward, owner: Any) -> None:
    """Record that ``owner`` (a wrapper) uses ``module``.

    Raises:
        ConfigError: if another live wrapper uses ``module`` already: one module would
            interleave the streams of several envs and each env's seeded reset would
            reset the shared module. The message shows the factory form.
    """
    ref = _OWNERS.get(module)
    current = None if ref is None else ref()
    if current is not None and current is not owner:
        raise ConfigError(
            f"module {module!r} (id {id(module):#x}) is already used by the wrapper of "
            f"another env; one module per env is needed: {_FACTORY_HINT}"
        )
    _OWNERS[module] = weakref.ref(owner)


def release_module(module: IntrinsicReward, owner: Any) -> None:
    """Undo :func:`bind_module` (nothing happens if ``owner`` does not hold ``module``)."""
    ref = _OWNERS.get(module)
    if ref is not None and ref() is owner:
        del _OWNERS[module]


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


class WrapperOptions(TypedDict, total=False):
    """The keyword options of both wrappers (see :class:`IntrinsicRewardWrapper`)."""

    update_every: int
    sensor_key: str
    reseed_module: bool


class ModuleHost:
    """The module side both wrappers share: build, validate and bind the module, reset
    it, and feed it one batch per step (updating it every ``update_every`` batches)."""

    module: IntrinsicReward
    weight: float
    update_every: int
    sensor_key: str
    reseed_module: bool
    _pending: list[TransitionBatch]

    def _attach(
        self,
        module: ModuleSpec,
        observation_space: Any,
        action_space: Any,
        weight: Any,
        *,
        update_every: int = 1,
        sensor_key: str = "sensor",
        reseed_module: bool = True,
    ) -> None:
        """Build the module on one env's spaces, validate the options and bind it here."""
        built = build_module(module, observation_space, action_space)
        self.weight, self.update_every = check_wrapper_args(
            built, weight, update_every, sensor_key, reseed_module
        )
        if built.reads_observations:
            check_encodable(observation_space, type(built).__name__)
        bind_module(built, self)
        self.module = built
        self.sensor_key = sensor_key
        self.reseed_module = reseed_module
        self._pending = []

    def _reset_module(self, seed: int | None, n_envs: int) -> None:
        """Reset the module if it never was, or on a seeded reset with ``reseed_module``."""
        if not self.module.ready or (seed is not None and self.reseed_module):
            self.module.reset(seed, n_envs=n_envs)
            self._pending = []

    def _feed(
        self, batch: TransitionBatch
    ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
        """The module's rewards and components of ``batch``; once ``update_every`` batches
        are pending, one ``module.update`` on all of them."""
        rewards = self.module.compute(batch)
        components = dict(self.module.components)
        self._pending.append(batch)
        if len(self._pending) >= self.update_every:
            self.module.update(TransitionBatch.concatenate(self._pending))
            self._pending = []
        return rewards, components


class IntrinsicRewardWrapper(
    gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs, ModuleHost
):
    """Adds ``weight * module.compute(transition)`` to every reward of a ``gymnasium.Env``.

    ``module`` is an :class:`~sgeval.rewards.IntrinsicReward` instance, or a class or
    zero-argument factory from which the wrapper builds its own (:func:`build_module`).
    One module serves one env: an instance already used by another live wrapper raises
    a :class:`~sgeval.errors.ConfigError` showing the factory form. With Stable-Baselines3
    vector envs, pass the class::

        make_vec_env("sgeval/VibrationGrid-v0", n_envs=4,
                     wrapper_class=IntrinsicRewardWrapper,
                     wrapper_kwargs={"module": SGEReward})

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

    Observations: for a module that reads them (``module.reads_observations``: Count,
    ICM, RND), those of array spaces (Box, Discrete, MultiDiscrete, MultiBinary) reach
    the module as they are, Dict and Tuple ones flattened with
    ``gymnasium.spaces.flatten`` (build ICM / RND on
    :func:`~sgeval.wrappers.module_observation_space` of the env's space), and a space
    with no array form (Text, Graph, MiniGrid's mission, ...) raises a
    :class:`~sgeval.errors.ConfigError` at construction naming the subspace and the fix.
    A module that does not read them (SGE) gets no flattening: ``next_obs`` holds the
    observation for array spaces and a placeholder ``0.0`` otherwise, and the env's own
    observation is in ``batch.env_next_obs`` (what ``SGEReward(sensor_fn=...)`` reads).

    Args:
        env: the environment.
        module: the intrinsic reward: an instance, a class or a zero-argument factory.
        weight: multiplies the module's output (finite).
        update_every: steps between calls to ``module.update`` (>= 1).
        sensor_key: info key of the sensor inputs, shape ``(n_inputs,)``.
        reseed_module: see above.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        module: ModuleSpec,
        weight: float = 1.0,
        **options: Unpack[WrapperOptions],
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, module=module, weight=weight, **options)
        gym.Wrapper.__init__(self, env)
        self._attach(module, env.observation_space, env.action_space, weight, **options)
        self._obs: Any = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the env (and the module: see the class docstring)."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._reset_module(seed, 1)
        self._obs = self._module_obs(obs)
        return obs, info

    def _module_obs(self, obs: Any) -> Any:
        """``obs`` as the module sees it (see the class docstring)."""
        return module_obs(self.env.observation_space, obs, self.module.reads_observations)

    def close(self) -> None:
        """Close the env and free the module for another wrapper."""
        release_module(self.module, self)
        super().close()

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
            self._module_obs(next_obs),
            info,
            sensors,
            env_next_obs=next_obs,
        )
        rewards, comps = self._feed(batch)
        intrinsic = self.weight * float(rewards[0, 0])
        components = {key: float(val[0, 0]) for key, val in comps.items()}
        self._obs = batch.next_obs[0, 0]
        info = dict(info)
        info["intrinsic"] = intrinsic
        info["extrinsic"] = float(reward)
        info[self.module.name] = components
        return next_obs, float(reward) + intrinsic, terminated, truncated, info
