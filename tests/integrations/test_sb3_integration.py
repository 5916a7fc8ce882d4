"""SB3: make_vec_env with the wrapper, and the rollout-level IntrinsicRewardCallback."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import pytest

from _support.threads import one_torch_thread  # noqa: F401  (autouse fixture)

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

import sgeval.envs  # noqa: F401  (registers the sgeval envs)
from sgeval.errors import ConfigError
from sgeval.integrations.sb3 import IntrinsicRewardCallback
from sgeval.rewards import CountReward, ICMReward, RNDReward, SGEReward
from sgeval.wrappers import IntrinsicRewardWrapper

GRID = "sgeval/VibrationGrid-v0"
SMALL = {"n_inputs": 10, "max_steps": 30}
# SGE with the fast "last" predictor; the other modules as classes (ICM / RND get the spaces)
MODULES: dict[str, Any] = {
    "count": CountReward,
    "icm": ICMReward,
    "rnd": RNDReward,
    "sge": functools.partial(SGEReward, predictor="last"),
}


def ppo(env: Any, seed: int = 0, n_steps: int = 64) -> PPO:
    return PPO(
        "MlpPolicy", env, n_steps=n_steps, batch_size=64, n_epochs=1, seed=seed, device="cpu"
    )


def test_make_vec_env_asks_for_rgb_array_and_gets_it() -> None:
    venv = make_vec_env(GRID, n_envs=2, seed=0, env_kwargs=SMALL)
    venv.reset()
    frames = venv.get_images()
    assert len(frames) == 2 and frames[0].dtype == np.uint8 and frames[0].ndim == 3


@pytest.mark.parametrize("name", sorted(MODULES))
def test_make_vec_env_then_ppo_learn_2048_with_each_module(name: str) -> None:
    venv = make_vec_env(
        GRID,
        n_envs=2,
        seed=0,
        env_kwargs=SMALL,
        wrapper_class=IntrinsicRewardWrapper,
        # ICM / RND train every 16 steps to keep the test short
        wrapper_kwargs={"module": MODULES[name], "update_every": 16},
    )
    modules = [w.module for w in venv.envs if isinstance(w, IntrinsicRewardWrapper)] or [
        e.env.module for e in venv.envs
    ]
    assert len({id(m) for m in modules}) == 2  # one module per sub-env
    model = ppo(venv, n_steps=256).learn(2048)
    assert model.num_timesteps == 2048
    assert all(m.ready for m in modules)


def test_one_instance_for_several_sub_envs_raises_the_factory_form() -> None:
    with pytest.raises(ConfigError, match=r"already used.*wrapper_kwargs=\{'module': SGEReward\}"):
        make_vec_env(
            GRID,
            n_envs=2,
            env_kwargs=SMALL,
            wrapper_class=IntrinsicRewardWrapper,
            wrapper_kwargs={"module": SGEReward(predictor="last")},
        )


def rollout_buffer_after_one_rollout(callback: IntrinsicRewardCallback | None) -> Any:
    venv = make_vec_env(GRID, n_envs=2, seed=3, env_kwargs=SMALL)
    model = ppo(venv, seed=3, n_steps=32)
    model.learn(64, callback=callback)  # the buffer then holds the last of two rollouts
    return model.rollout_buffer


def test_callback_adds_the_bonus_to_the_buffer_and_recomputes_returns() -> None:
    plain = rollout_buffer_after_one_rollout(None)
    callback = IntrinsicRewardCallback(CountReward, weight=0.5)
    bonus = rollout_buffer_after_one_rollout(callback)
    assert callback.last_intrinsic is not None and callback.last_intrinsic.shape == (32, 2)
    # Known answer on the first rollout is not reachable after training, so check the
    # second rollout's bookkeeping: rewards carry the bonus the callback computed...
    intrinsic = callback.last_intrinsic
    assert np.all((intrinsic > 0) & (intrinsic <= 1.0))
    # ...and returns/advantages were recomputed from the new rewards (GAE identity).
    np.testing.assert_allclose(bonus.returns, bonus.advantages + bonus.values, rtol=1e-6)
    assert not np.allclose(bonus.returns, plain.returns)


def test_callback_bonus_equals_the_reward_difference_on_the_first_rollout() -> None:
    """Before any update the policy is the same with and without the callback, so the
    first rollout's actions match and the buffer rewards differ exactly by the bonus."""
    seen: dict[str, Any] = {}

    class Probe(IntrinsicRewardCallback):
        def _on_rollout_end(self) -> None:
            seen["before"] = self.model.rollout_buffer.rewards.copy()
            super()._on_rollout_end()
            seen["after"] = self.model.rollout_buffer.rewards.copy()
            seen["intrinsic"] = self.last_intrinsic

    venv = make_vec_env(GRID, n_envs=2, seed=1, env_kwargs=SMALL)
    ppo(venv, seed=1, n_steps=32).learn(32, callback=Probe(CountReward, weight=0.25))
    np.testing.assert_allclose(
        seen["after"] - seen["before"], 0.25 * seen["intrinsic"], rtol=1e-6, atol=1e-7
    )


@pytest.mark.parametrize("name", sorted(MODULES))
def test_callback_with_each_module_runs_ppo(name: str) -> None:
    venv = make_vec_env(GRID, n_envs=2, seed=0, env_kwargs=SMALL)
    callback = IntrinsicRewardCallback(MODULES[name])
    ppo(venv, n_steps=64).learn(256, callback=callback)
    assert callback.module is not None and callback.module.n_updates == 2
    assert callback.last_intrinsic is not None and np.all(np.isfinite(callback.last_intrinsic))
