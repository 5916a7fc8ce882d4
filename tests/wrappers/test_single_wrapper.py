"""IntrinsicRewardWrapper on single Gymnasium envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sgeval.envs  # noqa: F401  (registers the sgeval envs)
from _support.toy_env import N_INPUTS, ToySensorEnv
from sgeval.errors import ConfigError, InputError, LifecycleError
from sgeval.rewards import (
    CountReward,
    ICMReward,
    IntrinsicReward,
    RNDReward,
    SGEReward,
    TransitionBatch,
)
from sgeval.wrappers import IntrinsicRewardWrapper, module_observation_space

# check_env warns that a wrapped env is not its unwrapped self: expected here.
CHECK_ENV_WARNING = pytest.mark.filterwarnings("ignore:.*different from the unwrapped")


def modules(env: gym.Env) -> dict[str, IntrinsicReward]:
    obs_space = module_observation_space(env.observation_space)
    return {
        "count": CountReward(),
        "icm": ICMReward(obs_space, env.action_space),
        "rnd": RNDReward(obs_space),
        "sge": SGEReward(predictor="last"),
    }


@CHECK_ENV_WARNING
@pytest.mark.parametrize("name", ["count", "icm", "rnd", "sge"])
@pytest.mark.parametrize("box_obs", [False, True])
def test_check_env_passes_on_toy_env(name: str, box_obs: bool) -> None:
    env = ToySensorEnv(box_obs=box_obs)
    wrapped = IntrinsicRewardWrapper(env, modules(env)[name])
    check_env(wrapped, skip_render_check=True)


@CHECK_ENV_WARNING
@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value")
@pytest.mark.parametrize("env_id", ["sgeval/VibrationGrid-v0", "sgeval/NoisyTVGrid-v0"])
@pytest.mark.parametrize("name", ["count", "icm", "rnd", "sge"])
def test_check_env_passes_on_sgeval_envs(env_id: str, name: str) -> None:
    env = gym.make(env_id)
    wrapped = IntrinsicRewardWrapper(env, modules(env)[name])
    check_env(wrapped, skip_render_check=True)


def test_sge_on_vibration_grid_reports_curiosity_and_fear() -> None:
    env = IntrinsicRewardWrapper(gym.make("sgeval/VibrationGrid-v0"), SGEReward())
    env.reset(seed=0)
    _, reward, _, _, info = env.step(env.action_space.sample())
    assert set(info["sge"]) == {"curiosity", "fear", "fear_strength", "E", "R"}
    assert info["sge"]["fear_strength"] == pytest.approx(1.0 - info["sge"]["fear"])
    assert 0.0 <= info["sge"]["curiosity"] <= 1.0 and 0.0 <= info["sge"]["fear"] <= 1.0
    assert reward == pytest.approx(info["extrinsic"] + info["intrinsic"])
    assert info["intrinsic"] == info["sge"]["R"]


def test_spaces_are_the_wrapped_envs() -> None:
    env = ToySensorEnv()
    wrapped = IntrinsicRewardWrapper(env, CountReward())
    assert wrapped.observation_space == env.observation_space
    assert wrapped.action_space == env.action_space


def test_reward_and_info_and_the_two_weights_multiply() -> None:
    env = IntrinsicRewardWrapper(ToySensorEnv(), CountReward(weight=2.0), weight=3.0)
    env.reset(seed=0)
    _, r1, _, _, info1 = env.step(1)
    assert info1["intrinsic"] == pytest.approx(6.0)  # 3 * 2 * 1/sqrt(1)
    assert info1["extrinsic"] == pytest.approx(-0.1)
    assert r1 == pytest.approx(-0.1 + 6.0)
    assert info1["count"] == {"count": 1.0}
    assert info1["sensor"].shape == (N_INPUTS,)  # the env's own info is kept
    env.step(0)
    _, _, _, _, info3 = env.step(1)  # back to cell 1: second visit
    assert info3["intrinsic"] == pytest.approx(6.0 / np.sqrt(2))


def test_seeded_reset_restarts_module_unseeded_reset_keeps_it() -> None:
    module = CountReward()
    env = IntrinsicRewardWrapper(ToySensorEnv(), module)
    env.reset(seed=0)
    env.step(1)
    env.reset()  # episode boundary: counts kept
    _, _, _, _, info = env.step(1)
    assert info["count"]["count"] == 2.0
    env.reset(seed=0)  # seeded: a fresh module
    assert module.counts == {}
    assert module.seed == 0


def test_seeded_runs_are_reproducible_with_icm() -> None:
    def rollout() -> list[float]:
        env = ToySensorEnv()
        wrapped = IntrinsicRewardWrapper(env, ICMReward(env.observation_space, env.action_space))
        wrapped.reset(seed=5)
        return [float(wrapped.step(a)[1]) for a in [1, 1, 0, 1, 1, 1]]

    assert rollout() == rollout()


def test_reseed_module_false_keeps_a_loaded_state() -> None:
    module = CountReward()
    module.reset(0)
    module.update(TransitionBatch.from_single(0, 1, 1))
    env = IntrinsicRewardWrapper(ToySensorEnv(), module, reseed_module=False)
    env.reset(seed=3)
    assert module.counts == {1: 1}
    _, _, _, _, info = env.step(1)
    assert info["count"]["count"] == 2.0


def test_update_every_batches_the_updates() -> None:
    module = CountReward()
    env = IntrinsicRewardWrapper(ToySensorEnv(), module, update_every=3)
    env.reset(seed=0)
    env.step(1)
    env.step(1)
    assert module.n_updates == 0 and module.counts == {}
    env.step(0)
    assert module.n_updates == 1
    assert module.counts == {1: 2, 2: 1}


def test_sge_without_sensor_in_info_raises() -> None:
    class NoSensor(ToySensorEnv):
        def step(self, action: object) -> tuple:  # type: ignore[override]
            obs, r, term, trunc, _info = super().step(action)
            return obs, r, term, trunc, {}

    env = IntrinsicRewardWrapper(NoSensor(), SGEReward(predictor="last"))
    env.reset(seed=0)
    with pytest.raises(InputError, match="sensor"):
        env.step(1)
    counted = IntrinsicRewardWrapper(NoSensor(), CountReward())  # needs no sensors
    counted.reset(seed=0)
    assert counted.step(1)[4]["intrinsic"] == 1.0


def test_sensor_key_is_configurable() -> None:
    class Accel(ToySensorEnv):
        def step(self, action: object) -> tuple:  # type: ignore[override]
            obs, r, term, trunc, info = super().step(action)
            return obs, r, term, trunc, {"accel": info["sensor"]}

    a = IntrinsicRewardWrapper(Accel(), SGEReward(predictor="last", sensor_key="accel"))
    b = IntrinsicRewardWrapper(ToySensorEnv(), SGEReward(predictor="last"))
    a.reset(seed=1)
    b.reset(seed=1)
    assert a.step(1)[1] == b.step(1)[1]


def test_step_before_reset_raises() -> None:
    env = IntrinsicRewardWrapper(ToySensorEnv(), CountReward())
    with pytest.raises(LifecycleError, match="reset"):
        env.step(1)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"module": "count"}, "module"),
        ({"weight": float("inf")}, "weight"),
        ({"update_every": 0}, "update_every"),
        ({"sensor_key": 1}, "sensor_key"),
        ({"reseed_module": "yes"}, "reseed_module"),
    ],
)
def test_config_errors_name_the_field(kwargs: dict[str, object], field: str) -> None:
    args: dict[str, object] = {"module": CountReward(), **kwargs}
    with pytest.raises(ConfigError, match=field):
        IntrinsicRewardWrapper(ToySensorEnv(), **args)  # type: ignore[arg-type]


def test_non_1d_sensor_info_is_left_in_the_info() -> None:
    class TwoSensors(ToySensorEnv):
        def step(self, action: object) -> tuple:  # type: ignore[override]
            obs, r, term, trunc, info = super().step(action)
            return obs, r, term, trunc, {"sensor": np.stack([info["sensor"], info["sensor"]])}

    env = IntrinsicRewardWrapper(TwoSensors(), CountReward())
    env.reset(seed=0)
    _, _, _, _, info = env.step(1)
    assert info["intrinsic"] == 1.0 and info["sensor"].shape == (2, N_INPUTS)
