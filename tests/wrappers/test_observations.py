"""Issue 12, frictions 3 and 4: what observation modules and sensor_fn see."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import sgeval.envs  # noqa: F401  (registers the sgeval envs)
from _support.toy_env import TextObsEnv
from sgeval.errors import ConfigError
from sgeval.rewards import CountReward, ICMReward, SGEReward
from sgeval.wrappers import IntrinsicRewardWrapper, module_observation_space


def test_sensor_fn_gets_the_envs_own_dict_observation() -> None:
    seen: list[Any] = []

    def features(obs: Any, info: Any) -> Any:
        seen.append(obs)
        return obs["features"]

    env = IntrinsicRewardWrapper(
        gym.make("sgeval/NoisyTVGrid-v0"), SGEReward(predictor="last", sensor_fn=features)
    )
    env.reset(seed=0)
    obs, _, _, _, info = env.step(1)
    assert isinstance(seen[-1], dict) and set(seen[-1]) == {"cell", "features"}
    np.testing.assert_array_equal(seen[-1]["features"], obs["features"])
    assert -1.0 <= info["intrinsic"] <= 1.0


def test_module_that_reads_no_observation_works_on_a_text_space() -> None:
    env = IntrinsicRewardWrapper(TextObsEnv(), SGEReward(predictor="last"))
    env.reset(seed=0)
    obs, _, _, _, info = env.step(1)
    assert obs["mission"] == "go right" and "sge" in info


def test_unencodable_space_gets_a_one_line_error_naming_the_subspace_and_fix() -> None:
    with pytest.raises(ConfigError) as err:
        IntrinsicRewardWrapper(TextObsEnv(), CountReward())
    msg = str(err.value)
    assert "\n" not in msg
    assert "observation_space['mission']" in msg and "Text" in msg
    assert "minigrid.wrappers.ImgObsWrapper" in msg and "CountReward" in msg
    with pytest.raises(ConfigError, match=r"\['mission'\] is a Text"):
        module_observation_space(TextObsEnv().observation_space)


def test_array_and_dict_observations_still_reach_reading_modules_flattened() -> None:
    env = IntrinsicRewardWrapper(gym.make("sgeval/NoisyTVGrid-v0"), CountReward())
    env.reset(seed=0)
    env.step(1)
    (key,) = env.module.counts
    n_cells = env.unwrapped.layout.n_cells
    assert len(key) == n_cells + env.unwrapped.n_features  # one-hot cell + features


minigrid = pytest.importorskip("minigrid")


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_minigrid_default_observation_with_sge_and_the_fix_for_icm() -> None:
    from minigrid.wrappers import ImgObsWrapper

    from sgeval.adapters import MotionSensor

    raw = gym.make("MiniGrid-Empty-5x5-v0")
    with pytest.raises(ConfigError, match=r"\['mission'\] is a MissionSpace.*ImgObsWrapper"):
        IntrinsicRewardWrapper(raw, ICMReward)
    # SGE never reads the observation: MiniGrid's Dict goes through untouched
    sge = IntrinsicRewardWrapper(
        MotionSensor(gym.make("MiniGrid-Empty-5x5-v0"), n_inputs=20, seed=0),
        SGEReward(predictor="last"),
    )
    sge.reset(seed=0)
    _, _, _, _, info = sge.step(2)  # forward
    assert np.isfinite(info["intrinsic"])
    # ICM on the image: uint8 pixels scaled to [0, 1], so the error stays small
    icm = IntrinsicRewardWrapper(ImgObsWrapper(gym.make("MiniGrid-Empty-5x5-v0")), ICMReward)
    icm.reset(seed=0)
    errors = [icm.step(icm.action_space.sample())[4]["icm"]["forward_error"] for _ in range(5)]
    assert max(errors) < 10.0
