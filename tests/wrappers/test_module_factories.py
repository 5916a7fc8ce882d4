"""Issue 12, friction 2: one module per wrapped env (factories, and a clear error)."""

from __future__ import annotations

import functools
import gc

import gymnasium as gym
import pytest

import sgeval.envs  # noqa: F401  (registers the sgeval envs)
from _support.toy_env import ToySensorEnv
from sgeval.errors import ConfigError
from sgeval.rewards import CountReward, ICMReward, RNDReward, SGEReward
from sgeval.wrappers import IntrinsicRewardWrapper, build_module


def test_a_class_builds_one_module_per_env() -> None:
    a = IntrinsicRewardWrapper(ToySensorEnv(), SGEReward)
    b = IntrinsicRewardWrapper(ToySensorEnv(), SGEReward)
    assert isinstance(a.module, SGEReward) and isinstance(b.module, SGEReward)
    assert a.module is not b.module


def test_icm_and_rnd_classes_get_the_spaces_the_module_sees() -> None:
    env = gym.make("sgeval/NoisyTVGrid-v0")  # Dict observation: flattened for the module
    icm = IntrinsicRewardWrapper(env, ICMReward).module
    assert isinstance(icm, ICMReward)
    assert icm.action_space == env.action_space
    assert isinstance(icm.observation_space, gym.spaces.Box)  # flatten_space of the Dict
    rnd = IntrinsicRewardWrapper(gym.make("sgeval/NoisyTVGrid-v0"), RNDReward).module
    assert isinstance(rnd, RNDReward)


def test_a_zero_argument_factory_builds_the_module() -> None:
    wrapped = IntrinsicRewardWrapper(ToySensorEnv(), functools.partial(SGEReward, predictor="last"))
    assert isinstance(wrapped.module, SGEReward) and wrapped.module.predictor == "last"
    wrapped.reset(seed=0)
    assert "sge" in wrapped.step(1)[4]


def test_an_instance_bound_to_another_env_raises_with_the_factory_form() -> None:
    module = SGEReward(predictor="last")
    first = IntrinsicRewardWrapper(ToySensorEnv(), module)
    with pytest.raises(ConfigError, match=r"already used") as err:
        IntrinsicRewardWrapper(ToySensorEnv(), module)
    message = str(err.value)
    assert "module=SGEReward" in message
    assert "wrapper_kwargs={'module': SGEReward}" in message
    assert first.module is module  # the first wrapper keeps it


def test_a_closed_or_collected_wrapper_frees_its_module() -> None:
    module = CountReward()
    first = IntrinsicRewardWrapper(ToySensorEnv(), module)
    first.close()
    second = IntrinsicRewardWrapper(ToySensorEnv(), module)
    assert second.module is module
    del second
    gc.collect()
    assert IntrinsicRewardWrapper(ToySensorEnv(), module).module is module


def test_a_factory_must_return_a_module() -> None:
    with pytest.raises(ConfigError, match="must return an IntrinsicReward"):
        IntrinsicRewardWrapper(ToySensorEnv(), lambda: "count")  # type: ignore[arg-type,return-value]
    with pytest.raises(ConfigError, match="zero-argument callable"):
        build_module(3, ToySensorEnv().observation_space, ToySensorEnv().action_space)


def test_separate_modules_keep_separate_streams() -> None:
    """Two envs with their own SGE module give the same rewards as each alone."""
    solo = IntrinsicRewardWrapper(ToySensorEnv(), functools.partial(SGEReward, predictor="last"))
    solo.reset(seed=4)
    alone = [solo.step(a)[1] for a in [1, 1, 0, 1]]
    a = IntrinsicRewardWrapper(ToySensorEnv(), functools.partial(SGEReward, predictor="last"))
    b = IntrinsicRewardWrapper(ToySensorEnv(), functools.partial(SGEReward, predictor="last"))
    a.reset(seed=4)
    b.reset(seed=9)
    interleaved = []
    for act in [1, 1, 0, 1]:
        interleaved.append(a.step(act)[1])
        b.step(act)
    assert interleaved == alone
